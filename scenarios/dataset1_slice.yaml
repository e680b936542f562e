# The paper's planner table sized for +-0.05: all 27 Dataset I settings x 2 seeds = 54 maps,
# 8 of the 216 trials per map (a fixed, seeded subset): 432 flights per combination (Wilson
# 95 % interval at most +-0.047), obstacles drawn per trial, the reference code's planner,
# gaze and sensor rules (autonomy.profile: reference) on the kinematic vehicle (the paper's
# MAV), the nine published combinations: 3888 flights.
# `swerve run scenarios/dataset1_slice.yaml --out DIR` then `swerve table DIR`
# (`swerve metrics DIR --profile reference` for survivability's SRCC and CV).
# dataset1_slice_px4.yaml flies the same trials on the PX4-like vehicle.
name: dataset1_slice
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
