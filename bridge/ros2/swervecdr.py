"""swerve's perception, truth and plan as ROS 2 messages in CDR, and back.

The in-process types stay `bridge.schemas` (Scan, Detections, SimTruth, Plan); on the wire
they are:

- the scan: `sensor_msgs/msg/LaserScan` in the vehicle's body frame (`base_link`, FRD),
  rays that hit nothing at +inf (REP 117), and the pose it was taken from as a
  `tf2_msgs/msg/TFMessage` `map` -> `base_link` with the same stamp. That is what a ROS 2
  or Foxglove user expects of a range sensor: a LaserScan says nothing about where it is,
  `/tf` does, and Foxglove draws a LaserScan through it. `map` is the swerve map frame as
  PX4 has it (x north, y east, z down, origin at the map corner), so a yaw from north toward
  east is a positive turn about its z.
- detections, truth, plan: `swerve_msgs/msg/Detections`, `SimTruth`, `Plan` (all float64,
  so they cross exactly); the plan also as `nav_msgs/msg/Path` for ROS 2 tools.

Stamps are `builtin_interfaces/Time` of simulation time; a stamp of `t` seconds crosses as
`round(t * 1e9)` ns and comes back as `ns / 1e9`, which is `t` again for every time the
SITL makes (whole microseconds).
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass

import numpy as np

from bridge.ros2.cdrio import CdrError, Reader, Writer
from bridge.schemas.perception import Detection, Detections, Scan
from bridge.schemas.plan import PLAN_STATUSES, Plan, TrackedObstacles
from bridge.schemas.truth import COLLISION_KINDS, CollisionEvent, SimTruth, VehicleTruth

MAP_FRAME = "map"
BODY_FRAME = "base_link"

_SCAN_FIELDS = struct.Struct("<7f")
_TRANSFORM = struct.Struct("<7d")
_VEHICLE = struct.Struct("<8d")
_PLAN_FIELDS = struct.Struct("<4d")
_COLLISION = struct.Struct("<i")
_XY = struct.Struct("<2d")
_TRACK = np.dtype(
    [("id", "<i8"), ("x", "<f8"), ("y", "<f8"), ("vx", "<f8"), ("vy", "<f8"), ("radius", "<f8")]
)


def stamp_ns(seconds: float) -> int:
    return round(seconds * 1e9)


def body_frame(namespace: str = "") -> str:
    """`base_link`, or `px4_1/base_link` for a vehicle in a namespace (tf2's prefixing)."""
    prefix = namespace.strip("/")
    return f"{prefix}/{BODY_FRAME}" if prefix else BODY_FRAME


# -- scan + pose ------------------------------------------------------------------------


@dataclass(frozen=True)
class LaserScan:
    """A decoded LaserScan, waiting for the pose (`/tf`) of its stamp to become a `Scan`."""

    stamp_ns: int
    frame_id: str
    angle_min: float
    angle_increment: float
    range_max: float
    ranges: np.ndarray

    def in_pose(self, x: float, y: float, yaw: float) -> Scan:
        """The scan in the map frame, taken at (x, y) heading `yaw`."""
        n = len(self.ranges)
        angles = yaw + (self.angle_min + self.angle_increment * np.arange(n, dtype=np.float64))
        hits = np.isfinite(self.ranges)
        ranges = np.where(hits, self.ranges, self.range_max)
        return Scan(self.stamp_ns / 1e9, (x, y), angles, ranges, hits, self.range_max)


def encode_scan(scan: Scan, yaw: float, frame_id: str = BODY_FRAME) -> bytes:
    """LaserScan of `scan`, its angles relative to the heading `yaw` it was taken at."""
    n = len(scan.angles)
    first = float(scan.angles[0] - yaw) if n else 0.0
    last = float(scan.angles[-1] - yaw) if n else 0.0
    step = (last - first) / (n - 1) if n > 1 else 0.0
    w = Writer()
    w.time(stamp_ns(scan.stamp))
    w.string(frame_id)
    w.pack(_SCAN_FIELDS, 4, first, last, step, 0.0, 0.0, 0.0, scan.max_range)
    w.f32_sequence(np.where(scan.hits, scan.ranges, np.inf))
    w.u32(0)  # no intensities
    return w.bytes()


def decode_scan(payload: bytes) -> LaserScan:
    r = Reader(payload)
    stamp = r.time_ns()
    frame = r.string()
    first, _last, step, _dt, _scan_time, _rmin, rmax = r.unpack(_SCAN_FIELDS, 4)
    ranges = r.f32_sequence()
    r.f32_sequence()
    r.end()
    return LaserScan(stamp, frame, first, step, rmax, ranges)


@dataclass(frozen=True)
class Transform:
    """One planar pose of `child` in `parent` from a TFMessage (z as given, yaw about z)."""

    stamp_ns: int
    parent: str
    child: str
    x: float
    y: float
    z: float
    yaw: float


def encode_pose_tf(
    stamp: float,
    x: float,
    y: float,
    z: float,
    yaw: float,
    parent: str = MAP_FRAME,
    child: str = BODY_FRAME,
) -> bytes:
    """A TFMessage with one transform: `child` at (x, y, z) in `parent`, turned `yaw` about z."""
    q = (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))
    return encode_transform(stamp_ns(stamp), parent, child, (x, y, z), q)


def encode_transform(
    ns: int,
    parent: str,
    child: str,
    translation: tuple[float, float, float],
    rotation: tuple[float, float, float, float],
) -> bytes:
    """A TFMessage with one transform (rotation as the quaternion x, y, z, w)."""
    w = Writer()
    w.u32(1)
    w.time(ns)
    w.string(parent)
    w.string(child)
    w.pack(_TRANSFORM, 8, *translation, *rotation)
    return w.bytes()


def decode_tf(payload: bytes) -> list[Transform]:
    r = Reader(payload)
    out = []
    for _ in range(r.count()):
        stamp = r.time_ns()
        parent, child = r.string(), r.string()
        x, y, z, qx, qy, qz, qw = r.unpack(_TRANSFORM, 8)
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        out.append(Transform(stamp, parent, child, x, y, z, yaw))
    r.end()
    return out


# -- detections, truth ------------------------------------------------------------------


def encode_detections(detections: Detections) -> bytes:
    w = Writer()
    w.time(stamp_ns(detections.stamp))
    w.f64_flat([v for d in detections.items for v in (*d.position, d.radius)], 3)
    return w.bytes()


def decode_detections(payload: bytes) -> Detections:
    r = Reader(payload)
    stamp = r.time_ns()
    v = r.f64_flat(3)
    r.end()
    items = tuple(Detection((v[i], v[i + 1]), v[i + 2]) for i in range(0, len(v), 3))
    return Detections(stamp / 1e9, items)


def encode_truth(truth: SimTruth) -> bytes:
    v = truth.vehicle
    w = Writer()
    w.time(stamp_ns(truth.stamp))
    w.pack(_VEHICLE, 8, *v.position, *v.velocity, v.yaw, v.yaw_rate, v.altitude, v.radius)
    w.f64_rows(
        np.column_stack((truth.obstacle_positions, truth.obstacle_velocities, truth.obstacle_radii))
    )
    w.u32(len(truth.collisions))
    for c in truth.collisions:
        w.time(stamp_ns(c.time))
        w.string(c.kind)
        w.pack(_COLLISION, 4, -1 if c.obstacle is None else c.obstacle)
        w.pack(_XY, 8, *c.position)
    w.u32(truth.collision_count)
    return w.bytes()


def decode_truth(payload: bytes) -> SimTruth:
    r = Reader(payload)
    stamp = r.time_ns()
    x, y, vx, vy, yaw, yaw_rate, altitude, radius = r.unpack(_VEHICLE, 8)
    obstacles = r.f64_rows(5)
    collisions = []
    for _ in range(r.count()):
        t = r.time_ns()
        kind = r.string()
        if kind not in COLLISION_KINDS:
            raise CdrError(f"collision kind {kind!r}")
        (index,) = r.unpack(_COLLISION, 4)
        cx, cy = r.unpack(_XY, 8)
        obstacle = None if index < 0 else index
        collisions.append(CollisionEvent(t / 1e9, kind, obstacle, (cx, cy)))  # type: ignore[arg-type]
    count = r.u32()
    r.end()
    vehicle = VehicleTruth((x, y), (vx, vy), yaw, altitude, radius, yaw_rate)
    return SimTruth(
        stamp / 1e9,
        vehicle,
        obstacles[:, 0:2],
        obstacles[:, 2:4],
        obstacles[:, 4],
        tuple(collisions),
        count,
    )


# -- plan -------------------------------------------------------------------------------


def encode_plan(plan: Plan) -> bytes:
    w = Writer()
    w.time(stamp_ns(plan.stamp))
    w.string(plan.status)
    w.string(plan.planner)
    w.string(plan.gaze)
    w.pack(_PLAN_FIELDS, 8, plan.cycle_time, plan.goal[0], plan.goal[1], plan.yaw)
    w.f64_rows(
        np.column_stack(
            (plan.times[:, None], plan.positions, plan.velocities, plan.yaws[:, None])
        ).reshape(-1, 6)
    )
    tracks = plan.tracks
    rows = np.empty(len(tracks.ids), _TRACK)
    rows["id"] = tracks.ids
    rows["x"], rows["y"] = tracks.positions[:, 0], tracks.positions[:, 1]
    rows["vx"], rows["vy"] = tracks.velocities[:, 0], tracks.velocities[:, 1]
    rows["radius"] = tracks.radii
    w.u32(len(rows))
    if len(rows):
        w.align(8)
        w.buf += rows.tobytes()
    return w.bytes()


def decode_plan(payload: bytes) -> Plan:
    r = Reader(payload)
    stamp = r.time_ns()
    status, planner, gaze = r.string(), r.string(), r.string()
    if status not in PLAN_STATUSES:
        raise CdrError(f"plan status {status!r}")
    cycle_time, goal_x, goal_y, yaw = r.unpack(_PLAN_FIELDS, 8)
    trajectory = r.f64_rows(6)
    n = r.count()
    if n:
        r.align(8)
    start = r._take(_TRACK.itemsize * n)
    rows = np.frombuffer(r.data, _TRACK, n, start)
    r.end()
    tracks = TrackedObstacles(
        ids=rows["id"],
        positions=np.column_stack((rows["x"], rows["y"])),
        velocities=np.column_stack((rows["vx"], rows["vy"])),
        radii=rows["radius"],
    )
    return Plan(
        stamp=stamp / 1e9,
        status=status,  # type: ignore[arg-type]
        times=trajectory[:, 0],
        positions=trajectory[:, 1:3],
        velocities=trajectory[:, 3:5],
        yaws=trajectory[:, 5],
        yaw=yaw,
        goal=(goal_x, goal_y),
        tracks=tracks,
        cycle_time=cycle_time,
        planner=planner,
        gaze=gaze,
    )


def encode_path(plan: Plan, z: float = 0.0, frame_id: str = MAP_FRAME) -> bytes:
    """nav_msgs/Path of the planned trajectory: one pose per sample at its own time, heading
    the gaze plan's yaw, at height `z` of the map frame (z down: minus the altitude)."""
    w = Writer()
    w.time(stamp_ns(plan.stamp))
    w.string(frame_id)
    w.u32(len(plan.times))
    for t, (x, y), yaw in zip(
        plan.times.tolist(), plan.positions.tolist(), plan.yaws.tolist(), strict=True
    ):
        w.time(stamp_ns(t))
        w.string(frame_id)
        w.pack(_TRANSFORM, 8, x, y, z, 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))
    return w.bytes()
