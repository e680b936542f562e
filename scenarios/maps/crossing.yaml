# The scenario of DESIGN.md: one explicit crossing obstacle plus 20 generated ones
# (Dataset I rules). `swerve sitl scenarios/maps/crossing.yaml`, `swerve survivability ...`.
name: crossing
seed: 7
map: {size: [50.0, 50.0], resolution: 1.0, walls: true, static: []}
obstacles:
  motion: constant_velocity
  items:
    - {position: [20.0, 25.0], velocity: [-2.0, 0.0], radius: 1.0}
  random:
    {count: 20, radius: 1.0, radius_jitter: 0.2, speed: 4.0, heading: spread, clearance: 8.0}
vehicle: {start: [4.0, 4.0], goal: [46.0, 46.0], radius: 1.0, max_speed: 4.0,
          max_accel: 4.0, max_yaw_rate: 1.4, altitude: 3.0}
sensor: {fov_deg: 90.0, range: 8.0, rays: 50, noise: 0.0}
autonomy: {planner: local_primitives, gaze: lookahead}
run: {timeout: 80.0, goal_tolerance: 1.0, dt: 0.1}
