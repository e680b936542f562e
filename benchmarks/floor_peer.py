"""The far side of `bench_lockstep`'s protocol-floor ping-pong: no simulator, no MAVLink.

    python -m benchmarks.floor_peer UDP_PORT REPLY_PORT ZENOH_ENDPOINT [WORK_S]
    python -m benchmarks.floor_peer zenoh - ZENOH_ENDPOINT [WORK_S]

Per UDP datagram received (the "token"), it spins WORK_S seconds (a SITL's step, default 0)
and does what a lockstepped SITL's step ends with, and nothing else: two Zenoh puts (a
detections-sized and a scan-sized payload, on the benchmark's own keys) and one UDP datagram
back (the telemetry). Exits after 3 s of silence.

`zenoh`: the shape of the ROS 2 link instead. The token is a Zenoh sample (a
TrajectorySetpoint's size, with rmw_zenoh's 33-byte attachment), handled on Zenoh's thread
as the SITL handles it; the telemetry goes back as a third put (a VehicleOdometry's size).
"""

from __future__ import annotations

import socket
import sys


def main(argv: list[str]) -> int:
    from benchmarks.timing import spin
    from bridge.zenoh import SessionConfig, open_session

    endpoint = argv[2]
    work = float(argv[3]) if len(argv) > 3 else 0.0
    session = open_session(SessionConfig(listen=(endpoint,)))
    small = session.declare_publisher("bench/floor/detections")
    large = session.declare_publisher("bench/floor/scan")
    if argv[0] == "zenoh":
        return _zenoh_peer(session, small, large, work)
    port, reply_port = int(argv[0]), int(argv[1])
    sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sock.bind(("127.0.0.1", port))
    sock.settimeout(3.0)
    try:
        while True:
            try:
                sock.recv(2048)
            except TimeoutError:
                return 0
            spin(work)
            small.put(b"d" * 170)
            large.put(b"s" * 2200)
            sock.sendto(b"t" * 230, ("127.0.0.1", reply_port))
    finally:
        sock.close()
        session.close()


def _zenoh_peer(session, small, large, work: float) -> int:
    import threading
    import time

    import zenoh

    from benchmarks.timing import spin

    odometry = session.declare_publisher("bench/floor/odometry")
    attachment = b"a" * 33
    last = [time.monotonic()]

    def on_token(_sample) -> None:
        last[0] = time.monotonic()
        spin(work)
        small.put(b"d" * 170, attachment=attachment)
        large.put(b"s" * 2200, attachment=attachment)
        odometry.put(b"o" * 240, attachment=attachment)

    sub = session.declare_subscriber(
        "bench/floor/token", zenoh.handlers.Callback(on_token, indirect=False)
    )
    try:
        while time.monotonic() - last[0] < 3.0:
            threading.Event().wait(0.2)
    finally:
        sub.undeclare()
        session.close()
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
