"""The SITL's own MAVLink 2 packer and its UDP link against pymavlink's parser."""

from __future__ import annotations

import socket
import time

from pymavlink.dialects.v20 import common as mavlink

from bridge.mavlink import signing_secret
from sitl.autopilot import telemetry
from sitl.autopilot.geo import Home
from sitl.autopilot.modes import LOITER
from sitl.endpoint import LinkConfig, MavlinkLink, pack_v2


def _frame() -> telemetry.TelemetryFrame:
    nan = float("nan")
    return telemetry.TelemetryFrame(
        time_us=1_234_567,
        position=(1.0, -2.0, -3.0),
        velocity=(0.5, 0.25, -0.1),
        acceleration=(0.0, 0.1, 0.0),
        quaternion=(0.99, 0.01, 0.02, 0.1),
        rates=(0.01, -0.02, 0.3),
        armed=True,
        mode=LOITER,
        landed_state=2,
        system_status=4,
        health_ok=True,
        home=Home(),
        battery_cells=4,
        throttle=0.5,
        motors=(0.5, 0.51, 0.49, 0.5),
        target=telemetry.Target((nan,) * 3, (0.0, 1.0, 0.0), (nan,) * 3, 0.5, nan),
        mission_seq=0,
        mission_count=0,
    )


def test_pack_v2_is_byte_identical_to_pymavlink() -> None:
    mav = mavlink.MAVLink(None, srcSystem=7, srcComponent=1)
    frame = _frame()
    msgs = [build(frame) for build in telemetry.BUILDERS.values()]
    msgs += [
        telemetry.autopilot_version(frame, 7),
        mavlink.MAVLink_statustext_message(4, b"Failsafe activated"),
        mavlink.MAVLink_param_value_message(b"MPC_XY_VEL_MAX", 12.0, 9, 90, 3),
        mavlink.MAVLink_command_ack_message(400, 0, 0, 0, 255, 190),
    ]
    for i, msg in enumerate(msgs):
        mav.seq = i
        assert pack_v2(msg, i, 7, 1) == msg.pack(mav), msg.get_type()


def test_link_drops_garbage_and_batches_replies() -> None:
    peer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    peer.bind(("127.0.0.1", 0))
    peer.settimeout(1.0)
    link = MavlinkLink(LinkConfig("t", ("127.0.0.1", 0), peer.getsockname()), 9)
    target = link.sock.getsockname()
    wire = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    good = mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(wire)
    for datagram in (b"\x00garbage", good[:-3], good[:-1] + b"\x00", good + good):
        peer.sendto(datagram, target)
    time.sleep(0.05)
    msgs = link.receive(100)
    assert [m.get_type() for m in msgs] == ["HEARTBEAT", "HEARTBEAT"]
    assert link.stats.garbage >= 3 and link.stats.received == 2
    link.send_many([mavlink.MAVLink_statustext_message(6, b"x" * 40) for _ in range(50)])
    parser = mavlink.MAVLink(None)
    got, datagrams = 0, 0
    while got < 50:
        got += len(parser.parse_buffer(peer.recv(65535)) or [])
        datagrams += 1
    assert datagrams < 10  # batched up to the MTU
    link.close()
    peer.close()


def test_signing_link_accepts_only_signed_packets() -> None:
    key = signing_secret("passphrase")
    link = MavlinkLink(LinkConfig("s", ("127.0.0.1", 0), ("127.0.0.1", 9)), 9, key)
    target = link.sock.getsockname()
    peer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    unsigned = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    signed = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    signed.signing.secret_key = key
    signed.signing.sign_outgoing = True
    signed.signing.timestamp = int((time.time() - 1420070400) * 1e5)  # replay window: now
    cmd = mavlink.MAVLink_command_long_message(9, 1, 512, 0, 148, 0, 0, 0, 0, 0, 0)
    peer.sendto(cmd.pack(unsigned), target)
    peer.sendto(mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3).pack(unsigned), target)
    peer.sendto(cmd.pack(signed), target)
    time.sleep(0.05)
    assert [m.get_type() for m in link.receive(10)] == ["HEARTBEAT", "COMMAND_LONG"]
    assert link.stats.rejected_unsigned == 1
    link.close()
    peer.close()


def _signer(key: bytes, system: int = 255, component: int = 190) -> mavlink.MAVLink:
    mav = mavlink.MAVLink(None, srcSystem=system, srcComponent=component)
    mav.signing.secret_key = key
    mav.signing.sign_outgoing = True
    mav.signing.timestamp = int((time.time() - 1420070400) * 1e5)
    return mav


def _receive(link: MavlinkLink, want: int) -> list:
    got: list = []
    deadline = time.monotonic() + 2.0
    while len(got) < want and time.monotonic() < deadline:
        got += link.receive(10)
        time.sleep(0.01)
    return got


def test_a_forged_far_future_signature_does_not_lock_the_client_out() -> None:
    key = signing_secret("passphrase")
    link = MavlinkLink(LinkConfig("s", ("127.0.0.1", 0), ("127.0.0.1", 9)), 9, key)
    target = link.sock.getsockname()
    peer = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    client = _signer(key)
    attacker = _signer(signing_secret("not the key"))  # same stream: link 0, 255/190
    attacker.signing.timestamp = client.signing.timestamp + 10**12  # ~4 months ahead
    cmd = mavlink.MAVLink_command_long_message(9, 1, 512, 0, 148, 0, 0, 0, 0, 0, 0)
    peer.sendto(cmd.pack(client), target)
    assert [m.get_type() for m in _receive(link, 1)] == ["COMMAND_LONG"]
    peer.sendto(cmd.pack(attacker), target)
    time.sleep(0.05)
    assert link.receive(10) == [] and link.stats.rejected_unsigned == 1
    peer.sendto(cmd.pack(client), target)  # the client's next command is still accepted
    assert [m.get_type() for m in _receive(link, 1)] == ["COMMAND_LONG"]
    replay = cmd.pack(client)
    peer.sendto(replay, target)
    peer.sendto(replay, target)  # a replay of a genuine packet is still refused
    assert len(_receive(link, 3)) == 1
    link.close()
    peer.close()


def test_an_unsigned_heartbeat_does_not_move_a_signing_link() -> None:
    key = signing_secret("passphrase")
    client = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    intruder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    for s in (client, intruder):
        s.bind(("127.0.0.1", 0))
        s.settimeout(1.0)
    link = MavlinkLink(LinkConfig("s", ("127.0.0.1", 0), ("127.0.0.1", 9)), 9, key)
    target = link.sock.getsockname()
    heartbeat = mavlink.MAVLink_heartbeat_message(6, 8, 0, 0, 0, 3)
    client.sendto(heartbeat.pack(_signer(key)), target)
    _receive(link, 1)
    assert link.remote == client.getsockname()
    unsigned = mavlink.MAVLink(None, srcSystem=200, srcComponent=190)
    intruder.sendto(heartbeat.pack(unsigned), target)
    assert [m.get_type() for m in _receive(link, 1)] == ["HEARTBEAT"]  # accepted, unsigned
    assert link.remote == client.getsockname()  # but the telemetry stays with the client
    link.send(mavlink.MAVLink_statustext_message(6, b"still yours"))
    assert b"still yours" in client.recv(65535)
    link.close()
    client.close()
    intruder.close()
