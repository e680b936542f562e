"""swerve's own .msg files against PX4's: same RIHS01 hashes; CDR through rosbags."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from bridge.errors import SwerveError
from bridge.ros2 import types
from bridge.ros2.topics import TOPICS

PX4_REFERENCE = Path(__file__).resolve().parents[2] / "fixtures" / "px4-msgs"
PX4_TYPES = [name for name in types.msg_files() if name.startswith("px4_msgs/")]


@pytest.mark.parametrize("name", PX4_TYPES)
def test_each_px4_message_hashes_as_px4s_own_definition(name: str) -> None:
    reference = get_typestore(Stores.ROS2_JAZZY)
    short = name.rsplit("/", 1)[1]
    text = (PX4_REFERENCE / f"{short}.msg").read_text()
    reference.register(get_types_from_msg(text, name))
    assert types.type_hash(name) == reference.hash_rihs01(name)
    assert types.type_hash(name).startswith("RIHS01_") and len(types.type_hash(name)) == 71


def test_every_px4_type_the_topic_table_names_is_shipped() -> None:
    px4 = {t.type for t in TOPICS if t.type.startswith("px4_msgs/")}
    assert px4 <= set(PX4_TYPES)
    assert len(PX4_TYPES) == 10


# The RIHS01 hashes ROS 2 Jazzy's own packages announce for the standard types swerve
# publishes (as `ros2 topic info -v` prints them; rmw_zenoh keys carry them).
JAZZY_HASHES = {
    "sensor_msgs/msg/LaserScan": "64c191398013af96509d518dac71d5164f9382553fce5c1f8cca5be7924bd828",
    "tf2_msgs/msg/TFMessage": "e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087",
    "nav_msgs/msg/Path": "1957a5bb3cee5da65c4e52e52b65a93df227efce4c20f8458b36e73066ca334b",
    "visualization_msgs/msg/MarkerArray": (
        "86cb8800b6fb05b5eff1abd7a56f62a5641d3ae9a1c29e78e67e704f1d067dcf"
    ),
}


@pytest.mark.parametrize("name", sorted(JAZZY_HASHES))
def test_standard_types_are_jazzys(name: str) -> None:
    assert types.type_hash(name) == f"RIHS01_{JAZZY_HASHES[name]}"


def test_every_standard_type_of_the_topic_table_has_its_jazzy_hash() -> None:
    standard = {t.type for t in TOPICS if not t.type.startswith(("px4_msgs/", "swerve_msgs/"))}
    assert standard <= set(JAZZY_HASHES)


def test_dds_names_both_ways() -> None:
    dds = types.dds_type_name("px4_msgs/msg/VehicleOdometry")
    assert dds == "px4_msgs::msg::dds_::VehicleOdometry_"
    assert types.ros_type_name(dds) == "px4_msgs/msg/VehicleOdometry"
    with pytest.raises(SwerveError, match="not a DDS type name"):
        types.ros_type_name("px4_msgs/msg/VehicleOdometry")


def test_cdr_round_trip_keeps_nan_and_header() -> None:
    cls = types.msg_class("px4_msgs/msg/TrajectorySetpoint")
    nan3 = [math.nan] * 3
    import numpy as np

    sp = cls(
        timestamp=1_500_000,
        position=np.array([1.0, 2.0, -3.0], np.float32),
        velocity=np.array(nan3, np.float32),
        acceleration=np.array(nan3, np.float32),
        jerk=np.array(nan3, np.float32),
        yaw=0.5,
        yawspeed=math.nan,
    )
    raw = types.encode(sp, "px4_msgs/msg/TrajectorySetpoint")
    assert raw[:4] == b"\x00\x01\x00\x00"  # CDR little-endian, XCDR1
    assert len(raw) == 4 + 8 + 4 * 12 + 8
    back = types.decode(raw, "px4_msgs/msg/TrajectorySetpoint")
    assert back.timestamp == 1_500_000 and list(back.position) == [1.0, 2.0, -3.0]
    assert math.isnan(back.velocity[0]) and math.isnan(back.yawspeed)


@pytest.mark.parametrize("cut", [0, 3, 4, 11, 30])
def test_truncated_cdr_is_a_decode_error(cut: int) -> None:
    cls = types.msg_class("px4_msgs/msg/VehicleCommand")
    raw = types.encode(
        cls(0, 1.0, 0, 0, 0, 0, 0, 0, 400, 1, 1, 255, 190, 0, True),
        "px4_msgs/msg/VehicleCommand",
    )
    with pytest.raises(types.CdrDecodeError):
        types.decode(raw[:cut], "px4_msgs/msg/VehicleCommand")


def test_message_definition_is_ros2msg_with_dependencies() -> None:
    text = types.message_definition("swerve_msgs/msg/Detections")
    assert "swerve_msgs/Detection[] items" in text
    assert "MSG: builtin_interfaces/Time" in text and "MSG: swerve_msgs/Detection" in text
