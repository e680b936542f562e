# The map `swerve demo` flies: a Dataset I map (10 obstacles of radius 1 m at 3 m/s, seed 1;
# survivability 8.0 s) on which the default stack (local primitives + LookAhead) reaches the
# goal while obstacles pass within 1-2 m and the plan bends around them. Chosen by
# `python -m scenarios.demo_search`: it also succeeds when the obstacles get 0.6-2.1 s of
# head start, so it does not hinge on the exact climb before OFFBOARD.
name: demo
seed: 1
map: {size: [50.0, 50.0], resolution: 1.0, walls: true, static: []}
obstacles:
  motion: constant_velocity
  random:
    {count: 10, radius: 1.0, radius_jitter: 0.2, speed: 3.0, heading: spread, clearance: 8.0}
vehicle: {start: [4.0, 4.0], goal: [46.0, 46.0], radius: 1.0, max_speed: 4.0,
          max_accel: 4.0, max_yaw_rate: 1.4, altitude: 3.0}
sensor: {fov_deg: 90.0, range: 8.0, rays: 50, noise: 0.0}
autonomy: {planner: local_primitives, gaze: lookahead}
run: {timeout: 80.0, goal_tolerance: 1.0, dt: 0.1}
