# A larger slice of Dataset I (about an hour on one 2-core machine): all 27 settings
# x 2 seeds = 54 maps, 24 of the 216 trials per map (a fixed, seeded subset), the same three
# combinations. `swerve run scenarios/dataset1_medium.yaml --out DIR` then `swerve metrics DIR`.
name: dataset1_medium
base:
  seed: 0
  map: {size: [50.0, 50.0], resolution: 1.0, walls: true}
  obstacles:
    motion: constant_velocity
    random: {radius_jitter: 0.2, heading: spread, clearance: 8.0}
  vehicle: {start: [4.0, 4.0], radius: 1.0, max_accel: 4.0, max_yaw_rate: 1.4, altitude: 3.0}
  sensor: {fov_deg: 90.0, range: 8.0, rays: 50, noise: 0.0}
  run: {timeout: 80.0, goal_tolerance: 1.0, dt: 0.1}
grid:
  obstacles.random.count: [10, 20, 30]
  obstacles.random.radius: [0.5, 1.0, 1.5]
  obstacles.random.speed: [2.0, 4.0, 6.0]
seeds: 2
trials:
  start_goal: grid3x3
  max_speed: [2.0, 4.0, 6.0]
  per_map: 24
  draw: per_trial  # the paper code's protocol; per_map: one map for all trials
# The three planners the paper carries to Dataset II (best, worst, and a third kind), so the
# Dataset I fit applies to the Dataset II runs.
combinations:
  - {planner: local_primitives, gaze: fullrange}
  - {planner: global_primitives, gaze: finean}
  - {planner: mpc, gaze: lookahead}
