"""Fit every field of an outgoing MAVLink message into its wire type.

`struct` refuses an int outside its field (a uint16 voltage of 17 cells, a uint8 system id of
256) and a finite double beyond float32 (1e39 raises OverflowError), so one odd value would
stop the whole send. `fit` clamps integers to their type (NaN and infinities read 0) and
finite floats to +-FLT_MAX (NaN and infinities are valid float32 and stay).
"""

from __future__ import annotations

import math
from typing import Any

FLT_MAX = 3.4028234663852886e38
_INT_RANGES: dict[str, tuple[int, int]] = {
    "int8_t": (-(2**7), 2**7 - 1),
    "uint8_t": (0, 2**8 - 1),
    "int16_t": (-(2**15), 2**15 - 1),
    "uint16_t": (0, 2**16 - 1),
    "int32_t": (-(2**31), 2**31 - 1),
    "uint32_t": (0, 2**32 - 1),
    "int64_t": (-(2**63), 2**63 - 1),
    "uint64_t": (0, 2**64 - 1),
}
_FIELDS: dict[type, tuple[tuple[str, str], ...]] = {}


def fit_int(value: Any, ftype: str) -> int:
    lo, hi = _INT_RANGES[ftype]
    if isinstance(value, float):
        if not math.isfinite(value):
            return 0
        value = round(value)
    return max(lo, min(hi, int(value)))


def fit_float(value: Any, ftype: str) -> float:
    value = float(value)
    if ftype == "float" and math.isfinite(value):
        return max(-FLT_MAX, min(FLT_MAX, value))
    return value


def _fields(cls: type) -> tuple[tuple[str, str], ...]:
    fields = _FIELDS.get(cls)
    if fields is None:
        names, types = cls.fieldnames, cls.fieldtypes  # type: ignore[attr-defined]
        fields = tuple((n, t) for n, t in zip(names, types, strict=True) if t != "char")
        _FIELDS[cls] = fields
    return fields


def fit(msg: Any) -> Any:
    """`msg` with every numeric field inside its wire type (changed in place, returned)."""
    for name, ftype in _fields(type(msg)):
        convert = fit_int if ftype in _INT_RANGES else fit_float
        value = getattr(msg, name)
        if isinstance(value, (bytes, bytearray)):
            continue  # a uint8 array given as bytes: every byte fits
        if isinstance(value, (list, tuple)):
            setattr(msg, name, [convert(v, ftype) for v in value])
        else:
            setattr(msg, name, convert(value, ftype))
    return msg
