# Attitude estimate.
uint32 MESSAGE_VERSION = 0
uint64 timestamp  # us
uint64 timestamp_sample  # us
float32[4] q  # w, x, y, z: FRD body to NED
float32[4] delta_q_reset
uint8 quat_reset_counter
