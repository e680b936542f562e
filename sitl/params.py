"""Vehicle parameters under PX4's names, units and defaults (SIH airframe, mc_* v1.16).

`SihParams` describes the simulated airframe (PX4's simulator_sih), `McParams` the
multicopter controller cascade. PX4 stores angles and angular rates of the MPC_/MC_ limits in
degrees (MPC_TILTMAX_AIR, MPC_YAWRAUTO_MAX, MC_*RATE_MAX): so do we. Two defaults differ
and gains are PX4's (v1.17, checked against a real PX4 SIH); three SWV_* parameters are
swerve's own feed-forwards, off by default as PX4 has none of the kind.
The jitted controller reads `McParams` from a flat float64 array; its index constants follow
the field order and are checked against it by the tests.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, fields

import numpy as np

from bridge.config import bounded
from bridge.errors import SwerveError

GRAVITY = 9.80665  # m/s^2, CONSTANTS_ONE_G


@dataclass(frozen=True)
class SihParams:
    """The SIH quadrotor: rigid body, four rotors in PX4's quad-X order, first-order motors."""

    SIH_MASS: float = bounded(1.0, gt=0)  # kg
    SIH_IXX: float = bounded(0.025, gt=0)  # kg m^2
    SIH_IYY: float = bounded(0.025, gt=0)
    SIH_IZZ: float = bounded(0.030, gt=0)
    SIH_IXY: float = 0.0
    SIH_IXZ: float = 0.0
    SIH_IYZ: float = 0.0
    SIH_T_MAX: float = bounded(5.0, gt=0)  # N, max thrust of one rotor
    SIH_Q_MAX: float = bounded(0.1, ge=0)  # N m, max yaw torque of one rotor
    SIH_L_ROLL: float = bounded(0.2, gt=0)  # m, roll arm length
    SIH_L_PITCH: float = bounded(0.2, gt=0)  # m, pitch arm length
    SIH_KDV: float = bounded(1.0, ge=0)  # N/(m/s), linear drag
    SIH_KDW: float = bounded(0.025, ge=0)  # N m/(rad/s), angular damping
    SIH_T_TAU: float = bounded(0.05, gt=0)  # s, motor time constant


@dataclass(frozen=True)
class McParams:
    """mc_pos_control, mc_att_control and mc_rate_control gains and limits."""

    MPC_XY_P: float = bounded(0.95, ge=0)
    MPC_Z_P: float = bounded(1.0, ge=0)
    MPC_XY_VEL_P_ACC: float = bounded(1.8, ge=0)
    MPC_XY_VEL_I_ACC: float = bounded(0.4, ge=0)
    MPC_XY_VEL_D_ACC: float = bounded(0.2, ge=0)
    MPC_Z_VEL_P_ACC: float = bounded(4.0, ge=0)
    MPC_Z_VEL_I_ACC: float = bounded(2.0, ge=0)
    MPC_Z_VEL_D_ACC: float = bounded(0.0, ge=0)
    MPC_THR_HOVER: float = bounded(0.5, gt=0)
    MPC_THR_MIN: float = bounded(0.12, ge=0)
    MPC_THR_MAX: float = bounded(1.0, gt=0)
    MPC_THR_XY_MARG: float = bounded(0.3, ge=0)
    MPC_TILTMAX_AIR: float = bounded(45.0, gt=0)  # deg
    MPC_XY_VEL_MAX: float = bounded(12.0, gt=0)  # m/s
    MPC_XY_CRUISE: float = bounded(5.0, gt=0)  # m/s, position-only (goto) setpoints
    MPC_ACC_HOR: float = bounded(3.0, gt=0)  # m/s^2, position-only (goto) setpoints
    MPC_ACC_HOR_MAX: float = bounded(5.0, gt=0)  # m/s^2, velocity-only setpoints
    MPC_JERK_MAX: float = bounded(8.0, gt=0)  # m/s^3, velocity-only setpoints
    MPC_ACC_UP_MAX: float = bounded(4.0, gt=0)
    MPC_ACC_DOWN_MAX: float = bounded(3.0, gt=0)
    MPC_Z_VEL_MAX_UP: float = bounded(3.0, gt=0)
    MPC_Z_VEL_MAX_DN: float = bounded(1.5, gt=0)
    MPC_YAWRAUTO_MAX: float = bounded(60.0, gt=0)  # deg/s
    MC_ROLL_P: float = bounded(4.0, ge=0)
    MC_PITCH_P: float = bounded(4.0, ge=0)
    MC_YAW_P: float = bounded(2.8, ge=0)
    MC_YAW_WEIGHT: float = bounded(0.4, gt=0)
    MC_ROLLRATE_MAX: float = bounded(220.0, gt=0)  # deg/s
    MC_PITCHRATE_MAX: float = bounded(220.0, gt=0)
    MC_YAWRATE_MAX: float = bounded(200.0, gt=0)
    MC_ROLLRATE_P: float = bounded(0.15, ge=0)
    MC_ROLLRATE_I: float = bounded(0.2, ge=0)
    MC_ROLLRATE_D: float = bounded(0.003, ge=0)
    MC_ROLLRATE_FF: float = bounded(0.0, ge=0)
    MC_ROLLRATE_K: float = bounded(1.0, ge=0)
    MC_RR_INT_LIM: float = bounded(0.3, ge=0)
    MC_PITCHRATE_P: float = bounded(0.15, ge=0)
    MC_PITCHRATE_I: float = bounded(0.2, ge=0)
    MC_PITCHRATE_D: float = bounded(0.003, ge=0)
    MC_PITCHRATE_FF: float = bounded(0.0, ge=0)
    MC_PITCHRATE_K: float = bounded(1.0, ge=0)
    MC_PR_INT_LIM: float = bounded(0.3, ge=0)
    MC_YAWRATE_P: float = bounded(0.2, ge=0)
    MC_YAWRATE_I: float = bounded(0.1, ge=0)
    MC_YAWRATE_D: float = bounded(0.0, ge=0)
    MC_YAWRATE_FF: float = bounded(0.0, ge=0)
    MC_YAWRATE_K: float = bounded(1.0, ge=0)
    MC_YR_INT_LIM: float = bounded(0.3, ge=0)
    # swerve's own (PX4 has no such parameter): acceleration feed-forward per m/s of velocity
    # setpoint that cancels the airframe's linear drag (SIH_KDV / SIH_MASS), so trajectories
    # are tracked without waiting for the velocity integrator. 0 (default) is PX4's behaviour.
    SWV_DRAG_FF: float = bounded(0.0, ge=0)  # 1/s
    # swerve's own: a position+velocity(+acceleration) setpoint is a sample of a trajectory;
    # between samples it is extrapolated (constant acceleration) for at most this long, so a
    # 10 Hz stream is followed as smoothly as a 250 Hz one. 0 holds it as PX4 does.
    SWV_SP_EXTRAP: float = bounded(0.5, ge=0)  # s
    # swerve's own: share of the attitude setpoint's tilt rate fed forward to the rate
    # controller (PX4 feeds forward only the yaw rate), removing the attitude P loop's lag
    # behind a turning thrust vector. 0 (default) is PX4's behaviour.
    SWV_ATT_FF: float = bounded(0.0, ge=0)
    # first-order low-pass on the yaw torque (mc_rate_control, PX4 v1.15+); 0 turns it off
    MC_YAW_TQ_CUTOFF: float = bounded(2.0, ge=0)  # Hz
    # swerve's own: 1 flies and publishes an EKF2-like estimate (sitl.estimator: PX4 SIH's
    # low velocity read-out, position trail and hover noise), 0 the truth. `swerve sitl`
    # turns it on, as PX4 SITL runs EKF2; the shipped datasets fly without it.
    SWV_EST_EKF2: float = bounded(0.0, ge=0)


# Index constants into the flat array of `mc_array` (field order).
MPC_XY_P, MPC_Z_P, MPC_XY_VEL_P_ACC, MPC_XY_VEL_I_ACC, MPC_XY_VEL_D_ACC = range(5)
MPC_Z_VEL_P_ACC, MPC_Z_VEL_I_ACC, MPC_Z_VEL_D_ACC = range(5, 8)
MPC_THR_HOVER, MPC_THR_MIN, MPC_THR_MAX, MPC_THR_XY_MARG, MPC_TILTMAX_AIR = range(8, 13)
MPC_XY_VEL_MAX, MPC_XY_CRUISE, MPC_ACC_HOR, MPC_ACC_HOR_MAX = range(13, 17)
MPC_JERK_MAX = 17
MPC_ACC_UP_MAX, MPC_ACC_DOWN_MAX, MPC_Z_VEL_MAX_UP, MPC_Z_VEL_MAX_DN = range(18, 22)
MPC_YAWRAUTO_MAX, MC_ROLL_P, MC_PITCH_P, MC_YAW_P, MC_YAW_WEIGHT = range(22, 27)
MC_ROLLRATE_MAX, MC_PITCHRATE_MAX, MC_YAWRATE_MAX = range(27, 30)
MC_ROLLRATE_P = 30  # then _I, _D, _FF, _K, MC_RR_INT_LIM; pitch from 36, yaw from 42
MC_RATE_BLOCK = 6  # fields per axis in the rate-controller block
SWV_DRAG_FF, SWV_SP_EXTRAP, SWV_ATT_FF, MC_YAW_TQ_CUTOFF, SWV_EST_EKF2 = 48, 49, 50, 51, 52

SIH_NAMES: tuple[str, ...] = tuple(f.name for f in fields(SihParams))
MC_NAMES: tuple[str, ...] = tuple(f.name for f in fields(McParams))
PARAM_NAMES: frozenset[str] = frozenset(SIH_NAMES + MC_NAMES)


def mc_array(p: McParams) -> np.ndarray:
    """The controller parameters as the flat float64 array the jitted cascade reads."""
    return np.array([getattr(p, n) for n in MC_NAMES], dtype=np.float64)


def param_items(sih: SihParams, mc: McParams) -> tuple[tuple[str, float, bool], ...]:
    """(name, value, is_int) for every parameter, as the parameter protocol lists them."""
    return tuple(
        (f.name, float(getattr(p, f.name)), f.type in (int, "int"))
        for p in (sih, mc)
        for f in fields(p)
    )


def _check_value(f: dataclasses.Field, name: str, value: float) -> float:
    value = float(value)
    ge, gt = f.metadata.get("ge"), f.metadata.get("gt")
    if (
        not math.isfinite(value)
        or (ge is not None and value < ge)
        or (gt is not None and value <= gt)
    ):
        bound = f" > {gt:g}" if gt is not None else (f" >= {ge:g}" if ge is not None else "")
        raise SwerveError(f"parameter: {name}: expected a finite number{bound}, got {value!r}")
    return value


def with_param(sih: SihParams, mc: McParams, name: str, value: float) -> tuple[SihParams, McParams]:
    """Both parameter sets with `name` set to `value` (checked against its bounds)."""
    for p in (sih, mc):
        for f in fields(p):
            if f.name == name:
                new = dataclasses.replace(p, **{name: _check_value(f, name, value)})
                return (new, mc) if p is sih else (sih, new)  # type: ignore[return-value]
    raise SwerveError(f"parameter: {name}: unknown parameter, got {value!r}")
