ppo:
  condition: train-current
  num_envs: 4096
  iterations: 120
  steps_per_env: 48
  epochs: 5
  minibatches: 4
  clip: 0.2
  value_coef: 1.0
  entropy_coef: 0.0
  gamma: 0.99
  lam: 0.95
  lr: 0.0005
  schedule: adaptive
  desired_kl: 0.01
  max_grad_norm: 1.0
  init_std: 1.0
  hidden:
  - 64
  - 64
  features: none
  seed: 3
  device: cpu
  checkpoint_every: 50
  threads: 1
  compile: true
  update_chunks: 2
  precision: fp32
  grad_clip: joint
  backward: tall-reorder
condition:
  name: train-current
  kind: train
  description: authors' code DR, rate limiter, random current (0-0.4 m/s) and wind
    (0-6 m/s) from any direction, a quarter of the goals drifting; bearing rewards
    from the course over ground; episodes end at the first approach
  policy: rate_limited
  rate_limit: 1.0
  loe: null
  delay_s: 0.0
  perception: null
  dynamics: {}
  randomization:
    thrust_gain:
    - 0.9
    - 1.1
    initial_command:
    - -0.35
    - 0.35
    initial_command_mode: per_thruster
    initial_surge:
    - 0.0
    - 0.7
    initial_yaw_rate:
    - -1.0
    - 1.0
    cog_y_offset:
    - -0.05
    - 0.05
    force_x:
    - -0.3
    - 0.3
    force_y:
    - -0.3
    - 0.3
    torque_z:
    - -0.3
    - 0.3
    obs_position_noise: 0.0
    obs_heading_noise: 0.0
    action_noise: 0.0
  flow:
    current_speed:
    - 0.0
    - 0.4
    current_direction_deg:
    - -180.0
    - 180.0
    current_std: 0.02
    current_tau: 60.0
    goal_drift: 0.25
    wind_speed:
    - 0.0
    - 6.0
    wind_direction_deg:
    - -180.0
    - 180.0
    wind_std: 0.5
    wind_tau: 10.0
  task:
    physics_dt: 0.02
    decimation: 5
    episode_length_s: 60.0
    goal_range:
    - 1.0
    - 10.0
    goal_bearing:
    - -3.141592653589793
    - 3.141592653589793
    spawn_heading:
    - -3.141592653589793
    - 3.141592653589793
    success_distance: 0.1
    rewards:
      distance_progress: 1.0
      bearing_progress: 5.0
      bearing_bonus: 0.01
      energy: -0.1
      speed_window: 1.0
      time: -0.05
      success: 10.0
      bearing_threshold: 0.1
      energy_max: 2.0
      speed_kappa: -10.0
      speed_min: -0.05
      speed_max: 0.6
      bearing_reference: course
    first_approach: true
  rate_limit_substeps: false
  quirks: null
