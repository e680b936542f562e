"""The Foxglove layout shipped as `docs/foxglove-layout.json`: one import, and a flight log
opens as a 3D scene, plots of speed, clearance and yaw, and the raw messages.

Topic names are those of DESIGN.md (`/swerve/sim/truth`, `/fmu/out/vehicle_odometry`,
`/swerve/autonomy/plan`, ...), plus the `/viz/*` scene channels and `/tf` of the recorder.
Speed and clearance are not fields of any message, so a user script (TypeScript, run by
Foxglove) derives them from the ground truth; the same script is written for both the log's
JSON truth (`vehicle.position`, obstacle rows) and the ROS 2 `swerve_msgs/SimTruth` (x, y,
vx, vy, obstacles). A log of the earlier `swerve/<v>/...` channel names gets a second copy
of the script on `swerve/v0/sim/truth`, so its plots fill as well.

`python -m scenarios.foxglove_layout > docs/foxglove-layout.json` rewrites the file.
"""

from __future__ import annotations

import json

from bridge.foxglove import (
    MAP_TOPIC,
    OBSTACLES_TOPIC,
    PLAN_TOPIC,
    SENSOR_TOPIC,
    TF_TOPIC,
    VEHICLE_FRAME,
    VEHICLE_TOPIC,
    WORLD_FRAME,
)

TRUTH = "/swerve/sim/truth"  # DESIGN.md
LEGACY_TRUTH = "swerve/v0/sim/truth"  # logs recorded under Zenoh key names (format 2)
ODOMETRY = "/fmu/out/vehicle_odometry"
PLAN = "/swerve/autonomy/plan"
FLIGHT = "/studio_script/swerve_flight"  # what the user script publishes
LEGACY_FLIGHT = "/studio_script/swerve_flight_v0"
SCENE_TOPICS = (MAP_TOPIC, OBSTACLES_TOPIC, VEHICLE_TOPIC, SENSOR_TOPIC, PLAN_TOPIC)

SCRIPT_BODY = """
// Speed (m/s), clearance to the nearest obstacle (m, surface to surface) and yaw (deg) of
// the vehicle, from the simulator's ground truth: swerve's JSON log payload
// (vehicle.position, vehicle.velocity, obstacle rows) or swerve_msgs/SimTruth (x, y, vx, vy).
export default function script(event) {
  const truth = event.message;
  const vehicle = truth.vehicle ?? truth;
  const [x, y] = vehicle.position ?? [vehicle.x, vehicle.y];
  const [vx, vy] = vehicle.velocity ?? [vehicle.vx, vehicle.vy];
  const radius = vehicle.radius ?? 1.0;
  let clearance = null;
  for (const o of truth.obstacles ?? []) {
    const gap = Math.hypot(o.x - x, o.y - y) - o.radius - radius;
    clearance = clearance === null ? gap : Math.min(clearance, gap);
  }
  return {
    speed: Math.hypot(vx, vy),
    clearance: clearance,
    yaw_deg: (vehicle.yaw * 180) / Math.PI,
  };
}
"""


def script_source(topic: str, output: str) -> str:
    return (
        f"export const inputs = [{json.dumps(topic)}];\n"
        f"export const output = {json.dumps(output)};\n" + SCRIPT_BODY
    )


def _plot(title: str, field: str, unit: str) -> dict:
    series = [
        {"value": f"{topic}.{field}", "enabled": True, "timestampMethod": "receiveTime",
         "label": f"{title} ({unit})"}
        for topic in (FLIGHT, LEGACY_FLIGHT)
    ]  # fmt: skip
    return {
        "title": title,
        "paths": series,
        "showXAxisLabels": True,
        "showYAxisLabels": True,
        "showLegend": True,
        "legendDisplay": "floating",
        "isSynced": True,
        "xAxisVal": "timestamp",
    }


def layout() -> dict:
    scene = {
        "followTf": VEHICLE_FRAME,
        "followMode": "follow-position",
        "scene": {"transforms": {"showLabel": False}},
        "transforms": {f"frame:{WORLD_FRAME}": {"visible": True}},
        "topics": {topic: {"visible": True} for topic in (*SCENE_TOPICS, TF_TOPIC)},
        "cameraState": {
            "perspective": True,
            "distance": 60.0,
            "phi": 45.0,
            "thetaOffset": 0.0,
            "targetOffset": [0.0, 0.0, 0.0],
            "fovy": 45.0,
            "near": 0.5,
            "far": 5000.0,
        },
    }
    return {
        "configById": {
            "3D!swerve": scene,
            "Plot!speed": _plot("speed", "speed", "m/s"),
            "Plot!clearance": _plot("clearance", "clearance", "m"),
            "Plot!yaw": _plot("yaw", "yaw_deg", "deg"),
            "RawMessages!truth": {"topicPath": TRUTH, "diffEnabled": False, "expansion": "none"},
            "RawMessages!plan": {"topicPath": PLAN, "diffEnabled": False, "expansion": "none"},
            "RawMessages!odometry": {
                "topicPath": ODOMETRY,
                "diffEnabled": False,
                "expansion": "none",
            },
        },
        "globalVariables": {},
        "userNodes": {
            "swerve-flight": {"name": "swerve flight", "sourceCode": script_source(TRUTH, FLIGHT)},
            "swerve-flight-v0": {
                "name": "swerve flight (swerve/v0 logs)",
                "sourceCode": script_source(LEGACY_TRUTH, LEGACY_FLIGHT),
            },
        },
        "linkedGlobalVariables": [],
        "playbackConfig": {"speed": 1.0},
        "layout": {
            "direction": "row",
            "splitPercentage": 55,
            "first": "3D!swerve",
            "second": {
                "direction": "column",
                "splitPercentage": 60,
                "first": {
                    "direction": "column",
                    "splitPercentage": 33,
                    "first": "Plot!speed",
                    "second": {
                        "direction": "column",
                        "splitPercentage": 50,
                        "first": "Plot!clearance",
                        "second": "Plot!yaw",
                    },
                },
                "second": {
                    "direction": "row",
                    "splitPercentage": 34,
                    "first": "RawMessages!truth",
                    "second": {
                        "direction": "row",
                        "splitPercentage": 50,
                        "first": "RawMessages!plan",
                        "second": "RawMessages!odometry",
                    },
                },
            },
        },
    }


def main() -> int:
    print(json.dumps(layout(), indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
