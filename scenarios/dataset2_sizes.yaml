# Dataset II, type 2 (supplementary section IV.B): 45 maps, obstacle count in {10, 20, 30},
# one speed per map in {2, 4, 6} m/s, each obstacle's radius drawn uniformly from [0.5, 1.5] m.
# The paper's code (`script/validation_size.py`) seeds each map by its map_id 0-4 (base.seed 0 +
# seed index) and, per trial, draws x, y, then the radius in [0.5, 1.5] m per candidate, clear of
# that trial's start; headings spread as in Dataset I.
name: dataset2_sizes
base:
  seed: 0
  map: {size: [50.0, 50.0], resolution: 1.0, walls: true}
  obstacles:
    motion: constant_velocity
    random: {heading: spread, clearance: 8.0, radius_range: [0.5, 1.5]}
  vehicle: {start: [4.0, 4.0], radius: 1.0, max_accel: 4.0, max_yaw_rate: 1.4, altitude: 3.0}
  sensor: {fov_deg: 90.0, range: 8.0, rays: 50, noise: 0.0}
  run: {timeout: 80.0, goal_tolerance: 1.0, dt: 0.1}
grid:
  obstacles.random.count: [10, 20, 30]
  obstacles.random.speed: [2.0, 4.0, 6.0]
seeds: 5
trials:
  start_goal: grid3x3
  max_speed: [2.0, 4.0, 6.0]
  per_map: 216
  draw: per_trial  # the paper code's protocol; per_map: one map for all trials
combinations:
  - {planner: local_primitives, gaze: fullrange}
  - {planner: global_primitives, gaze: finean}
  - {planner: mpc, gaze: lookahead}
