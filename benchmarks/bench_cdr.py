"""CDR of the per-step messages: the precompiled codecs beside rosbags' generic one, and
the JSON they replace on the Zenoh link, each measured in this run."""

from __future__ import annotations

import math
import timeit

from bridge.ros2 import topics
from bridge.ros2.types import build, decode, encode, typestore
from bridge.schemas import fmu

N = 5_000


def _us(fn) -> float:
    return min(timeit.repeat(fn, number=N, repeat=3)) / N * 1e6


def main() -> None:
    store = typestore()
    nan3 = (math.nan,) * 3
    samples = {
        topics.VEHICLE_ODOMETRY.type: (
            build(
                topics.VEHICLE_ODOMETRY.type,
                timestamp=1_200_000,
                position=[1.0, 2.0, -3.0],
                q=[1.0, 0.0, 0.0, 0.0],
                velocity_frame=3,
                velocity=[0.5, 0.1, 0.0],
                angular_velocity=[0.0, 0.0, 0.3],
            ),
            fmu.VehicleOdometry(
                1_200_000,
                1_200_000,
                (1.0, 2.0, -3.0),
                (1.0, 0.0, 0.0, 0.0),
                (0.5, 0.1, 0.0),
                (0.0, 0.0, 0.3),
            ),
        ),
        topics.TRAJECTORY_SETPOINT.type: (
            build(
                topics.TRAJECTORY_SETPOINT.type,
                timestamp=1_200_000,
                position=[1.0, 2.0, -3.0],
                velocity=[0.5, 0.1, 0.0],
                acceleration=nan3,
                jerk=nan3,
                yaw=0.2,
                yawspeed=math.nan,
            ),
            fmu.TrajectorySetpoint(1_200_000, (1.0, 2.0, -3.0), (0.5, 0.1, 0.0), yaw=0.2),
        ),
    }
    for name, (message, json_message) in samples.items():
        raw = encode(message, name)
        text = json_message.to_json()
        cls = type(json_message)
        ours = _us(lambda m=message, n=name: encode(m, n)), _us(lambda r=raw, n=name: decode(r, n))
        theirs = (
            _us(lambda m=message, n=name: store.serialize_cdr(m, n)),
            _us(lambda r=raw, n=name: store.deserialize_cdr(r, n)),
        )
        js = _us(json_message.to_json), _us(lambda t=text, c=cls: c.from_json(t))
        short = name.rsplit("/", 1)[1]
        print(f"{short:<20} encode {ours[0]:5.1f} us (rosbags {theirs[0]:5.1f}, JSON {js[0]:5.1f})"
              f"  decode {ours[1]:5.1f} us (rosbags {theirs[1]:5.1f}, JSON {js[1]:5.1f})"
              f"  -> {theirs[0] / ours[0]:.1f}x / {theirs[1] / ours[1]:.1f}x rosbags")  # fmt: skip
    perception()


def perception() -> None:
    """The per-frame perception and truth messages (a 50-ray scan, 20 obstacles): swerve's
    CDR codecs beside rosbags' generic codec of the same ROS 2 message and the JSON of the
    format they replace."""
    import numpy as np

    from bridge.ros2 import swervecdr as sc
    from bridge.schemas import Detection, Detections, Scan, SimTruth, VehicleTruth

    store = typestore()
    rng = np.random.default_rng(0)
    n = 20
    scan = Scan(1.2, (3.0, 4.0), 0.3 + np.linspace(-0.8, 0.8, 50), rng.uniform(0, 8, 50),
                rng.random(50) < 0.5, 8.0)  # fmt: skip
    truth = SimTruth(1.2, VehicleTruth((3.0, 4.0), (1.0, 0.5), 0.3), rng.uniform(0, 50, (n, 2)),
                     rng.normal(0, 2, (n, 2)), np.ones(n))  # fmt: skip
    dets = Detections(
        1.2, tuple(Detection((float(x), float(y)), 1.0) for x, y in rng.random((5, 2)))
    )
    cases = [
        ("LaserScan", "sensor_msgs/msg/LaserScan", scan,
         lambda: sc.encode_scan(scan, 0.3), sc.decode_scan),
        ("SimTruth", "swerve_msgs/msg/SimTruth", truth,
         lambda: sc.encode_truth(truth), sc.decode_truth),
        ("Detections", "swerve_msgs/msg/Detections", dets,
         lambda: sc.encode_detections(dets), sc.decode_detections),
    ]  # fmt: skip
    for short, name, message, enc, dec in cases:
        raw = enc()
        ros = store.deserialize_cdr(raw, name)
        text = message.to_json()
        cls = type(message)
        ours = _us(enc), _us(lambda r=raw, d=dec: d(r))
        theirs = (
            _us(lambda m=ros, n=name: store.serialize_cdr(m, n)),
            _us(lambda r=raw, n=name: store.deserialize_cdr(r, n)),
        )
        js = _us(message.to_json), _us(lambda t=text, c=cls: c.from_json(t))
        print(f"{short:<20} encode {ours[0]:5.1f} us (rosbags {theirs[0]:5.1f}, JSON {js[0]:5.1f})"
              f"  decode {ours[1]:5.1f} us (rosbags {theirs[1]:5.1f}, JSON {js[1]:5.1f})"
              f"  -> {js[0] / ours[0]:.1f}x / {js[1] / ours[1]:.1f}x JSON")  # fmt: skip


if __name__ == "__main__":
    main()
