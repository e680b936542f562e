# The paper's planner table, reference protocol: all 27 Dataset I settings x 1 seed = 27 maps,
# 2 of the 216 trials per map (a fixed, seeded subset), obstacles drawn per trial, the
# reference code's planner and sensor rules (autonomy.profile: reference) on the kinematic
# vehicle (the paper's MAV), and the nine published combinations: 486 flights.
# `swerve run scenarios/dataset1_table.yaml --out DIR` then `swerve table DIR`.
# dataset1_table_px4.yaml flies the same trials on the PX4-like vehicle.
name: dataset1_table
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
seeds: 1
trials:
  start_goal: grid3x3
  max_speed: [2.0, 4.0, 6.0]
  per_map: 2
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
