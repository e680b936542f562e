"""The range of every parameter the SITL models: PX4's own metadata where it gives one.

`(min, max)` come from the `@min`/`@max` of the PX4 module that owns the parameter
(commander_params.c, navigator/mission/rtl_params.c, mc_pos_control/*_params.yaml,
mc_att_control and mc_rate_control_params.yaml, simulator_sih/sih_params.yaml,
land_detector, battery and mavlink params). A PARAM_SET outside its range is refused and
never stored, as is a non-finite value.

PX4 leaves some bounds open (most SIH_* airframe values have only `@min 0`, integral gains
have no `@max`). An open bound here is closed by swerve, marked `# swerve`: the simulated
quadrotor has to stay one the controller can fly and the physics has to stay finite (with
SIH_T_MAX 1e6 the first second of a takeoff already climbs kilometres). A parameter missing
from the table is only checked against its dataclass bounds.
"""

from __future__ import annotations

import math

Range = tuple[float, float]
INF = math.inf

RANGES: dict[str, Range] = {
    # commander
    "COM_OF_LOSS_T": (0.0, 60.0),
    "COM_OBL_RC_ACT": (0, 7),
    "COM_DISARM_LAND": (-1.0, 20.0),  # PX4: no bound; <= 0 disables
    "COM_DISARM_PRFLT": (-1.0, 300.0),  # swerve: PX4 gives none; < 0 disables
    "COM_SPOOLUP_TIME": (0.0, 30.0),
    "COM_DL_LOSS_T": (5, 300),
    "COM_RC_LOSS_T": (0.0, 35.0),
    "NAV_DLL_ACT": (0, 6),
    # navigator
    "NAV_ACC_RAD": (0.05, 200.0),
    "MIS_TAKEOFF_ALT": (0.0, 80.0),
    "RTL_RETURN_ALT": (0.0, 150.0),
    "RTL_DESCEND_ALT": (2.0, 100.0),
    "RTL_LAND_DELAY": (-1.0, 300.0),
    # land detector, battery, mavlink
    "LNDMC_Z_VEL_MAX": (0.0, 5.0),  # swerve: PX4 gives only @min 0
    "BAT1_N_CELLS": (1, 16),  # PX4's enum: 1S .. 16S (0 "unknown" is not modelled)
    "MAV_SYS_ID": (1, 250),
    # mc_pos_control
    "MPC_XY_P": (0.0, 2.0),
    "MPC_Z_P": (0.1, 1.5),
    "MPC_XY_VEL_P_ACC": (1.2, 5.0),
    "MPC_XY_VEL_I_ACC": (0.0, 60.0),
    "MPC_XY_VEL_D_ACC": (0.1, 2.0),
    "MPC_Z_VEL_P_ACC": (2.0, 15.0),
    "MPC_Z_VEL_I_ACC": (0.2, 3.0),
    "MPC_Z_VEL_D_ACC": (0.0, 2.0),
    "MPC_THR_HOVER": (0.1, 0.8),
    "MPC_THR_MIN": (0.05, 0.5),
    "MPC_THR_MAX": (0.0, 1.0),
    "MPC_THR_XY_MARG": (0.0, 0.5),
    "MPC_TILTMAX_AIR": (20.0, 89.0),
    "MPC_XY_VEL_MAX": (0.0, 20.0),
    "MPC_XY_CRUISE": (3.0, 20.0),
    "MPC_ACC_HOR": (2.0, 15.0),
    "MPC_ACC_HOR_MAX": (2.0, 15.0),
    "MPC_JERK_MAX": (0.5, 500.0),
    "MPC_ACC_UP_MAX": (2.0, 15.0),
    "MPC_ACC_DOWN_MAX": (2.0, 15.0),
    "MPC_Z_VEL_MAX_UP": (0.5, 8.0),
    "MPC_Z_VEL_MAX_DN": (0.5, 4.0),
    "MPC_YAWRAUTO_MAX": (5.0, 360.0),
    "MPC_TKO_SPEED": (1.0, 5.0),
    "MPC_LAND_SPEED": (0.6, 5.0),  # swerve closes PX4's open @max
    "MPC_TKO_RAMP_T": (0.1, 5.0),
    "MPC_LAND_ALT1": (0.0, 122.0),
    "MPC_LAND_ALT2": (0.0, 122.0),
    "MPC_LAND_ALT3": (0.0, 122.0),
    "MPC_LAND_CRWL": (0.1, 5.0),  # swerve closes PX4's open @max
    "MPC_VEL_MANUAL": (3.0, 20.0),
    "MPC_MAN_Y_MAX": (0.0, 400.0),
    # mc_att_control
    "MC_ROLL_P": (0.0, 12.0),
    "MC_PITCH_P": (0.0, 12.0),
    "MC_YAW_P": (0.0, 5.0),
    "MC_YAW_WEIGHT": (0.0, 1.0),
    "MC_ROLLRATE_MAX": (0.0, 1800.0),
    "MC_PITCHRATE_MAX": (0.0, 1800.0),
    "MC_YAWRATE_MAX": (0.0, 1800.0),
    # mc_rate_control (PX4 leaves I, FF and the integrator limits open: swerve closes them)
    "MC_ROLLRATE_P": (0.01, 0.5),
    "MC_ROLLRATE_I": (0.0, 5.0),
    "MC_ROLLRATE_D": (0.0, 0.01),
    "MC_ROLLRATE_FF": (0.0, 5.0),
    "MC_ROLLRATE_K": (0.01, 5.0),
    "MC_RR_INT_LIM": (0.0, 5.0),
    "MC_PITCHRATE_P": (0.01, 0.6),
    "MC_PITCHRATE_I": (0.0, 5.0),
    "MC_PITCHRATE_D": (0.0, 0.01),  # swerve: roll's @max
    "MC_PITCHRATE_FF": (0.0, 5.0),
    "MC_PITCHRATE_K": (0.01, 5.0),
    "MC_PR_INT_LIM": (0.0, 5.0),
    "MC_YAWRATE_P": (0.0, 0.6),
    "MC_YAWRATE_I": (0.0, 5.0),
    "MC_YAWRATE_D": (0.0, 0.01),  # swerve: roll's @max
    "MC_YAWRATE_FF": (0.0, 5.0),
    "MC_YAWRATE_K": (0.01, 5.0),
    "MC_YR_INT_LIM": (0.0, 5.0),
    "MC_YAW_TQ_CUTOFF": (0.0, 10.0),  # Hz; 0 disables the filter
    # simulator_sih: PX4 gives @min 0 only; swerve bounds a small quadrotor
    "SIH_MASS": (0.1, 10.0),
    "SIH_IXX": (0.001, 1.0),
    "SIH_IYY": (0.001, 1.0),
    "SIH_IZZ": (0.001, 1.0),
    "SIH_IXY": (-0.1, 0.1),
    "SIH_IXZ": (-0.1, 0.1),
    "SIH_IYZ": (-0.1, 0.1),
    "SIH_T_MAX": (0.5, 50.0),
    "SIH_Q_MAX": (0.0, 1.0),
    "SIH_L_ROLL": (0.05, 2.0),
    "SIH_L_PITCH": (0.05, 2.0),
    "SIH_KDV": (0.0, 10.0),
    "SIH_KDW": (0.0, 1.0),
    "SIH_T_TAU": (0.005, 1.0),
    # swerve's own feed-forwards (0 turns each off)
    "SWV_DRAG_FF": (0.0, 2.0),
    "SWV_SP_EXTRAP": (0.0, 2.0),
    "SWV_ATT_FF": (0.0, 2.0),
    "SWV_EST_EKF2": (0.0, 1.0),  # a switch: 0 truth, 1 the EKF2-like estimate
}


def in_range(name: str, value: float) -> bool:
    """True when `value` is finite and inside the range of `name` (unlisted: any finite)."""
    if not math.isfinite(value):
        return False
    lo, hi = RANGES.get(name, (-INF, INF))
    return lo <= value <= hi
