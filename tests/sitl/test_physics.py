"""The SIH airframe on its own: fixed motor commands in, rigid-body motion out."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from sitl.params import GRAVITY, SihParams
from sitl.physics import (
    ACC,
    GROUNDED,
    MOTOR,
    POS,
    QUAT,
    RATE,
    VEL,
    airframe_array,
    fly_open_loop,
    initial_state,
)

SIH = SihParams()
HOVER_U = SIH.SIH_MASS * GRAVITY / (4 * SIH.SIH_T_MAX)


def airborne(z: float = -10.0, yaw: float = 0.0, u: float = 0.0) -> np.ndarray:
    x = initial_state((0.0, 0.0, z), yaw)
    x[MOTOR : MOTOR + 4] = u
    return x


def test_free_fall_follows_gravity_and_linear_drag() -> None:
    x = fly_open_loop(airborne(-100.0), (0.0, 0.0, 0.0, 0.0), SIH, 1.0)
    tau = SIH.SIH_MASS / SIH.SIH_KDV  # v(t) = g tau (1 - exp(-t / tau))
    assert x[VEL + 2] == pytest.approx(GRAVITY * tau * (1 - math.exp(-1.0 / tau)), rel=0.01)
    assert x[ACC + 2] == pytest.approx(GRAVITY - SIH.SIH_KDV * x[VEL + 2], rel=0.01)
    assert abs(x[VEL]) < 1e-12 and abs(x[VEL + 1]) < 1e-12


def test_hover_thrust_balances_weight() -> None:
    x = fly_open_loop(airborne(u=HOVER_U), (HOVER_U,) * 4, SIH, 2.0)
    assert np.allclose(x[VEL : VEL + 3], 0.0, atol=1e-9)
    assert np.allclose(x[RATE : RATE + 3], 0.0, atol=1e-12)


def test_motor_lag_is_first_order_with_sih_t_tau() -> None:
    x = fly_open_loop(airborne(), (1.0,) * 4, SIH, SIH.SIH_T_TAU)
    assert x[MOTOR] == pytest.approx(1 - math.exp(-1.0), abs=0.02)
    slow = fly_open_loop(airborne(), (1.0,) * 4, dataclasses.replace(SIH, SIH_T_TAU=0.2), 0.05)
    assert slow[MOTOR] < x[MOTOR] - 0.3


@pytest.mark.parametrize(
    ("motors", "axis", "sign"),
    [
        ((0.45, 0.55, 0.55, 0.45), 0, 1.0),  # left rotors (1, 2) harder: roll right
        ((0.55, 0.45, 0.55, 0.45), 1, 1.0),  # front rotors (0, 2) harder: pitch up
        ((0.55, 0.55, 0.45, 0.45), 2, 1.0),  # CCW rotors (0, 1) harder: yaw right
    ],
)
def test_quad_x_torques_turn_the_body_about_the_right_axis(motors, axis, sign) -> None:
    x = fly_open_loop(airborne(u=0.5), motors, SIH, 0.2)
    rates = x[RATE : RATE + 3]
    assert sign * rates[axis] > 0.05
    others = [abs(rates[i]) for i in range(3) if i != axis]
    assert max(others) < 1e-9


def test_yaw_torque_scales_with_sih_q_max_and_izz() -> None:
    motors = (0.55, 0.55, 0.45, 0.45)
    base = fly_open_loop(airborne(u=0.5), motors, SIH, 0.1)[RATE + 2]
    stronger = dataclasses.replace(SIH, SIH_Q_MAX=0.2)
    assert fly_open_loop(airborne(u=0.5), motors, stronger, 0.1)[RATE + 2] > 1.5 * base
    heavier = dataclasses.replace(SIH, SIH_IZZ=0.06)
    assert fly_open_loop(airborne(u=0.5), motors, heavier, 0.1)[RATE + 2] < 0.7 * base


def test_products_of_inertia_couple_the_axes() -> None:
    coupled = dataclasses.replace(SIH, SIH_IXZ=0.01)
    x = fly_open_loop(airborne(u=0.5), (0.45, 0.55, 0.55, 0.45), coupled, 0.1)
    assert abs(x[RATE + 2]) > 1e-3  # a pure roll torque now also yaws


def test_tilted_thrust_accelerates_horizontally() -> None:
    x = airborne(u=0.6)
    tilt = math.radians(20.0)  # pitched nose down: thrust tips forward (north)
    x[QUAT], x[QUAT + 2] = math.cos(-tilt / 2), math.sin(-tilt / 2)
    out = fly_open_loop(x, (0.6,) * 4, SIH, 0.05)
    assert out[VEL] > 0.05
    assert abs(out[VEL + 1]) < 1e-9


def test_vehicle_rests_on_the_ground_below_hover_thrust() -> None:
    x = initial_state((1.0, 2.0, 0.0), 0.3)
    out = fly_open_loop(x, (0.9 * HOVER_U,) * 4, SIH, 2.0)
    assert out[GROUNDED] == 1.0
    assert tuple(out[POS : POS + 3]) == (1.0, 2.0, 0.0)
    assert np.all(out[VEL : VEL + 3] == 0.0)
    lift = fly_open_loop(x, (1.2 * HOVER_U,) * 4, SIH, 1.0)
    assert lift[GROUNDED] == 0.0 and lift[POS + 2] < -0.1


def test_falling_vehicle_stops_at_the_ground_level_keeping_heading() -> None:
    x = airborne(-2.0, yaw=1.0)
    x[RATE] = 1.0  # tumbling a little on the way down
    out = fly_open_loop(x, (0.0,) * 4, SIH, 2.0)
    assert out[POS + 2] == 0.0 and out[GROUNDED] == 1.0
    assert np.all(out[VEL : VEL + 3] == 0.0)
    w, qx, qy, qz = out[QUAT : QUAT + 4]
    assert qx == 0.0 and qy == 0.0
    assert math.atan2(2 * w * qz, 1 - 2 * qz * qz) == pytest.approx(1.0, abs=0.1)


def test_attitude_stays_a_unit_quaternion() -> None:
    x = airborne(u=0.5)
    x[RATE : RATE + 3] = (3.0, -2.0, 1.0)
    out = fly_open_loop(x, (0.5,) * 4, SIH, 1.0)
    assert np.linalg.norm(out[QUAT : QUAT + 4]) == pytest.approx(1.0, abs=1e-12)


def test_airframe_array_holds_the_inverse_inertia() -> None:
    p = dataclasses.replace(SIH, SIH_IXY=0.002, SIH_IYZ=-0.001)
    a = airframe_array(p)
    inertia, inverse = a[8:17].reshape(3, 3), a[17:26].reshape(3, 3)
    assert np.allclose(inertia @ inverse, np.eye(3))
