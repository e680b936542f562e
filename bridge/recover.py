"""Salvage a flight log that was cut short (SIGKILL, power loss, full disk) or damaged.

A recording that never reached `close()` has no summary, index or footer, but every chunk
the recorder flushed is complete on disk; a copied or stored log may also have flipped bits.
`recover` walks the data section record by record and keeps what is provably intact:

- a chunk counts only if it decompresses to its stated size and matches its CRC; a chunk
  that does not is skipped and counted, and the walk goes on with the next one;
- where the framing itself is lost (a flipped length or opcode), the walk resynchronises on
  the next record that parses whole (a chunk: decompresses and matches its CRC);
- the data section ends at DATA_END: the summary that follows repeats the schemas and
  channels (they fill in for a skipped chunk that held their only copy), nothing else.

The salvage is written to a temporary file next to the target and renamed into place, so
a recovery that fails leaves nothing behind. The Go `mcap` CLI's `mcap recover` does the
same job.
"""

from __future__ import annotations

import contextlib
import mmap
import os
import struct
import tempfile
import zlib
from dataclasses import dataclass, field
from io import BytesIO
from pathlib import Path
from typing import BinaryIO

import zstandard
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Attachment, Channel, Message, Metadata, Schema
from mcap.writer import CompressionType, Writer

from bridge.errors import SwerveError

MAGIC = b"\x89MCAP0\r\n"
HEAD = 9  # opcode (1) + record length (8)
MAX_CHUNK_BYTES = 1 << 30  # an uncompressed size past this is a flipped bit, not a chunk
_KNOWN = frozenset(int(op) for op in Opcode)
_COMPRESSIONS = ("", "zstd", "lz4")
# What a damaged record's parse can raise: mcap's own errors, short or garbled fields,
# bad UTF-8 in a string, a length past any buffer, a corrupt compressed frame.
_CORRUPT = (
    McapError,
    ValueError,
    OverflowError,
    struct.error,
    EOFError,
    zstandard.ZstdError,
    RuntimeError,
)


@dataclass(frozen=True)
class Recovery:
    messages: int
    channels: int
    complete: bool
    """True if the source was whole: it ended with a footer and nothing was skipped."""
    corrupt_chunks: int = 0
    """Chunks skipped because they did not decompress or failed their CRC."""
    lost_bytes: int = 0
    """Bytes outside any readable record: corrupt chunks, lost framing, a cut-off tail."""
    orphans: int = 0
    """Messages dropped because their channel's definition was lost."""


@dataclass
class Salvage:
    """Everything readable in one MCAP file's data section, in file order."""

    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    messages: list[Message] = field(default_factory=list)
    metadata: list[Metadata] = field(default_factory=list)
    attachments: list[Attachment] = field(default_factory=list)
    loose: list[Message] = field(default_factory=list)
    """Messages outside any chunk: no CRC covers them (see `settle`)."""
    chunked: bool = False
    corrupt_chunks: int = 0
    lost_bytes: int = 0
    footer: bool = False

    def settle(self) -> Salvage:
        """Keep messages outside chunks only in a file without chunks. In a chunked file (the
        recorder chunks every message) a loose one has no CRC and is most likely another
        record hit by a flipped bit: a MessageIndex whose opcode flipped parses as a
        Message of a real channel and time, with garbage for data."""
        if not self.chunked:
            self.messages.extend(self.loose)
        self.loose = []
        return self

    def add(self, record: object) -> None:
        if isinstance(record, Schema):
            self.schemas.setdefault(record.id, record)
        elif isinstance(record, Channel):
            self.channels.setdefault(record.id, record)
        elif isinstance(record, Message):
            self.messages.append(record)
        elif isinstance(record, Metadata):
            self.metadata.append(record)
        elif isinstance(record, Attachment):
            self.attachments.append(record)


class _Corrupt(Exception):
    """A record whose bytes do not hold what its header says."""


def _u64(data: bytes | mmap.mmap, pos: int) -> int:
    return struct.unpack_from("<Q", data, pos)[0]


def _parse(opcode: int, body: bytes) -> object | None:
    """One record from exactly `body` (None: a kind recovery does not keep)."""
    stream = ReadDataStream(BytesIO(body))
    try:
        if opcode == Opcode.SCHEMA:
            record: object = Schema.read(stream)
        elif opcode == Opcode.CHANNEL:
            record = Channel.read(stream)
        elif opcode == Opcode.MESSAGE:
            if len(body) < 22:
                raise _Corrupt("message shorter than its header")
            record = Message.read(stream, len(body))
        elif opcode == Opcode.METADATA:
            record = Metadata.read(stream)
        elif opcode == Opcode.ATTACHMENT:
            record = Attachment.read(stream)
        else:
            return None
    except _CORRUPT as exc:
        raise _Corrupt(str(exc)) from None
    if stream.count != len(body):  # a string or map length that ran past the record
        raise _Corrupt(f"record of {len(body)} bytes parsed as {stream.count}")
    return record


def _chunk_records(body: bytes) -> list[object]:
    """The records of one chunk, all or none: raises `_Corrupt` unless it is intact."""
    try:
        start, end, size, crc, name_len = struct.unpack_from("<QQQII", body, 0)
        if name_len > 8:
            raise _Corrupt("compression name too long")
        pos = 32 + name_len
        compression = body[32:pos].decode()
        (data_len,) = struct.unpack_from("<Q", body, pos)
    except (struct.error, UnicodeDecodeError) as exc:
        raise _Corrupt(str(exc)) from None
    pos += 8
    if compression not in _COMPRESSIONS or pos + data_len != len(body):
        raise _Corrupt("chunk header does not match its length")
    if size > MAX_CHUNK_BYTES or start > end:
        raise _Corrupt("implausible chunk header")
    data = _decompress(compression, body[pos:], size)
    if crc and zlib.crc32(data) != crc:
        raise _Corrupt("chunk CRC mismatch")
    records, at = [], 0
    while at < len(data):
        if at + HEAD > len(data):
            raise _Corrupt("record header cut off inside a chunk")
        opcode, length = data[at], _u64(data, at + 1)
        if at + HEAD + length > len(data):
            raise _Corrupt("record runs past the end of its chunk")
        record = _parse(opcode, data[at + HEAD : at + HEAD + length])
        if record is not None:
            records.append(record)
        at += HEAD + length
    return records


def _decompress(compression: str, data: bytes, size: int) -> bytes:
    try:
        if compression == "zstd":
            out = zstandard.ZstdDecompressor().decompress(data, max_output_size=size)
        elif compression == "lz4":
            import lz4.frame

            out = lz4.frame.decompress(data)
        else:
            out = data
    except _CORRUPT as exc:
        raise _Corrupt(f"chunk does not decompress: {exc}") from None
    if len(out) != size:
        raise _Corrupt("chunk decompresses to the wrong size")
    return out


def _record_at(data: bytes | mmap.mmap, pos: int) -> tuple[int, int] | None:
    """(opcode, end) of a well-framed record at `pos`, or None."""
    if pos + HEAD > len(data) or data[pos] not in _KNOWN:
        return None
    end = pos + HEAD + _u64(data, pos + 1)
    return (data[pos], end) if end <= len(data) else None


def _intact_at(data: bytes | mmap.mmap, pos: int) -> bool:
    """A record starts at `pos` and parses whole: where to pick the walk up after damage."""
    framed = _record_at(data, pos)
    if framed is None:
        return False
    opcode, end = framed
    body = bytes(data[pos + HEAD : end])
    try:
        if opcode == Opcode.CHUNK:
            _chunk_records(body)
            return True
        if opcode == Opcode.DATA_END:
            return len(body) == 4
        if opcode in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.METADATA, Opcode.ATTACHMENT):
            _parse(opcode, body)
            # Short records could match by chance: the next one must be framed too.
            return end == len(data) or _record_at(data, end) is not None
    except _Corrupt:
        return False
    return False


def _resync(data: bytes | mmap.mmap, pos: int) -> int:
    """The first offset after `pos` where an intact record starts (len(data): none)."""
    at = pos + 1
    while at < len(data):
        if data[at] in _KNOWN and _intact_at(data, at):
            return at
        at += 1
    return len(data)


def scan(data: bytes | mmap.mmap) -> Salvage:
    """Read every intact record of an MCAP file's data section (the magic included)."""
    if bytes(data[: len(MAGIC)]) != MAGIC:
        raise _Corrupt("no MCAP magic at the start")
    found = Salvage()
    pos, size = len(MAGIC), len(data)
    while pos < size:
        framed = _record_at(data, pos)
        if framed is None:
            nxt = _resync(data, pos)
            found.lost_bytes += nxt - pos
            pos = nxt
            continue
        opcode, end = framed
        if opcode == Opcode.DATA_END:
            _read_summary(data, end, found)
            return found.settle()
        body = bytes(data[pos + HEAD : end])
        try:
            if opcode == Opcode.CHUNK:
                for record in _chunk_records(body):
                    found.add(record)
                found.chunked = True
            elif isinstance(record := _parse(opcode, body), Message):
                found.loose.append(record)
            else:
                found.add(record)
        except _Corrupt:
            found.corrupt_chunks += opcode == Opcode.CHUNK
            # The length may be what was hit: look for the next record inside this one too.
            nxt = _resync(data, pos)
            found.lost_bytes += nxt - pos
            pos = nxt
            continue
        pos = end
    return found.settle()


def _read_summary(data: bytes | mmap.mmap, pos: int, found: Salvage) -> None:
    """Schemas and channels repeated in the summary; whether the file ends with its footer."""
    size = len(data)
    while (framed := _record_at(data, pos)) is not None:
        opcode, end = framed
        if opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            with contextlib.suppress(_Corrupt):
                found.add(_parse(opcode, bytes(data[pos + HEAD : end])))
        elif opcode == Opcode.FOOTER:
            found.footer = end + len(MAGIC) == size and bytes(data[end:]) == MAGIC
            return
        pos = end


def recover(source: str | Path, target: str | Path) -> Recovery:
    """Copy every intact record of `source` into a new, indexed MCAP file `target`.

    The copy goes to a temporary file beside `target`, renamed into place once complete:
    a recovery that fails, for whatever reason, leaves nothing behind."""
    source, target = Path(source), Path(target)
    try:
        fd, temp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    except OSError as exc:
        raise SwerveError(f"{target}: cannot write the recovered log: {exc.strerror}") from None
    try:
        with os.fdopen(fd, "wb") as out:
            result = _recover_into(source, out)
        os.replace(temp, target)
    except OSError as exc:
        raise SwerveError(f"{target}: cannot write the recovered log: {exc.strerror}") from None
    finally:
        Path(temp).unlink(missing_ok=True)
    return result


def _recover_into(source: Path, out: BinaryIO) -> Recovery:
    try:
        with open(source, "rb") as stream:
            if os.fstat(stream.fileno()).st_size == 0:
                raise SwerveError(f"{source}: not an MCAP file (empty)")
            with mmap.mmap(stream.fileno(), 0, access=mmap.ACCESS_READ) as data:
                found = scan(data)
    except OSError as exc:
        raise SwerveError(f"{source}: cannot read: {exc.strerror}") from None
    except _Corrupt as exc:
        raise SwerveError(f"{source}: not an MCAP file ({exc})") from None
    kept = [m for m in found.messages if m.channel_id in found.channels]
    if not kept and not found.channels:
        raise SwerveError(
            f"{source}: nothing recoverable ({found.corrupt_chunks} corrupt chunks, "
            f"{found.lost_bytes} unreadable bytes)"
        )
    _write(out, found, kept)
    return Recovery(
        messages=len(kept),
        channels=len(found.channels),
        complete=found.footer and not found.corrupt_chunks and not found.lost_bytes,
        corrupt_chunks=found.corrupt_chunks,
        lost_bytes=found.lost_bytes,
        orphans=len(found.messages) - len(kept),
    )


def _write(out: BinaryIO, found: Salvage, messages: list[Message]) -> None:
    writer = Writer(out, compression=CompressionType.ZSTD)
    writer.start(library="swerve recover")
    schema_ids = {
        sid: writer.register_schema(s.name, s.encoding, s.data)
        for sid, s in sorted(found.schemas.items())
    }
    channel_ids = {
        cid: writer.register_channel(
            c.topic, c.message_encoding, schema_ids.get(c.schema_id, 0), c.metadata
        )
        for cid, c in sorted(found.channels.items())
    }
    for m in messages:
        writer.add_message(
            channel_ids[m.channel_id], m.log_time, m.data, m.publish_time, m.sequence
        )
    for record in found.metadata:
        writer.add_metadata(record.name, record.metadata)
    for a in found.attachments:
        writer.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)
    writer.finish()
