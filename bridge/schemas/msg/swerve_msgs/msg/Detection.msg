# One obstacle seen in the sensor's field of view (map frame, no ground-truth id).
float64 x  # m north of the map corner
float64 y  # m east of the map corner
float64 radius  # m
