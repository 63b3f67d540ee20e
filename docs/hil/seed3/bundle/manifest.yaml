format: 1
asvrl_version: 0.1.0
torch_version: 2.13.0+cpu
training_config: {}
calibration:
  fx: 870.83
  fy: 870.34
  cx: 614.66
  cy: 515.95
  dist:
  - -0.24627
  - 0.077879
  - 0.00022
  - 0.0006
  - 0.0
  rvec:
  - 1.56198
  - -1.56963
  - 0.92502
  tvec:
  - 0.005175
  - 0.534747
  - 0.105753
  width: 1224
  height: 1024
arbiter:
  tau_max: 5.0
  r_z: 0.3
  r_w: 1.5
  r_d: 5.0
  loop: false
  capacity: 64
timing:
  control_period_s: 0.1
  max_pose_age_s: 1.0
  pose_delay_s: 0.0
  detection_latency_s: 0.25013
  actuator_slew_per_s: 1.0
signatures:
  controller.pt:
    call: forward(pose, velocity, goal, prev_command) -> command; checked(...) ->
      (command, policy_failed)
    inputs:
      pose: '[..., 3] world x, y [m], psi [rad]'
      velocity: '[..., 3] body u, v [m/s], r [rad/s]'
      goal: '[..., 2] world x, y [m]'
      prev_command: '[..., 2] left, right in [-1, 1] (the last sent)'
    outputs:
      command: '[..., 2] float32 left, right in [-1, 1], zero where an input or the
        policy is not finite'
      policy_failed: '[..., 1] bool (checked only): the policy''s own output was not
        finite'
  perception.pt:
    call: forward(pixels, roll, pitch) -> (xy, valid)
    inputs:
      pixels: '[N, 2] image u (right), v (down) [px] of one image'
      roll: float hull roll [rad] at the image time
      pitch: float hull pitch [rad] at the image time
    outputs:
      xy: '[N, 2] float64 water points in the level body frame (x forward, y left)
        [m]; NaN where not valid'
      valid: '[N] bool: inside the image and below the horizon'
  arbiter.pt:
    call: forward(t, pose, det_xy, det_stamp, det_valid, mem_xy, mem_stamp, mem_valid,
      tour, waypoints, laps) -> (goal, source, mem_xy, mem_stamp, mem_valid, tour);
      initial_state() -> (mem_xy, mem_stamp, mem_valid, tour)
    inputs:
      t: float mission time [s]
      pose: '[3] world x, y [m], psi [rad]'
      det_xy: '[M, 2] world detections [m]'
      det_stamp: '[M] image times [s]'
      det_valid: '[M] bool'
      mem_xy, mem_stamp, mem_valid: the memory the previous call returned (capacity
        C rows)
      tour: '[2] int64 waypoint index, lap'
      waypoints: '[W, 2] world [m]'
      laps: int
    outputs:
      goal: '[2] float64 world [m], NaN when the tour is done'
      source: 'int: 0 waypoint, 1 detection, 2 done'
      mem_*, tour: the state for the next call
files:
  controller.pt: 726de5de0987bf819836b90142bfc4e75d715b4497bf6ac28988fef4fb30e0f7
  perception.pt: 2d81d4151b64be5faabc21bc2fab0a52d200cb3fca2d06f3a9b980b71d490e6d
  arbiter.pt: 82503e57cd2ae80743700578562dd4ee352ba4506426dd713bda02588aa9dfe0
