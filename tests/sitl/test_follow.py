"""`--follow`: the newest pose of each read wins; older ones are dropped and counted."""

from __future__ import annotations

from pymavlink.dialects.v20 import common as mavlink

from sitl.follow import FollowStatus, newest


def parsed(sysid: int, *messages: object, compid: int = 1) -> list:
    """Messages as they arrive: packed by system `sysid` and parsed back (with headers)."""
    sender, parser = (
        mavlink.MAVLink(None, srcSystem=sysid, srcComponent=compid),
        mavlink.MAVLink(None),
    )
    data = b"".join(m.pack(sender) for m in messages)
    return parser.parse_buffer(data) or []


def lpn(ms: int, x: float = 0.0):
    return mavlink.MAVLink_local_position_ned_message(ms, x, 0.0, -1.0, 0.0, 0.0, 0.0)


def attitude(ms: int, yaw: float):
    return mavlink.MAVLink_attitude_message(ms, 0.0, 0.0, yaw, 0.0, 0.0, 0.1)


def test_the_newest_pose_by_the_vehicle_clock_wins() -> None:
    # 140 ms overtook 120 ms on the way: time never moves back
    news = newest(parsed(2, lpn(100, 1.0), lpn(140, 3.0), lpn(120, 2.0), attitude(130, 0.5)), 2)
    assert news.position.time_boot_ms == 140 and news.position.x == 3.0
    assert news.attitude.yaw == 0.5
    assert news.stale == 2


def test_other_systems_and_components_are_not_the_vehicle() -> None:
    messages = parsed(3, lpn(900)) + parsed(2, lpn(50), compid=191) + parsed(2, lpn(40))
    news = newest(messages, 2)
    assert news.position.time_boot_ms == 40 and news.stale == 0


def test_a_read_without_a_pose_changes_nothing() -> None:
    news = newest(parsed(2, attitude(10, 1.0)), 2)
    assert news.position is None and news.stale == 0 and news.attitude.yaw == 1.0
    assert newest([], 2) == newest(parsed(5, lpn(1)), 2)


def test_the_status_is_a_follow_status_message_with_every_figure() -> None:
    from bridge.ros2 import topics
    from bridge.ros2.types import decode, encode

    status = FollowStatus(12.5, behind_s=0.04, latency_s=0.001, poses=10, stale=3, max_behind_s=2.5)
    wire = encode(status.to_message(), topics.FOLLOW.type)
    back = decode(wire, topics.FOLLOW.type)
    assert (back.stamp.sec, back.stamp.nanosec) == (12, 500_000_000)
    assert (back.behind_s, back.latency_s, back.poses, back.stale, back.max_behind_s) == (
        0.04, 0.001, 10, 3, 2.5,
    )  # fmt: skip
