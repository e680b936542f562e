# Which setpoint fields the offboard controller follows; stream at 2 Hz or more.
uint64 timestamp  # us on the autopilot clock
bool position
bool velocity
bool acceleration
bool attitude
bool body_rate
bool thrust_and_torque
bool direct_actuator
