"""Salvage a flight log that was cut short (SIGKILL, power loss, full disk).

A recording that never reached `close()` has no summary, index or footer, but every chunk
the recorder flushed is complete on disk. `recover` reads records front to back, keeps the
schemas, channels, messages and metadata of every complete record, stops at the first
incomplete one, and writes them to a fresh, indexed file. The Go `mcap` CLI's
`mcap recover IN -o OUT` does the same job.
"""

from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Message, Metadata, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from bridge.errors import SwerveError


@dataclass(frozen=True)
class Recovery:
    messages: int
    channels: int
    complete: bool
    """True if the source already ended with a footer (nothing was lost)."""


def recover(source: str | Path, target: str | Path) -> Recovery:
    """Copy every complete record of `source` into a new, indexed MCAP file `target`."""
    source, target = Path(source), Path(target)
    try:
        stream = open(source, "rb")  # noqa: SIM115 (closed below)
    except OSError as exc:
        raise SwerveError(f"{source}: cannot read: {exc.strerror}") from None
    try:
        out = open(target, "wb")  # noqa: SIM115 (closed below)
    except OSError as exc:
        stream.close()
        raise SwerveError(f"{target}: cannot write the recovered log: {exc.strerror}") from None
    with stream, out:
        writer = Writer(out, compression=CompressionType.ZSTD)
        writer.start(library="swerve recover")
        schema_ids: dict[int, int] = {}
        channel_ids: dict[int, int] = {}
        messages = 0
        complete = False
        reader = StreamReader(stream, skip_magic=False)
        try:
            for record in reader.records:
                if isinstance(record, Schema):
                    schema_ids[record.id] = writer.register_schema(
                        record.name, record.encoding, record.data
                    )
                elif isinstance(record, Channel):
                    channel_ids[record.id] = writer.register_channel(
                        record.topic,
                        record.message_encoding,
                        schema_ids.get(record.schema_id, 0),
                        record.metadata,
                    )
                elif isinstance(record, Message) and record.channel_id in channel_ids:
                    writer.add_message(
                        channel_ids[record.channel_id],
                        record.log_time,
                        record.data,
                        record.publish_time,
                        record.sequence,
                    )
                    messages += 1
                elif isinstance(record, Metadata):
                    writer.add_metadata(record.name, record.metadata)
                elif isinstance(record, Footer):
                    complete = True
        except McapError as exc:
            if messages == 0 and not channel_ids:
                raise SwerveError(
                    f"{source}: not an MCAP file or nothing recoverable ({exc})"
                ) from None
        except (ValueError, OSError, EOFError, struct.error) as exc:  # truncated inside a record
            if messages == 0 and not channel_ids:
                raise SwerveError(f"{source}: nothing recoverable ({exc})") from None
        writer.finish()
    return Recovery(messages=messages, channels=len(channel_ids), complete=complete)
