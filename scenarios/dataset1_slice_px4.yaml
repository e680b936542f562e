# dataset1_slice.yaml on the PX4-like vehicle: the same 54 maps, 8 trials per map, per-trial
# obstacles and reference rules, all nine combinations (432 flights each, 3888 in all), so each
# row's drop from the kinematic slice is what tracking the trajectory costs.
# `swerve run scenarios/dataset1_slice_px4.yaml --out DIR` then `swerve table DIR`.
name: dataset1_slice_px4
base:
  seed: 0
  map: {size: [50.0, 50.0], resolution: 1.0, walls: true}
  obstacles:
    motion: constant_velocity
    random: {radius_jitter: 0.2, heading: spread, clearance: 8.0}
  vehicle: {model: px4, start: [4.0, 4.0], radius: 1.0, max_accel: 4.0,
            max_yaw_rate: 1.4, altitude: 3.0}
  sensor: {fov_deg: 90.0, range: 8.0, rays: 50, noise: 0.0}
  autonomy: {profile: reference}
  run: {timeout: 80.0, goal_tolerance: 1.0, dt: 0.1}
grid:
  obstacles.random.count: [10, 20, 30]
  obstacles.random.radius: [0.5, 1.0, 1.5]
  obstacles.random.speed: [2.0, 4.0, 6.0]
seeds: 2
trials:
  start_goal: grid3x3
  max_speed: [2.0, 4.0, 6.0]
  per_map: 8
  draw: per_trial
combinations:
  - {planner: local_primitives, gaze: fullrange}
  - {planner: local_primitives, gaze: lookahead}
  - {planner: local_primitives, gaze: owl}
  - {planner: mpc, gaze: fullrange}
  - {planner: global_primitives, gaze: fullrange}
  - {planner: global_primitives, gaze: lookgoal}
  - {planner: global_primitives, gaze: lookahead}
  - {planner: global_primitives, gaze: owl}
  - {planner: global_primitives, gaze: finean}
