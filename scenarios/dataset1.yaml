# Dataset I of the paper: 27 settings x 20 seeds = 540 maps; per map 72 start/goal pairs of
# the 3 x 3 grid {4, 25, 46}^2 m x 3 MAV speed limits = 216 trials, each flown by every
# combination. Lower trials.per_map to trade accuracy for time (a fixed, seeded subset).
name: dataset1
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
seeds: 20
trials:
  start_goal: grid3x3
  max_speed: [2.0, 4.0, 6.0]
  per_map: 216
  draw: per_trial  # the paper code's protocol; per_map: one map for all trials
# The three planners the paper carries to Dataset II (best, worst, and a third kind), so the
# Dataset I fit applies to the Dataset II runs.
combinations:
  - {planner: local_primitives, gaze: fullrange}
  - {planner: global_primitives, gaze: finean}
  - {planner: mpc, gaze: lookahead}
