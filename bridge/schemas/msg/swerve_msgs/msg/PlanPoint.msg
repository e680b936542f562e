# One sample of a planned trajectory.
float64 t  # s, absolute simulation time
float64 x  # m, map frame
float64 y
float64 vx  # m/s
float64 vy
float64 yaw  # rad, the gaze planner's heading
