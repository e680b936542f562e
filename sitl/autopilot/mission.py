"""The MAVLink mission protocol (upload, download, clear, set current), as PX4 answers it.

Transfers are driven by the client (MAVSDK, QGroundControl, MAVProxy): the autopilot asks for
each item with MISSION_REQUEST_INT, answers duplicates again, and finishes with MISSION_ACK.
Items are kept per mission type (mission, fence, rally); AUTO.MISSION flies the mission.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

MISSION_TYPES = (
    mavlink.MAV_MISSION_TYPE_MISSION,
    mavlink.MAV_MISSION_TYPE_FENCE,
    mavlink.MAV_MISSION_TYPE_RALLY,
)
MAX_ITEMS = 1000


@dataclass(frozen=True)
class MissionItem:
    seq: int
    frame: int
    command: int
    current: int
    autocontinue: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int  # latitude * 1e7 (or local x * 1e4 in local frames)
    y: int
    z: float
    mission_type: int = 0

    @classmethod
    def from_message(cls, msg: Any) -> MissionItem:
        x, y = msg.x, msg.y
        if msg.get_type() == "MISSION_ITEM":  # legacy float coordinates
            x, y = round(x * 1e7), round(y * 1e7)
        return cls(
            msg.seq,
            msg.frame,
            msg.command,
            msg.current,
            msg.autocontinue,
            msg.param1,
            msg.param2,
            msg.param3,
            msg.param4,
            int(x),
            int(y),
            msg.z,
            getattr(msg, "mission_type", 0),
        )

    def to_message(self, target: tuple[int, int]) -> Any:
        return mavlink.MAVLink_mission_item_int_message(
            target[0],
            target[1],
            self.seq,
            self.frame,
            self.command,
            self.current,
            self.autocontinue,
            self.param1,
            self.param2,
            self.param3,
            self.param4,
            self.x,
            self.y,
            self.z,
            self.mission_type,
        )


@dataclass
class _Upload:
    mission_type: int
    count: int
    items: list[MissionItem]
    peer: tuple[int, int]


class MissionStore:
    """Stored missions and the state of the current upload."""

    def __init__(self) -> None:
        self._items: dict[int, tuple[MissionItem, ...]] = {t: () for t in MISSION_TYPES}
        self._upload: _Upload | None = None
        self.current_seq = 0
        self.version = 0  # bumped on every change, so the flight logic can restart

    @property
    def mission(self) -> tuple[MissionItem, ...]:
        return self._items[mavlink.MAV_MISSION_TYPE_MISSION]

    def handle(self, msg: Any) -> list[Any]:
        kind = msg.get_type()
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        mtype = getattr(msg, "mission_type", 0)
        if kind == "MISSION_COUNT":
            return self._start_upload(msg.count, mtype, peer)
        if kind in ("MISSION_ITEM_INT", "MISSION_ITEM"):
            if kind == "MISSION_ITEM":  # legacy float degrees: they must fit MISSION_ITEM_INT
                for value, error in ((msg.x, _BAD_X), (msg.y, _BAD_Y)):
                    if not (math.isfinite(value) and abs(value * 1e7) <= _INT32_MAX):
                        return [_ack(peer, error, mtype)]
            return self._receive_item(MissionItem.from_message(msg), peer)
        if kind == "MISSION_REQUEST_LIST":
            if mtype not in self._items:
                return [_ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, mtype)]
            count = len(self._items[mtype])
            return [mavlink.MAVLink_mission_count_message(peer[0], peer[1], count, mtype)]
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            items = self._items.get(mtype, ())
            if not 0 <= msg.seq < len(items):
                return [_ack(peer, mavlink.MAV_MISSION_INVALID_SEQUENCE, mtype)]
            return [items[msg.seq].to_message(peer)]
        if kind == "MISSION_CLEAR_ALL":
            types = MISSION_TYPES if mtype == mavlink.MAV_MISSION_TYPE_ALL else (mtype,)
            if not all(t in self._items for t in types):
                return [_ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, mtype)]
            for t in types:
                self._set(t, ())
            return [_ack(peer, mavlink.MAV_MISSION_ACCEPTED, mtype)]
        if kind == "MISSION_SET_CURRENT":
            if 0 <= msg.seq < len(self.mission):
                self.current_seq = msg.seq
                self.version += 1
            return [self.current_message()]
        return []  # MISSION_ACK from a client ends a download: nothing to answer

    def current_message(self) -> Any:
        return mavlink.MAVLink_mission_current_message(self.current_seq, len(self.mission), 0, 0)

    def _start_upload(self, count: int, mtype: int, peer: tuple[int, int]) -> list[Any]:
        if mtype not in self._items:
            return [_ack(peer, mavlink.MAV_MISSION_UNSUPPORTED, mtype)]
        if count > MAX_ITEMS:
            return [_ack(peer, mavlink.MAV_MISSION_NO_SPACE, mtype)]
        if count == 0:
            self._set(mtype, ())
            self._upload = None
            return [_ack(peer, mavlink.MAV_MISSION_ACCEPTED, mtype)]
        self._upload = _Upload(mtype, count, [], peer)
        return [_request(peer, 0, mtype)]

    def _receive_item(self, item: MissionItem, peer: tuple[int, int]) -> list[Any]:
        up = self._upload
        if up is None or item.mission_type != up.mission_type:
            # PX4 answers a stray item of a finished upload with a final ACK again.
            return [_ack(peer, mavlink.MAV_MISSION_ACCEPTED, item.mission_type)]
        expected = len(up.items)
        if item.seq != expected:
            if item.seq < expected:  # a duplicate: ask for the one we need again
                return [_request(peer, expected, up.mission_type)]
            return [_ack(peer, mavlink.MAV_MISSION_INVALID_SEQUENCE, up.mission_type)]
        up.items.append(item)
        if len(up.items) < up.count:
            return [_request(peer, len(up.items), up.mission_type)]
        self._set(up.mission_type, tuple(up.items))
        self._upload = None
        return [_ack(peer, mavlink.MAV_MISSION_ACCEPTED, up.mission_type)]

    def _set(self, mtype: int, items: tuple[MissionItem, ...]) -> None:
        self._items[mtype] = items
        if mtype == mavlink.MAV_MISSION_TYPE_MISSION:
            self.current_seq = 0
            self.version += 1


_INT32_MAX = 2**31 - 1
_BAD_X = mavlink.MAV_MISSION_INVALID_PARAM5_X
_BAD_Y = mavlink.MAV_MISSION_INVALID_PARAM6_Y


def _ack(peer: tuple[int, int], result: int, mtype: int) -> Any:
    return mavlink.MAVLink_mission_ack_message(peer[0], peer[1], result, mtype)


def _request(peer: tuple[int, int], seq: int, mtype: int) -> Any:
    return mavlink.MAVLink_mission_request_int_message(peer[0], peer[1], seq, mtype)
