# A moving obstacle as the simulator knows it.
float64 x  # m, map frame
float64 y
float64 vx  # m/s
float64 vy
float64 radius  # m
