"""Build frozen config dataclasses from plain YAML data, validated once at the edge.

The field's type hint says what is accepted (float, int, bool, a Literal of names, a fixed
tuple of floats, a tuple of nested configs, an optional nested config); `field(metadata=...)`
adds bounds. Every error names the source file, the dotted key path and the bad value in one
line, and unknown keys are errors, so a typo never silently falls back to a default.
"""

from __future__ import annotations

import dataclasses
import types
import typing
from pathlib import Path
from typing import Any, Literal, TypeVar, Union, get_args, get_origin, get_type_hints

import yaml

from bridge.errors import SwerveError

T = TypeVar("T")


class ConfigError(SwerveError):
    """A bad value in a configuration file; the message is the whole story."""


def bounded(default: Any, *, ge: float | None = None, gt: float | None = None, **kw: Any) -> Any:
    """A dataclass field with numeric bounds checked by `build`."""
    meta = {"ge": ge, "gt": gt}
    if isinstance(default, (list, dict, set)):
        raise TypeError("use an immutable default")
    return dataclasses.field(default=default, metadata=meta, **kw)


def _describe_bounds(meta: typing.Mapping[str, Any]) -> str:
    if meta.get("gt") is not None:
        return f" > {meta['gt']:g}"
    if meta.get("ge") is not None:
        return f" >= {meta['ge']:g}"
    return ""


def _fail(source: str, path: str, expected: str, value: Any) -> typing.NoReturn:
    raise ConfigError(f"{source}: {path}: expected {expected}, got {value!r}")


def _check_bounds(value: float, meta: typing.Mapping[str, Any]) -> bool:
    ge, gt = meta.get("ge"), meta.get("gt")
    return not ((ge is not None and value < ge) or (gt is not None and value <= gt))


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
        ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        if not ok or value != value or not _check_bounds(float(value), meta):
            _fail(source, path, "a number" + _describe_bounds(meta), value)
        return float(value)
    if hint is str:
        if not isinstance(value, str) or not value:
            _fail(source, path, "a non-empty string", value)
        return value
    if origin is tuple:
        args = get_args(hint)
        if not isinstance(value, (list, tuple)):
            _fail(source, path, "a list", value)
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(
                _convert(args[0], v, f"{path}[{i}]", source, meta) for i, v in enumerate(value)
            )
        if len(value) != len(args) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) for v in value
        ):
            _fail(source, path, f"a list of {len(args)} numbers", value)
        return tuple(float(v) for v in value)
    if dataclasses.is_dataclass(hint):
        return build(hint, value, source, path)
    raise TypeError(f"unsupported config type {hint!r} at {path}")


def build(cls: type[T], data: Any, source: str, path: str = "") -> T:
    """Make a `cls` from a mapping, checking every key; missing keys take the defaults."""
    where = path or "top level"
    if data is None:
        data = {}
    if not isinstance(data, dict):
        _fail(source, where, "a mapping", data)
    hints = get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}  # type: ignore[arg-type]
    for key in data:
        if key not in fields:
            known = ", ".join(fields)
            raise ConfigError(
                f"{source}: {_join(path, str(key))}: unknown key (known keys: {known})"
            )
    values = {}
    for name, f in fields.items():
        if name in data:
            values[name] = _convert(hints[name], data[name], _join(path, name), source, f.metadata)
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise ConfigError(f"{source}: {_join(path, name)}: required key is missing")
    try:
        return cls(**values)
    except ValueError as exc:  # cross-field checks in __post_init__
        prefix = f"{source}: {path}: " if path else f"{source}: "
        raise ConfigError(f"{prefix}{exc}") from None


def read_yaml(path: Path, what: str) -> Any:
    """The data of a YAML file; unreadable or malformed files are one-line errors."""
    try:
        text = path.read_text()
    except OSError as exc:
        raise ConfigError(f"{path}: cannot read {what} file: {exc.strerror}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark else ""
        raise ConfigError(f"{path}: not valid YAML{where}") from None


def to_plain(obj: Any) -> Any:
    """The inverse of `build`: plain dicts, lists and scalars, ready for YAML or JSON."""
    if dataclasses.is_dataclass(obj):
        return {f.name: to_plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, tuple):
        return [to_plain(v) for v in obj]
    return obj


def _join(path: str, key: str) -> str:
    return f"{path}.{key}" if path else key
