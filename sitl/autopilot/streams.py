"""Message streams per link at PX4's rates, with SET_MESSAGE_INTERVAL.

Each stream keeps an accumulating deadline (next += interval), so a coarse scheduler tick
never loses rate the way ``now - last >= period`` does; a stream that fell more than one
interval behind skips ahead instead of bursting.

A link streams at most MAX_LINK_RATE messages per second: when SET_MESSAGE_INTERVAL asks for
more, every stream but HEARTBEAT is slowed by the same factor, as PX4 scales its streams to
the link's data rate, so a client cannot make the SITL spend its time on telemetry.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from sitl.autopilot.telemetry import BUILDERS, MESSAGE_IDS

# PX4's onboard (API) link, Hz (observed on PX4 SITL, see PX4-ON-THE-WIRE.md).
API_RATES: dict[str, float] = {
    "HEARTBEAT": 1.0,
    "ATTITUDE": 100.0,
    "ATTITUDE_QUATERNION": 50.0,
    "HIGHRES_IMU": 50.0,
    "GLOBAL_POSITION_INT": 50.0,
    "LOCAL_POSITION_NED": 30.0,
    "ODOMETRY": 30.0,
    "ALTITUDE": 10.0,
    "POSITION_TARGET_LOCAL_NED": 10.0,
    "VFR_HUD": 10.0,
    "SERVO_OUTPUT_RAW": 10.0,
    "GPS_RAW_INT": 8.0,
    "EXTENDED_SYS_STATE": 5.0,
    "SYS_STATUS": 5.0,
    "ESTIMATOR_STATUS": 1.0,
    "MISSION_CURRENT": 1.0,
    "SCALED_PRESSURE": 1.0,
    "SYSTEM_TIME": 1.0,
    "BATTERY_STATUS": 0.5,
    "HOME_POSITION": 0.5,
}
# PX4's "normal" mode, used on the GCS link.
GCS_RATES: dict[str, float] = {
    "HEARTBEAT": 1.0,
    "ATTITUDE": 15.0,
    "GLOBAL_POSITION_INT": 5.0,
    "VFR_HUD": 4.0,
    "LOCAL_POSITION_NED": 1.0,
    "GPS_RAW_INT": 1.0,
    "SYS_STATUS": 1.0,
    "EXTENDED_SYS_STATE": 1.0,
    "ALTITUDE": 1.0,
    "POSITION_TARGET_LOCAL_NED": 1.0,
    "SYSTEM_TIME": 1.0,
    "MISSION_CURRENT": 1.0,
    "BATTERY_STATUS": 0.5,
    "HOME_POSITION": 0.5,
    "ESTIMATOR_STATUS": 0.5,
}


MAX_LINK_RATE = 2000.0  # stream messages per second and link (PX4's API link: ~370)


@dataclass
class _Stream:
    name: str
    default_interval_us: int
    interval_us: int  # <= 0: off; as the client asked
    next_us: int
    effective_us: int = 0  # as streamed: interval_us slowed to the link's budget


class StreamSchedule:
    """The streams of one link and when each is next due (simulation microseconds)."""

    def __init__(self, rates: dict[str, float], start_us: int = 0) -> None:
        self._streams: dict[str, _Stream] = {}
        self._next: int | None = start_us
        for name in BUILDERS:
            rate = rates.get(name, 0.0)
            interval = round(1e6 / rate) if rate > 0 else 0
            self._streams[name] = _Stream(name, interval, interval, start_us, interval)

    def interval_us(self, name: str) -> int:
        return self._streams[name].interval_us

    def switched_off(self, name: str) -> bool:
        """True for a stream this link streams by default that a client turned off."""
        stream = self._streams[name]
        return stream.interval_us <= 0 < stream.default_interval_us

    def forced(self, names: Sequence[str]) -> tuple[str, ...]:
        """Of `names` (sent whether due or not), those the client has not switched off; all
        of them if it switched off every one."""
        return tuple(n for n in names if not self.switched_off(n)) or tuple(names)

    def set_interval(self, msg_id: int, interval_us: float, now_us: int) -> bool:
        """SET_MESSAGE_INTERVAL semantics: -1 off, 0 default, else microseconds.

        False for a message this autopilot cannot stream, and for HEARTBEAT (as PX4).
        """
        name = next((n for n, i in MESSAGE_IDS.items() if i == msg_id), None)
        if name is None or name == "HEARTBEAT" or not -(2**31) <= interval_us < 2**31:
            return False  # NaN too: it compares False
        stream = self._streams[name]
        if interval_us < 0:
            stream.interval_us = 0
        elif interval_us == 0:
            stream.interval_us = stream.default_interval_us
        else:
            stream.interval_us = max(int(interval_us), 1000)  # 1 kHz at most
        stream.next_us = now_us
        self._apply_budget()
        self._next = self._earliest()
        return True

    def _apply_budget(self) -> None:
        on = [s for s in self._streams.values() if s.interval_us > 0 and s.name != "HEARTBEAT"]
        scale = max(1.0, sum(1e6 / s.interval_us for s in on) / MAX_LINK_RATE)
        for stream in self._streams.values():
            slow = stream.name != "HEARTBEAT" and stream.interval_us > 0
            stream.effective_us = round(stream.interval_us * scale) if slow else stream.interval_us

    def due(self, now_us: int) -> list[str]:
        """Names of the streams due at `now_us`, advancing their deadlines."""
        out: list[str] = []
        if self._next is None or self._next > now_us:
            return out
        for stream in self._streams.values():
            interval = stream.effective_us
            if interval > 0 and stream.next_us <= now_us:
                out.append(stream.name)
                stream.next_us += interval
                if stream.next_us <= now_us:  # fell behind by more than a period
                    stream.next_us = now_us + interval
        self._next = self._earliest()
        return out

    def next_due_us(self) -> int | None:
        return self._next

    def _earliest(self) -> int | None:
        times = [s.next_us for s in self._streams.values() if s.effective_us > 0]
        return min(times) if times else None

    def reset(self, now_us: int) -> None:
        for stream in self._streams.values():
            stream.next_us = now_us
        self._next = self._earliest()
