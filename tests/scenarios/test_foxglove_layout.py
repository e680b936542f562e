"""The shipped Foxglove layout: in sync with its generator, on the topics swerve records,
and its user script computes speed and clearance as `swerve analyze` does (run in Node)."""

from __future__ import annotations

import dataclasses
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.typesys import Stores, get_typestore

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bridge"))
from ros2_bag import types_from_embedded
from synthetic_flight import FlightScript, fly

from bridge.foxglove import VISUAL_TOPICS
from bridge.recorder import Recorder, RecordingInfo
from bridge.ros2.topics import TOPICS, Graph
from bridge.scenario import parse_scenario, scenario_to_dict
from scenarios.analyze import clearance_series
from scenarios.flight_log import load_flight
from scenarios.foxglove_layout import (
    FLIGHT,
    LEGACY_FLIGHT,
    LEGACY_TRUTH,
    SCRIPT_BODY,
    TRUTH,
    layout,
    script_source,
)

SHIPPED = Path(__file__).resolve().parents[2] / "docs" / "foxglove-layout.json"
JSON_LOG = Path(__file__).resolve().parents[1] / "fixtures" / "logs" / "json-format2.mcap"


def _plain(message: object) -> object:
    """A decoded ROS 2 message as the plain object a Foxglove user script receives."""
    if dataclasses.is_dataclass(message):
        return {
            f.name: _plain(getattr(message, f.name))
            for f in dataclasses.fields(message)
            if not f.name.startswith("__")
        }
    if isinstance(message, list | tuple):
        return [_plain(m) for m in message]
    return message.tolist() if isinstance(message, np.ndarray) else message


def test_shipped_file_is_the_generated_layout() -> None:
    assert json.loads(SHIPPED.read_text()) == layout()


def _topics(config: dict) -> set[str]:
    found = set()
    for panel in config["configById"].values():
        found |= set(panel.get("topics", {}))
        if "topicPath" in panel:
            found.add(panel["topicPath"])
        found |= {p["value"].split(".")[0] for p in panel.get("paths", [])}
    return found


def test_every_topic_is_one_swerve_records_or_the_script_makes() -> None:
    config = layout()
    ros2 = {Graph.for_instance(0).topic_name(t) for t in TOPICS} | {"/swerve/sim/truth"}
    scripts = {FLIGHT, LEGACY_FLIGHT}
    assert _topics(config) <= ros2 | set(VISUAL_TOPICS) | scripts
    assert {"/swerve/sim/truth", "/fmu/out/vehicle_odometry", "/swerve/autonomy/plan"} <= (
        _topics(config)
    )
    panels = {key.split("!")[0] for key in config["configById"]}
    assert panels == {"3D", "Plot", "RawMessages"}
    titles = {p["title"] for k, p in config["configById"].items() if k.startswith("Plot")}
    assert titles == {"speed", "clearance", "yaw"}
    # every panel of the configuration is placed in the layout tree, once
    placed, stack = [], [config["layout"]]
    while stack:
        node = stack.pop()
        if isinstance(node, str):
            placed.append(node)
        else:
            stack += [node["first"], node["second"]]
    assert sorted(placed) == sorted(config["configById"])


@pytest.mark.skipif(shutil.which("node") is None, reason="Node.js runs the user script")
def test_user_script_gives_speed_clearance_and_yaw_of_the_truth(tmp_path: Path) -> None:
    sc = parse_scenario(
        {
            "seed": 3,
            "map": {"size": [30.0, 30.0]},
            "obstacles": {"items": [{"position": [15.0, 9.0], "velocity": [0.0, 0.6]}]},
            "vehicle": {"start": [4.0, 4.0], "goal": [26.0, 26.0]},
        }
    )
    path = tmp_path / "flight.mcap"
    with Recorder.to_file(path, RecordingInfo(seed=3, planner="scripted")) as recorder:
        recorder.record_scenario(scenario_to_dict(sc))
        fly(sc, recorder.record, recorder.record_mavlink, FlightScript(speed=3.0))
    # as Foxglove hands the script a ROS 2 message: the CDR decoded by its ros2msg schema
    store = get_typestore(Stores.EMPTY)
    with path.open("rb") as f:
        ros = []
        for schema, _c, m in make_reader(f).iter_messages(topics=[TRUTH]):
            if schema.name not in store.types:
                store.register(types_from_embedded(schema.data.decode(), schema.name))
            ros.append(_plain(store.deserialize_cdr(m.data, schema.name)))
    # a log of the earlier JSON format (its truth on `swerve/v0/sim/truth`)
    with JSON_LOG.open("rb") as f:
        payloads = [
            json.loads(m.data) for _s, _c, m in make_reader(f).iter_messages(topics=[LEGACY_TRUTH])
        ]
    runner = tmp_path / "run.mjs"
    runner.write_text(
        "import script from './script.mjs';\n"
        "import { readFileSync } from 'node:fs';\n"
        "const messages = JSON.parse(readFileSync(process.argv[2], 'utf8'));\n"
        "console.log(JSON.stringify(messages.map((m) => script({ message: m }))));\n"
    )
    for messages, log_path, topic, output in (
        (ros, path, TRUTH, FLIGHT),
        (payloads, JSON_LOG, LEGACY_TRUTH, LEGACY_FLIGHT),
    ):
        (tmp_path / "script.mjs").write_text(script_source(topic, output))
        log = load_flight(log_path)
        expected_speed = np.linalg.norm(log.velocity, axis=1)
        data = tmp_path / "messages.json"
        data.write_text(json.dumps(messages))
        result = subprocess.run(
            ["node", str(runner), str(data)], capture_output=True, text=True, timeout=60
        )
        assert result.returncode == 0, result.stderr
        out = json.loads(result.stdout)
        assert len(out) == len(log.t) > 10
        np.testing.assert_allclose([o["speed"] for o in out], expected_speed, atol=1e-9)
        np.testing.assert_allclose([o["clearance"] for o in out], clearance_series(log))
        np.testing.assert_allclose([o["yaw_deg"] for o in out], np.degrees(log.yaw))
    assert "export default function script(event)" in SCRIPT_BODY
