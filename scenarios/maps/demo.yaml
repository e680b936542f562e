# The map `swerve demo` flies: a Dataset I map (10 obstacles of radius 1 m at 2 m/s, seed 1;
# survivability about 10 s) crossed from south to north, on which the default stack (local
# primitives + LookAhead) reaches the goal while obstacles pass within 1-2 m and the plan
# bends around them. The goal lies due north, the way the vehicle faces before OFFBOARD.
# Chosen by `python -m scenarios.demo_search`: in-process it also succeeds when the
# obstacles get 0-2.4 s of head start, so it does not hinge on the climb before OFFBOARD.
# The goal counts within 1.5 m (Dataset I: 1 m): the PX4-like controller brakes past a goal
# by about a metre, and the ground truth should see the arrival the autonomy reports.
name: demo
seed: 1
map: {size: [50.0, 50.0], resolution: 1.0, walls: true, static: []}
obstacles:
  motion: constant_velocity
  random:
    {count: 10, radius: 1.0, radius_jitter: 0.2, speed: 2.0, heading: spread, clearance: 8.0}
vehicle: {start: [4.0, 25.0], goal: [46.0, 25.0], radius: 1.0, max_speed: 4.0,
          max_accel: 4.0, max_yaw_rate: 1.4, altitude: 3.0}
sensor: {fov_deg: 90.0, range: 8.0, rays: 50, noise: 0.0}
autonomy: {planner: local_primitives, gaze: lookahead}
run: {timeout: 80.0, goal_tolerance: 1.5, dt: 0.1}
