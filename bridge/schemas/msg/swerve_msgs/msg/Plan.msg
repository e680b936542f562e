# One planner cycle of the autonomy (2D map frame: x north, y east, m; yaw from north
# toward east, rad).
builtin_interfaces/Time stamp  # autopilot clock (simulation time on swerve sitl)
string status  # ok, no_solution, braking, deadlock, goal_reached or hold
string planner
string gaze
float64 cycle_time  # s of wall clock the cycle took
float64 goal_x
float64 goal_y
float64 yaw  # heading commanded now
PlanPoint[] trajectory
Track[] tracks
