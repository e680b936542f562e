# A hard Dataset I map (20 obstacles of radius 1 m at 4 m/s, seed 7; survivability 5.2 s):
# the map `swerve demo` flew before it had `demo.yaml`, and the one the lockstep benchmark
# measures on. An obstacle bouncing off the wall behind the start comes at the vehicle from
# its side, outside the 90-degree view. `swerve demo --hard` flies it.
name: hard
seed: 7
map: {size: [50.0, 50.0], resolution: 1.0, walls: true, static: []}
obstacles:
  motion: constant_velocity
  random:
    {count: 20, radius: 1.0, radius_jitter: 0.2, speed: 4.0, heading: spread, clearance: 8.0}
vehicle: {start: [4.0, 4.0], goal: [46.0, 46.0], radius: 1.0, max_speed: 4.0,
          max_accel: 4.0, max_yaw_rate: 1.4, altitude: 3.0}
sensor: {fov_deg: 90.0, range: 8.0, rays: 50, noise: 0.0}
autonomy: {planner: local_primitives, gaze: lookahead}
run: {timeout: 80.0, goal_tolerance: 1.0, dt: 0.1}
