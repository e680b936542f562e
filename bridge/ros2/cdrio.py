"""A minimal little-endian XCDR1 writer and reader for the per-step messages of swerve.

rosbags' generic codec builds and walks one Python object per field; perception, truth and
plan messages hold arrays of all-float64 rows, which CDR lays out as plain contiguous
float64 (a row of 8-byte fields has no padding inside it). These write and read those rows
as one NumPy block. Alignment counts from the end of the 4-byte encapsulation header, as in
CDR; the tests compare every message against rosbags' bytes.
"""

from __future__ import annotations

import struct

import numpy as np

from bridge.ros2.types import CdrDecodeError

HEADER = b"\x00\x01\x00\x00"  # CDR_LE, options 0
_U32 = struct.Struct("<I")
_TIME = struct.Struct("<iI")
_F32 = np.dtype("<f4")
_F64 = np.dtype("<f8")
MAX_SEQUENCE = 1 << 20  # elements: anything longer in a swerve message is not a real sample


class CdrError(CdrDecodeError):
    """A payload that does not hold the expected layout."""


class Writer:
    """Appends CDR fields to a buffer that starts with the encapsulation header."""

    __slots__ = ("buf",)

    def __init__(self) -> None:
        self.buf = bytearray(HEADER)

    def align(self, size: int) -> None:
        pad = -(len(self.buf) - 4) % size
        if pad:
            self.buf += bytes(pad)

    def time(self, ns: int) -> None:
        self.align(4)
        sec, nanosec = divmod(int(ns), 1_000_000_000)
        self.buf += _TIME.pack(sec, nanosec)

    def u32(self, value: int) -> None:
        self.align(4)
        self.buf += _U32.pack(value)

    def string(self, text: str) -> None:
        raw = text.encode()
        self.u32(len(raw) + 1)
        self.buf += raw
        self.buf += b"\x00"

    def pack(self, fmt: struct.Struct, align: int, *values: object) -> None:
        self.align(align)
        self.buf += fmt.pack(*values)

    def f32_sequence(self, values: np.ndarray) -> None:
        self.u32(len(values))
        self.buf += np.ascontiguousarray(values, _F32).tobytes()

    def f64_rows(self, rows: np.ndarray) -> None:
        """A sequence of messages whose fields are all 8 bytes wide: (n, k) values."""
        self.u32(len(rows))
        if len(rows):
            self.align(8)
            self.buf += np.ascontiguousarray(rows, _F64).tobytes()

    def f64_flat(self, values: list[float], width: int) -> None:
        """The same from a flat Python list (faster than NumPy for a handful of rows)."""
        self.u32(len(values) // width)
        if values:
            self.align(8)
            self.buf += struct.pack(f"<{len(values)}d", *values)

    def bytes(self) -> bytes:
        return bytes(self.buf)


class Reader:
    """Reads CDR fields from a payload, checking every length against what is left."""

    __slots__ = ("data", "pos")

    def __init__(self, data: bytes) -> None:
        if len(data) < 4 or data[:4] != HEADER:
            raise CdrError(f"not a little-endian CDR header ({data[:4].hex()})")
        self.data, self.pos = data, 4

    def align(self, size: int) -> None:
        self.pos += -(self.pos - 4) % size

    def _take(self, n: int) -> int:
        start = self.pos
        if start + n > len(self.data):
            raise CdrError(f"truncated: {n} bytes wanted at {start}, {len(self.data)} in all")
        self.pos = start + n
        return start

    def unpack(self, fmt: struct.Struct, align: int) -> tuple:
        self.align(align)
        return fmt.unpack_from(self.data, self._take(fmt.size))

    def time_ns(self) -> int:
        sec, nanosec = self.unpack(_TIME, 4)
        return sec * 1_000_000_000 + nanosec

    def u32(self) -> int:
        return self.unpack(_U32, 4)[0]

    def count(self) -> int:
        n = self.u32()
        if n > MAX_SEQUENCE:
            raise CdrError(f"sequence of {n} elements")
        return n

    def string(self) -> str:
        n = self.count()
        if n == 0:
            raise CdrError("string without its terminating NUL")
        start = self._take(n)
        if self.data[start + n - 1] != 0:
            raise CdrError("string without its terminating NUL")
        try:
            return self.data[start : start + n - 1].decode()
        except UnicodeDecodeError as exc:
            raise CdrError(f"string: {exc}") from None

    def f32_sequence(self) -> np.ndarray:
        n = self.count()
        start = self._take(4 * n)
        return np.frombuffer(self.data, _F32, n, start).astype(np.float64)

    def f64_rows(self, width: int) -> np.ndarray:
        n = self.count()
        if n:
            self.align(8)
        start = self._take(8 * width * n)
        return np.frombuffer(self.data, _F64, n * width, start).reshape(n, width)

    def f64_flat(self, width: int) -> tuple[float, ...]:
        n = self.count()
        if n:
            self.align(8)
        start = self._take(8 * width * n)
        return struct.unpack_from(f"<{width * n}d", self.data, start)

    def end(self) -> None:
        """CDR pads a sample to 4 bytes at most: anything more is not this type."""
        if len(self.data) - self.pos > 3:
            raise CdrError(f"{len(self.data) - self.pos} bytes after the message")
