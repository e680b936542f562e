# A quick batch with a real result: 9 Dataset I settings (10 / 20 / 30 obstacles at 2 / 4 /
# 6 m/s) x 2 seeds = 18 maps, 4 seeded trials per map for each of 2 combinations = 144
# flights, about 3 minutes on 2 cores (`swerve run scenarios/quick.yaml --out DIR --workers
# 2`, then `swerve metrics DIR`). Enough for survivability's SRCC to be clearly above 0 and
# its CV defined; rankings as tight as the paper's need the Dataset I slices.
name: quick
base:
  seed: 0
  map: {size: [50.0, 50.0], resolution: 1.0, walls: true}
  obstacles:
    motion: constant_velocity
    random: {radius: 1.0, radius_jitter: 0.2, heading: spread, clearance: 8.0}
  vehicle: {start: [4.0, 4.0], radius: 1.0, max_accel: 4.0, max_yaw_rate: 1.4, altitude: 3.0}
  sensor: {fov_deg: 90.0, range: 8.0, rays: 50, noise: 0.0}
  run: {timeout: 60.0, goal_tolerance: 1.0, dt: 0.1}
grid:
  obstacles.random.count: [10, 20, 30]
  obstacles.random.speed: [2.0, 4.0, 6.0]
seeds: 2
trials:
  start_goal: grid3x3
  max_speed: [4.0]
  per_map: 4
combinations:
  - {planner: local_primitives, gaze: fullrange}
  - {planner: global_primitives, gaze: finean}
