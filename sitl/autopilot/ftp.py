"""A MAVLink FTP responder that has no files: every request gets a NAK.

PX4 serves parameters and metadata over MAVLink FTP; clients such as MAVProxy try it first.
Answering at once (FileNotFound for opens, UnknownCommand otherwise) makes them fall back to
the parameter protocol immediately instead of waiting for a timeout.
"""

from __future__ import annotations

import struct
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

OP_NAK = 129
OPEN_OPS = frozenset({4, 6, 12, 13})  # OpenFileRO, CreateFile, CalcFileCRC32, OpenFileWO
ERR_UNKNOWN_COMMAND, ERR_FILE_NOT_FOUND = 7, 10
_HEADER = struct.Struct("<HBBBBBBI")


def nak(msg: Any, system_id: int) -> Any | None:
    """The NAK answering a FILE_TRANSFER_PROTOCOL request (None if not addressed to us)."""
    if msg.target_system not in (0, system_id) or msg.target_component not in (0, 1):
        return None
    payload = bytes(msg.payload)
    if len(payload) < _HEADER.size:
        return None
    seq, session, opcode, _size, _req, _burst, _pad, offset = _HEADER.unpack_from(payload)
    if opcode in (0, OP_NAK, 128):  # None, NAK, ACK: not requests
        return None
    error = ERR_FILE_NOT_FOUND if opcode in OPEN_OPS else ERR_UNKNOWN_COMMAND
    head = _HEADER.pack((seq + 1) & 0xFFFF, session, OP_NAK, 1, opcode, 0, 0, offset)
    body = head + bytes([error])
    data = list(body + bytes(251 - len(body)))
    return mavlink.MAVLink_file_transfer_protocol_message(
        0, msg.get_srcSystem(), msg.get_srcComponent(), data
    )
