"""The kinematic vehicle: exactly on its trajectory setpoint at the end of every period,
PX4-like semantics for the other setpoints, and the same interface as the 6-DoF one."""

from __future__ import annotations

import math

import pytest

from bridge.config import ConfigError
from bridge.scenario import parse_scenario
from sitl.control import Setpoint
from sitl.kinematic import KinematicVehicle, make_vehicle
from sitl.simulation import Simulation
from sitl.vehicle import Vehicle

NAN = math.nan


def _airborne() -> KinematicVehicle:
    v = KinematicVehicle(position=(0.0, 0.0, -3.0), period=0.1)
    v.arm()
    return v


def test_takes_every_trajectory_setpoint_at_the_end_of_the_period() -> None:
    v = _airborne()
    for k in range(20):
        sp = Setpoint(
            position=(0.3 * k, -0.1 * k * k, -3.0 - 0.01 * k),
            velocity=(3.0, -0.2 * k, 0.1),
            acceleration=(0.5, -0.2, 0.0),
            yaw=0.05 * k,
        )
        for _ in range(5):  # the world's 50 Hz steps within one 0.1 s period
            v.step(sp, 0.02)
        s = v.state
        assert s.position == sp.position
        assert s.velocity == sp.velocity
        assert s.acceleration == sp.acceleration
        assert s.yaw == pytest.approx(sp.yaw, abs=1e-12)


def test_moves_linearly_within_a_period_and_flies_on_without_a_new_setpoint() -> None:
    v = _airborne()
    sp = Setpoint(position=(1.0, 0.0, -3.0), velocity=(2.0, 0.0, 0.0), acceleration=(1.0, 0, 0))
    v.step(sp, 0.04)
    assert v.state.position[0] == pytest.approx(0.4)
    v.step(sp, 0.06)
    assert v.state.position[0] == 1.0
    v.step(sp, 0.1)  # the same setpoint again: on along it at constant acceleration
    assert v.state.position[0] == pytest.approx(1.0 + 2.0 * 0.1 + 0.5 * 0.01)
    assert v.state.velocity[0] == pytest.approx(2.1)


def test_takeoff_hold_and_disarm_follow_px4_semantics() -> None:
    v = KinematicVehicle(period=0.1)
    assert v.state.on_ground and not v.armed
    v.arm()
    climb = Setpoint(position=(0.0, 0.0, NAN), velocity=(NAN, NAN, -1.5))
    v.step(climb, 1.0)
    assert v.state.position[2] == pytest.approx(-1.5) and not v.state.on_ground
    v.step(Setpoint.hold((4.0, 3.0, -3.0), 0.0), 0.5)  # goto at MPC_XY_CRUISE (5 m/s)
    assert math.dist(v.state.position[:2], (0.0, 0.0)) == pytest.approx(2.5)
    v.step(None, 2.0)  # None keeps a plain hold
    assert v.state.position == (4.0, 3.0, -3.0) and v.state.velocity == (0.0, 0.0, 0.0)
    v.disarm()
    v.step(Setpoint.hold((9.0, 9.0, -9.0)), 2.0)  # ignored: it falls
    s = v.state
    assert s.position == (4.0, 3.0, 0.0) and s.on_ground and s.thrust == 0.0


def test_same_inputs_same_bits() -> None:
    def fly() -> list:
        v = _airborne()
        out = []
        for k in range(30):
            sp = Setpoint(position=(0.1 * k, 0.0, -3.0), velocity=(1.0, 0.0, 0.0), yaw_rate=0.3)
            v.step(sp, 0.1)
            out.append(v.state)
        return out

    assert fly() == fly()


def test_make_vehicle_and_the_scenario_key() -> None:
    assert isinstance(make_vehicle("px4"), Vehicle) and make_vehicle("px4").model == "px4"
    assert make_vehicle("kinematic").model == "kinematic"
    with pytest.raises(ValueError, match=r"vehicle\.model"):
        make_vehicle("boat")
    scenario = parse_scenario({"vehicle": {"model": "kinematic"}})
    sim = Simulation(scenario)
    assert sim.vehicle.model == "kinematic"
    sim.reset(parse_scenario({}))
    assert sim.vehicle.model == "px4"
    with pytest.raises(ConfigError, match=r"^s.yaml: vehicle.model: expected one of px4, "):
        parse_scenario({"vehicle": {"model": "boat"}}, "s.yaml")
