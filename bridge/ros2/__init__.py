"""ROS 2 on Zenoh as rmw_zenoh puts it on the wire: message types (CDR, RIHS01 hashes),
PX4's topic table, key expressions, attachments and liveliness tokens."""
