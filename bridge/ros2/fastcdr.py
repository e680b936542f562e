"""Precompiled CDR codecs for the fixed-layout messages of every lockstep step.

rosbags' generic codec takes 12-18 us per VehicleOdometry or TrajectorySetpoint; these are
one `struct` call each, and give exactly rosbags' bytes and messages (the tests compare them
on random values, NaN included). Little-endian XCDR1 only, exact size only: anything else
goes to rosbags, which decodes it or says why not.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

HEADER = b"\x00\x01\x00\x00"  # CDR_LE, options 0
F32 = np.float32

# Layouts after the 4-byte header (alignment counts from there, as in CDR).
_ODOMETRY = struct.Struct("<4sQQB3x3f4fB3x3f3f3f3f3fBb")
_SETPOINT = struct.Struct("<4sQ3f3f3f3fff")
_MODE = struct.Struct("<4sQ7?")


def _l(values: Any) -> list:
    """A float array's values as Python floats (unpacking NumPy scalars one by one is slow)."""
    return values.tolist() if isinstance(values, np.ndarray) else list(values)


def _odometry_encode(m: Any) -> bytes:
    return _ODOMETRY.pack(
        HEADER, m.timestamp, m.timestamp_sample, m.pose_frame, *_l(m.position), *_l(m.q),
        m.velocity_frame, *_l(m.velocity), *_l(m.angular_velocity), *_l(m.position_variance),
        *_l(m.orientation_variance), *_l(m.velocity_variance), m.reset_counter, m.quality,
    )  # fmt: skip


def _odometry_decode(cls: Any, raw: bytes) -> Any:
    v = _ODOMETRY.unpack(raw)
    a = np.array(v[4:11] + v[12:27], F32)
    return cls(v[1], v[2], v[3], a[0:3], a[3:7], v[11], a[7:10], a[10:13], a[13:16],
               a[16:19], a[19:22], v[27], v[28])  # fmt: skip


def _setpoint_encode(m: Any) -> bytes:
    return _SETPOINT.pack(
        HEADER, m.timestamp, *_l(m.position), *_l(m.velocity), *_l(m.acceleration),
        *_l(m.jerk), m.yaw, m.yawspeed,
    )  # fmt: skip


def _setpoint_decode(cls: Any, raw: bytes) -> Any:
    v = _SETPOINT.unpack(raw)
    a = np.array(v[2:14], F32)
    return cls(v[1], a[0:3], a[3:6], a[6:9], a[9:12], v[14], v[15])


def _mode_encode(m: Any) -> bytes:
    return _MODE.pack(
        HEADER, m.timestamp, m.position, m.velocity, m.acceleration, m.attitude, m.body_rate,
        m.thrust_and_torque, m.direct_actuator,
    )  # fmt: skip


def _mode_decode(cls: Any, raw: bytes) -> Any:
    return cls(*_MODE.unpack(raw)[1:])


Codec = tuple[struct.Struct, Callable[[Any], bytes], Callable[[Any, bytes], Any]]
CODECS: dict[str, Codec] = {
    "px4_msgs/msg/VehicleOdometry": (_ODOMETRY, _odometry_encode, _odometry_decode),
    "px4_msgs/msg/TrajectorySetpoint": (_SETPOINT, _setpoint_encode, _setpoint_decode),
    "px4_msgs/msg/OffboardControlMode": (_MODE, _mode_encode, _mode_decode),
}


def encode(message: Any, name: str) -> bytes | None:
    """The CDR bytes, or None for a type without a precompiled codec."""
    codec = CODECS.get(name)
    return None if codec is None else codec[1](message)


def decode(cls: Any, payload: bytes, name: str) -> Any | None:
    """The message, or None: no codec for the type, another encoding or another size."""
    codec = CODECS.get(name)
    if codec is None or len(payload) != codec[0].size or payload[:4] != HEADER:
        return None
    return codec[2](cls, payload)


# -- straight from Python floats: no message object, no NumPy arrays -------------------------
# The hot paths (the SITL's odometry, the autonomy's setpoints) hold plain floats; packing
# them with struct's `f` rounds each to float32 as NumPy does (the same C cast), so the bytes
# are those of the message path. struct refuses what overflows float32 (NumPy makes it inf):
# then these return None and the caller takes the message path.
NAN = float("nan")
_NAN9 = (NAN,) * 9


def pack_odometry(
    timestamp: int,
    timestamp_sample: int,
    pose_frame: int,
    position: tuple[float, ...],
    q: tuple[float, ...],
    velocity_frame: int,
    velocity: tuple[float, ...],
    angular_velocity: tuple[float, ...],
    reset_counter: int,
    quality: int,
) -> bytes | None:
    """A VehicleOdometry's CDR with NaN variances (as PX4 sends them unknown), or None."""
    try:
        return _ODOMETRY.pack(
            HEADER, timestamp, timestamp_sample, pose_frame, *position, *q, velocity_frame,
            *velocity, *angular_velocity, *_NAN9, reset_counter, quality,
        )  # fmt: skip
    except OverflowError:
        return None


def pack_setpoint(
    timestamp: int,
    position: tuple[float, ...],
    velocity: tuple[float, ...],
    acceleration: tuple[float, ...],
    yaw: float,
    yawspeed: float,
) -> bytes | None:
    """A TrajectorySetpoint's CDR with NaN jerk (not controlled), or None."""
    try:
        return _SETPOINT.pack(
            HEADER, timestamp, *position, *velocity, *acceleration, NAN, NAN, NAN, yaw, yawspeed
        )
    except OverflowError:
        return None


def pack_mode(timestamp: int, position: bool, velocity: bool, acceleration: bool) -> bytes:
    """An OffboardControlMode's CDR selecting position, velocity and/or acceleration."""
    return _MODE.pack(HEADER, timestamp, position, velocity, acceleration, False, False, False,
                      False)  # fmt: skip


@dataclass(frozen=True, slots=True)
class Odometry:
    """What a VehicleOdometry's reader uses, as Python floats (each exactly its float32)."""

    timestamp: int
    position: tuple[float, float, float]
    q: tuple[float, float, float, float]
    velocity_frame: int
    velocity: tuple[float, float, float]
    angular_velocity: tuple[float, float, float]


@dataclass(frozen=True, slots=True)
class TrajectorySetpoint:
    """A TrajectorySetpoint as Python floats (each exactly its float32)."""

    timestamp: int
    position: tuple[float, float, float]
    velocity: tuple[float, float, float]
    acceleration: tuple[float, float, float]
    jerk: tuple[float, float, float]
    yaw: float
    yawspeed: float


def unpack_odometry(payload: bytes) -> Odometry | None:
    """The odometry of a little-endian payload of the exact size, else None."""
    if len(payload) != _ODOMETRY.size or payload[:4] != HEADER:
        return None
    v = _ODOMETRY.unpack(payload)
    return Odometry(v[1], v[4:7], v[7:11], v[11], v[12:15], v[15:18])


def unpack_setpoint(payload: bytes) -> TrajectorySetpoint | None:
    """The setpoint of a little-endian payload of the exact size, else None."""
    if len(payload) != _SETPOINT.size or payload[:4] != HEADER:
        return None
    v = _SETPOINT.unpack(payload)
    return TrajectorySetpoint(v[1], v[2:5], v[5:8], v[8:11], v[11:14], v[14], v[15])
