# Ground truth at one world step: the vehicle, every obstacle, new contacts.
builtin_interfaces/Time stamp
float64 x  # vehicle, m, map frame
float64 y
float64 vx  # m/s
float64 vy
float64 yaw  # rad from north toward east
float64 yaw_rate  # rad/s
float64 altitude  # m
float64 radius  # m
Obstacle[] obstacles
Collision[] collisions
uint32 collision_count
