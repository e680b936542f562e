"""The 3D scene of a flight as ROS 2 visualization messages (CDR), for Foxglove and RViz.

Each scene is a `visualization_msgs/msg/MarkerArray` in the `map` frame (the swerve map frame
as PX4 has it: x north, y east, z down), the vehicle pose a `geometry_msgs/msg/PoseStamped`;
`/tf` (tf2_msgs/TFMessage) places `map` in Foxglove's z-up `world`. Obstacles are drawn as
cylinders from the ground to twice the flight altitude, so the top-down view matches the 2D
world. They are built with rosbags (the recorder's thread, ten times a second), not a codec
of our own.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from bridge.ros2.types import build, encode, time_msg

DELETEALL = 3
MARKERS = "visualization_msgs/msg/MarkerArray"
POSE = "geometry_msgs/msg/PoseStamped"
MAP_FRAME = "map"
ARROW, CUBE, SPHERE, CYLINDER, LINE_STRIP, TRIANGLE_LIST = 0, 1, 2, 3, 4, 11

Rgba = tuple[float, float, float, float]
OBSTACLE: Rgba = (0.85, 0.25, 0.2, 0.9)
STATIC: Rgba = (0.45, 0.45, 0.5, 1.0)
VEHICLE: Rgba = (0.15, 0.45, 0.95, 1.0)
SENSOR: Rgba = (0.3, 0.8, 1.0, 0.25)
PLAN: Rgba = (0.1, 0.8, 0.3, 1.0)
TRACK: Rgba = (1.0, 0.65, 0.0, 0.45)
GOAL: Rgba = (1.0, 0.85, 0.0, 1.0)


def _header(ns: int) -> Any:
    return build("std_msgs/msg/Header", stamp=time_msg(ns), frame_id=MAP_FRAME)


def _pose(x: float, y: float, z: float, yaw: float = 0.0) -> Any:
    return build(
        "geometry_msgs/msg/Pose",
        position=build("geometry_msgs/msg/Point", x=x, y=y, z=z),
        orientation=build(
            "geometry_msgs/msg/Quaternion", z=math.sin(yaw / 2.0), w=math.cos(yaw / 2.0)
        ),
    )


def _point(x: float, y: float, z: float) -> Any:
    return build("geometry_msgs/msg/Point", x=x, y=y, z=z)


def marker(
    ns: int,
    group: str,
    index: int,
    kind: int,
    color: Rgba,
    pose: Any = None,
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0),
    points: Sequence[Any] = (),
) -> Any:
    """One marker; `group`/`index` are its ns/id, so each cycle replaces the last."""
    return build(
        "visualization_msgs/msg/Marker",
        header=_header(ns),
        ns=group,
        id=index,
        type=kind,
        pose=pose if pose is not None else _pose(0.0, 0.0, 0.0),
        scale=build("geometry_msgs/msg/Vector3", x=scale[0], y=scale[1], z=scale[2]),
        color=build("std_msgs/msg/ColorRGBA", r=color[0], g=color[1], b=color[2], a=color[3]),
        points=list(points),
    )


def discs(
    ns: int,
    group: str,
    xy: Sequence[Sequence[float]],
    radii: Sequence[float],
    height: float,
    color: Rgba,
    z: float | None = None,
) -> list[Any]:
    """Upright cylinders; centred at `z`, or standing on the ground if not given."""
    centre = -height / 2.0 if z is None else z
    return [
        marker(ns, group, i, CYLINDER, color, _pose(float(p[0]), float(p[1]), centre),
               (2.0 * float(r), 2.0 * float(r), height))
        for i, (p, r) in enumerate(zip(xy, radii, strict=True))
    ]  # fmt: skip


def line(ns: int, group: str, xy: Sequence[Sequence[float]], z: float, color: Rgba, width: float):
    points = [_point(float(x), float(y), z) for x, y in xy]
    return marker(ns, group, 0, LINE_STRIP, color, scale=(width, 0.0, 0.0), points=points)


def array(markers: list[Any], ns: int, groups: Sequence[str]) -> bytes:
    """The MarkerArray, led by a DELETEALL per group (action 3): markers of the last cycle
    that no longer exist (an obstacle that left, fewer tracks) go before the new ones."""
    clear = [
        build("visualization_msgs/msg/Marker", header=_header(ns), ns=group, action=DELETEALL)
        for group in groups
    ]
    return encode(build(MARKERS, markers=clear + markers), MARKERS)


def pose_stamped(ns: int, x: float, y: float, z: float, yaw: float) -> bytes:
    return encode(build(POSE, header=_header(ns), pose=_pose(x, y, z, yaw)), POSE)


def box(ns: int, group: str, index: int, rect: tuple[float, float, float, float], height: float):
    x0, y0, x1, y1 = rect
    pose = _pose((x0 + x1) / 2.0, (y0 + y1) / 2.0, -height / 2.0)
    return marker(ns, group, index, CUBE, STATIC, pose, (x1 - x0, y1 - y0, height))


def sphere(ns: int, group: str, x: float, y: float, z: float, size: float, color: Rgba):
    return marker(ns, group, 0, SPHERE, color, _pose(x, y, z), (size, size, size))


def arrow(ns: int, group: str, x: float, y: float, z: float, yaw: float, length: float):
    return marker(ns, group, 0, ARROW, VEHICLE, _pose(x, y, z, yaw), (length, 0.15, 0.4))


def triangles(ns: int, group: str, points: Sequence[tuple[float, float, float]], color: Rgba):
    pts = [_point(*p) for p in points]
    return marker(ns, group, 0, TRIANGLE_LIST, color, points=pts)
