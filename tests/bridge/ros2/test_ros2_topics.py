"""PX4's topic names, versions and namespaces; rmw_zenoh's keys and QoS tokens."""

from __future__ import annotations

import pytest

from bridge.errors import SwerveError
from bridge.ros2 import qos
from bridge.ros2.topics import (
    TRAJECTORY_SETPOINT,
    VEHICLE_LOCAL_POSITION,
    VEHICLE_ODOMETRY,
    VEHICLE_STATUS,
    Graph,
    check_domain,
    check_namespace,
)


def test_versioned_topics_carry_their_suffix() -> None:
    g = Graph()
    assert g.topic_name(VEHICLE_STATUS) == "/fmu/out/vehicle_status_v1"
    assert g.topic_name(VEHICLE_LOCAL_POSITION) == "/fmu/out/vehicle_local_position_v1"
    assert g.topic_name(VEHICLE_ODOMETRY) == "/fmu/out/vehicle_odometry"


def test_keys_are_rmw_zenohs() -> None:
    key = Graph(domain=3).key(TRAJECTORY_SETPOINT)
    domain, *name, dds, rihs = key.split("/")
    assert domain == "3" and name == ["fmu", "in", "trajectory_setpoint"]
    assert dds == "px4_msgs::msg::dds_::TrajectorySetpoint_"
    assert rihs.startswith("RIHS01_") and len(rihs) == 71


def test_instance_namespaces_are_px4s() -> None:
    assert Graph.for_instance(0).topic_name(VEHICLE_STATUS) == "/fmu/out/vehicle_status_v1"
    one = Graph.for_instance(1)
    assert one.topic_name(VEHICLE_STATUS) == "/px4_1/fmu/out/vehicle_status_v1"
    assert one.key(VEHICLE_STATUS).startswith("0/px4_1/fmu/out/vehicle_status_v1/")
    assert Graph.for_instance(2, namespace="/").namespace == ""


@pytest.mark.parametrize("bad", [-1, 233, 1000, True, "0"])
def test_bad_domain_is_one_line_error(bad) -> None:
    with pytest.raises(SwerveError, match=r"^--domain: expected a ROS 2 domain id 0-232"):
        check_domain(bad)


@pytest.mark.parametrize("bad", ["px4_1", "/1px4", "/px4 1", "//x", "/a/b*", "/ä"])
def test_bad_namespace_is_one_line_error(bad: str) -> None:
    with pytest.raises(SwerveError, match=r"^--namespace: expected a ROS 2 namespace"):
        check_namespace(bad)


def test_qos_token_encoding_elides_defaults_as_rmw_zenoh() -> None:
    assert qos.Qos().encode() == "::,:,:,:,,"
    assert qos.SENSOR.encode() == "2::,5:,:,:,,"
    assert qos.Qos(qos.RELIABILITY_RELIABLE, qos.DURABILITY_TRANSIENT_LOCAL).encode() == (
        ":1:,:,:,:,,"
    )
