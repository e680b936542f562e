"""The precompiled hot-path codecs give exactly rosbags' bytes and messages."""

from __future__ import annotations

import dataclasses

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from bridge.ros2 import fastcdr
from bridge.ros2.types import build, decode, typestore

f32 = st.floats(width=32, allow_nan=True, allow_infinity=True)
u64 = st.integers(0, 2**64 - 1)
u8 = st.integers(0, 255)


def _vec(n: int):
    return st.lists(f32, min_size=n, max_size=n)


def _same(a, b) -> bool:
    for field in dataclasses.fields(a):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, np.ndarray):
            if x.dtype != y.dtype or x.tobytes() != y.tobytes():  # NaN bits too
                return False
        elif isinstance(x, float):
            if np.float32(x).tobytes() != np.float32(y).tobytes():
                return False
        elif field.name != "__msgtype__" and x != y:
            return False
    return True


def _check(name: str, message) -> None:
    theirs = bytes(typestore().serialize_cdr(message, name))
    ours = fastcdr.encode(message, name)
    assert ours == theirs
    fast = fastcdr.decode(type(message), theirs, name)
    assert fast is not None and _same(fast, typestore().deserialize_cdr(theirs, name))
    assert fastcdr.decode(type(message), theirs[:-1], name) is None  # rosbags says why
    assert fastcdr.decode(type(message), b"\x00\x00" + theirs[2:], name) is None  # big-endian


@settings(max_examples=200, deadline=None)
@given(u64, u64, u8, _vec(3), _vec(4), u8, _vec(3), _vec(3), _vec(9), u8,
       st.integers(-128, 127))  # fmt: skip
def test_vehicle_odometry(t, ts, pf, pos, q, vf, vel, rates, var, reset, quality) -> None:
    _check("px4_msgs/msg/VehicleOdometry", build(
        "px4_msgs/msg/VehicleOdometry", timestamp=t, timestamp_sample=ts, pose_frame=pf,
        position=pos, q=q, velocity_frame=vf, velocity=vel, angular_velocity=rates,
        position_variance=var[:3], orientation_variance=var[3:6], velocity_variance=var[6:],
        reset_counter=reset, quality=quality,
    ))  # fmt: skip


@settings(max_examples=200, deadline=None)
@given(u64, _vec(12), f32, f32)
def test_trajectory_setpoint(t, values, yaw, rate) -> None:
    _check("px4_msgs/msg/TrajectorySetpoint", build(
        "px4_msgs/msg/TrajectorySetpoint", timestamp=t, position=values[:3],
        velocity=values[3:6], acceleration=values[6:9], jerk=values[9:], yaw=yaw,
        yawspeed=rate,
    ))  # fmt: skip


@settings(max_examples=50, deadline=None)
@given(u64, st.lists(st.booleans(), min_size=7, max_size=7))
def test_offboard_control_mode(t, flags) -> None:
    names = ["position", "velocity", "acceleration", "attitude", "body_rate",
             "thrust_and_torque", "direct_actuator"]  # fmt: skip
    message = build(
        "px4_msgs/msg/OffboardControlMode", timestamp=t, **dict(zip(names, flags, strict=True))
    )
    _check("px4_msgs/msg/OffboardControlMode", message)


def test_decode_falls_back_to_rosbags_for_other_encodings() -> None:
    message = build("px4_msgs/msg/TrajectorySetpoint", timestamp=7, yaw=0.5)
    big_endian = bytes(typestore().serialize_cdr(message, "px4_msgs/msg/TrajectorySetpoint",
                                                 little_endian=False))  # fmt: skip
    assert big_endian[:2] == b"\x00\x00"
    back = decode(big_endian, "px4_msgs/msg/TrajectorySetpoint")
    assert back.timestamp == 7 and back.yaw == 0.5


f64 = st.floats(allow_nan=True, allow_infinity=True)


def _bits32(values) -> bytes:
    return np.asarray(values, np.float32).tobytes()


@settings(max_examples=300, deadline=None)
@given(u64, st.lists(f64, min_size=13, max_size=13), u8, st.sampled_from((1, 3)))
def test_odometry_packed_from_floats_is_the_messages_cdr(t, values, reset, frame) -> None:
    """Doubles packed straight are the bytes of the message built from them (NumPy's float32
    rounding), and what overflows float32 goes back to the message path (None)."""
    pos, q, vel, rates = values[:3], values[3:7], values[7:10], values[10:13]
    ours = fastcdr.pack_odometry(t, t, 1, pos, q, frame, vel, rates, reset, 0)
    with np.errstate(over="ignore"):
        nan3 = np.full(3, np.nan, np.float32)
        message = build(
            "px4_msgs/msg/VehicleOdometry", timestamp=t, timestamp_sample=t, pose_frame=1,
            position=np.array(pos, np.float32), q=np.array(q, np.float32), velocity_frame=frame,
            velocity=np.array(vel, np.float32), angular_velocity=np.array(rates, np.float32),
            position_variance=nan3, orientation_variance=nan3, velocity_variance=nan3,
            reset_counter=reset, quality=0,
        )  # fmt: skip
        overflows = not np.all(np.isfinite(np.float32(values)) | ~np.isfinite(values))
    theirs = bytes(typestore().serialize_cdr(message, "px4_msgs/msg/VehicleOdometry"))
    assert ours == (None if overflows else theirs)
    fast = fastcdr.unpack_odometry(theirs)
    slow = decode(theirs, "px4_msgs/msg/VehicleOdometry")
    assert fast is not None and fast.timestamp == slow.timestamp
    assert fast.velocity_frame == slow.velocity_frame
    for field in ("position", "q", "velocity", "angular_velocity"):
        assert _bits32(getattr(fast, field)) == getattr(slow, field).tobytes()
    assert fastcdr.unpack_odometry(theirs[:-1]) is None
    assert fastcdr.unpack_odometry(b"\x00\x00" + theirs[2:]) is None


@settings(max_examples=300, deadline=None)
@given(u64, st.lists(f64, min_size=11, max_size=11))
def test_setpoint_packed_from_floats_is_the_messages_cdr(t, values) -> None:
    pos, vel, acc, (yaw, rate) = values[:3], values[3:6], values[6:9], values[9:]
    ours = fastcdr.pack_setpoint(t, pos, vel, acc, yaw, rate)
    with np.errstate(over="ignore"):
        message = build(
            "px4_msgs/msg/TrajectorySetpoint", timestamp=t, position=np.array(pos, np.float32),
            velocity=np.array(vel, np.float32), acceleration=np.array(acc, np.float32),
            jerk=np.full(3, np.nan, np.float32), yaw=yaw, yawspeed=rate,
        )  # fmt: skip
        overflows = not np.all(np.isfinite(np.float32(values)) | ~np.isfinite(values))
    if overflows:
        assert ours is None
        return
    theirs = bytes(typestore().serialize_cdr(message, "px4_msgs/msg/TrajectorySetpoint"))
    assert ours == theirs
    fast = fastcdr.unpack_setpoint(theirs)
    slow = decode(theirs, "px4_msgs/msg/TrajectorySetpoint")
    assert fast is not None and fast.timestamp == slow.timestamp
    for field in ("position", "velocity", "acceleration", "jerk"):
        assert _bits32(getattr(fast, field)) == getattr(slow, field).tobytes()
    assert _bits32([fast.yaw, fast.yawspeed]) == _bits32([slow.yaw, slow.yawspeed])
    assert fastcdr.unpack_setpoint(theirs + b"\x00") is None


@given(u64, st.booleans(), st.booleans(), st.booleans())
def test_mode_packed_from_flags_is_the_messages_cdr(t, position, velocity, acceleration) -> None:
    message = build("px4_msgs/msg/OffboardControlMode", timestamp=t, position=position,
                    velocity=velocity, acceleration=acceleration)  # fmt: skip
    theirs = bytes(typestore().serialize_cdr(message, "px4_msgs/msg/OffboardControlMode"))
    assert fastcdr.pack_mode(t, position, velocity, acceleration) == theirs
