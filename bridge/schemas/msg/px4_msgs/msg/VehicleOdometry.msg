# Estimated pose and velocity (REP 147 for aerial vehicles).
uint32 MESSAGE_VERSION = 0
uint64 timestamp  # us
uint64 timestamp_sample  # us
uint8 POSE_FRAME_UNKNOWN = 0
uint8 POSE_FRAME_NED = 1
uint8 POSE_FRAME_FRD = 2
uint8 pose_frame
float32[3] position  # m
float32[4] q  # w, x, y, z: FRD body to reference frame
uint8 VELOCITY_FRAME_UNKNOWN = 0
uint8 VELOCITY_FRAME_NED = 1
uint8 VELOCITY_FRAME_FRD = 2
uint8 VELOCITY_FRAME_BODY_FRD = 3
uint8 velocity_frame
float32[3] velocity  # m/s
float32[3] angular_velocity  # rad/s, body frame
float32[3] position_variance
float32[3] orientation_variance
float32[3] velocity_variance
uint8 reset_counter
int8 quality
