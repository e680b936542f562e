# A slice of Dataset II, type 3 (supplementary section IV.C): the same 45 maps of obstacles that
# avoid each other (RVO/ORCA motion) as dataset2_rvo.yaml, 6 trials per map instead of 216.
# `swerve run ... --out DIR2`, then `swerve metrics DIR2 --fit-on DIR1` (DIR1 a Dataset I run).
# Drawn as dataset2_rvo.yaml: map_id 0-4 (base.seed 0 + seed index), per trial.
name: dataset2_rvo_small
base:
  seed: 0
  map: {size: [50.0, 50.0], resolution: 1.0, walls: true}
  obstacles:
    motion: rvo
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
  per_map: 6  # of 216 (a fixed, seeded subset): about 15 minutes on 2 cores
  draw: per_trial  # the paper code's protocol; per_map: one map for all trials
combinations:
  - {planner: local_primitives, gaze: fullrange}
  - {planner: global_primitives, gaze: finean}
  - {planner: mpc, gaze: lookahead}
