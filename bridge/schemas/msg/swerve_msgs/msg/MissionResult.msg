# The outcome of one mission of `swerve fly --serve`, when its flight has ended.
builtin_interfaces/Time stamp  # when it ended (wall clock, as a ROS node's now())
string id  # the mission's id, as its response gave it
string outcome  # success, collision, timeout, ... or error (it could not be flown)
float64 time_s  # flight time, s (NaN when it could not be flown)
float64 path_m  # path length, m (NaN when it could not be flown)
uint32 ticks  # autonomy cycles
uint32 setpoints  # setpoints sent
string reason  # one line: why it ended so (empty when there is nothing to say)
