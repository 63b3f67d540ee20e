policy:
- runs/reproduce/sweep_results/trials/rate_limited-seed0/policy.pt
- runs/reproduce/sweep_results/trials/rate_limited-seed1/policy.pt
- runs/reproduce/sweep_results/trials/rate_limited-seed2/policy.pt
- runs/reproduce/sweep_results/trials/rate_limited-seed3/policy.pt
- runs/reproduce/sweep_results/trials/rate_limited-seed4/policy.pt
experiments:
- E2
arbiters:
- paper
- tracking
- tour
area: null
seeds:
- 0
perception: null
arbiter_params:
  paper:
    tau_max: 5.0
    r_z: 0.3
    r_w: 1.5
    r_d: 5.0
    loop: false
  tracking:
    r_z: 0.3
    r_w: 1.5
    turn_radius: 1.5
    hysteresis: 0.7
    speed: 0.5
    margin: 3.0
    cover_range: 3.0
    loop: false
    sigma_px: 4.0
    sigma_pitch_deg: 1.0
    accel_std: 0.01
    gate: 9.2103
    confirm_hits: 2
    max_misses: 3.0
    collect_window: 3.0
  tour:
    r_z: 0.3
    r_w: 1.5
    turn_radius: 1.5
    hysteresis: 0.7
    speed: 0.5
    margin: 3.0
    cover_range: 3.0
    loop: false
    sigma_px: 4.0
    sigma_pitch_deg: 1.0
    accel_std: 0.01
    gate: 9.2103
    confirm_hits: 2
    max_misses: 3.0
    collect_window: 3.0
    switch_margin: 1.0
    replan_period: 2.0
    exact_max: 8
    time_budget_s: null
missions:
- E2-large
- E2-small
