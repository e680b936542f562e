"""A wake-up pipe from Zenoh's callback threads to the node's loop, and a wait on several fds.

The node waits on the MAVLink socket and on news from Zenoh at once, so Zenoh callbacks write
a byte into a pipe the loop can wait on. A `swerve fly --serve` process lives for thousands
of flights: the pipe must be closed with its flight, and a callback still running while it
closes must not write into a descriptor number the process has meanwhile given to another
file.
"""

from __future__ import annotations

import contextlib
import os
import select
import threading
from collections.abc import Iterable


class WakePipe:
    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._read, self._write = os.pipe()
        os.set_blocking(self._read, False)
        os.set_blocking(self._write, False)
        self._closed = False

    def notify(self) -> None:
        with self._lock:
            if self._closed:
                return
            with contextlib.suppress(BlockingIOError):  # full of wake-ups already
                os.write(self._write, b"!")

    def fileno(self) -> int:
        return self._read

    def drain(self) -> None:
        with contextlib.suppress(BlockingIOError):
            while os.read(self._read, 4096):
                pass

    def close(self) -> None:
        with self._lock:
            if self._closed:
                return
            self._closed = True
            os.close(self._read)
            os.close(self._write)


def wait_readable(fds: Iterable[int], timeout: float) -> None:
    """Block until one of `fds` is readable or `timeout` s pass. poll(2), not select(2):
    select cannot watch a descriptor numbered 1024 or above."""
    poller = select.poll()
    for fd in fds:
        poller.register(fd, select.POLLIN)
    with contextlib.suppress(InterruptedError):
        poller.poll(max(timeout, 0.0) * 1000.0)
