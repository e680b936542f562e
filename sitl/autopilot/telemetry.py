"""Telemetry messages as PX4 fills them, built from one snapshot of the autopilot.

`TelemetryFrame` is taken once per scheduler tick; every builder is a pure function of it, so
all messages of a tick describe the same instant (simulation time). Builders never raise
on a diverged state (NaN, inf, 1e39, a position off the Earth): integers come from `_int`,
and a value outside its field's wire type is fitted into it when the link packs it
(`sitl.endpoint.pack_frame`).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from sitl.autopilot.geo import Home
from sitl.autopilot.modes import FlightMode

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
GRAVITY = 9.80665
NAN = float("nan")

# SYS_STATUS sensor bits MAVSDK checks for health (gyro, accel, mag, baro, GPS, ...).
SENSORS_PRESENT = (
    mavlink.MAV_SYS_STATUS_SENSOR_3D_GYRO
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_ACCEL
    | mavlink.MAV_SYS_STATUS_SENSOR_3D_MAG
    | mavlink.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
    | mavlink.MAV_SYS_STATUS_SENSOR_GPS
    | mavlink.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | mavlink.MAV_SYS_STATUS_SENSOR_YAW_POSITION
    | mavlink.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL
    | mavlink.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | mavlink.MAV_SYS_STATUS_AHRS
    | mavlink.MAV_SYS_STATUS_SENSOR_BATTERY
)
PREARM_CHECK = mavlink.MAV_SYS_STATUS_PREARM_CHECK
# PX4 v1.16 as AUTOPILOT_VERSION reports it: major << 24 | minor << 16 | patch << 8 | type.
PX4_VERSION = (1 << 24) | (16 << 16) | (0 << 8) | 255
PX4_CAPABILITIES = 0xE8FF & ~0x20  # PX4's, minus MAVLink FTP (not implemented here)
UNIX_EPOCH_US = 1_767_225_600_000_000  # 2026-01-01: SYSTEM_TIME counts from here in sim time


@dataclass(frozen=True)
class Target:
    """The setpoint the controller is tracking, for POSITION_TARGET_LOCAL_NED."""

    position: Vec3
    velocity: Vec3
    acceleration: Vec3
    yaw: float
    yaw_rate: float


@dataclass(frozen=True)
class TelemetryFrame:
    time_us: int
    position: Vec3
    velocity: Vec3
    acceleration: Vec3
    quaternion: Quat  # w x y z, body FRD -> NED
    rates: Vec3  # body angular velocity
    armed: bool
    mode: FlightMode
    landed_state: int  # MAV_LANDED_STATE
    system_status: int  # MAV_STATE
    health_ok: bool  # pre-arm checks pass
    home: Home
    battery_cells: int
    throttle: float  # 0..1
    motors: tuple[float, float, float, float]  # outputs 0..1, PX4 quad-X order
    target: Target
    mission_seq: int
    mission_count: int

    @property
    def time_ms(self) -> int:
        return self.time_us // 1000

    @property
    def euler(self) -> Vec3:
        w, x, y, z = self.quaternion
        roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
        pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        return roll, pitch, yaw

    def to_body(self, v: Vec3) -> Vec3:
        """Rotate an NED vector into body FRD (by the conjugate attitude)."""
        w, x, y, z = self.quaternion
        vx, vy, vz = v
        # t = 2 * cross(-q_vec, v); v' = v + w * t + cross(-q_vec, t)
        qx, qy, qz = -x, -y, -z
        tx = 2.0 * (qy * vz - qz * vy)
        ty = 2.0 * (qz * vx - qx * vz)
        tz = 2.0 * (qx * vy - qy * vx)
        return (
            vx + w * tx + (qy * tz - qz * ty),
            vy + w * ty + (qz * tx - qx * tz),
            vz + w * tz + (qx * ty - qy * tx),
        )

    @property
    def battery_voltage(self) -> float:
        return 4.05 * self.battery_cells

    @property
    def global_position(self) -> tuple[float, float, float]:
        return self.home.to_global(*self.position)


def _int(v: float) -> int:
    """A rounded int of a state-derived value; NaN and infinities (a diverged state) read 0
    here; the link then fits the value into its field (`pack_frame`)."""
    return round(v) if math.isfinite(v) else 0


def _pressure_hpa(amsl: float) -> float:
    """ISA pressure: 0 above the model's 44 km ceiling (not a complex number), inf far
    below the ground (not an OverflowError)."""
    base = 1.0 - 2.25577e-5 * amsl
    if not base > 0.0:
        return 0.0
    try:
        return 1013.25 * math.pow(base, 5.25588)
    except OverflowError:
        return math.inf


def heartbeat(f: TelemetryFrame) -> Any:
    return mavlink.MAVLink_heartbeat_message(
        mavlink.MAV_TYPE_QUADROTOR,
        mavlink.MAV_AUTOPILOT_PX4,
        f.mode.base_mode(f.armed),
        f.mode.custom_mode,
        f.system_status,
        3,
    )


def sys_status(f: TelemetryFrame) -> Any:
    health = SENSORS_PRESENT | (PREARM_CHECK if f.health_ok else 0)
    present = SENSORS_PRESENT | PREARM_CHECK
    return mavlink.MAVLink_sys_status_message(
        present, present, health, 250, _int(f.battery_voltage * 1000), 120, 100, 0, 0, 0, 0, 0, 0
    )


def extended_sys_state(f: TelemetryFrame) -> Any:
    return mavlink.MAVLink_extended_sys_state_message(
        mavlink.MAV_VTOL_STATE_UNDEFINED, f.landed_state
    )


def attitude(f: TelemetryFrame) -> Any:
    roll, pitch, yaw = f.euler
    return mavlink.MAVLink_attitude_message(f.time_ms, roll, pitch, yaw, *f.rates)


def attitude_quaternion(f: TelemetryFrame) -> Any:
    return mavlink.MAVLink_attitude_quaternion_message(
        f.time_ms, *f.quaternion, *f.rates, [0.0, 0.0, 0.0, 0.0]
    )


def local_position_ned(f: TelemetryFrame) -> Any:
    return mavlink.MAVLink_local_position_ned_message(f.time_ms, *f.position, *f.velocity)


def odometry(f: TelemetryFrame) -> Any:
    cov = [NAN] + [0.0] * 20
    return mavlink.MAVLink_odometry_message(
        f.time_us,
        mavlink.MAV_FRAME_LOCAL_NED,
        mavlink.MAV_FRAME_BODY_FRD,
        *f.position,
        list(f.quaternion),
        *f.to_body(f.velocity),
        *f.rates,
        cov,
        cov,
        0,
        mavlink.MAV_ESTIMATOR_TYPE_VIO,
        100,
    )


def global_position_int(f: TelemetryFrame) -> Any:
    lat, lon, alt = f.global_position
    vn, ve, vd = f.velocity
    hdg = _int(math.degrees(f.euler[2]) % 360.0 * 100) % 36000
    return mavlink.MAVLink_global_position_int_message(
        f.time_ms,
        _int(lat * 1e7),
        _int(lon * 1e7),
        _int(alt * 1000),
        _int(-f.position[2] * 1000),
        _clamp16(vn * 100),
        _clamp16(ve * 100),
        _clamp16(vd * 100),
        hdg,
    )


def gps_raw_int(f: TelemetryFrame) -> Any:
    lat, lon, alt = f.global_position
    vn, ve, _ = f.velocity
    speed = math.hypot(vn, ve)
    cog = _int(math.degrees(math.atan2(ve, vn)) % 360.0 * 100) % 36000 if speed > 0.1 else 0
    return mavlink.MAVLink_gps_raw_int_message(
        f.time_us,
        mavlink.GPS_FIX_TYPE_3D_FIX,
        _int(lat * 1e7),
        _int(lon * 1e7),
        _int(alt * 1000),
        70,
        100,
        _int(speed * 100),
        cog,
        12,
        _int(alt * 1000),
        500,
        800,
        200,
        500,
        0,
    )


def altitude(f: TelemetryFrame) -> Any:
    _, _, amsl = f.global_position
    local = -f.position[2]
    return mavlink.MAVLink_altitude_message(f.time_us, amsl, amsl, local, local, NAN, NAN)


def vfr_hud(f: TelemetryFrame) -> Any:
    vn, ve, vd = f.velocity
    speed = math.hypot(vn, ve)
    heading = _int(math.degrees(f.euler[2])) % 360
    _, _, amsl = f.global_position
    return mavlink.MAVLink_vfr_hud_message(speed, speed, heading, _int(100 * f.throttle), amsl, -vd)


def battery_status(f: TelemetryFrame) -> Any:
    n = max(0, min(f.battery_cells, 10))
    cells = [4050] * n + [65535] * (10 - n)
    return mavlink.MAVLink_battery_status_message(
        0,
        mavlink.MAV_BATTERY_FUNCTION_ALL,
        mavlink.MAV_BATTERY_TYPE_LIPO,
        2500,
        cells,
        120,
        -1,
        -1,
        100,
    )


def home_position(f: TelemetryFrame) -> Any:
    h = f.home
    return mavlink.MAVLink_home_position_message(
        _int(h.lat * 1e7),
        _int(h.lon * 1e7),
        _int(h.alt * 1000),
        0.0,
        0.0,
        0.0,
        [1.0, 0.0, 0.0, 0.0],
        0.0,
        0.0,
        0.0,
        f.time_us,
    )


def system_time(f: TelemetryFrame) -> Any:
    return mavlink.MAVLink_system_time_message(UNIX_EPOCH_US + f.time_us, f.time_ms)


def highres_imu(f: TelemetryFrame) -> Any:
    ax, ay, az = f.acceleration
    acc = f.to_body((ax, ay, az - GRAVITY))
    mag = f.to_body((0.21, 0.0, 0.43))
    _, _, amsl = f.global_position
    pressure = _pressure_hpa(amsl)
    return mavlink.MAVLink_highres_imu_message(
        f.time_us, *acc, *f.rates, *mag, pressure, 0.0, amsl, 25.0, 0x1FFF, 0
    )


def position_target_local_ned(f: TelemetryFrame) -> Any:
    t = f.target
    return mavlink.MAVLink_position_target_local_ned_message(
        f.time_ms,
        mavlink.MAV_FRAME_LOCAL_NED,
        0,
        *t.position,
        *t.velocity,
        *t.acceleration,
        t.yaw,
        t.yaw_rate,
    )


def estimator_status(f: TelemetryFrame) -> Any:
    flags = 0x3FF if f.health_ok else 0
    return mavlink.MAVLink_estimator_status_message(
        f.time_us, flags, 0.1, 0.1, 0.1, 0.1, 0.1, 0.0, 0.5, 0.5
    )


def mission_current(f: TelemetryFrame) -> Any:
    return mavlink.MAVLink_mission_current_message(f.mission_seq, f.mission_count, 0, 0)


def scaled_pressure(f: TelemetryFrame) -> Any:
    _, _, amsl = f.global_position
    pressure = _pressure_hpa(amsl)
    return mavlink.MAVLink_scaled_pressure_message(f.time_ms, pressure, 0.0, 2500)


def autopilot_version(f: TelemetryFrame, system_id: int) -> Any:
    return mavlink.MAVLink_autopilot_version_message(
        PX4_CAPABILITIES,
        PX4_VERSION,
        PX4_VERSION,
        0,
        0,
        b"swerve\x00\x00",
        b"\x00" * 8,
        b"\x00" * 8,
        0,
        0,
        0x5357455256450000 | system_id,
    )


def servo_output_raw(f: TelemetryFrame) -> Any:
    # PWM as PX4's SIH mixer reports it: 1000 us disarmed, 1000-2000 us with the output.
    pwm = [_int(1000 + 1000 * m) if f.armed else 1000 for m in f.motors]
    return mavlink.MAVLink_servo_output_raw_message(f.time_us & 0xFFFFFFFF, 0, *pwm, *([0] * 12))


def _clamp16(v: float) -> int:
    return max(-32768, min(32767, _int(v)))


BUILDERS: dict[str, Callable[[TelemetryFrame], Any]] = {
    "HEARTBEAT": heartbeat,
    "SYS_STATUS": sys_status,
    "EXTENDED_SYS_STATE": extended_sys_state,
    "ATTITUDE": attitude,
    "ATTITUDE_QUATERNION": attitude_quaternion,
    "LOCAL_POSITION_NED": local_position_ned,
    "ODOMETRY": odometry,
    "GLOBAL_POSITION_INT": global_position_int,
    "GPS_RAW_INT": gps_raw_int,
    "ALTITUDE": altitude,
    "VFR_HUD": vfr_hud,
    "BATTERY_STATUS": battery_status,
    "HOME_POSITION": home_position,
    "SYSTEM_TIME": system_time,
    "HIGHRES_IMU": highres_imu,
    "POSITION_TARGET_LOCAL_NED": position_target_local_ned,
    "ESTIMATOR_STATUS": estimator_status,
    "MISSION_CURRENT": mission_current,
    "SCALED_PRESSURE": scaled_pressure,
    "SERVO_OUTPUT_RAW": servo_output_raw,
}
MESSAGE_IDS: dict[str, int] = {
    name: getattr(mavlink, f"MAVLINK_MSG_ID_{name}") for name in BUILDERS
}
NAMES_BY_ID: dict[int, str] = {v: k for k, v in MESSAGE_IDS.items()}
