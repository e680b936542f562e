# One raw MAVLink 2 frame as it crossed the autopilot link, either direction (decode it with
# the dialect named in the channel's metadata; the log time is the simulation time).
uint8[] frame
