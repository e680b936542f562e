"""swerve's perception, truth and plan CDR: exactly rosbags' bytes, and back unchanged."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bridge.ros2 import swervecdr as sc
from bridge.ros2.cdrio import CdrError
from bridge.ros2.types import build, typestore
from bridge.schemas.perception import Detection, Detections, Scan
from bridge.schemas.plan import Plan, TrackedObstacles
from bridge.schemas.truth import CollisionEvent, SimTruth, VehicleTruth

real = st.floats(-1e6, 1e6, allow_nan=False)
stamps = st.integers(0, 10**9).map(lambda us: us / 1e6)  # whole microseconds, as the SITL


def _time(ns: int):
    return build("builtin_interfaces/msg/Time", sec=ns // 10**9, nanosec=ns % 10**9)


def _header(ns: int, frame: str):
    return build("std_msgs/msg/Header", stamp=_time(ns), frame_id=frame)


def _theirs(message, name: str) -> bytes:
    return bytes(typestore().serialize_cdr(message, name))


@settings(max_examples=40, deadline=None)
@given(
    stamp=stamps,
    yaw=st.floats(-math.pi, math.pi),
    ranges=st.lists(st.floats(0.0, 8.0), min_size=0, max_size=60),
    data=st.data(),
)
def test_scan_is_rosbags_laserscan(stamp, yaw, ranges, data) -> None:
    n = len(ranges)
    hits = data.draw(st.lists(st.booleans(), min_size=n, max_size=n))
    offsets = np.linspace(-0.7, 0.7, n) if n > 1 else np.zeros(n)
    ranges = np.where(hits, ranges, 8.0)  # a ray that hits nothing reads the sensor range
    scan = Scan(stamp, (3.0, 4.0), yaw + offsets, ranges, hits, 8.0)
    ours = sc.encode_scan(scan, yaw, "base_link")
    step = (offsets[-1] - offsets[0]) / (n - 1) if n > 1 else 0.0
    msg = build(
        "sensor_msgs/msg/LaserScan",
        header=_header(sc.stamp_ns(stamp), "base_link"),
        angle_min=float(scan.angles[0] - yaw) if n else 0.0,
        angle_max=float(scan.angles[-1] - yaw) if n else 0.0,
        angle_increment=step,
        range_max=8.0,
        ranges=np.where(scan.hits, scan.ranges, np.inf).astype(np.float32),
    )
    assert ours == _theirs(msg, "sensor_msgs/msg/LaserScan")
    back = sc.decode_scan(ours).in_pose(3.0, 4.0, yaw)
    assert back.stamp == stamp and back.origin == (3.0, 4.0)
    assert back.hits.tolist() == list(hits)
    assert np.allclose(back.ranges, scan.ranges, atol=1e-5)
    assert np.allclose(back.angles, scan.angles, atol=1e-5)


@settings(max_examples=30, deadline=None)
@given(stamp=stamps, x=real, y=real, z=real, yaw=st.floats(-3.1, 3.1))
def test_pose_tf_is_rosbags_tfmessage(stamp, x, y, z, yaw) -> None:
    ours = sc.encode_pose_tf(stamp, x, y, z, yaw, "map", "px4_1/base_link")
    q = build("geometry_msgs/msg/Quaternion", z=math.sin(yaw / 2), w=math.cos(yaw / 2))
    t = build(
        "geometry_msgs/msg/Transform",
        translation=build("geometry_msgs/msg/Vector3", x=x, y=y, z=z),
        rotation=q,
    )
    stamped = build(
        "geometry_msgs/msg/TransformStamped",
        header=_header(sc.stamp_ns(stamp), "map"),
        child_frame_id="px4_1/base_link",
        transform=t,
    )
    msg = build("tf2_msgs/msg/TFMessage", transforms=[stamped])
    assert ours == _theirs(msg, "tf2_msgs/msg/TFMessage")
    (back,) = sc.decode_tf(ours)
    assert (back.parent, back.child, back.x, back.y, back.z) == ("map", "px4_1/base_link", x, y, z)
    assert back.stamp_ns == sc.stamp_ns(stamp) and back.yaw == pytest.approx(yaw, abs=1e-12)


@settings(max_examples=30, deadline=None)
@given(stamp=stamps, rows=st.lists(st.tuples(real, real, real), max_size=8))
def test_detections_are_rosbags_and_exact(stamp, rows) -> None:
    dets = Detections(stamp, tuple(Detection((x, y), r) for x, y, r in rows))
    ours = sc.encode_detections(dets)
    items = [build("swerve_msgs/msg/Detection", x=x, y=y, radius=r) for x, y, r in rows]
    msg = build("swerve_msgs/msg/Detections", stamp=_time(sc.stamp_ns(stamp)), items=items)
    assert ours == _theirs(msg, "swerve_msgs/msg/Detections")
    assert sc.decode_detections(ours) == dets


def _truth(stamp: float, obstacles: list, collisions: list) -> SimTruth:
    o = np.array(obstacles, np.float64).reshape(-1, 5)
    return SimTruth(
        stamp,
        VehicleTruth((1.0, 2.0), (0.5, -0.5), 0.3, 3.0, 1.0, 0.1),
        o[:, :2],
        o[:, 2:4],
        o[:, 4],
        tuple(collisions),
        len(collisions) + 2,
    )


@settings(max_examples=30, deadline=None)
@given(
    stamp=stamps,
    obstacles=st.lists(st.tuples(real, real, real, real, real), max_size=6),
    kinds=st.lists(st.sampled_from(["static", "dynamic"]), max_size=3),
)
def test_truth_is_rosbags_and_exact(stamp, obstacles, kinds) -> None:
    collisions = [
        CollisionEvent(stamp, k, None if k == "static" else i, (1.5, 2.5))
        for i, k in enumerate(kinds)
    ]
    truth = _truth(stamp, obstacles, collisions)
    ours = sc.encode_truth(truth)
    msg = build(
        "swerve_msgs/msg/SimTruth",
        stamp=_time(sc.stamp_ns(stamp)),
        x=1.0, y=2.0, vx=0.5, vy=-0.5, yaw=0.3, yaw_rate=0.1, altitude=3.0, radius=1.0,
        obstacles=[
            build("swerve_msgs/msg/Obstacle", x=a, y=b, vx=c, vy=d, radius=e)
            for a, b, c, d, e in obstacles
        ],
        collisions=[
            build(
                "swerve_msgs/msg/Collision",
                time=_time(sc.stamp_ns(c.time)),
                kind=c.kind,
                obstacle=-1 if c.obstacle is None else c.obstacle,
                x=1.5,
                y=2.5,
            )
            for c in collisions
        ],
        collision_count=truth.collision_count,
    )  # fmt: skip
    assert ours == _theirs(msg, "swerve_msgs/msg/SimTruth")
    back = sc.decode_truth(ours)
    assert back.to_json() == truth.to_json()


def _plan(stamp: float, k: int, tracks: int) -> Plan:
    t = stamp + np.arange(k) * 0.1
    return Plan(
        stamp=stamp,
        status="ok",
        times=t,
        positions=np.column_stack((t, -t)),
        velocities=np.ones((k, 2)),
        yaws=np.linspace(0, 1, k),
        yaw=0.25,
        goal=(40.0, 41.0),
        tracks=TrackedObstacles(
            ids=np.arange(tracks),
            positions=np.full((tracks, 2), 3.0),
            velocities=np.zeros((tracks, 2)),
            radii=np.full(tracks, 0.8),
        ),
        cycle_time=0.004,
        planner="mpc",
        gaze="finean",
    )


@pytest.mark.parametrize(("k", "tracks"), [(0, 0), (1, 0), (12, 3)])
def test_plan_is_rosbags_and_exact(k: int, tracks: int) -> None:
    plan = _plan(1.25, k, tracks)
    ours = sc.encode_plan(plan)
    msg = build(
        "swerve_msgs/msg/Plan",
        stamp=_time(sc.stamp_ns(1.25)),
        status="ok", planner="mpc", gaze="finean", cycle_time=0.004,
        goal_x=40.0, goal_y=41.0, yaw=0.25,
        trajectory=[
            build("swerve_msgs/msg/PlanPoint", t=t, x=x, y=y, vx=1.0, vy=1.0, yaw=w)
            for t, (x, y), w in zip(plan.times, plan.positions, plan.yaws, strict=True)
        ],
        tracks=[
            build("swerve_msgs/msg/Track", id=i, x=3.0, y=3.0, vx=0.0, vy=0.0, radius=0.8)
            for i in range(tracks)
        ],
    )  # fmt: skip
    assert ours == _theirs(msg, "swerve_msgs/msg/Plan")
    assert sc.decode_plan(ours).to_json() == plan.to_json()


def test_path_is_rosbags() -> None:
    plan = _plan(2.0, 5, 0)
    ours = sc.encode_path(plan, -3.0)
    poses = [
        build(
            "geometry_msgs/msg/PoseStamped",
            header=_header(sc.stamp_ns(t), "map"),
            pose=build(
                "geometry_msgs/msg/Pose",
                position=build("geometry_msgs/msg/Point", x=x, y=y, z=-3.0),
                orientation=build(
                    "geometry_msgs/msg/Quaternion", z=math.sin(w / 2), w=math.cos(w / 2)
                ),
            ),
        )
        for t, (x, y), w in zip(plan.times, plan.positions.tolist(), plan.yaws, strict=True)
    ]
    msg = build("nav_msgs/msg/Path", header=_header(sc.stamp_ns(2.0), "map"), poses=poses)
    assert ours == _theirs(msg, "nav_msgs/msg/Path")


@pytest.mark.parametrize(
    "decode", [sc.decode_scan, sc.decode_tf, sc.decode_detections, sc.decode_truth, sc.decode_plan]
)
def test_truncated_or_foreign_payloads_are_cdr_errors(decode) -> None:
    good = {
        sc.decode_scan: sc.encode_scan(Scan(1.0, (0, 0), [0.1, 0.2], [1, 2], [1, 0]), 0.0),
        sc.decode_tf: sc.encode_pose_tf(1.0, 1, 2, 3, 0.5),
        sc.decode_detections: sc.encode_detections(Detections(1.0, (Detection((1, 2), 1),))),
        sc.decode_truth: sc.encode_truth(_truth(1.0, [(1, 2, 3, 4, 5)], [])),
        sc.decode_plan: sc.encode_plan(_plan(1.0, 3, 1)),
    }[decode]
    decode(good)
    for cut in range(len(good) - 4):  # every truncation (CDR pads at most 3 bytes)
        with pytest.raises(CdrError):
            decode(good[:cut])
    with pytest.raises(CdrError):
        decode(good + bytes(8))
    with pytest.raises(CdrError):
        decode(b"\x00\x00\x00\x00" + good[4:])  # big-endian header
