"""Search and capture: coverage waypoints, goal arbitration (the paper's mu, a greedy tracking
arbiter with memory and a re-planned tour over the tracks), the target tracker and the mission
runner on the stage-2 twin.

Names load on first use (:mod:`asvrl._lazy`): the arbiters do not pull in the twin."""

from asvrl._lazy import lazy_exports

__getattr__, __dir__, __all__ = lazy_exports(__name__, {
    "lawnmower": "waypoints", "next_waypoint": "waypoints", "GoalChoice": "arbiter", "NearestEligibleArbiter": "arbiter",
    "Mission": "mission", "MissionResult": "mission", "run_mission": "mission", "NET_OPENING": "mission",
    "in_net": "mission", "small_area": "mission", "large_area": "mission", "FAILURE_MODES": "mission",
    "TargetTracker": "tracking", "Track": "tracking", "TrackingArbiter": "tracking_arbiter",
    "TourArbiter": "tour", "plan_tour": "tour",
})  # fmt: skip
