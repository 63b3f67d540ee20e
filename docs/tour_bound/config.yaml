policy:
- runs/reproduce/sweep_results/trials/rate_limited-seed0/policy.pt
seeds:
- 0
- 1
- 2
- 3
- 4
goal_ranges:
- 2.0
- 4.0
- 7.0
goal_bearings_deg:
- 0.0
- 45.0
- 90.0
- 135.0
- 170.0
- -45.0
- -90.0
greedy_turn_radius: 1.5
