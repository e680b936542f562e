"""Build frozen config dataclasses from plain YAML data, validated once at the edge.

The field's type hint says what is accepted (float, int, bool, a Literal of names, a fixed
tuple of floats, a tuple of nested configs, an optional nested config); `field(metadata=...)`
adds bounds. Every error names the source file, the dotted key path and the bad value in one
line, and unknown keys are errors, so a typo never silently falls back to a default.
"""

from __future__ import annotations

import codecs
import dataclasses
import functools
import json
import math
import reprlib
import types
import typing
from pathlib import Path
from typing import Any, Literal, TypeVar, Union, get_args, get_origin, get_type_hints

import yaml

from bridge import strict_yaml
from bridge.errors import SwerveError

T = TypeVar("T")

MAX_NAME_CHARS = 200
MAX_FILE_BYTES = 64 * 1024  # a configuration file; a scenario at every bound is ~25 KB
MAX_PAYLOAD_BYTES = 1024 * 1024  # a JSON message carrying a configuration
_SHORT = reprlib.Repr()
_SHORT.maxstring, _SHORT.maxother, _SHORT.maxlist, _SHORT.maxdict, _SHORT.maxlevel = 60, 60, 6, 4, 3


class ConfigError(SwerveError):
    """A bad value in a configuration file; the message is the whole story."""


def bounded(
    default: Any,
    *,
    ge: float | None = None,
    gt: float | None = None,
    le: float | None = None,
    lt: float | None = None,
    max_items: int | None = None,
    **kw: Any,
) -> Any:
    """A dataclass field with numeric bounds (or, for a tuple, a length bound) for `build`."""
    meta = {"ge": ge, "gt": gt, "le": le, "lt": lt, "max_items": max_items}
    if isinstance(default, (list, dict, set)):
        raise TypeError("use an immutable default")
    return dataclasses.field(default=default, metadata=meta, **kw)


def short(value: Any) -> str:
    """`repr` cut to a few dozen characters, safe on huge or self-referencing data."""
    return _SHORT.repr(value)


def _describe_bounds(meta: typing.Mapping[str, Any]) -> str:
    """` > 0`, ` <= 360` or ` in (0, 360]`: the bounds as the message states them."""
    low = next(((k, meta[k]) for k in ("gt", "ge") if meta.get(k) is not None), None)
    high = next(((k, meta[k]) for k in ("lt", "le") if meta.get(k) is not None), None)
    if low and high:
        left, right = "(" if low[0] == "gt" else "[", ")" if high[0] == "lt" else "]"
        return f" in {left}{low[1]:g}, {high[1]:g}{right}"
    signs = {"gt": ">", "ge": ">=", "lt": "<", "le": "<="}
    return (
        "".join(f" {signs[k]} {v:g}" for k, v in filter(None, (low, high))) if (low or high) else ""
    )


def _fail(source: str, path: str, expected: str, value: Any) -> typing.NoReturn:
    raise ConfigError(f"{source}: {path}: expected {expected}, got {short(value)}")


def _check_bounds(value: float, meta: typing.Mapping[str, Any]) -> bool:
    ge, gt, le, lt = (meta.get(k) for k in ("ge", "gt", "le", "lt"))
    return not (
        (ge is not None and value < ge)
        or (gt is not None and value <= gt)
        or (le is not None and value > le)
        or (lt is not None and value >= lt)
    )


def _is_finite_number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def _convert(hint: Any, value: Any, path: str, source: str, meta: typing.Mapping) -> Any:
    origin = get_origin(hint)
    if origin in (Union, types.UnionType):
        options = [a for a in get_args(hint) if a is not type(None)]
        if value is None:
            return None
        return _convert(options[0], value, path, source, meta)
    if origin is Literal:
        choices = get_args(hint)
        if value not in choices:
            _fail(source, path, "one of " + ", ".join(map(str, choices)), value)
        return value
    if hint is bool:
        if not isinstance(value, bool):
            _fail(source, path, "true or false", value)
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int) or not _check_bounds(value, meta):
            _fail(source, path, "an integer" + _describe_bounds(meta), value)
        return value
    if hint is float:
        if not _is_finite_number(value) or not _check_bounds(float(value), meta):
            _fail(source, path, "a finite number" + _describe_bounds(meta), value)
        return float(value)
    if hint is str:
        ok = isinstance(value, str) and 0 < len(value) <= MAX_NAME_CHARS and value.isprintable()
        if not ok:
            _fail(source, path, f"a printable string of 1-{MAX_NAME_CHARS} characters", value)
        return value
    if origin is tuple:
        args = get_args(hint)
        if not isinstance(value, (list, tuple)):
            _fail(source, path, "a list", value)
        limit = meta.get("max_items")
        if limit is not None and len(value) > limit:
            _fail(source, path, f"a list of at most {limit} items", f"{len(value)} items")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(
                _convert(args[0], v, f"{path}[{i}]", source, meta) for i, v in enumerate(value)
            )
        if len(value) != len(args) or not all(_is_finite_number(v) for v in value):
            _fail(source, path, f"a list of {len(args)} finite numbers", value)
        return tuple(float(v) for v in value)
    if dataclasses.is_dataclass(hint):
        return build(hint, value, source, path)
    raise TypeError(f"unsupported config type {hint!r} at {path}")


@functools.cache
def _schema(cls: type) -> tuple[dict[str, Any], dict[str, dataclasses.Field]]:
    """The type hints and fields of a config class (resolving hints is most of `build`)."""
    return get_type_hints(cls), {f.name: f for f in dataclasses.fields(cls)}


def build(cls: type[T], data: Any, source: str, path: str = "") -> T:
    """Make a `cls` from a mapping, checking every key; missing keys take the defaults."""
    where = path or "top level"
    if data is None:
        data = {}
    if not isinstance(data, dict):
        _fail(source, where, "a mapping", data)
    hints, fields = _schema(cls)
    for key in data:
        if key not in fields:
            known = ", ".join(fields)
            name = key if isinstance(key, str) and len(key) <= 60 else short(key)
            raise ConfigError(f"{source}: {_join(path, name)}: unknown key (known keys: {known})")
    values = {}
    for name, f in fields.items():
        if name in data:
            values[name] = _convert(hints[name], data[name], _join(path, name), source, f.metadata)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ConfigError(f"{source}: {_join(path, name)}: required key is missing")
    try:
        return cls(**values)
    except ValueError as exc:  # cross-field checks in __post_init__, "key: what, got value"
        raise ConfigError(f"{source}: {_join(path, str(exc))}") from None


def read_text(path: Path, what: str) -> str:
    """A configuration file's text: UTF-8 (a BOM is fine), at most `MAX_FILE_BYTES`."""
    try:
        with path.open("rb") as handle:
            data = handle.read(MAX_FILE_BYTES + 1)
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read {what} file: {exc.strerror}") from None
    if len(data) > MAX_FILE_BYTES:
        raise ConfigError(f"{path}: {what} file is larger than {MAX_FILE_BYTES} bytes")
    if data.startswith((codecs.BOM_UTF32_LE, codecs.BOM_UTF32_BE)):
        raise ConfigError(f"{path}: {what} file is UTF-32 text; save it as UTF-8")
    if data.startswith((codecs.BOM_UTF16_LE, codecs.BOM_UTF16_BE)):
        raise ConfigError(f"{path}: {what} file is UTF-16 text; save it as UTF-8")
    if b"\0" in data:
        at = data.index(b"\0")
        raise ConfigError(f"{path}: {what} file is binary, not YAML text (a NUL byte at {at})")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{path}: {what} file is not UTF-8 text (byte 0x{data[exc.start]:02x} at {exc.start})"
        ) from None


def read_yaml(path: Path, what: str) -> Any:
    """The data of a YAML file; unreadable, malformed or ambiguous files are one-line errors.

    Duplicate keys, nesting past `strict_yaml.MAX_DEPTH` and alias bombs are refused."""
    text = read_text(path, what)
    try:
        return strict_yaml.load(text)
    except strict_yaml.YamlInputError as exc:
        raise ConfigError(f"{path}: {exc} (line {exc.line})") from None
    except (ValueError, OverflowError) as exc:  # a scalar that cannot be built (a 5,000-digit int)
        raise ConfigError(f"{path}: not valid YAML: {short(str(exc).split(';')[0])}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        problem = getattr(exc, "problem", None)
        reason = f": {problem}" if problem else ""
        raise ConfigError(f"{path}: not valid YAML{where}{reason}") from None


def _no_duplicate_keys(pairs: list[tuple[str, Any]]) -> dict:
    out: dict = {}
    for key, value in pairs:
        if key in out:
            raise _JsonInputError(f"{key}: duplicate key")
        out[key] = value
    return out


class _JsonInputError(ValueError):
    pass


def _no_constant(name: str) -> typing.NoReturn:
    raise _JsonInputError(f"{name} is not a JSON number")


def decode_json(payload: bytes, source: str) -> Any:
    """Data from a JSON message, strictly: no NaN/Infinity, no duplicate keys, bounded size.

    The one codec for configuration crossing a process boundary (`encode_json` writes it)."""
    if len(payload) > MAX_PAYLOAD_BYTES:
        raise ConfigError(f"{source}: payload of {len(payload)} bytes, at most {MAX_PAYLOAD_BYTES}")
    try:
        return json.loads(
            payload, object_pairs_hook=_no_duplicate_keys, parse_constant=_no_constant
        )
    except _JsonInputError as exc:
        raise ConfigError(f"{source}: {exc}") from None
    except (ValueError, RecursionError) as exc:  # UnicodeDecodeError is a ValueError
        reason = str(exc).split(":")[0]
        raise ConfigError(f"{source}: not JSON ({reason}), got {short(payload)}") from None


def encode_json(data: Any) -> bytes:
    """Plain data (from `to_plain`) as the JSON that `decode_json` reads back equal."""
    return json.dumps(data, allow_nan=False, separators=(",", ":")).encode()


def to_plain(obj: Any) -> Any:
    """The inverse of `build`: plain dicts, lists and scalars, ready for YAML or JSON."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple):
        return [to_plain(v) for v in obj]
    return obj


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key
