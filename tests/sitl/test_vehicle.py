"""The vehicle flies: hover, setpoint modes, limits, ground contact, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sitl.control import Setpoint, hold
from sitl.params import McParams
from sitl.vehicle import Vehicle

NAN = math.nan


def hovering(z: float = -3.0, mc: McParams | None = None) -> Vehicle:
    """A vehicle armed on the ground, climbed to and settled at NED z."""
    v = Vehicle(mc=mc or McParams())
    v.arm()
    v.step(hold((0.0, 0.0, z), 0.0), 8.0)
    return v


def test_hover_equilibrium_holds_within_centimetres() -> None:
    v = hovering()
    worst = 0.0
    for _ in range(20):
        v.step(None, 0.1)
        worst = max(worst, float(np.linalg.norm(np.subtract(v.state.position, (0, 0, -3)))))
    s = v.state
    assert worst < 0.03
    assert not s.on_ground
    # SIH: 4 rotors of 5 N lift 1 kg at u = g / 20
    assert s.thrust == pytest.approx(9.80665 / 20.0, abs=0.01)


def test_velocity_step_overshoot_and_settling() -> None:
    v = hovering()
    sp = Setpoint(velocity=(4.0, 0.0, NAN), position=(NAN, NAN, -3.0), yaw=0.0)
    speeds, times = [], []
    for _ in range(100):
        v.step(sp, 0.04)
        speeds.append(v.state.velocity[0])
        times.append(v.state.time)
    speeds = np.array(speeds)
    assert speeds.max() < 4.0 * 1.15
    t0 = times[0] - 0.04
    late = speeds[np.array(times) - t0 >= 2.0]
    assert np.all(np.abs(late - 4.0) < 0.2)


def test_disarmed_vehicle_stays_on_the_ground() -> None:
    v = Vehicle(position=(1.0, 2.0, 0.0), yaw=0.5)
    v.step(Setpoint(velocity=(3.0, 0.0, -2.0)), 2.0)
    s = v.state
    assert s.on_ground
    assert s.position == (1.0, 2.0, 0.0)
    assert s.velocity == (0.0, 0.0, 0.0)
    assert s.motors == (0.0, 0.0, 0.0, 0.0)
    assert s.yaw == pytest.approx(0.5)


def test_identical_runs_are_bit_identical() -> None:
    def fly() -> tuple:
        v = Vehicle(position=(0.0, 0.0, 0.0))
        v.arm()
        v.step(hold((2.0, -1.0, -3.0), 1.0), 3.0)
        v.step(Setpoint(velocity=(3.0, 1.0, NAN), position=(NAN, NAN, -2.0), yaw_rate=0.5), 2.0)
        return v.state

    assert fly() == fly()


def test_duration_must_be_whole_steps() -> None:
    v = Vehicle()
    with pytest.raises(ValueError, match="whole number"):
        v.step(None, 0.001)
