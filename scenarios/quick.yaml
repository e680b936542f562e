# A quick batch: 4 Dataset I maps (easy to hard) x 3 trials x 2 combinations = 24 flights,
# a couple of minutes on 2 cores. Enough to exercise the whole pipeline, not to rank metrics.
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
  obstacles.random.count: [10, 30]
  obstacles.random.speed: [2.0, 6.0]
seeds: 1
trials:
  start_goal: grid3x3
  max_speed: [4.0]
  per_map: 3
combinations:
  - {planner: local_primitives, gaze: fullrange}
  - {planner: global_primitives, gaze: finean}
