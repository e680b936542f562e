"""CRC-valid MAVLink 2 messages of every type the SITL handles, with boundary values in every
field: 0, the type's min and max, NaN, +-inf, +-3.4e38, wrong parameter types and names.

One table of value pools per field type (and per field name where the name means more: the
command, the target, the parameter's name and type) drives both the hypothesis strategies
and the seeded generator of the CI-sized blast, so both probe the same corners.
"""

from __future__ import annotations

import math
import struct
from collections.abc import Callable
from typing import Any

import numpy as np
from hypothesis import strategies as st
from pymavlink.dialects.v20 import common as mavlink

from sitl.autopilot.commands import HANDLERS
from sitl.autopilot.params import AutopilotParams
from sitl.params import McParams, SihParams

FLT_MAX = 3.4028234663852886e38
# The message types `sitl.autopilot.autopilot.Autopilot.handle` acts on, and how often the
# blast sends each (a PARAM_REQUEST_LIST costs ~100 replies: it is sent rarely).
HANDLED: dict[str, float] = {
    "HEARTBEAT": 1.0,
    "SET_POSITION_TARGET_LOCAL_NED": 3.0,
    "SET_ATTITUDE_TARGET": 2.0,
    "MANUAL_CONTROL": 2.0,
    "COMMAND_LONG": 4.0,
    "COMMAND_INT": 3.0,
    "SET_MODE": 1.0,
    "PARAM_REQUEST_LIST": 0.02,
    "PARAM_REQUEST_READ": 1.0,
    "PARAM_SET": 4.0,
    "MISSION_COUNT": 1.0,
    "MISSION_ITEM_INT": 2.0,
    "MISSION_ITEM": 1.0,
    "MISSION_REQUEST_LIST": 0.5,
    "MISSION_REQUEST_INT": 1.0,
    "MISSION_REQUEST": 0.5,
    "MISSION_CLEAR_ALL": 0.3,
    "MISSION_SET_CURRENT": 0.5,
    "MISSION_ACK": 0.5,
    "PING": 0.5,
    "FILE_TRANSFER_PROTOCOL": 0.5,
    "TIMESYNC": 0.5,
}
CLASSES = {name: getattr(mavlink, f"MAVLink_{name.lower()}_message") for name in HANDLED}

FLOATS = [0.0, -0.0, 1.0, -1.0, math.nan, math.inf, -math.inf, 3.4e38, -3.4e38, FLT_MAX]
FLOATS += [-FLT_MAX, 1e-45, 0.5, 21196.0, 1e9, -1e9]
_INT_BOUNDS = {
    "int8_t": (-(2**7), 2**7 - 1),
    "uint8_t": (0, 2**8 - 1),
    "int16_t": (-(2**15), 2**15 - 1),
    "uint16_t": (0, 2**16 - 1),
    "int32_t": (-(2**31), 2**31 - 1),
    "uint32_t": (0, 2**32 - 1),
    "int64_t": (-(2**63), 2**63 - 1),
    "uint64_t": (0, 2**64 - 1),
}
PARAM_NAMES = sorted(
    f for group in (AutopilotParams, SihParams, McParams) for f in group.__dataclass_fields__
)


def _int_pool(ftype: str) -> list[int]:
    lo, hi = _INT_BOUNDS[ftype]
    return sorted({0, 1, 2, 3, lo, hi, hi - 1, -1 if lo < 0 else 4, lo + 1})


def _bits(value: int) -> float:
    """An INT32 parameter value as PARAM_SET carries it (bytewise in the float)."""
    return struct.unpack("<f", struct.pack("<i", value))[0]


def special_pools(system_id: int) -> dict[str, list[Any]]:
    """Field names whose values mean more than their type: aim some of them where the
    autopilot looks (its system id, its commands, its parameters)."""
    msg_ids = [0, 30, 32, 33, 74, 148, 242, 331, 1000, 3e9, -1.0]
    commands = [*sorted(HANDLERS), 0, 1, 31999, 65535]
    return {
        "target_system": [0, system_id, 1, 255],
        "target": [0, system_id, 255],
        "target_component": [0, 1, 190, 255],
        "command": commands,
        "param_id": [n.encode() for n in PARAM_NAMES] + [b"", b"X" * 16, b"NOPE", b"\xff\x00"],
        "param_type": [*range(11), 255],
        "param_value": FLOATS + [_bits(v) for v in (256, 17, -1, 2**31 - 1, -(2**31), 5)],
        "param_index": [-1, 0, 1, 89, 90, 1000, 32767, -32768],
        "param1": FLOATS + [float(i) for i in msg_ids] + [1.0, 0.0, 4.0],
        "param2": [*FLOATS, 21196.0, 3000000000.0, 1000000.0, 6.0, 4.0],
        "param3": [*FLOATS, 2.0, 3.0, 4.0, 5.0],
        "base_mode": [0, 1, 29, 81, 128, 157, 209, 217, 255],
        "custom_mode": [0, 1 << 16, 2 << 16, 3 << 16, 6 << 16, 4 << 16 | 2 << 24, 2**32 - 1],
        "coordinate_frame": [*range(22), 255],
        "frame": [*range(22), 255],
        "mission_type": [0, 1, 2, 255],
        "type_mask": [0, 0x0DF8, 0x0DC7, 0x09C7, 0x0FFF, 0xFFFF, 0x01C0, 7, 128],
    }


FieldSpec = tuple[str, str, int]  # name, type, array length (0: scalar)


def field_specs(cls: type) -> list[FieldSpec]:
    return [
        (n, t, cls.array_lengths[cls.ordered_fieldnames.index(n)])  # type: ignore[attr-defined]
        for n, t in zip(cls.fieldnames, cls.fieldtypes, strict=True)  # type: ignore[attr-defined]
    ]


def pool(name: str, ftype: str, specials: dict[str, list[Any]]) -> list[Any]:
    if name in specials:
        return specials[name]
    if ftype in ("float", "double"):
        return FLOATS
    if ftype == "char":
        return [b"", b"x", b"\xff" * 8]
    return _int_pool(ftype)


def _fits(value: Any, ftype: str) -> bool:
    if ftype in _INT_BOUNDS:
        lo, hi = _INT_BOUNDS[ftype]
        return isinstance(value, int) and lo <= value <= hi
    return True


# -- hypothesis ---------------------------------------------------------------------------
def _field_strategy(name: str, ftype: str, length: int, specials: dict) -> st.SearchStrategy:
    values = [v for v in pool(name, ftype, specials) if _fits(v, ftype)]
    if ftype in ("float", "double"):
        one = st.one_of(st.sampled_from(values), st.floats(width=32))
    elif ftype == "char":
        return st.one_of(st.sampled_from(values), st.binary(max_size=length))
    else:
        lo, hi = _INT_BOUNDS[ftype]
        one = st.one_of(st.sampled_from(values), st.integers(lo, hi))
    if length and ftype != "char":
        return st.lists(one, min_size=length, max_size=length)
    return one


def message_strategy(system_id: int) -> st.SearchStrategy:
    """Any handled message type, every field drawn from its boundary pool or its range."""
    specials = special_pools(system_id)
    per_type = [
        st.builds(cls, *(_field_strategy(n, t, k, specials) for n, t, k in field_specs(cls)))
        for cls in CLASSES.values()
    ]
    return st.one_of(per_type)


# -- the seeded blast ---------------------------------------------------------------------
def message_generator(system_id: int, seed: int) -> Callable[[], Any]:
    """A function returning the next random boundary-value message (seeded, so the blast
    is the same every run)."""
    rng = np.random.default_rng(seed)
    specials = special_pools(system_id)
    names = list(HANDLED)
    weights = np.array([HANDLED[n] for n in names])
    weights /= weights.sum()
    specs = {n: field_specs(CLASSES[n]) for n in names}
    pools = {
        n: [[v for v in pool(f, t, specials) if _fits(v, t)] for f, t, _ in specs[n]] for n in names
    }

    def value(values: list[Any], ftype: str, length: int) -> Any:
        def one() -> Any:
            if rng.random() < 0.75:
                return values[int(rng.integers(len(values)))]
            if ftype in ("float", "double"):
                spread = rng.normal(0.0, 10.0 ** int(rng.integers(0, 39)))
                return float(np.float32(max(-FLT_MAX, min(FLT_MAX, spread))))
            if ftype == "char":
                return rng.bytes(int(rng.integers(0, length + 1)))
            lo, hi = _INT_BOUNDS[ftype]
            return int(
                rng.integers(lo, hi, endpoint=True, dtype=np.uint64 if lo == 0 else np.int64)
            )

        if length and ftype != "char":
            return [one() for _ in range(length)]
        return one()

    def next_message() -> Any:
        name = names[int(rng.choice(len(names), p=weights))]
        cls = CLASSES[name]
        args = [value(p, t, k) for p, (_, t, k) in zip(pools[name], specs[name], strict=True)]
        return cls(*args)

    return next_message


def packer(system: int = 255, component: int = 190) -> Callable[[Any], bytes]:
    """Pack messages as a client would: MAVLink 2 frames with a valid CRC, sequence counting."""
    mav = mavlink.MAVLink(None, srcSystem=system, srcComponent=component)

    def pack(msg: Any) -> bytes:
        frame = msg.pack(mav)
        mav.seq = (mav.seq + 1) % 256
        return bytes(frame)

    return pack
