"""The vehicle flies as PX4 does: hover, setpoint modes, limits, ground contact, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from sitl.control import Setpoint, hold
from sitl.params import GRAVITY, McParams, SihParams
from sitl.vehicle import Vehicle

NAN = math.nan


def hovering(z: float = -3.0, mc: McParams | None = None) -> Vehicle:
    """A vehicle armed on the ground, climbed to and settled at NED z."""
    v = Vehicle(mc=mc or McParams())
    v.arm()
    v.step(hold((0.0, 0.0, z), 0.0), 8.0)
    return v


def fly(v: Vehicle, sp: Setpoint, duration: float, dt: float = 0.02) -> list:
    """Step `sp` for `duration` s; the state after every `dt`."""
    states = []
    for _ in range(round(duration / dt)):
        v.step(sp, dt)
        states.append(v.state)
    return states


def test_hover_equilibrium_holds_within_centimetres() -> None:
    v = hovering()
    states = fly(v, Setpoint(position=(0.0, 0.0, -3.0), yaw=0.0), 2.0, 0.1)
    worst = max(np.linalg.norm(np.subtract(s.position, (0, 0, -3))) for s in states)
    assert worst < 0.05
    assert not states[-1].on_ground
    # SIH: four 5 N rotors lift 1 kg at u = g / 20
    assert states[-1].thrust == pytest.approx(GRAVITY / 20.0, abs=0.01)


def test_velocity_step_has_bounded_overshoot_and_settles() -> None:
    v = hovering()
    states = fly(v, Setpoint(velocity=(4.0, 0.0, NAN), position=(NAN, NAN, -3.0), yaw=0.0), 12.0)
    north = np.array([s.velocity[0] for s in states])
    t = np.array([s.time for s in states]) - (states[0].time - 0.02)
    assert north.max() < 4.0 * 1.15
    # PX4 has no drag feed-forward: the velocity integrator takes SIH's drag over seconds
    assert np.all(np.abs(north[t >= 10.0] - 4.0) < 0.45)
    assert np.all(np.diff(north[t >= 4.0]) > -1e-3)  # creeping up, not oscillating
    assert max(abs(s.position[2] + 3.0) for s in states) < 0.3


def test_position_hold_recovers_from_an_offset() -> None:
    v = hovering()
    states = fly(v, hold((3.0, -2.0, -4.0), 0.0), 12.0, 0.1)
    err = [np.linalg.norm(np.subtract(s.position, (3.0, -2.0, -4.0))) for s in states]
    assert err[-1] < 0.1
    assert max(s.position[0] for s in states) < 3.0 + 0.15  # little overshoot
    # a go-to cruises at most at MPC_XY_CRUISE
    assert max(math.hypot(*s.velocity[:2]) for s in states) <= McParams().MPC_XY_CRUISE + 0.1


def test_yaw_step_never_exceeds_the_yaw_rate_limit() -> None:
    limit = math.radians(80.0)
    v = hovering(mc=McParams(MPC_YAWRAUTO_MAX=80.0))
    states = fly(v, hold((0.0, 0.0, -3.0), math.pi - 0.01), 4.0, 0.004)
    yaw = np.unwrap([s.yaw for s in states])
    rate = np.diff(yaw) / 0.004
    assert rate.max() <= limit * 1.05
    assert rate.max() >= limit * 0.9  # and it does turn at about the limit
    # PX4's yaw-rate gains on SIH overshoot a yaw step by ~11 deg, then settle
    assert yaw.max() < math.pi - 0.01 + 0.25
    assert yaw[-1] == pytest.approx(math.pi - 0.01, abs=0.03)
    body_rate = max(abs(s.angular_velocity[2]) for s in states)
    assert body_rate <= limit * 1.05


def test_yaw_rate_setpoints_are_clamped_to_the_limit() -> None:
    v = hovering(mc=McParams(MPC_YAWRAUTO_MAX=45.0))
    states = fly(v, Setpoint(position=(0.0, 0.0, -3.0), yaw_rate=3.0), 3.0)
    rates = [s.angular_velocity[2] for s in states[50:]]
    # PX4 SIH turns at ~93 % of a yaw-rate setpoint (yaw torque low-pass, integrator)
    assert np.mean(rates) <= math.radians(45.0)
    assert np.mean(rates) == pytest.approx(math.radians(45.0), rel=0.12)


def circle_setpoint(t: float, r: float, speed: float) -> Setpoint:
    w = speed / r
    c, s = math.cos(w * t), math.sin(w * t)
    return Setpoint(
        position=(r * c, r * s, -3.0),
        velocity=(-speed * s, speed * c, 0.0),
        acceleration=(-speed * w * c, -speed * w * s, 0.0),
        yaw=0.0,
    )


# PX4's default cascade lags SIH's drag (1 N per m/s on 1 kg) by ~metres on a circle; swerve's
# drag and tilt-rate feed-forwards (SWV_DRAG_FF, SWV_ATT_FF) track it within decimetres.
FEED_FORWARDS = McParams(SWV_DRAG_FF=1.0, SWV_ATT_FF=1.0)


@pytest.mark.parametrize(
    ("radius", "speed", "rate_hz", "mc", "limit"),
    [
        (5.0, 3.0, 50, FEED_FORWARDS, 0.3),
        (9.0, 6.0, 10, FEED_FORWARDS, 0.3),
        (5.0, 3.0, 50, McParams(), 2.0),
        (9.0, 6.0, 10, McParams(), 3.5),
    ],
)
def test_acceleration_feed_forward_tracks_a_circle(radius, speed, rate_hz, mc, limit) -> None:
    v = Vehicle(mc=mc)
    v.arm()
    v.step(hold((radius, 0.0, -3.0), 0.0), 6.0)
    errors = []
    period = 1.0 / rate_hz
    for k in range(round(20.0 * rate_hz)):
        t = k * period
        sp = circle_setpoint(t, radius, speed)
        for i in range(round(period / 0.02)):  # the autopilot steps while the sample ages
            v.step(sp, 0.02)
            truth = circle_setpoint(t + (i + 1) * 0.02, radius, speed).position
            if t > 10.0:
                errors.append(np.linalg.norm(np.subtract(v.state.position, truth)))
    assert max(errors) < limit


def test_velocity_with_fixed_altitude_holds_altitude_at_max_acceleration() -> None:
    v = hovering(mc=FEED_FORWARDS)  # without SIH's drag lag, the smoothing's limit shows
    states = fly(v, Setpoint(velocity=(10.0, 0.0, NAN), position=(NAN, NAN, -3.0)), 3.0)
    speeds = np.array([s.velocity[0] for s in states])
    accel = np.diff(speeds) / 0.02
    limit = McParams().MPC_ACC_HOR_MAX
    assert accel.max() == pytest.approx(limit, rel=0.15)  # reaches it (after the jerk ramp)
    assert np.mean(accel[(accel > 0.9 * limit)]) == pytest.approx(limit, rel=0.05)
    assert max(abs(s.position[2] + 3.0) for s in states) < 0.3


def test_mpc_xy_vel_max_caps_the_speed() -> None:
    v = hovering(mc=McParams(MPC_XY_VEL_MAX=5.0, SWV_DRAG_FF=1.0))
    states = fly(v, Setpoint(velocity=(20.0, 0.0, NAN), position=(NAN, NAN, -3.0)), 6.0, 0.1)
    speeds = [math.hypot(*s.velocity[:2]) for s in states]
    assert max(speeds) < 5.0 * 1.1
    assert speeds[-1] == pytest.approx(5.0, abs=0.1)


def test_mpc_tiltmax_air_limits_the_tilt() -> None:
    v = hovering(mc=McParams(MPC_TILTMAX_AIR=20.0))
    states = fly(v, Setpoint(acceleration=(8.0, 0.0, NAN), position=(NAN, NAN, -3.0)), 2.0)

    def tilt(q: tuple) -> float:
        w, x, y, z = q
        return math.degrees(math.acos(min(1.0, w * w - x * x - y * y + z * z)))

    tilts = [tilt(s.attitude) for s in states]
    assert max(tilts) < 20.0 + 3.0  # a step to the limit overshoots a little
    assert np.mean(tilts[-25:]) == pytest.approx(20.0, abs=1.0)


def test_disarmed_vehicle_stays_on_the_ground() -> None:
    v = Vehicle(position=(1.0, 2.0, 0.0), yaw=0.5)
    v.step(Setpoint(velocity=(3.0, 0.0, -2.0)), 2.0)
    s = v.state
    assert s.on_ground and not s.armed
    assert s.position == (1.0, 2.0, 0.0)
    assert s.velocity == (0.0, 0.0, 0.0)
    assert s.motors == (0.0, 0.0, 0.0, 0.0)
    assert s.yaw == pytest.approx(0.5)


def test_armed_on_the_ground_idles_until_a_takeoff_setpoint() -> None:
    v = Vehicle()
    v.arm()
    fly(v, Setpoint(velocity=(2.0, 0.0, NAN)), 1.0)  # no climb asked: stays put
    s = v.state
    assert s.on_ground and s.position == (0.0, 0.0, 0.0)
    assert s.thrust == pytest.approx(McParams().MPC_THR_MIN, abs=1e-6)
    fly(v, hold((0.0, 0.0, -2.0)), 4.0)
    assert not v.state.on_ground and v.state.position[2] == pytest.approx(-2.0, abs=0.1)


def _ramp(vz: float) -> Setpoint:
    """A setpoint of PX4's takeoff ramp: vertical velocity, no feed-forward."""
    return Setpoint(
        position=(0.0, 0.0, NAN),
        velocity=(NAN, NAN, vz),
        acceleration=(NAN, NAN, 0.0),
        takeoff=True,
    )


def _lift_off_time(v: Vehicle, sp: Setpoint, limit: float = 10.0) -> float:
    start = v.time
    while v.state.on_ground and v.time - start < limit:
        v.step(sp, 0.02)
    return v.time - start


def test_takeoff_ramp_runs_from_zero_thrust_and_winds_the_integrator_on_the_ground() -> None:
    # PX4's ramp starts at vz = g / MPC_Z_VEL_P_ACC down: zero thrust, below MPC_THR_MIN
    v = Vehicle()
    v.arm()
    fly(v, _ramp(GRAVITY / McParams().MPC_Z_VEL_P_ACC), 0.5)
    assert v.state.on_ground and v.state.thrust < 0.5 * McParams().MPC_THR_MIN
    # a setpoint that pointed down on the ground wound the integrator: lift-off comes later
    fresh, wound = Vehicle(), Vehicle()
    fresh.arm()
    wound.arm()
    fly(wound, _ramp(1.0), 2.0)  # MPC_Z_VEL_I_ACC 2: 4 m/s^2 of integrator, pointing down
    assert wound.state.on_ground
    climb = _ramp(-0.3)
    assert _lift_off_time(wound, climb) > _lift_off_time(fresh, climb) + 2.0


def test_landing_descends_to_the_ground_and_stays() -> None:
    v = hovering(z=-1.5)
    states = fly(v, Setpoint(velocity=(0.0, 0.0, 0.7)), 4.0, 0.1)
    assert states[-1].on_ground and states[-1].position[2] == 0.0
    descent = [s.velocity[2] for s in states if not s.on_ground]
    assert max(descent) <= 0.7 + 0.1


def test_disarming_in_the_air_drops_the_vehicle() -> None:
    v = hovering(z=-2.0)
    v.disarm()
    v.step(None, 2.0)
    assert v.state.on_ground and max(v.state.motors) < 1e-9


def test_none_holds_the_last_position_target() -> None:
    v = hovering()
    v.step(hold((2.0, 1.0, -3.0), 0.0), 1.0)
    v.step(None, 6.0)
    assert np.allclose(v.state.position, (2.0, 1.0, -3.0), atol=0.1)
    v.step(Setpoint(velocity=(2.0, 0.0, 0.0)), 1.0)
    here = v.state.position
    v.step(None, 4.0)  # after a velocity setpoint: brakes and holds about there
    assert np.linalg.norm(np.subtract(v.state.position, here)) < 1.5
    assert np.linalg.norm(v.state.velocity) < 0.05
    v.step(Setpoint(position=v.state.position, yaw_rate=1.0), 0.5)
    v.step(None, 3.0)  # a spinning hold stops spinning
    assert abs(v.state.angular_velocity[2]) < 0.05


def test_set_params_takes_effect_in_flight() -> None:
    v = hovering()
    v.set_params(sih=SihParams(SIH_MASS=1.3))
    assert v.sih.SIH_MASS == 1.3
    v.step(None, 10.0)  # the integrator picks up the extra weight
    assert v.state.position[2] == pytest.approx(-3.0, abs=0.05)
    assert v.state.thrust == pytest.approx(1.3 * GRAVITY / 20.0, abs=0.01)


def test_identical_runs_are_bit_identical() -> None:
    def run() -> tuple:
        v = Vehicle(position=(0.0, 0.0, 0.0))
        v.arm()
        v.step(hold((2.0, -1.0, -3.0), 1.0), 3.0)
        v.step(Setpoint(velocity=(3.0, 1.0, NAN), position=(NAN, NAN, -2.0), yaw_rate=0.5), 2.0)
        return v.state

    assert run() == run()


def test_reset_starts_over() -> None:
    v = hovering()
    v.reset((1.0, 1.0, 0.0), 1.0)
    s = v.state
    assert s.time == 0.0 and not s.armed and s.on_ground
    assert s.position == (1.0, 1.0, 0.0) and s.yaw == pytest.approx(1.0)


def test_duration_must_be_whole_steps() -> None:
    v = Vehicle()
    with pytest.raises(ValueError, match="whole number"):
        v.step(None, 0.001)
    v.step(None, 0.0)
    assert v.state.time == 0.0


component = st.one_of(st.just(NAN), st.floats(-30.0, 30.0))
setpoints = st.builds(
    Setpoint,
    position=st.tuples(component, component, st.one_of(st.just(NAN), st.floats(-20.0, 0.0))),
    velocity=st.tuples(component, component, component),
    acceleration=st.tuples(component, component, component),
    yaw=st.one_of(st.just(NAN), st.floats(-10.0, 10.0)),
    yaw_rate=st.one_of(st.just(NAN), st.floats(-5.0, 5.0)),
)


@settings(max_examples=40, deadline=None)
@given(st.lists(setpoints, min_size=1, max_size=8))
def test_any_setpoint_sequence_keeps_the_state_finite_and_above_ground(sequence) -> None:
    v = Vehicle(mc=McParams(MPC_TILTMAX_AIR=80.0))
    v.arm()
    v.step(hold((0.0, 0.0, -5.0), 0.0), 2.0)
    for sp in sequence:
        v.step(sp, 0.5)
        s = v.state
        values = (*s.position, *s.velocity, *s.attitude, *s.angular_velocity, *s.motors)
        assert all(math.isfinite(x) for x in values)
        assert s.position[2] <= 0.0
        assert all(0.0 <= u <= 1.0 for u in s.motors)


def test_setpoint_comparison_is_array_equal_with_nan():
    from sitl.vehicle import _same_values

    nan = float("nan")
    cases = [
        ([1.0, nan, 0.0], [1.0, nan, -0.0]),
        ([1.0, nan], [1.0, 2.0]),
        ([nan, nan], [nan, nan]),
        ([1.0, 2.0], [1.0, 2.5]),
    ]
    for a, b in cases:
        assert _same_values(a, b) == np.array_equal(np.array(a), np.array(b), equal_nan=True)
