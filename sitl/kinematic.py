"""The kinematic vehicle (`vehicle.model: kinematic`): it is wherever its setpoint says.

The paper's reference MAV has no dynamics: every step it jumps to the next sample of its
planned trajectory. This vehicle does the same with an offboard trajectory setpoint, so the
same MAVLink pipeline (modes, failsafes, lockstep, recording) flies it: a trajectory setpoint
(position and velocity set) is the state to be in at the end of the control period it arrives
in (`period`, the scenario's `run.dt`). At that instant the vehicle takes its position,
velocity, acceleration and yaw exactly; in between it moves linearly from where the setpoint
found it; if no new setpoint comes it flies on along the setpoint at constant acceleration.
`swerve fly` and the in-process loop therefore send a kinematic vehicle the plan's state at
the end of the period (`autonomy.stack.setpoint_lead`), a PX4-like one the state now. A
sender that does not know (a plain PX4 client) gets a vehicle one period behind its plan.

Other setpoints, per axis group (horizontal, vertical), as in the PX4 setpoint semantics:
- position only (hold, goto, the end of a takeoff): a straight line from where the vehicle
  was when the setpoint came, at MPC_XY_CRUISE horizontally, MPC_Z_VEL_MAX_UP/DN vertically;
- velocity only (takeoff climb, landing descent): that velocity (plus acceleration), from
  where the vehicle was;
- acceleration only: integrated from the vehicle's state.
Yaw jumps to a set yaw at once (a yaw rate alone is integrated). Disarmed it falls straight
down and rests on the ground (NED z = 0). No tilt, no thrust lag, no limits of its own: the
autopilot's guards and the autonomy keep it within its envelope. Same inputs, same bits out,
like `sitl.vehicle.Vehicle`, which it stands in for.
"""

from __future__ import annotations

import math
from typing import Protocol

from sitl.control import Setpoint
from sitl.params import McParams, SihParams
from sitl.vehicle import Vehicle, VehicleState

Vec3 = tuple[float, float, float]
GRAVITY = 9.80665
MODELS = ("px4", "kinematic")
_NAN = math.nan


class VehicleBody(Protocol):
    """What the autopilot, the simulation and the closed loop need of a vehicle."""

    model: str
    rate_hz: int
    dt: float

    @property
    def sih(self) -> SihParams: ...
    @property
    def mc(self) -> McParams: ...
    @property
    def armed(self) -> bool: ...
    @property
    def time(self) -> float: ...
    @property
    def state(self) -> VehicleState: ...
    def set_params(self, sih: SihParams | None = None, mc: McParams | None = None) -> None: ...
    def reset(self, position: Vec3 = (0.0, 0.0, 0.0), yaw: float = 0.0) -> None: ...
    def arm(self) -> None: ...
    def disarm(self) -> None: ...
    def step(self, setpoint: Setpoint | None, duration: float) -> None: ...
    def estimate_of(self, state: VehicleState) -> VehicleState: ...


def make_vehicle(
    model: str,
    sih: SihParams | None = None,
    mc: McParams | None = None,
    position: Vec3 = (0.0, 0.0, 0.0),
    yaw: float = 0.0,
    rate_hz: int = 250,
    period: float = 0.1,
) -> VehicleBody:
    """The vehicle of `vehicle.model`: the 6-DoF SIH model under the PX4-like cascade, or this
    (`period`: the control period, run.dt, at whose end it takes a trajectory setpoint)."""
    sih, mc = sih or SihParams(), mc or McParams()
    if model == "kinematic":
        return KinematicVehicle(sih, mc, position, yaw, rate_hz, period)
    if model == "px4":
        return Vehicle(sih, mc, position, yaw, rate_hz)
    raise ValueError(f"vehicle.model: expected one of {', '.join(MODELS)}, got {model!r}")


def _values(sp: Setpoint) -> tuple[float, ...]:
    return (*sp.position, *sp.velocity, *sp.acceleration, sp.yaw, sp.yaw_rate)


def _same(a: tuple[float, ...], b: tuple[float, ...]) -> bool:
    return all(x == y or (x != x and y != y) for x, y in zip(a, b, strict=True))


def _fin(x: float) -> bool:
    return x == x  # components are finite or NaN (Setpoint refuses infinities)


def _quat(yaw: float) -> tuple[float, float, float, float]:
    return (math.cos(yaw / 2.0), 0.0, 0.0, math.sin(yaw / 2.0))


class KinematicVehicle:
    """A vehicle that flies its setpoint exactly; the interface of `sitl.vehicle.Vehicle`."""

    model = "kinematic"

    def __init__(
        self,
        sih: SihParams = SihParams(),  # noqa: B008 - frozen, shared safely
        mc: McParams = McParams(),  # noqa: B008
        position: Vec3 = (0.0, 0.0, 0.0),
        yaw: float = 0.0,
        rate_hz: int = 250,
        period: float = 0.1,
    ) -> None:
        if rate_hz <= 0 or period <= 0:
            raise ValueError(f"rate_hz and period must be positive, got {rate_hz}, {period}")
        self.rate_hz = int(rate_hz)
        self.period = float(period)
        self._period_steps = max(1, round(period * rate_hz))
        self.dt = 1.0 / self.rate_hz
        self.set_params(sih, mc)
        self.reset(position, yaw)

    @property
    def sih(self) -> SihParams:
        return self._sih

    @property
    def mc(self) -> McParams:
        return self._mc

    def set_params(self, sih: SihParams | None = None, mc: McParams | None = None) -> None:
        if sih is not None:
            self._sih = sih
        if mc is not None:
            self._mc = mc

    def reset(self, position: Vec3 = (0.0, 0.0, 0.0), yaw: float = 0.0) -> None:
        """At rest at `position` (NED) heading `yaw`, disarmed, time zero."""
        self._p = [float(v) for v in position]
        self._v = [0.0, 0.0, 0.0]
        self._a = [0.0, 0.0, 0.0]
        self._yaw = float(yaw)
        self._rate = 0.0
        self._steps = 0
        self._armed = False
        self._ground()
        self._take(self._rest())

    # -- arming ----------------------------------------------------------------------------
    @property
    def armed(self) -> bool:
        return self._armed

    def arm(self) -> None:
        """Arm: hold where it is until told otherwise."""
        if not self._armed:
            self._armed = True
            self._take(Setpoint.hold(self._position(), self._yaw))

    def disarm(self) -> None:
        if self._armed:
            self._armed = False
            self._take(self._rest())

    # -- stepping --------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return self._steps * self.dt

    def step(self, setpoint: Setpoint | None, duration: float) -> None:
        """Fly `setpoint` for `duration` s (a whole number of `dt` steps). None holds the
        setpoint in force if it is a plain position hold, else where the vehicle is now; a
        setpoint equal to the one in force keeps its age (MAVSDK re-sends at 20 Hz)."""
        n = round(duration * self.rate_hz)
        if n < 0 or abs(n - duration * self.rate_hz) > 1e-6:
            raise ValueError(
                f"duration must be a whole number of {self.dt:g} s steps, got {duration!r}"
            )
        if not self._armed:
            pass  # falling or resting, whatever the autopilot asks
        elif setpoint is not None:
            if not _same(_values(setpoint), self._sp_values):
                self._take(setpoint)
        elif not self._is_hold():
            self._take(Setpoint.hold(self._position(), self._yaw))
        self._steps += n
        self._age_steps += n
        self._evaluate()

    # -- the setpoint as a trajectory --------------------------------------------------------
    def _rest(self) -> Setpoint:
        """Disarmed: no horizontal motion, free fall to the ground."""
        return Setpoint(velocity=(0.0, 0.0, _NAN), acceleration=(_NAN, _NAN, GRAVITY))

    def _is_hold(self) -> bool:
        sp = self._sp
        return all(_fin(v) for v in sp.position) and not any(
            _fin(v) for v in (*sp.velocity, *sp.acceleration, sp.yaw_rate)
        )

    def _take(self, setpoint: Setpoint) -> None:
        """Start flying `setpoint` from the current state."""
        self._sp = setpoint
        self._sp_values = _values(setpoint)
        self._age_steps = 0
        self._p0, self._v0, self._yaw0 = list(self._p), list(self._v), self._yaw

    def _evaluate(self) -> None:
        sp, t = self._sp, self._age_steps * self.dt
        self._horizontal(sp, t)
        self._vertical(sp, t)
        if _fin(sp.yaw):
            self._yaw, self._rate = sp.yaw, 0.0
        elif _fin(sp.yaw_rate):
            self._rate = sp.yaw_rate
            self._yaw = math.remainder(self._yaw0 + sp.yaw_rate * t, math.tau)
        else:
            self._rate = 0.0
        self._ground()

    def _axis(self, i: int, sp: Setpoint, t: float) -> None:
        """Trajectory, velocity-only or acceleration-only behaviour of axis i."""
        a = sp.acceleration[i] if _fin(sp.acceleration[i]) else 0.0
        if _fin(sp.velocity[i]) and _fin(sp.position[i]):  # trajectory: there at the period's end
            if self._age_steps < self._period_steps:
                w = self._age_steps / self._period_steps
                self._p[i] = self._p0[i] + (sp.position[i] - self._p0[i]) * w
                self._v[i] = self._v0[i] + (sp.velocity[i] - self._v0[i]) * w
                self._a[i] = a
                return
            base, v0 = sp.position[i], sp.velocity[i]
            t = (self._age_steps - self._period_steps) * self.dt
        elif _fin(sp.velocity[i]):
            base, v0 = self._p0[i], sp.velocity[i]
        else:
            base, v0 = self._p0[i], self._v0[i]
        self._p[i] = base + v0 * t + 0.5 * a * t * t
        self._v[i] = v0 + a * t
        self._a[i] = a

    def _horizontal(self, sp: Setpoint, t: float) -> None:
        if _fin(sp.position[0]) and _fin(sp.position[1]) and not _fin(sp.velocity[0]):
            self._approach((0, 1), (sp.position[0], sp.position[1]), self._mc.MPC_XY_CRUISE, t)
        elif _fin(sp.velocity[0]) or _fin(sp.acceleration[0]):
            self._axis(0, sp, t)
            self._axis(1, sp, t)
        else:  # nothing horizontal set: stay
            self._p[0], self._p[1] = self._p0[0], self._p0[1]
            self._v[0] = self._v[1] = self._a[0] = self._a[1] = 0.0

    def _vertical(self, sp: Setpoint, t: float) -> None:
        if _fin(sp.position[2]) and not _fin(sp.velocity[2]):
            down = sp.position[2] > self._p0[2]
            speed = self._mc.MPC_Z_VEL_MAX_DN if down else self._mc.MPC_Z_VEL_MAX_UP
            self._approach((2,), (sp.position[2],), speed, t)
        elif _fin(sp.velocity[2]) or _fin(sp.acceleration[2]):
            self._axis(2, sp, t)
        else:
            self._p[2], self._v[2], self._a[2] = self._p0[2], 0.0, 0.0

    def _approach(
        self, axes: tuple[int, ...], target: tuple[float, ...], speed: float, t: float
    ) -> None:
        """A straight line at `speed` from where the setpoint found the vehicle to `target`."""
        d = [target[k] - self._p0[i] for k, i in enumerate(axes)]
        dist = math.sqrt(sum(x * x for x in d))
        done = dist <= speed * t or dist == 0.0
        frac = 1.0 if done else speed * t / dist
        for k, i in enumerate(axes):
            self._p[i] = self._p0[i] + d[k] * frac
            self._v[i] = 0.0 if done else d[k] / dist * speed
            self._a[i] = 0.0

    def _ground(self) -> None:
        """The ground (NED z = 0) stops a descent."""
        if self._p[2] >= 0.0 and self._v[2] >= 0.0:
            self._p[2], self._v[2], self._a[2] = 0.0, 0.0, 0.0
            if not self._armed:
                self._v[0] = self._v[1] = self._a[0] = self._a[1] = 0.0

    # -- telemetry -------------------------------------------------------------------------
    def _position(self) -> Vec3:
        return (self._p[0], self._p[1], self._p[2])

    @property
    def on_ground(self) -> bool:
        return self._p[2] >= 0.0

    @property
    def estimate(self) -> VehicleState:
        return self.state

    def estimate_of(self, state: VehicleState) -> VehicleState:
        """What the autopilot publishes: the truth (the reference MAV knows its state; no
        estimator runs, whatever SWV_EST_EKF2 says)."""
        return state

    @property
    def state(self) -> VehicleState:
        thrust = (0.5 if not self.on_ground else 0.1) if self._armed else 0.0
        return VehicleState(
            time=self.time,
            position=self._position(),
            velocity=(self._v[0], self._v[1], self._v[2]),
            acceleration=(self._a[0], self._a[1], self._a[2]),
            attitude=_quat(self._yaw),
            angular_velocity=(0.0, 0.0, self._rate),
            on_ground=self.on_ground,
            armed=self._armed,
            thrust=thrust,
            motors=(thrust, thrust, thrust, thrust),
        )
