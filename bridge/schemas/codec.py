"""Shared JSON encoding for every swerve message.

Each message type is a frozen dataclass with `to_dict()` / `from_dict()`; this module turns
those into compact JSON bytes (the Zenoh payload and the MCAP message body) and back. JSON has
no NaN, and PX4 uses NaN for "not set" in setpoints, so NaN travels as `null`.

orjson does the text: a lockstepped flight encodes and decodes a scan every control step, and
the standard library's encoder was a sixth of the transport's cost per step. It writes NumPy
arrays and scalars directly and NaN as `null`, the convention above.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any, ClassVar, Self

import numpy as np
import orjson


class SchemaDecodeError(ValueError):
    """A payload that is not a valid message of the expected type."""


def frozen_array(values: object, dtype: type, shape_tail: tuple[int, ...] = ()) -> np.ndarray:
    """A read-only array, reshaped so an empty list still has the right trailing shape."""
    array = np.asarray(values, dtype=dtype)
    if shape_tail:
        array = array.reshape((-1, *shape_tail))
    array.setflags(write=False)
    return array


def nan_to_none(value: float) -> float | None:
    return None if math.isnan(value) else float(value)


def none_to_nan(value: float | None) -> float:
    return math.nan if value is None else float(value)


def vec_out(values: Iterable[float]) -> list[float | None]:
    """A float vector for JSON: NaN becomes null."""
    return [nan_to_none(v) for v in values]


def vec_in(values: Sequence[float | None], n: int, name: str) -> tuple[float, ...]:
    """A fixed-length float vector from JSON: null becomes NaN."""
    if len(values) != n:
        raise SchemaDecodeError(f"{name}: expected {n} values, got {len(values)}")
    return tuple(none_to_nan(v) for v in values)


def number_array_schema(description: str = "", items: int | None = None) -> dict[str, Any]:
    """An array of numbers. Items may be null (NaN) on the wire, but the schema keeps one
    plain type per field: Foxglove's JSON Schema reader accepts no type lists."""
    schema: dict[str, Any] = {"type": "array", "items": {"type": "number"}}
    if items is not None:
        schema["minItems"] = schema["maxItems"] = items
    if description:
        schema["description"] = description
    return schema


def rows_schema(description: str, **fields: str) -> dict[str, Any]:
    """An array of flat objects (one per obstacle, sample, ...): Foxglove reads arrays of
    objects, not arrays of arrays, and can then plot e.g. `obstacles[0].x`."""
    return {
        "type": "array",
        "description": description,
        "items": {
            "type": "object",
            "properties": {name: {"type": kind} for name, kind in fields.items()},
            "required": list(fields),
        },
    }


def rows(columns: dict[str, np.ndarray]) -> list[dict[str, Any]]:
    """Column arrays -> a list of row objects for JSON."""
    names = list(columns)
    lists = [columns[name].tolist() for name in names]
    return [dict(zip(names, values, strict=True)) for values in zip(*lists, strict=True)]


def columns(items: Sequence[dict[str, Any]], *names: str) -> list[list[Any]]:
    """A list of row objects from JSON -> one list per requested column."""
    return [[item[name] for item in items] for name in names]


class JsonMessage:
    """Mixin: JSON bytes from `to_dict()`, and back through `from_dict()`.

    Subclasses define `JSON_SCHEMA` (with a `title` naming the schema, as Foxglove shows it)
    and the two dict converters.
    """

    JSON_SCHEMA: ClassVar[dict[str, Any]]

    def to_dict(self) -> dict[str, Any]:
        raise NotImplementedError

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Self:
        raise NotImplementedError

    def to_json(self) -> bytes:
        return orjson.dumps(self.to_dict(), option=orjson.OPT_SERIALIZE_NUMPY)

    @classmethod
    def from_json(cls, payload: bytes | str) -> Self:
        try:
            data = orjson.loads(payload)
            if not isinstance(data, dict):
                raise SchemaDecodeError(f"expected a JSON object, got {type(data).__name__}")
            return cls.from_dict(data)
        except SchemaDecodeError:
            raise
        except (ValueError, KeyError, TypeError, IndexError) as exc:
            raise SchemaDecodeError(f"{cls.__name__}: {exc!r}") from exc
