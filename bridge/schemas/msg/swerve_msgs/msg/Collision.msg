# A contact that began: with a wall (obstacle = -1) or with an obstacle.
builtin_interfaces/Time time
string kind  # static or dynamic
int32 obstacle
float64 x  # m, map frame
float64 y
