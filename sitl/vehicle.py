"""The simulated multicopter: SIH physics under the PX4-like cascade, stepped in one jit call.

`Vehicle` is what the autopilot and the in-process closed loop fly: arm it, give it a
`Setpoint` (or None to hold), step it by a whole number of physics steps. Same inputs, same
bits out: there is no wall clock and no randomness inside.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from sitl._ctrl_layout import C_MOTOR_SP, C_YAW_SP, SP_ACC, SP_AGE, SP_POS, SP_VEL, SP_YAWRATE
from sitl._jit import cached_entry
from sitl.control import Setpoint, controller_memory, controller_step, hold, reset_memory
from sitl.estimator import estimate_step, estimator_memory, published
from sitl.params import McParams, SihParams, mc_array
from sitl.physics import (
    ACC,
    GROUNDED,
    MOTOR,
    POS,
    QUAT,
    RATE,
    VEL,
    airframe_array,
    initial_state,
    sih_step,
)

Vec3 = tuple[float, float, float]


def _yaw_of(q: tuple[float, ...]) -> float:
    """ZYX Euler yaw of a w, x, y, z quaternion."""
    w, x, y, z = (float(v) for v in q)
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


@dataclass(frozen=True)
class VehicleState:
    """A snapshot of the vehicle, local NED / body FRD, SI units."""

    time: float  # s since the last reset
    position: Vec3
    velocity: Vec3
    acceleration: Vec3  # kinematic dv/dt (not what an accelerometer reads)
    attitude: tuple[float, float, float, float]  # quaternion w, x, y, z, body -> NED
    angular_velocity: Vec3  # body FRD, rad/s
    on_ground: bool
    armed: bool
    thrust: float  # collective thrust, normalised 0..1 (mean motor output)
    motors: tuple[float, float, float, float]  # motor outputs 0..1, PX4 quad-X order

    @property
    def yaw(self) -> float:
        """Heading in rad, from north towards east."""
        return _yaw_of(self.attitude)


def _make_run(digest: str):
    def run(
        x: np.ndarray,
        c: np.ndarray,
        sp: np.ndarray,
        air: np.ndarray,
        mc: np.ndarray,
        dt: float,
        n: int,
        armed: bool,
        e: np.ndarray,
    ) -> None:
        """`n` steps of controller (if armed), physics and estimator, in place."""
        if len(digest) == 0:  # the digest is in the closure, hence in the cache key
            return
        xe = np.empty_like(x)
        for _ in range(n):
            if armed:
                controller_step(x, c, sp, mc, dt, e, xe)
            else:
                reset_memory(c)
            sih_step(x, c[C_MOTOR_SP : C_MOTOR_SP + 4], air, dt)
            estimate_step(x, e, mc, dt)

    return run


_run = cached_entry(_make_run)


def _is_position_hold(sp: np.ndarray) -> bool:
    """A full position (and maybe yaw), nothing that moves it. (Plain floats: NumPy's
    reductions cost more than the test on a dozen numbers.)"""
    values = sp.tolist()
    isfinite = math.isfinite
    return (
        all(isfinite(v) for v in values[SP_POS : SP_POS + 3])
        and not any(isfinite(v) for v in values[SP_VEL : SP_ACC + 3])
        and not isfinite(values[SP_YAWRATE])
    )


def _same_values(a: list[float], b: list[float]) -> bool:
    """``np.array_equal(a, b, equal_nan=True)`` on a dozen plain floats, at a tenth the cost."""
    return all(x == y or (x != x and y != y) for x, y in zip(a, b, strict=True))


def _tuple(a: np.ndarray) -> tuple[float, ...]:
    return tuple(a.tolist())


class Vehicle:
    """A quadrotor with its controller; motors spin only while armed."""

    model = "px4"  # `vehicle.model` (the other one: sitl.kinematic.KinematicVehicle)

    def __init__(
        self,
        sih: SihParams = SihParams(),  # noqa: B008 - frozen, shared safely
        mc: McParams = McParams(),  # noqa: B008
        position: Vec3 = (0.0, 0.0, 0.0),
        yaw: float = 0.0,
        rate_hz: int = 250,
        seed: int = 0,
    ) -> None:
        """`seed`: of the estimate's noise (SWV_EST_EKF2), so a flight repeats bit for bit."""
        if rate_hz <= 0:
            raise ValueError(f"rate_hz must be positive, got {rate_hz}")
        self.seed = int(seed)
        self.rate_hz = int(rate_hz)
        self.dt = 1.0 / self.rate_hz
        self.set_params(sih, mc)
        self.reset(position, yaw)

    # -- configuration -------------------------------------------------------------------
    @property
    def sih(self) -> SihParams:
        return self._sih

    @property
    def mc(self) -> McParams:
        return self._mc

    def set_params(self, sih: SihParams | None = None, mc: McParams | None = None) -> None:
        """Swap airframe and/or controller parameters; takes effect on the next step."""
        if sih is not None:
            self._sih = sih
            self._air = airframe_array(sih)
        if mc is not None:
            self._mc = mc
            self._mc_arr = mc_array(mc)

    def reset(self, position: Vec3 = (0.0, 0.0, 0.0), yaw: float = 0.0) -> None:
        """Back to rest at `position` (NED) heading `yaw`, disarmed, time zero."""
        self._x = initial_state(tuple(float(v) for v in position), float(yaw))
        self._c = controller_memory()
        self._e = estimator_memory(self.seed)
        self._steps = 0
        self._armed = False
        self._sp = hold(tuple(float(v) for v in position), float(yaw)).as_array()

    # -- arming ----------------------------------------------------------------------------
    @property
    def armed(self) -> bool:
        return self._armed

    def arm(self) -> None:
        """Arm: the controller starts from a hold of the current position and heading."""
        if not self._armed:
            self._c[:] = controller_memory()
            self._sp = hold(self._position(), self._yaw()).as_array()
        self._armed = True

    def disarm(self) -> None:
        self._armed = False

    # -- stepping --------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._steps * self.dt

    def step(self, setpoint: Setpoint | None, duration: float) -> None:
        """Fly `setpoint` for `duration` s (a whole number of physics steps).

        None holds the current target: the setpoint in force if it is a plain position hold,
        else the position the vehicle has now and the heading it is turning to. A setpoint
        equal to the one in force keeps its age, so a trajectory sample is extrapolated from
        when it first came.
        """
        n = round(duration * self.rate_hz)
        if n < 0 or abs(n - duration * self.rate_hz) > 1e-6:
            raise ValueError(
                f"duration must be a whole number of {self.dt:g} s steps, got {duration!r}"
            )
        if setpoint is not None:
            new = setpoint.as_array()
            # a repeated setpoint (MAVSDK re-sends at 20 Hz) keeps its age for extrapolation
            if not _same_values(new[:SP_AGE].tolist(), self._sp[:SP_AGE].tolist()):
                self._sp = new
        elif not _is_position_hold(self._sp):
            self._sp = hold(self._position(), self._yaw()).as_array()
        _run(self._x, self._c, self._sp, self._air, self._mc_arr, self.dt, n, self._armed, self._e)
        self._steps += n

    # -- telemetry -------------------------------------------------------------------------
    def _position(self) -> Vec3:
        return _tuple(self._x[POS : POS + 3])  # type: ignore[return-value]

    def _yaw(self) -> float:
        ys = float(self._c[C_YAW_SP])
        if math.isfinite(ys):
            return ys
        return _yaw_of(tuple(self._x[QUAT : QUAT + 4]))

    @property
    def estimate(self) -> VehicleState:
        """The state as PX4 would publish it (LOCAL_POSITION_NED and the like): with
        SWV_EST_EKF2 the estimate (sitl.estimator), else the truth."""
        return self.estimate_of(self.state)

    def estimate_of(self, state: VehicleState) -> VehicleState:
        """`state` (this step's snapshot) with the published position and velocity."""
        if self._mc.SWV_EST_EKF2 < 0.5:
            return state
        pos, vel = published(self._x, self._e, True)
        return dataclasses.replace(state, position=pos, velocity=vel)  # type: ignore[arg-type]

    @property
    def state(self) -> VehicleState:
        x = self._x.tolist()  # one conversion to Python floats, then slices of it
        motors = tuple(x[MOTOR : MOTOR + 4])
        return VehicleState(
            time=self.time,
            position=tuple(x[POS : POS + 3]),  # type: ignore[arg-type]
            velocity=tuple(x[VEL : VEL + 3]),  # type: ignore[arg-type]
            acceleration=tuple(x[ACC : ACC + 3]),  # type: ignore[arg-type]
            attitude=tuple(x[QUAT : QUAT + 4]),  # type: ignore[arg-type]
            angular_velocity=tuple(x[RATE : RATE + 3]),  # type: ignore[arg-type]
            on_ground=x[GROUNDED] > 0.5,
            armed=self._armed,
            thrust=sum(motors) / 4.0,
            motors=motors,  # type: ignore[arg-type]
        )
