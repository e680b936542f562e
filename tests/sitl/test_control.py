"""Offboard setpoint decoding and the parameter sets the controller and airframe read."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from bridge.errors import SwerveError
from sitl import params as P
from sitl.control import (
    FORCE_SET,
    MASK_ACCELERATION,
    MASK_BODY_VELOCITY_YAW_RATE,
    MASK_POSITION,
    MASK_POSITION_VELOCITY,
    MASK_POSITION_VELOCITY_ACCELERATION,
    MASK_VELOCITY,
    Setpoint,
    hold,
)
from sitl.params import McParams, SihParams, param_items, with_param
from sitl.vehicle import Vehicle

FIELDS = (1.0, 2.0, -3.0, 0.5, -0.5, 0.25, 0.1, 0.2, 0.3, 1.5, 0.4)
POS, VEL, ACC = (1.0, 2.0, -3.0), (0.5, -0.5, 0.25), (0.1, 0.2, 0.3)


def set_mask(sp: Setpoint) -> tuple[bool, ...]:
    """Which of the 11 components are set."""
    return tuple(bool(math.isfinite(v)) for v in sp.as_array()[:11])


@pytest.mark.parametrize(
    ("mask", "pos", "vel", "acc", "yaw", "yaw_rate"),
    [
        (MASK_VELOCITY, False, True, False, True, False),
        (MASK_POSITION, True, False, False, True, False),
        (MASK_POSITION_VELOCITY, True, True, False, True, False),
        (MASK_POSITION_VELOCITY_ACCELERATION, True, True, True, True, False),
        (MASK_ACCELERATION, False, False, True, False, False),
        (MASK_BODY_VELOCITY_YAW_RATE, False, True, False, False, True),
    ],
)
def test_mavsdk_type_masks_decode(mask, pos, vel, acc, yaw, yaw_rate) -> None:
    sp = Setpoint.from_type_mask(mask, *FIELDS)
    assert set_mask(sp) == (pos,) * 3 + (vel,) * 3 + (acc,) * 3 + (yaw, yaw_rate)
    if pos:
        assert sp.position == POS
    if vel:
        assert sp.velocity == VEL
    if acc:
        assert sp.acceleration == ACC
    if yaw:
        assert sp.yaw == 1.5
    if yaw_rate:
        assert sp.yaw_rate == 0.4


def test_type_mask_bits_are_per_component() -> None:
    sp = Setpoint.from_type_mask(0x0001 | 0x0020 | 0x0100, *FIELDS)  # ignore x, vz, az
    assert set_mask(sp) == (False, True, True, True, True, False, True, True, False, True, True)


def test_force_setpoints_are_not_flown_as_accelerations() -> None:
    sp = Setpoint.from_type_mask(MASK_ACCELERATION | FORCE_SET, *FIELDS)
    assert not any(set_mask(sp))  # PX4 flies no force setpoints


def test_hold_is_a_position_setpoint() -> None:
    sp = hold((1.0, 2.0, -3.0), 0.5)
    assert sp.has_position and sp.yaw == 0.5
    assert not any(math.isfinite(v) for v in (*sp.velocity, *sp.acceleration, sp.yaw_rate))
    assert not Setpoint(position=(1.0, math.nan, -3.0)).has_position
    assert np.array_equal(
        Setpoint.hold((1.0, 2.0, -3.0)).as_array(),
        hold((1.0, 2.0, -3.0)).as_array(),
        equal_nan=True,
    )


def test_setpoint_rejects_infinities_and_bad_lengths() -> None:
    with pytest.raises(ValueError, match="finite or NaN"):
        Setpoint(velocity=(math.inf, 0.0, 0.0))
    with pytest.raises(ValueError, match="3 components"):
        Setpoint(position=(1.0, 2.0))  # type: ignore[arg-type]


def test_index_constants_follow_the_field_order() -> None:
    names = P.MC_NAMES
    for name in names:
        if hasattr(P, name):
            assert names.index(name) == getattr(P, name), name
    block = names[P.MC_ROLLRATE_P : P.MC_ROLLRATE_P + 3 * P.MC_RATE_BLOCK]
    expected = [
        f"MC_{axis}RATE_{k}"
        for axis in ("ROLL", "PITCH", "YAW")
        for k in ("P", "I", "D", "FF", "K")
    ]
    assert [n for n in block if not n.endswith("INT_LIM")] == expected
    assert [n for n in block if n.endswith("INT_LIM")] == [
        "MC_RR_INT_LIM",
        "MC_PR_INT_LIM",
        "MC_YR_INT_LIM",
    ]


def test_param_items_list_every_parameter_with_px4_defaults() -> None:
    items = {name: (value, is_int) for name, value, is_int in param_items(SihParams(), McParams())}
    assert len(items) == len(P.PARAM_NAMES)
    assert items["MPC_XY_VEL_MAX"] == (12.0, False)
    assert items["MPC_YAWRAUTO_MAX"] == (60.0, False)  # degrees per second, as PX4 stores it
    assert items["MPC_TILTMAX_AIR"] == (45.0, False)
    assert items["SIH_T_MAX"] == (5.0, False)
    assert all(np.isfinite(v) for v, _ in items.values())


def test_with_param_replaces_by_name_and_checks_bounds() -> None:
    sih, mc = with_param(SihParams(), McParams(), "MPC_ACC_HOR_MAX", 4.0)
    assert mc.MPC_ACC_HOR_MAX == 4.0 and sih == SihParams()
    sih, mc = with_param(sih, mc, "SIH_MASS", 1.5)
    assert sih.SIH_MASS == 1.5 and mc.MPC_ACC_HOR_MAX == 4.0
    with pytest.raises(SwerveError, match="MPC_XY_VEL_MAX"):
        with_param(sih, mc, "MPC_XY_VEL_MAX", -1.0)
    with pytest.raises(SwerveError, match="unknown parameter"):
        with_param(sih, mc, "MPC_NOPE", 1.0)
    with pytest.raises(SwerveError, match="finite"):
        with_param(sih, mc, "MC_ROLL_P", math.nan)


# -- every parameter changes how the vehicle flies -------------------------------------------

BASE_MC = McParams(MPC_THR_MAX=0.8)  # low enough that hard manoeuvres saturate the thrust


def manoeuvre(sih: SihParams, mc: McParams) -> np.ndarray:
    """A short flight through every setpoint mode; the concatenated states."""
    nan = math.nan
    v = Vehicle(sih, mc)
    v.arm()
    legs = [
        (None, 0.2),  # armed on the ground: idle
        (hold((0.0, 0.0, -3.0), 0.0), 1.0),  # takeoff (go-to)
        (hold((6.0, 1.0, -4.0), 2.5), 1.0),  # go-to with a yaw step
        (Setpoint(velocity=(9.0, 3.0, 1.2), yaw=-1.0), 1.0),  # velocity, descending
        (Setpoint(velocity=(-6.0, 0.0, -4.0), yaw_rate=2.0), 1.0),  # velocity, climbing
        (
            Setpoint(position=(8.0, 4.0, -5.0), velocity=(2.0, 3.0, 0.0), acceleration=(3, 0, 0)),
            0.6,
        ),  # trajectory sample, extrapolated
        (Setpoint(acceleration=(-2.0, 1.0, nan), position=(nan, nan, -5.0)), 0.6),
    ]
    out = []
    for sp, duration in legs:
        for _ in range(round(duration / 0.1)):
            v.step(sp, 0.1)
            s = v.state
            out.append((*s.position, *s.velocity, *s.attitude, *s.angular_velocity, *s.motors))
    return np.array(out)


def perturbed(name: str, value: float) -> float:
    if name == "SWV_EST_EKF2":  # a switch
        return 1.0
    if name.endswith("_INT_LIM"):  # the rate integrators stay small in a clean flight
        return 0.01 * value
    return 0.2 * value if value != 0.0 else 0.005


@pytest.fixture(scope="module")
def baseline() -> np.ndarray:
    return manoeuvre(SihParams(), BASE_MC)


@pytest.mark.parametrize("name", P.SIH_NAMES + P.MC_NAMES)
def test_every_parameter_changes_the_flight(name: str, baseline: np.ndarray) -> None:
    sih, mc = with_param(SihParams(), BASE_MC, name, perturbed(name, param_value(name)))
    changed = manoeuvre(sih, mc)
    assert not np.array_equal(changed, baseline), f"{name} has no effect"


def param_value(name: str) -> float:
    for p in (SihParams(), BASE_MC):
        if name in {f.name for f in dataclasses.fields(p)}:
            return float(getattr(p, name))
    raise KeyError(name)
