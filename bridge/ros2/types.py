"""The message types swerve speaks on Zenoh and records in MCAP, as ROS 2 interfaces.

Standard ROS 2 types (builtin_interfaces, std_msgs, geometry_msgs, sensor_msgs, nav_msgs,
visualization_msgs) come from rosbags' Jazzy type store; PX4's uORB messages (`px4_msgs`) and
swerve's own (`swerve_msgs`) from the `.msg` and `.srv` files shipped in `bridge/schemas/msg/`.
rosbags does the CDR (little-endian XCDR1 with its 4-byte encapsulation header) and the RIHS01
type hashes, which must equal those of the same definitions built by a ROS 2 workspace: a
peer with a different hash is a different type to rmw_zenoh.

A service `pkg/srv/Name` is what rosidl makes of it (REP 2011): the messages
`Name_Request`, `Name_Response` and `Name_Event` (a `service_msgs/ServiceEventInfo` and at
most one of each), and the service type itself, whose three fields `request_message`,
`response_message` and `event_message` are what its RIHS01 hash covers. rosidl reads the
`char[16] client_gid` of ServiceEventInfo.msg as `uint8[16]` (`char` is uint8 in .msg), so
the store does too: with rosbags' own `char` no service hash would be ROS 2's.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.interfaces import Nodetype
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from bridge.errors import SwerveError
from bridge.ros2 import fastcdr

MSG_DIR = Path(__file__).resolve().parent.parent / "schemas" / "msg"
PACKAGES = ("px4_msgs", "swerve_msgs")
SERVICE_EVENT_INFO = "service_msgs/msg/ServiceEventInfo"
SERVICE_PARTS = ("Request", "Response", "Event")


class CdrDecodeError(ValueError):
    """A payload that is not a valid CDR sample of the expected type."""


def msg_files(root: Path = MSG_DIR) -> dict[str, Path]:
    """`pkg/msg/Name` -> its `.msg` file, for every package under `root`."""
    return _definition_files(root, "msg")


def srv_files(root: Path = MSG_DIR) -> dict[str, Path]:
    """`pkg/srv/Name` -> its `.srv` file, for every package under `root`."""
    return _definition_files(root, "srv")


def _definition_files(root: Path, kind: str) -> dict[str, Path]:
    files: dict[str, Path] = {}
    for package in PACKAGES:
        for path in sorted((root / package / kind).glob(f"*.{kind}")):
            files[f"{package}/{kind}/{path.stem}"] = path
    return files


def register_msg_dir(store: Typestore, root: Path) -> None:
    """Add every `<pkg>/msg/<Name>.msg` and `<pkg>/srv/<Name>.srv` under `root` to `store`."""
    types: dict[str, Any] = {}
    for name, path in msg_files(root).items():
        types.update(get_types_from_msg(path.read_text(), name))
    for name, path in srv_files(root).items():
        types.update(service_types(name, path.read_text()))
    store.register(types)


def service_types(name: str, text: str) -> dict[str, Any]:
    """The four types rosidl makes of the service `pkg/srv/Name` defined by `text`."""
    lines = text.splitlines()
    cut = next((i for i, line in enumerate(lines) if line.strip() == "---"), None)
    if cut is None:
        raise SwerveError(f"ros2: {name}: a .srv needs a --- line between request and response")
    request, response = "\n".join(lines[:cut]) + "\n", "\n".join(lines[cut + 1 :]) + "\n"
    parts = {
        "Request": request,
        "Response": response,
        "Event": (
            f"{SERVICE_EVENT_INFO} info\n{name}_Request[<=1] request\n"
            f"{name}_Response[<=1] response\n"
        ),
    }
    texts = {f"{name}_{part}": body for part, body in parts.items()}
    texts[name] = "".join(f"{name}_{p} {p.lower()}_message\n" for p in SERVICE_PARTS)
    types: dict[str, Any] = {}
    for type_name, body in texts.items():
        types.update(get_types_from_msg(body, type_name))
    # rosbags files any type outside msg/ under `pkg/srv/msg/`; ROS 2 names it `pkg/srv/`
    return {
        _srv_name(k): (consts, [(f, _srv_node(n)) for f, n in fields])
        for k, (consts, fields) in types.items()
    }


def _srv_name(name: str) -> str:
    return name.replace("/srv/msg/", "/srv/")


def _srv_node(node: tuple) -> tuple:
    kind, detail = node
    if kind == Nodetype.NAME:
        return kind, _srv_name(detail)
    if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
        return kind, (_srv_node(detail[0]), detail[1])
    return node


def _gid_as_uint8(store: Typestore) -> None:
    """ServiceEventInfo's `client_gid` as rosidl types it (uint8[16]; same CDR bytes)."""
    consts, fields = store.fielddefs[SERVICE_EVENT_INFO]
    uint8_16 = (Nodetype.ARRAY, ((Nodetype.BASE, ("uint8", 0)), 16))
    store.fielddefs[SERVICE_EVENT_INFO] = (
        consts,
        [(f, uint8_16 if f == "client_gid" else node) for f, node in fields],
    )


@cache
def typestore() -> Typestore:
    """Jazzy's standard types plus px4_msgs and swerve_msgs (built once per process)."""
    store = get_typestore(Stores.ROS2_JAZZY)
    _gid_as_uint8(store)
    register_msg_dir(store, MSG_DIR)
    return store


def msg_class(name: str) -> Any:
    """The rosbags dataclass of `pkg/msg/Name` (construct with keyword fields)."""
    try:
        return typestore().types[name]
    except KeyError:
        raise SwerveError(f"ros2: type: unknown message type {name!r}") from None


@cache
def type_hash(name: str) -> str:
    """The RIHS01 hash of a type, as rmw_zenoh puts it in keys (`RIHS01_<64 hex>`)."""
    return typestore().hash_rihs01(name)


def dds_type_name(name: str) -> str:
    """`px4_msgs/msg/VehicleOdometry` -> `px4_msgs::msg::dds_::VehicleOdometry_`."""
    package, kind, short = name.split("/")
    return f"{package}::{kind}::dds_::{short}_"


def ros_type_name(dds_name: str) -> str:
    """The inverse of `dds_type_name`."""
    parts = dds_name.split("::")
    if len(parts) != 4 or parts[2] != "dds_" or not parts[3].endswith("_"):
        raise SwerveError(f"ros2: type: not a DDS type name, got {dds_name!r}")
    return f"{parts[0]}/{parts[1]}/{parts[3][:-1]}"


def known_type_of_key(key: str) -> tuple[str, str] | None:
    """(topic name, ROS type) of an rmw_zenoh data key whose type and RIHS01 hash swerve
    knows; None for anything else (another type, another version of it, not a data key)."""
    parts = key.split("/")
    if len(parts) < 4 or not parts[0].isdigit():
        return None
    try:
        name = ros_type_name(parts[-2])
    except SwerveError:
        return None
    if name not in typestore().types or type_hash(name) != parts[-1]:
        return None
    return "/" + "/".join(parts[1:-2]), name


def message_definition(name: str) -> str:
    """The type's `ros2msg` definition with its dependencies, as MCAP and rosbag2 store it."""
    return typestore().generate_msgdef(name, ros_version=2)[0]


def encode(message: Any, name: str) -> bytes:
    """CDR bytes (with encapsulation header) of a message of type `name`."""
    fast = fastcdr.encode(message, name)
    if fast is not None:
        return fast
    return bytes(typestore().serialize_cdr(message, name))


def decode(payload: bytes, name: str) -> Any:
    """A message of type `name` from CDR bytes; anything malformed is a CdrDecodeError."""
    if len(payload) < 4 or payload[0] != 0 or payload[1] not in (0, 1):
        raise CdrDecodeError(f"{name}: not a CDR encapsulation header ({payload[:4].hex()})")
    if name in fastcdr.CODECS:
        fast = fastcdr.decode(msg_class(name), payload, name)
        if fast is not None:
            return fast
    try:
        return typestore().deserialize_cdr(payload, name)
    except Exception as exc:  # rosbags raises struct/index/value errors on short input
        raise CdrDecodeError(f"{name}: {type(exc).__name__}: {exc}") from exc


_NUMPY = {
    "bool": np.bool_,
    "int8": np.int8,
    "uint8": np.uint8,
    "byte": np.uint8,
    "char": np.uint8,
    "int16": np.int16,
    "uint16": np.uint16,
    "int32": np.int32,
    "uint32": np.uint32,
    "int64": np.int64,
    "uint64": np.uint64,
    "float32": np.float32,
    "float64": np.float64,
}


def _default(node: tuple) -> Any:
    kind, detail = node
    if kind == Nodetype.BASE:
        base = detail[0]
        return "" if base == "string" else (False if base == "bool" else 0)
    if kind == Nodetype.NAME:
        return build(detail)
    if kind == Nodetype.ARRAY:
        (inner, count) = detail
        if inner[0] == Nodetype.BASE and inner[1][0] in _NUMPY:
            return np.zeros(count, _NUMPY[inner[1][0]])
        return [_default(inner) for _ in range(count)]
    inner = detail[0]  # SEQUENCE
    if inner[0] == Nodetype.BASE and inner[1][0] in _NUMPY:
        return np.zeros(0, _NUMPY[inner[1][0]])
    return []


@cache
def _defaults(name: str) -> tuple[Any, dict[str, Any], dict[str, Any]]:
    """(class, every field's zero value, the NumPy dtype of each base-type array field)."""
    cls = msg_class(name)
    values: dict[str, Any] = {}
    dtypes: dict[str, Any] = {}
    for field_name, node in typestore().fielddefs[name][1]:
        values[field_name] = _default(node)
        kind, detail = node
        if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE) and detail[0][0] == Nodetype.BASE:
            dtype = _NUMPY.get(detail[0][1][0])
            if dtype is not None:
                dtypes[field_name] = dtype
    return cls, values, dtypes


def time_msg(ns: int) -> Any:
    """A builtin_interfaces/Time of `ns` nanoseconds (a header's or a status's stamp)."""
    return build("builtin_interfaces/msg/Time", sec=ns // 10**9, nanosec=ns % 10**9)


def build(name: str, **fields: Any) -> Any:
    """A message of type `name` with the given fields, every other field zero (as a ROS 2
    message's default constructor leaves it). Fixed-size float arrays may be given as any
    sequence; they are stored as the NumPy arrays rosbags serializes. (Default arrays are
    shared between messages: treat built messages as read-only.)"""
    cls, defaults, dtypes = _defaults(name)
    unknown = fields.keys() - defaults.keys()
    if unknown:
        raise SwerveError(f"ros2: {name}: unknown field(s) {', '.join(sorted(unknown))}")
    for field_name, value in fields.items():
        dtype = dtypes.get(field_name)
        if dtype is not None and not isinstance(value, np.ndarray):
            fields[field_name] = np.asarray(value, dtype)
    return cls(**{**defaults, **fields})
