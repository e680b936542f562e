# FullRange + local primitives on 8 more trials per map of dataset1_slice.yaml's 54 maps
# (another seeded subset, trials.seed 1: 432 flights), to narrow that row's per-speed shares
# (144 flights per speed in the slice, +-0.08): `swerve run scenarios/dataset1_slice_more.yaml
# --out DIR_B`, then `swerve table DIR --also DIR_B` (a trial both hold counts once).
name: dataset1_slice_more
base:
  seed: 0
  map: {size: [50.0, 50.0], resolution: 1.0, walls: true}
  obstacles:
    motion: constant_velocity
    random: {radius_jitter: 0.2, heading: spread, clearance: 8.0}
  vehicle: {model: kinematic, start: [4.0, 4.0], radius: 1.0, max_accel: 4.0,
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
  seed: 1
  draw: per_trial
combinations:
  - {planner: local_primitives, gaze: fullrange}
