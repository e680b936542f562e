"""Flat-array layouts shared by the jitted controller stages (setpoint and controller memory)."""

# Setpoint array (local NED, NaN = not set): position, velocity, acceleration, yaw, yaw rate,
# 1.0 if position-/velocity-only parts are smoothed (auto modes) or 0.0 if flown as given
# (offboard), 1.0 during PX4's takeoff ramp (TakeoffState::rampup: from zero thrust, the
# integrator running on the ground), and the age of the setpoint (s since its value last
# changed; set by the kernel).
SP_POS, SP_VEL, SP_ACC, SP_YAW, SP_YAWRATE, SP_SMOOTH, SP_TAKEOFF, SP_AGE = (
    0,
    3,
    6,
    9,
    10,
    11,
    12,
    13,
)
SP_SIZE = 14

# Controller memory: integrators, smoothed setpoints and the last outputs (for telemetry).
C_VEL_INT = 0  # 3, velocity integrator (m/s^2)
C_RATE_INT = 3  # 3, body-rate integrator (normalised torque)
C_VEL_SP = 6  # 3, velocity setpoint used last step (slew-rate limited in some modes)
C_YAW_SP = 9  # yaw setpoint used last step (rate limited)
C_MOTOR_SP = 10  # 4, motor commands
C_THR_SP = 14  # 3, thrust setpoint, NED, normalised
C_RATE_SP = 17  # 3, body-rate setpoint
C_ATT_SP = 20  # 4, attitude setpoint quaternion
C_ACC_SP = 24  # 3, acceleration setpoint
C_YAWRATE_FF = 27  # yaw-rate feed-forward of this step
C_ZD_PREV = 28  # 3, thrust axis of the previous attitude setpoint (world)
C_TILT_FF = 31  # 3, filtered rate of that axis (world, rad/s)
C_SLEW_ACC = 34  # 3, acceleration of the smoothed velocity setpoint
C_YAW_TQ = 37  # yaw torque after the MC_YAW_TQ_CUTOFF low-pass
CTRL_SIZE = 38
