"""The PX4-like multicopter controller: offboard setpoints and the jitted control cascade.

`Setpoint` carries SET_POSITION_TARGET_LOCAL_NED semantics (local NED, NaN = not set, per
component). `controller_step` runs mc_pos_control then mc_att_control / mc_rate_control and
control allocation once, leaving motor commands in the controller memory; the vehicle calls
it before every physics step.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sitl import params as P
from sitl._attcontrol import attitude_rate_control
from sitl._ctrl_layout import (
    C_MOTOR_SP,
    C_VEL_SP,
    C_YAW_SP,
    C_ZD_PREV,
    CTRL_SIZE,
    SP_ACC,
    SP_AGE,
    SP_POS,
    SP_TAKEOFF,
    SP_VEL,
    SP_YAW,
    SP_YAWRATE,
)
from sitl._jit import kernel
from sitl._poscontrol import position_control
from sitl._quat import qyaw, wrap_pi
from sitl.estimator import flown_state
from sitl.physics import GROUNDED, POS, QUAT

Vec3 = tuple[float, float, float]
NAN3: Vec3 = (math.nan, math.nan, math.nan)

# POSITION_TARGET_TYPEMASK bits: set = ignore that field (0x200: afx..afz are forces).
IGNORE_X, IGNORE_Y, IGNORE_Z = 0x1, 0x2, 0x4
IGNORE_VX, IGNORE_VY, IGNORE_VZ = 0x8, 0x10, 0x20
IGNORE_AX, IGNORE_AY, IGNORE_AZ = 0x40, 0x80, 0x100
FORCE_SET, IGNORE_YAW, IGNORE_YAW_RATE = 0x200, 0x400, 0x800

# The masks MAVSDK's Offboard plugin sends.
MASK_VELOCITY = 0x09C7
MASK_POSITION = 0x09F8
MASK_POSITION_VELOCITY = 0x09C0
MASK_POSITION_VELOCITY_ACCELERATION = 0x0800
MASK_ACCELERATION = 0x0C3F
MASK_BODY_VELOCITY_YAW_RATE = 0x05C7


def _vec3(v: Vec3, name: str) -> Vec3:
    if len(v) != 3:
        raise ValueError(f"setpoint {name} must have 3 components, got {v!r}")
    return (float(v[0]), float(v[1]), float(v[2]))


@dataclass(frozen=True)
class Setpoint:
    """A trajectory setpoint in local NED; NaN marks a component as not set.

    Position set: position control, velocity and acceleration are feed-forward. Only
    velocity: velocity control. Only acceleration: acceleration control. The horizontal and
    vertical axes choose independently (e.g. horizontal velocity at a fixed altitude).
    `smooth`: a position-only or velocity-only part is smoothed, as PX4's auto modes plan
    their goto (MPC_XY_CRUISE, MPC_ACC_HOR, ...); False flies it as PX4 flies an offboard
    trajectory_setpoint, straight into the position/velocity PID. Yaw NaN: no heading
    control (PX4 takes the current heading as the yaw setpoint), only the yaw rate.
    `takeoff`: PX4's takeoff ramp (mc_pos_control's TakeoffState::rampup): the controller
    runs on the ground too, from zero thrust (no MPC_THR_MIN), and its integrator winds there.
    """

    position: Vec3 = NAN3
    velocity: Vec3 = NAN3
    acceleration: Vec3 = NAN3
    yaw: float = math.nan
    yaw_rate: float = math.nan
    smooth: bool = True
    takeoff: bool = False

    def __post_init__(self) -> None:
        for name in ("position", "velocity", "acceleration"):
            object.__setattr__(self, name, _vec3(getattr(self, name), name))
        object.__setattr__(self, "yaw", float(self.yaw))
        object.__setattr__(self, "yaw_rate", float(self.yaw_rate))
        object.__setattr__(self, "smooth", bool(self.smooth))
        object.__setattr__(self, "takeoff", bool(self.takeoff))
        values = (*self.position, *self.velocity, *self.acceleration, self.yaw, self.yaw_rate)
        if any(math.isinf(v) for v in values):
            raise ValueError(f"setpoint components must be finite or NaN, got {values!r}")

    @classmethod
    def from_type_mask(
        cls,
        type_mask: int,
        x: float,
        y: float,
        z: float,
        vx: float,
        vy: float,
        vz: float,
        afx: float,
        afy: float,
        afz: float,
        yaw: float,
        yaw_rate: float,
    ) -> Setpoint:
        """Decode SET_POSITION_TARGET_LOCAL_NED fields; ignored fields become NaN.

        PX4 does not support force setpoints: with FORCE_SET the afx..afz fields are dropped.
        Offboard setpoints are flown as given (PX4 smooths none of them).
        """

        def pick(bit: int, value: float) -> float:
            return math.nan if type_mask & bit else float(value)

        force = bool(type_mask & FORCE_SET)
        return cls(
            position=(pick(IGNORE_X, x), pick(IGNORE_Y, y), pick(IGNORE_Z, z)),
            velocity=(pick(IGNORE_VX, vx), pick(IGNORE_VY, vy), pick(IGNORE_VZ, vz)),
            acceleration=NAN3
            if force
            else (pick(IGNORE_AX, afx), pick(IGNORE_AY, afy), pick(IGNORE_AZ, afz)),
            yaw=pick(IGNORE_YAW, yaw),
            yaw_rate=pick(IGNORE_YAW_RATE, yaw_rate),
            smooth=False,
        )

    @classmethod
    def hold(cls, position: Vec3, yaw: float = math.nan) -> Setpoint:
        """Hold `position` (local NED) and `yaw` (NaN: keep the current heading target)."""
        return cls(position=position, yaw=yaw)

    @property
    def has_position(self) -> bool:
        """Every position component is set (a full position hold target)."""
        return all(math.isfinite(v) for v in self.position)

    def as_array(self) -> np.ndarray:
        """The flat float64 array the jitted controller reads."""
        return np.array(
            (
                *self.position,
                *self.velocity,
                *self.acceleration,
                self.yaw,
                self.yaw_rate,
                1.0 if self.smooth else 0.0,
                1.0 if self.takeoff else 0.0,
                0.0,
            ),
            dtype=np.float64,
        )


def hold(position: Vec3, yaw: float = math.nan) -> Setpoint:
    """Hold `position` (local NED) and `yaw` (NaN: keep the current heading target)."""
    return Setpoint.hold(position, yaw)


def controller_memory() -> np.ndarray:
    """Fresh controller memory: integrators zero, smoothed setpoints unset."""
    c = np.zeros(CTRL_SIZE)  # as reset_memory leaves it, without a jit call from Python
    c[C_VEL_SP : C_VEL_SP + 3] = math.nan
    c[C_ZD_PREV : C_ZD_PREV + 3] = math.nan
    c[C_YAW_SP] = math.nan
    return c


TAKEOFF_RISE = 0.2  # m, a position target this far above the ground vehicle means takeoff
TAKEOFF_CLIMB_RATE = 0.1  # m/s, ... and so does a climb-rate setpoint beyond this


@kernel
def reset_memory(c: np.ndarray) -> None:
    """Clear integrators and outputs; the smoothed setpoints restart from the vehicle state."""
    c[:] = 0.0
    for i in range(3):
        c[C_VEL_SP + i] = math.nan
        c[C_ZD_PREV + i] = math.nan
    c[C_YAW_SP] = math.nan


@kernel
def extrapolate(sp: np.ndarray, mc: np.ndarray) -> np.ndarray:
    """The setpoint moved along its own trajectory by its age (capped at SWV_SP_EXTRAP).

    Per axis: a position with a velocity advances by v t + a t^2 / 2, a velocity with an
    acceleration by a t, a yaw with a yaw rate by r t. Anything else is held, as PX4 does.
    """
    out = sp.copy()
    t = min(sp[SP_AGE], mc[P.SWV_SP_EXTRAP])
    if t <= 0.0:
        return out
    for i in range(3):
        p, v, a = sp[SP_POS + i], sp[SP_VEL + i], sp[SP_ACC + i]
        a = a if math.isfinite(a) else 0.0
        if math.isfinite(p) and math.isfinite(v):
            out[SP_POS + i] = p + v * t + 0.5 * a * t * t
        if math.isfinite(v):
            out[SP_VEL + i] = v + a * t
    if math.isfinite(sp[SP_YAW]) and math.isfinite(sp[SP_YAWRATE]):
        out[SP_YAW] = wrap_pi(sp[SP_YAW] + sp[SP_YAWRATE] * t)
    return out


@kernel
def wants_takeoff(x: np.ndarray, sp: np.ndarray) -> bool:
    """The setpoint asks to leave the ground (PX4's takeoff thresholds, roughly)."""
    z, vz, az = sp[SP_POS + 2], sp[SP_VEL + 2], sp[SP_ACC + 2]
    if math.isfinite(z) and z < x[POS + 2] - TAKEOFF_RISE:
        return True
    if math.isfinite(vz) and vz < -TAKEOFF_CLIMB_RATE:
        return True
    return not math.isfinite(z) and not math.isfinite(vz) and math.isfinite(az) and az < 0.0


@kernel
def ground_idle(x: np.ndarray, c: np.ndarray, mc: np.ndarray) -> None:
    """Landed and not taking off: motors at idle (MPC_THR_MIN), controller state cleared."""
    reset_memory(c)
    c[C_YAW_SP] = qyaw(x[QUAT], x[QUAT + 1], x[QUAT + 2], x[QUAT + 3])
    for i in range(4):
        c[C_MOTOR_SP + i] = mc[P.MPC_THR_MIN]


@kernel
def controller_step(
    x: np.ndarray,
    c: np.ndarray,
    sp: np.ndarray,
    mc: np.ndarray,
    dt: float,
    e: np.ndarray,
    xe: np.ndarray,
):
    """One pass of the whole cascade: setpoint `sp` -> motor commands in `c`; ages `sp`.

    The position controller flies the estimate in `e` (sitl.estimator), the attitude and
    rate controllers the true attitude and rates (EKF2's attitude is as good as the truth);
    `xe` is scratch space of the state's size.
    """
    eff = extrapolate(sp, mc)
    if x[GROUNDED] > 0.5 and not (eff[SP_TAKEOFF] > 0.5 or wants_takeoff(x, eff)):
        ground_idle(x, c, mc)
    else:
        position_control(flown_state(x, e, mc, xe), c, eff, mc, dt)
        attitude_rate_control(x, c, eff, mc, dt)
    sp[SP_AGE] += dt
