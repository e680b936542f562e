"""Heartbeats from the moment `swerve sitl` has its ports, while the flight kernels load.

PX4 SITL heartbeats within a second of launch; loading (or, on a cold cache, compiling) the
jitted physics takes longer. So the links are bound first and a thread sends PX4's boot
HEARTBEAT (system status BOOT, Hold, disarmed) on each at 1 Hz until the node takes the
sockets over. What clients send meanwhile waits in the sockets' buffers and is answered
once the node runs. Only light imports here: this runs before numba is imported.
"""

from __future__ import annotations

import contextlib
import socket
import threading
from collections.abc import Sequence

from pymavlink.dialects.v20 import common as mavlink

from sitl.autopilot.modes import LOITER
from sitl.endpoint import LinkConfig, bind_link_socket

PERIOD_S = 1.0  # PX4's HEARTBEAT rate on every link


class BootBeacon:
    """Bound link sockets and a thread heartbeating on them; `stop` before the node sends."""

    def __init__(
        self, links: Sequence[LinkConfig], system_id: int, signing_key: bytes | None = None
    ) -> None:
        self.links = tuple(links)
        self.signing_key = signing_key
        self.sockets: list[socket.socket] = []
        try:
            for lc in self.links:
                self.sockets.append(bind_link_socket(lc))
        except BaseException:
            self.close()
            raise
        self._mav = mavlink.MAVLink(None, srcSystem=system_id, srcComponent=1)
        if signing_key is not None:
            self._mav.signing.secret_key = signing_key
            self._mav.signing.sign_outgoing = True
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="boot-heartbeat", daemon=True)
        self._thread.start()

    def _heartbeat(self) -> bytes:
        return mavlink.MAVLink_heartbeat_message(
            mavlink.MAV_TYPE_QUADROTOR,
            mavlink.MAV_AUTOPILOT_PX4,
            LOITER.base_mode(False),
            LOITER.custom_mode,
            mavlink.MAV_STATE_BOOT,
            3,
        ).pack(self._mav)

    def _run(self) -> None:
        while not self._stop.is_set():
            data = self._heartbeat()
            for lc, sock in zip(self.links, self.sockets, strict=True):
                with contextlib.suppress(OSError):  # nobody listening yet: keep sending
                    sock.sendto(data, lc.remote)
            self._stop.wait(PERIOD_S)

    def stop(self) -> list[socket.socket]:
        """End the heartbeats; the sockets (still bound) are the caller's from now on."""
        self._stop.set()
        self._thread.join(2.0)
        return self.sockets

    def close(self) -> None:
        """End the heartbeats and release the ports (start-up failed)."""
        if hasattr(self, "_stop"):
            self.stop()
        for s in self.sockets:
            s.close()
        self.sockets = []
