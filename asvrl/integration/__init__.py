"""Search and capture: coverage waypoints, goal arbitration (the paper's mu and a tracking
arbiter with memory), the target tracker and the mission runner on the stage-2 twin."""

from asvrl.integration.arbiter import GoalChoice, NearestEligibleArbiter
from asvrl.integration.mission import (
    FAILURE_MODES,
    NET_OPENING,
    Mission,
    MissionResult,
    in_net,
    large_area,
    run_mission,
    small_area,
)
from asvrl.integration.tracking import TargetTracker, Track, TrackingArbiter
from asvrl.integration.waypoints import lawnmower

__all__ = ["lawnmower", "GoalChoice", "NearestEligibleArbiter", "Mission", "MissionResult", "run_mission",
           "NET_OPENING", "in_net", "small_area", "large_area", "FAILURE_MODES", "TargetTracker", "Track", "TrackingArbiter"]  # fmt: skip
