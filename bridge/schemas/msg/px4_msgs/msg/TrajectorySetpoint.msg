# Offboard setpoint in local NED; NaN leaves a field uncontrolled.
uint32 MESSAGE_VERSION = 0
uint64 timestamp  # us on the autopilot clock
float32[3] position  # m
float32[3] velocity  # m/s
float32[3] acceleration  # m/s^2
float32[3] jerk  # m/s^3, logged only
float32 yaw  # rad
float32 yawspeed  # rad/s
