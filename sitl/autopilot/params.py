"""The parameter table and PX4's parameter protocol.

Parameters are grouped in frozen dataclasses whose field names are PX4's parameter names
(the autopilot's own `AutopilotParams` here; the vehicle's SIH_*/MPC_*/MC_* groups come from
`sitl.params`). A field typed ``int`` is an INT32 parameter, ``float`` a REAL32 one. On the wire
INT32 values travel bytewise inside the float field (PARAM_ENCODE_BYTEWISE), as PX4 does.
Every value is checked against PX4's range for it (`param_ranges`) before it is stored.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable, Iterable, Sequence
from dataclasses import Field, dataclass, fields, replace
from enum import IntEnum
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from bridge.config import bounded
from sitl.autopilot.param_ranges import in_range


class ParamType(IntEnum):
    INT32 = mavlink.MAV_PARAM_TYPE_INT32
    REAL32 = mavlink.MAV_PARAM_TYPE_REAL32


@dataclass(frozen=True)
class AutopilotParams:
    """Parameters of commander, navigator and mavlink that this autopilot implements."""

    COM_OF_LOSS_T: float = bounded(1.0, gt=0)  # s without offboard setpoints before the failsafe
    COM_OBL_RC_ACT: int = bounded(
        0, ge=0
    )  # offboard-loss action: 0-2 need RC (-> land), 3 RTL, 4 land, 5 hold
    COM_DISARM_LAND: float = 2.0  # s after touchdown before auto-disarm (<= 0: never)
    COM_DISARM_PRFLT: float = 10.0  # s armed on the ground without takeoff before disarm
    COM_SPOOLUP_TIME: float = bounded(
        1.0, ge=0
    )  # s after arming before a takeoff may start climbing
    COM_DL_LOSS_T: int = bounded(
        10, gt=0
    )  # s without a GCS heartbeat before the data-link failsafe
    NAV_DLL_ACT: int = bounded(
        0, ge=0
    )  # data-link loss action: 0 off, 1 hold, 2 RTL, 3 land, 5 terminate
    NAV_ACC_RAD: float = bounded(2.0, gt=0)  # m, mission waypoint acceptance radius
    MIS_TAKEOFF_ALT: float = bounded(2.5, gt=0)  # m above home for NAV_TAKEOFF without altitude
    MPC_TKO_SPEED: float = bounded(1.5, gt=0)  # m/s climb in AUTO.TAKEOFF
    MPC_LAND_SPEED: float = bounded(0.7, gt=0)  # m/s descent in AUTO.LAND
    MPC_TKO_RAMP_T: float = bounded(3.0, gt=0)  # s, takeoff ramp (climb acceleration ramp)
    MPC_LAND_ALT1: float = bounded(10.0, ge=0)  # m, above it AUTO.LAND descends at Z_VEL_MAX_DN
    MPC_LAND_ALT2: float = bounded(5.0, ge=0)  # m, below it at MPC_LAND_SPEED (gradual between)
    MPC_LAND_ALT3: float = bounded(1.0, ge=0)  # m, below it at MPC_LAND_CRWL
    MPC_LAND_CRWL: float = bounded(0.3, gt=0)  # m/s, the last metre's descent
    MPC_VEL_MANUAL: float = bounded(10.0, gt=0)  # m/s horizontal speed at full stick (POSCTL)
    MPC_MAN_Y_MAX: float = bounded(150.0, gt=0)  # deg/s yaw rate at full stick (POSCTL)
    COM_RC_LOSS_T: float = bounded(0.5, gt=0)  # s without MANUAL_CONTROL before sticks are lost
    RTL_RETURN_ALT: float = 60.0  # m above home while returning
    RTL_DESCEND_ALT: float = 30.0  # m above home before the final descent
    RTL_LAND_DELAY: float = 0.0  # s hovering above home before landing (< 0: stay)
    LNDMC_Z_VEL_MAX: float = bounded(
        0.5, gt=0
    )  # m/s, vertical speed under which touchdown is detected
    BAT1_N_CELLS: int = bounded(4, gt=0)  # battery cells, sets the reported voltage
    MAV_SYS_ID: int = bounded(1, gt=0)  # MAVLink system id (default 1 + instance, <= 250)


@dataclass(frozen=True)
class ParamInfo:
    name: str
    type: ParamType
    group: int  # index of the group holding it


INT32_MIN, INT32_MAX = -(2**31), 2**31 - 1


def encode_value(value: float | int, ptype: ParamType) -> float:
    """The float that goes in PARAM_VALUE.param_value (INT32 bytewise, as PX4)."""
    if ptype == ParamType.INT32:
        number = max(INT32_MIN, min(INT32_MAX, int(value)))
        return struct.unpack("<f", struct.pack("<i", number))[0]
    return float(value)


def decode_value(raw: float, ptype: ParamType) -> float | int:
    """The value carried by a PARAM_SET.param_value of the given type."""
    if ptype == ParamType.INT32:
        return struct.unpack("<i", struct.pack("<f", raw))[0]
    return float(raw)


def _param_type(value: Any) -> ParamType:
    return ParamType.INT32 if isinstance(value, (bool, int)) else ParamType.REAL32


class ParamStore:
    """The table of every parameter, sorted by name as PX4 lists them."""

    def __init__(
        self,
        groups: Sequence[Any],
        on_change: Callable[[Any], None] | None = None,
    ) -> None:
        self._groups = list(groups)
        self._group_index = {type(g): i for i, g in enumerate(self._groups)}
        self._on_change = on_change
        infos: dict[str, ParamInfo] = {}
        self._fields: dict[str, Field] = {}
        for gi, group in enumerate(self._groups):
            for f in fields(group):
                if f.name in infos:
                    continue  # the first group defining a name owns it
                infos[f.name] = ParamInfo(f.name, _param_type(getattr(group, f.name)), gi)
                self._fields[f.name] = f
        self._names = sorted(infos)
        self._infos = infos
        self._index = {name: i for i, name in enumerate(self._names)}

    def __len__(self) -> int:
        return len(self._names)

    def __contains__(self, name: str) -> bool:
        return name in self._infos

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self._names)

    def group(self, cls: type) -> Any:
        """The current value of the group of the given dataclass type."""
        return self._groups[self._group_index[cls]]

    def info(self, name: str) -> ParamInfo:
        return self._infos[name]

    def get(self, name: str) -> float | int:
        info = self._infos[name]
        return getattr(self._groups[info.group], name)

    def set(self, name: str, value: float | int, *, checked: bool = True) -> bool:
        """Store a parameter (converted to its type) if it is finite and, when `checked`, in
        its range (`param_ranges`, PX4's metadata) and dataclass bounds; False: refused, the
        old value kept. Unchecked sets are the autopilot's own (DO_CHANGE_SPEED's cruise)."""
        info = self._infos[name]
        if not math.isfinite(value):
            return False
        stored: float | int = int(value) if info.type == ParamType.INT32 else float(value)
        if info.type == ParamType.INT32 and not INT32_MIN <= stored <= INT32_MAX:
            return False
        if checked and not (in_range(name, stored) and _within_bounds(self._fields[name], stored)):
            return False
        group = replace(self._groups[info.group], **{name: stored})
        self._groups[info.group] = group
        if self._on_change is not None:
            self._on_change(group)
        return True

    def set_many(self, values: dict[str, float | int]) -> None:
        for name, value in values.items():
            self.set(name, value)

    def value_message(self, name: str) -> mavlink.MAVLink_param_value_message:
        info = self._infos[name]
        return mavlink.MAVLink_param_value_message(
            name.encode(),
            encode_value(self.get(name), info.type),
            int(info.type),
            len(self._names),
            self._index[name],
        )

    def all_messages(self) -> Iterable[mavlink.MAVLink_param_value_message]:
        return (self.value_message(name) for name in self._names)

    def handle(self, msg: Any) -> list[Any]:
        """Answer PARAM_REQUEST_LIST / PARAM_REQUEST_READ / PARAM_SET as PX4's
        mavlink_parameters.cpp does: an unknown name or index gets PARAM_ERROR
        DOES_NOT_EXIST; a PARAM_SET whose type is not the parameter's is ignored (PX4 only
        logs "param types mismatch"), never decoded as the other type; a value outside the
        parameter's range gets PARAM_ERROR VALUE_OUT_OF_RANGE and the unchanged value."""
        kind = msg.get_type()
        if kind == "PARAM_REQUEST_LIST":
            return list(self.all_messages())
        if kind == "PARAM_REQUEST_READ":
            name = _param_name(msg.param_id)
            if msg.param_index >= 0:
                if msg.param_index >= len(self._names):
                    return [_error(msg, "", msg.param_index, _DOES_NOT_EXIST)]
                name = self._names[msg.param_index]
            if name not in self._infos:
                return [_error(msg, name, -1, _DOES_NOT_EXIST)]
            return [self.value_message(name)]
        if kind == "PARAM_SET":
            name = _param_name(msg.param_id)
            if name not in self._infos:
                return [_error(msg, name, -1, _DOES_NOT_EXIST)]
            ptype = self._infos[name].type
            if msg.param_type != ptype:
                return []
            if self.set(name, decode_value(msg.param_value, ptype)):
                return [self.value_message(name)]
            return [_error(msg, name, -1, _OUT_OF_RANGE), self.value_message(name)]
        return []


_DOES_NOT_EXIST = mavlink.MAV_PARAM_ERROR_DOES_NOT_EXIST
_OUT_OF_RANGE = mavlink.MAV_PARAM_ERROR_VALUE_OUT_OF_RANGE


def _error(msg: Any, name: str, index: int, error: int) -> Any:
    """PARAM_ERROR to the sender, naming the parameter (or the index, when one was asked)."""
    return mavlink.MAVLink_param_error_message(
        msg.get_srcSystem(), msg.get_srcComponent(), name.encode(), index, error
    )


def _within_bounds(f: Field, value: float) -> bool:
    if not math.isfinite(value):
        return False
    ge, gt = f.metadata.get("ge"), f.metadata.get("gt")
    return not ((ge is not None and value < ge) or (gt is not None and value <= gt))


def _param_name(raw: str | bytes) -> str:
    if isinstance(raw, bytes):
        raw = raw.decode("ascii", errors="replace")
    return raw.split("\x00", 1)[0]
