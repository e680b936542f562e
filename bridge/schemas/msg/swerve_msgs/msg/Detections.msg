# Obstacles seen at one sensor instant.
builtin_interfaces/Time stamp  # autopilot clock (simulation time on swerve sitl)
Detection[] items
