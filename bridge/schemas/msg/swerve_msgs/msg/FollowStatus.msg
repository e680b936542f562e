# How well `swerve sitl --follow` keeps up with the vehicle it follows, with every frame.
builtin_interfaces/Time stamp  # vehicle time of the newest frame (its autopilot's clock)
float64 behind_s  # most vehicle time skipped in one turn since the last status, s
float64 latency_s  # wall s from reading the pose to publishing its frame
uint32 poses  # poses simulated
uint32 stale  # poses dropped because a newer one had arrived
float64 max_behind_s  # most vehicle time skipped in one turn so far, s
