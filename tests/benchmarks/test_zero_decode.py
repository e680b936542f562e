"""The zero-decode bound reads stamps from the bytes: it must read the ones the codecs would."""

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from benchmarks.zero_decode import odometry_ms, payload_ms
from bridge.ros2 import swervecdr as sc
from bridge.ros2 import topics
from bridge.ros2.swerve import wire
from bridge.schemas.perception import Detection, Detections, Scan
from bridge.schemas.registry import DETECTIONS


def _odometry(time_usec: int) -> mavlink.MAVLink_odometry_message:
    nan = [float("nan")] * 21
    return mavlink.MAVLink_odometry_message(
        time_usec, 1, 8, 1.0, 2.0, 3.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
        nan, nan, 0, 0, 0,
    )  # fmt: skip


def test_odometry_stamp_found_among_other_frames():
    mav = mavlink.MAVLink(None, srcSystem=30, srcComponent=1)
    status = mavlink.MAVLink_extended_sys_state_message(0, 2)
    datagram = status.pack(mav) + _odometry(4_200_000).pack(mav)
    assert odometry_ms(datagram) == 4200
    assert odometry_ms(status.pack(mav)) is None
    assert odometry_ms(b"\xfe\x09garbage") is None


def test_odometry_stamp_of_a_truncated_payload():
    # MAVLink 2 drops trailing zero bytes: here all but the stamp's two low bytes.
    zeros = [0.0] * 21
    odometry = mavlink.MAVLink_odometry_message(
        5_000, 0, 0, 0.0, 0.0, 0.0, [0.0] * 4, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, zeros, zeros, 0, 0, 0
    )
    frame = odometry.pack(mavlink.MAVLink(None))
    assert frame[1] == 2  # payload length
    assert odometry_ms(frame) == 5


def test_payload_stamps_of_real_messages():
    scan = Scan(12.3, (1.0, 2.0), np.zeros(3), np.ones(3), np.zeros(3, bool))
    assert payload_ms(topics.SCAN.type, sc.encode_scan(scan, 0.0, "base_link")) == 12300
    tf = sc.encode_pose_tf(12.3, 1.0, 2.0, -3.0, 0.0, child="base_link")
    assert payload_ms(topics.TF.type, tf) == 12300
    detections = Detections(0.1, (Detection((1.0, 2.0), 0.5),))
    assert payload_ms(topics.DETECTIONS.type, wire(DETECTIONS).encode(detections)) == 100
    assert payload_ms(topics.SCAN.type, b"\x00\x01\x00\x00") is None
