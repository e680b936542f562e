# An obstacle the tracker believes in, with the tracker's own id.
int64 id
float64 x  # m, map frame
float64 y
float64 vx  # m/s
float64 vy
float64 radius  # m
