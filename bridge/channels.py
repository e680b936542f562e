"""The channels of a swerve flight log, and the sink interface that writes them.

A channel is named as DESIGN.md says: each Zenoh key is a channel of the same name with its
JSON Schema, `/mavlink` carries raw MAVLink 2 frames, `/scenario` the scenario as run. The
same specs feed the MCAP file and the live Foxglove server, so both show the same thing.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Protocol

from bridge.errors import SwerveError
from bridge.schemas.registry import TOPICS, split_key, topic_schema

MAVLINK_TOPIC = "/mavlink"
SCENARIO_TOPIC = "/scenario"
FORMAT_VERSION = 1
"""Version of the log layout; `swerve analyze` refuses files newer than it understands."""
METADATA_NAME = "swerve"
RECORDER_METADATA_NAME = "swerve.recorder"
RESULT_METADATA_NAME = "swerve.result"


@dataclass(frozen=True)
class ChannelSpec:
    """Everything a sink needs to declare a channel (MCAP terms: schema + channel)."""

    topic: str
    message_encoding: str
    schema_name: str = ""
    schema_encoding: str = ""
    schema_data: bytes = b""
    metadata: tuple[tuple[str, str], ...] = ()


class Sink(Protocol):
    """Where recorded messages go: an MCAP file, a live WebSocket server."""

    def add_channel(self, spec: ChannelSpec) -> int | None: ...

    def write(self, channel: int, data: bytes, log_time: int, publish_time: int) -> None: ...

    def write_metadata(self, name: str, data: dict[str, str]) -> None: ...

    def flush(self) -> None: ...

    def close(self) -> None: ...


def zenoh_channel(key: str) -> ChannelSpec:
    """The channel of a Zenoh key: its JSON Schema if the key is known, else schemaless JSON."""
    try:
        _vehicle, suffix = split_key(key)
    except SwerveError:
        suffix = ""
    if suffix not in TOPICS:
        return ChannelSpec(topic=key, message_encoding="json")
    schema = topic_schema(suffix)
    return ChannelSpec(
        topic=key,
        message_encoding="json",
        schema_name=schema.name,
        schema_encoding="jsonschema",
        schema_data=schema.data,
    )


def mavlink_channel(dialect: str = "common") -> ChannelSpec:
    """Raw MAVLink 2 frames, one frame per message; decode with the named dialect."""
    return ChannelSpec(
        topic=MAVLINK_TOPIC,
        message_encoding="mavlink",
        metadata=(("dialect", dialect), ("mavlink_version", "2.0"), ("framing", "frame")),
    )


SCENARIO_SCHEMA = {
    "title": "swerve.Scenario",
    "description": "The scenario as run (scenario YAML keys of DESIGN.md)",
    "type": "object",
    "properties": {
        "name": {"type": "string"},
        "seed": {"type": "integer"},
        "map": {"type": "object"},
        "obstacles": {"type": "object"},
        "vehicle": {"type": "object"},
        "sensor": {"type": "object"},
        "autonomy": {"type": "object"},
        "run": {"type": "object"},
    },
    "required": ["map", "vehicle"],
}


def scenario_channel() -> ChannelSpec:
    return ChannelSpec(
        topic=SCENARIO_TOPIC,
        message_encoding="json",
        schema_name=str(SCENARIO_SCHEMA["title"]),
        schema_encoding="jsonschema",
        schema_data=json.dumps(SCENARIO_SCHEMA, separators=(",", ":")).encode(),
    )
