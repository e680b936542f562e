"""The vehicle link: what the autonomy node needs from an autopilot, whatever the transport.

Everything is in the autopilot's local NED frame and on the autopilot's clock
(`time` = time since boot in seconds, from MAVLink `time_boot_ms` or a PX4 `timestamp`). On
`swerve sitl` that clock is simulation time, which is what makes lockstep work: a setpoint
stamped with the telemetry time `t` tells a lockstepped simulator "the answer for `t` is in".
Against a real autopilot the same stamps are just ignored.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable
from dataclasses import dataclass, field

Vec3 = tuple[float, float, float]
NAN3: Vec3 = (math.nan, math.nan, math.nan)

# PX4 custom modes (main << 16 | sub << 24) by the names PX4's commander prints.
PX4_MODES: dict[str, tuple[int, int]] = {
    "MANUAL": (1, 0),
    "ALTCTL": (2, 0),
    "POSCTL": (3, 0),
    "AUTO.READY": (4, 1),
    "AUTO.TAKEOFF": (4, 2),
    "AUTO.LOITER": (4, 3),
    "AUTO.MISSION": (4, 4),
    "AUTO.RTL": (4, 5),
    "AUTO.LAND": (4, 6),
    "ACRO": (5, 0),
    "OFFBOARD": (6, 0),
    "STABILIZED": (7, 0),
}
HOLD = "AUTO.LOITER"


def px4_mode_name(custom_mode: int) -> str:
    """The PX4 mode name for a HEARTBEAT custom_mode (unknown modes get a hex name)."""
    main, sub = (custom_mode >> 16) & 0xFF, (custom_mode >> 24) & 0xFF
    for name, (m, s) in PX4_MODES.items():
        if m == main and (s == sub or (m != 4 and s == 0)):
            return name
    return f"MODE_0x{custom_mode:08X}"


class LinkError(RuntimeError):
    """The autopilot refused or did not answer something the flight needs."""


@dataclass(frozen=True)
class AutopilotInfo:
    """Who answered the heartbeat; the node refuses anything but a PX4 multicopter."""

    system_id: int
    component_id: int
    vehicle_type: int
    autopilot: int
    is_px4: bool
    is_multicopter: bool


@dataclass(frozen=True)
class VehicleState:
    """The autopilot's estimate at `time` (s on the autopilot clock), local NED."""

    time: float
    position: Vec3
    velocity: Vec3
    yaw: float
    yaw_rate: float = 0.0

    @property
    def time_ms(self) -> int:
        return round(self.time * 1000.0)


@dataclass(frozen=True)
class VehicleStatus:
    """Mode, arming and health, as the latest HEARTBEAT / SYS_STATUS / EXTENDED_SYS_STATE say."""

    mode: str = "UNKNOWN"
    armed: bool = False
    in_air: bool = False
    landed: bool = True
    local_position_ok: bool = False
    armable: bool = False


@dataclass(frozen=True)
class Limits:
    """Vehicle limits read from the autopilot's parameters; the node never commands beyond."""

    max_speed: float = 12.0  # MPC_XY_VEL_MAX, m/s
    max_accel: float = 5.0  # MPC_ACC_HOR_MAX, m/s^2
    max_yaw_rate: float = math.radians(60.0)  # MPC_YAWRAUTO_MAX (deg/s on the wire), rad/s
    max_up: float = 3.0  # MPC_Z_VEL_MAX_UP, m/s
    max_down: float = 1.5  # MPC_Z_VEL_MAX_DN, m/s
    takeoff_altitude: float = 2.5  # MIS_TAKEOFF_ALT, m
    offboard_loss_timeout: float = 1.0  # COM_OF_LOSS_T, s


# Parameter names read for `Limits`, with the field each one fills and its wire unit scale.
LIMIT_PARAMS: dict[str, tuple[str, float]] = {
    "MPC_XY_VEL_MAX": ("max_speed", 1.0),
    "MPC_ACC_HOR_MAX": ("max_accel", 1.0),
    "MPC_YAWRAUTO_MAX": ("max_yaw_rate", math.pi / 180.0),
    "MPC_Z_VEL_MAX_UP": ("max_up", 1.0),
    "MPC_Z_VEL_MAX_DN": ("max_down", 1.0),
    "MIS_TAKEOFF_ALT": ("takeoff_altitude", 1.0),
    "COM_OF_LOSS_T": ("offboard_loss_timeout", 1.0),
}


@dataclass(frozen=True)
class Setpoint:
    """One offboard setpoint: position + velocity + acceleration + yaw + yaw rate (NaN = free).

    `stamp_ms` is the autopilot time it answers (the telemetry's time_boot_ms).
    """

    stamp_ms: int
    position: Vec3 = NAN3
    velocity: Vec3 = NAN3
    acceleration: Vec3 = NAN3
    yaw: float = math.nan
    yaw_rate: float = math.nan


@dataclass
class LinkCounters:
    """What went over the link, for the node's summary and the benchmarks."""

    setpoints_sent: int = 0
    commands_sent: int = 0
    telemetry_received: int = 0
    status_texts: list[str] = field(default_factory=list)


class VehicleLink(ABC):
    """PX4 offboard control over some transport (MAVLink, or Zenoh through the bridge)."""

    counters: LinkCounters

    @abstractmethod
    def connect(self, timeout: float) -> AutopilotInfo:
        """Wait for the autopilot's heartbeat."""

    @abstractmethod
    def poll(self, timeout: float) -> bool:
        """Take in what has arrived, waiting up to `timeout` s; True if new telemetry came."""

    @abstractmethod
    def state(self) -> VehicleState | None:
        """The latest estimate, or None before the first one."""

    @abstractmethod
    def status(self) -> VehicleStatus:
        """The latest mode, arming and health."""

    @abstractmethod
    def read_limits(self, timeout: float) -> Limits:
        """The vehicle limits from the autopilot's parameters."""

    @abstractmethod
    def send_setpoint(self, setpoint: Setpoint) -> None:
        """Stream one setpoint (fire and forget)."""

    @abstractmethod
    def command(self, command: int, params: tuple[float, ...], timeout: float) -> int:
        """Send a MAV_CMD and return the MAV_RESULT of its ACK; LinkError without one."""

    @abstractmethod
    def fileno(self) -> int:
        """A descriptor that turns readable when something arrives (for `select`)."""

    @abstractmethod
    def close(self) -> None:
        """Release the transport."""

    def wake_when(self, ready: Callable[[VehicleState], bool] | None) -> None:
        """Let telemetry turn `fileno` readable only when `ready(state)` holds (None: always),
        where the transport decodes off the caller's thread; a hint that saves the waiter
        wake-ups for samples it would not act on, never a condition it relies on."""
        return None

    def telemetry_age(self) -> float | None:
        """Wall seconds since the newest instant's telemetry came in (None: unknown): how long
        the autopilot's clock has stood still, as far as this link has seen."""
        return None

    def request_streams(self, rates: dict[int, float]) -> None:
        """Ask for these message rates (Hz, 0 = off) on our link, where the transport can."""
        return None

    def set_message_hook(self, hook: Callable[[bytes, bool], None] | None) -> None:
        """Called with each raw message (bytes, outgoing?) for the flight log; optional."""
        return None

    # Commands every transport spells the same way (MAV_CMD ids, PX4 semantics).
    def arm(self, timeout: float = 3.0) -> int:
        return self.command(400, (1.0,), timeout)

    def takeoff(self, altitude: float, timeout: float = 3.0) -> int:
        nan = math.nan
        return self.command(22, (nan, nan, nan, nan, nan, nan, altitude), timeout)

    def land(self, timeout: float = 3.0) -> int:
        nan = math.nan
        return self.command(21, (nan, nan, nan, nan, nan, nan, nan), timeout)

    def set_mode(self, mode: str, timeout: float = 3.0) -> int:
        main, sub = PX4_MODES[mode]
        base = 1 | (128 if self.status().armed else 0)
        return self.command(176, (float(base), float(main), float(sub)), timeout)
