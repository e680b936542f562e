# Clock offset between the autopilot and a companion.
uint64 timestamp  # us
uint8 SOURCE_PROTOCOL_MAVLINK = 0
uint8 SOURCE_PROTOCOL_DDS = 1
uint8 source_protocol
uint64 remote_timestamp  # us
int64 observed_offset  # us
int64 estimated_offset  # us
uint32 round_trip_time  # us
