"""The estimate PX4 publishes (SWV_EST_EKF2): off is the truth bit for bit; on reads the
velocity low as EKF2 did on PX4 SIH, carries its hover noise, and repeats given the seed."""

from __future__ import annotations

import json

import numpy as np
import pytest

from sitl.control import Setpoint
from sitl.params import McParams
from sitl.parity import HOLD, HOVER, REFERENCE_DIR
from sitl.vehicle import Vehicle

ON = McParams(SWV_EST_EKF2=1.0)


def _hover(mc: McParams, seconds: float, seed: int = 0) -> tuple[Vehicle, list, list]:
    v = Vehicle(mc=mc, position=HOVER, seed=seed)
    v.arm()
    v.step(HOLD, 3.0)
    truth, seen = [], []
    for _ in range(round(seconds / 0.02)):
        v.step(HOLD, 0.02)
        truth.append((*v.state.position, *v.state.velocity))
        seen.append((*v.estimate.position, *v.estimate.velocity))
    return v, truth, seen


def test_off_publishes_the_truth() -> None:
    _, truth, seen = _hover(McParams(), 1.0)
    assert truth == seen


def test_hover_noise_matches_px4s_recorded_spread() -> None:
    _, truth, seen = _hover(ON, 60.0)
    noise = np.std(np.subtract(seen, truth), axis=0)
    metrics = json.loads((REFERENCE_DIR / "step_metrics.json").read_text())
    hovers = [m["hover_noise_pre_step"]["lpn"] for k, m in metrics.items() if "yaw" not in k]
    for i, key in enumerate(("std_x", "std_y", "std_z", "std_vx", "std_vy", "std_vz")):
        recorded = [h[key] for h in hovers]
        assert 0.85 * min(recorded) <= noise[i] <= 1.15 * max(recorded), key


def test_noise_repeats_given_the_seed() -> None:
    _, _, a = _hover(ON, 2.0, seed=7)
    _, _, b = _hover(ON, 2.0, seed=7)
    _, _, c = _hover(ON, 2.0, seed=8)
    assert a == b and a != c


def test_steady_velocity_reads_low_while_the_truth_reaches_the_setpoint() -> None:
    v = Vehicle(mc=ON, position=HOVER)
    v.arm()
    v.step(HOLD, 3.0)
    sp = Setpoint.from_type_mask(0x0DE3, 0, 0, HOVER[2], 2.0, 0, 0, 0, 0, 0, 0, 0)
    v.step(sp, 5.0)
    true_vx, seen_vx = [], []
    for _ in range(150):
        v.step(sp, 0.02)
        true_vx.append(v.state.velocity[0])
        seen_vx.append(v.estimate.velocity[0])
    assert np.mean(true_vx) == pytest.approx(1.95, abs=0.08)  # PX4 SIH truth: 1.90-2.00
    assert np.mean(seen_vx) == pytest.approx(1.77, abs=0.08)  # PX4's LOCAL_POSITION_NED


def test_a_landed_vehicle_publishes_where_it_stands_and_wanders_once_flying() -> None:
    """PX4 SIH's hover wander is the flying vehicle's (its ground truth wanders as much as
    the estimate): a vehicle on the ground publishes its truth, at rest, so a plan made at
    take-off starts from rest and not from a wander the vehicle does not have."""
    v = Vehicle(mc=ON, position=(0.0, 0.0, 0.0), seed=7)
    v.arm()
    for _ in range(100):  # 2 s armed on the ground, as before an OFFBOARD take-off
        v.step(None, 0.02)
        assert v.estimate.position == v.state.position
        assert v.estimate.velocity == v.state.velocity == (0.0, 0.0, 0.0)
    _, truth, seen = _hover(ON, 20.0, seed=7)
    assert np.std(np.subtract(seen, truth), axis=0)[1] > 0.05  # in the air it wanders
