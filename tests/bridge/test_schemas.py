"""Every payload round-trips through JSON and matches its own JSON Schema."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from bridge.channels import SCENARIO_SCHEMA
from bridge.errors import SwerveError
from bridge.schemas import (
    TOPICS,
    CollisionEvent,
    Detection,
    Detections,
    Plan,
    Scan,
    SchemaDecodeError,
    SimTruth,
    TrackedObstacles,
    TrajectorySetpoint,
    VehicleCommand,
    VehicleCommandAck,
    VehicleOdometry,
    VehicleStatus,
    VehicleTruth,
    message_type,
    stamp_ns,
    topic_schema,
)
from bridge.schemas.registry import split_key

_JSON_TYPES = {
    "number": (int, float),
    "integer": (int,),
    "string": (str,),
    "boolean": (bool,),
    "array": (list,),
    "object": (dict,),
    "null": (type(None),),
}


def check_schema(value: Any, schema: dict[str, Any], path: str = "$") -> None:
    """A small JSON Schema checker (type, required, properties, items, enum, item counts);
    numbers may be null, as swerve sends NaN."""
    types = schema.get("type")
    if types is not None:
        names = [types] if isinstance(types, str) else types
        if value is None and {"number", "integer"} & set(names):
            return  # NaN / unset travels as null; the schema keeps the plain type
        ok = any(
            isinstance(value, _JSON_TYPES[n]) and not (n != "boolean" and isinstance(value, bool))
            for n in names
        )
        assert ok, f"{path}: {value!r} is not {names}"
    if "enum" in schema:
        assert value in schema["enum"], f"{path}: {value!r} not in {schema['enum']}"
    if isinstance(value, dict):
        for key in schema.get("required", ()):
            assert key in value, f"{path}: missing {key}"
        for key, sub in schema.get("properties", {}).items():
            if key in value:
                check_schema(value[key], sub, f"{path}.{key}")
    if isinstance(value, list):
        assert len(value) >= schema.get("minItems", 0), path
        assert len(value) <= schema.get("maxItems", len(value)), path
        for i, item in enumerate(value):
            check_schema(item, schema.get("items", {}), f"{path}[{i}]")


_FOXGLOVE_FIELD_TYPES = {"boolean", "string", "number", "integer", "object", "array"}


def check_foxglove_readable(schema: dict[str, Any], path: str = "$") -> None:
    """The rules of Foxglove's JSON Schema reader (`parseJsonSchema` in its MCAP support):
    objects list their properties, each with one plain type name; arrays hold scalars or
    objects, never arrays. A schema breaking them makes Foxglove refuse the channel."""
    assert schema.get("type") == "object", f"{path}: expected an object"
    assert isinstance(schema.get("properties"), dict), f"{path}: object without properties"
    for name, field in schema["properties"].items():
        where = f"{path}.{name}"
        kind = field.get("type")
        assert kind in _FOXGLOVE_FIELD_TYPES, f"{where}: type {kind!r}"
        if kind == "object":
            check_foxglove_readable(field, where)
        if kind == "array":
            item = field["items"]
            assert item.get("type") in _FOXGLOVE_FIELD_TYPES - {"array"}, f"{where}[]"
            if item["type"] == "object":
                check_foxglove_readable(item, f"{where}[]")


def _truth() -> SimTruth:
    return SimTruth(
        stamp=12.5,
        vehicle=VehicleTruth(position=(4.0, 5.0), velocity=(1.0, -0.5), yaw=0.3),
        obstacle_positions=[[10.0, 10.0], [20.0, 30.0]],
        obstacle_velocities=[[1.0, 0.0], [0.0, -2.0]],
        obstacle_radii=[1.0, 1.2],
        collisions=(CollisionEvent(12.4, "dynamic", 1, (4.0, 5.0)),),
        collision_count=1,
    )


def _plan() -> Plan:
    return Plan(
        stamp=3.0,
        status="ok",
        times=[3.0, 3.1, 3.2],
        positions=[[4.0, 4.0], [4.2, 4.1], [4.4, 4.2]],
        velocities=[[2.0, 1.0]] * 3,
        yaws=[0.4, 0.45, 0.5],
        yaw=0.4,
        goal=(46.0, 46.0),
        tracks=TrackedObstacles(ids=[7], positions=[[9.0, 9.0]], velocities=[[0, 1]], radii=[1]),
        cycle_time=0.004,
        planner="local_primitives",
        gaze="lookahead",
    )


SAMPLES: dict[str, Any] = {
    "perception/scan": Scan(
        stamp=1.0, origin=(4.0, 4.0), angles=[0.0, 0.1], ranges=[8.0, 3.0], hits=[False, True]
    ),
    "perception/detections": Detections(stamp=1.0, items=(Detection((7.0, 4.0), 1.0),)),
    "sim/truth": _truth(),
    "fmu/out/vehicle_odometry": VehicleOdometry(
        timestamp=1_000_000,
        timestamp_sample=999_000,
        position=(1.0, 2.0, -3.0),
        q=(math.cos(0.25), 0.0, 0.0, math.sin(0.25)),
        velocity=(0.5, 0.0, 0.0),
    ),
    "fmu/out/vehicle_status": VehicleStatus(timestamp=2_000_000, arming_state=2, nav_state=14),
    "fmu/in/trajectory_setpoint": TrajectorySetpoint(
        timestamp=3_000_000, position=(1.0, 2.0, -3.0), velocity=(1.0, 0.0, 0.0), yaw=0.2
    ),
    "fmu/in/vehicle_command": VehicleCommand(timestamp=4_000_000, command=176, param1=1, param2=6),
    "autonomy/plan": _plan(),
}


def test_registry_covers_every_design_key() -> None:
    assert set(TOPICS) == set(SAMPLES)
    for suffix, sample in SAMPLES.items():
        assert isinstance(sample, message_type(suffix))


@pytest.mark.parametrize("suffix", sorted(SAMPLES))
def test_round_trip_and_schema(suffix: str) -> None:
    message = SAMPLES[suffix]
    payload = message.to_json()
    decoded = type(message).from_json(payload)
    assert decoded.to_json() == payload
    schema = topic_schema(suffix)
    assert schema.name.startswith(("swerve.", "px4_msgs."))
    parsed_schema = json.loads(schema.data)
    assert parsed_schema["type"] == "object"
    check_schema(json.loads(payload), parsed_schema)


@pytest.mark.parametrize("suffix", sorted(SAMPLES))
def test_schemas_are_readable_by_foxglove(suffix: str) -> None:
    check_foxglove_readable(json.loads(topic_schema(suffix).data))


def test_scenario_schema_is_readable_by_foxglove_and_matches() -> None:
    from bridge.scenario import default_scenario, scenario_to_dict

    check_foxglove_readable(SCENARIO_SCHEMA)
    check_schema(json.loads(json.dumps(scenario_to_dict(default_scenario()))), SCENARIO_SCHEMA)


def test_nan_travels_as_null_and_comes_back() -> None:
    sp = TrajectorySetpoint(timestamp=5, velocity=(1.0, 2.0, 0.0))
    data = json.loads(sp.to_json())
    assert data["position"] == [None, None, None]
    assert data["yaw"] is None
    back = TrajectorySetpoint.from_json(sp.to_json())
    assert math.isnan(back.position[0]) and back.velocity == (1.0, 2.0, 0.0)
    assert math.isnan(back.yaw)
    command = VehicleCommand.from_json(VehicleCommand(timestamp=1, command=400).to_json())
    assert all(math.isnan(p) for p in command.params())


def test_odometry_yaw_from_quaternion() -> None:
    odom = SAMPLES["fmu/out/vehicle_odometry"]
    assert odom.yaw() == pytest.approx(0.5)


def test_status_names_and_ack() -> None:
    status = SAMPLES["fmu/out/vehicle_status"]
    assert status.armed and status.nav_state_name == "OFFBOARD"
    ack = VehicleCommandAck.from_json(
        VehicleCommandAck(timestamp=1, command=176, result=0).to_json()
    )
    assert ack.accepted


def test_truth_arrays_are_read_only_and_shaped() -> None:
    truth = SimTruth.from_json(_truth().to_json())
    assert truth.obstacle_positions.shape == (2, 2)
    with pytest.raises(ValueError):
        truth.obstacle_positions[0, 0] = 1.0
    empty = SimTruth(
        stamp=0.0,
        vehicle=truth.vehicle,
        obstacle_positions=[],
        obstacle_velocities=[],
        obstacle_radii=[],
    )
    assert SimTruth.from_json(empty.to_json()).obstacle_positions.shape == (0, 2)


@pytest.mark.parametrize(
    "payload",
    [
        b"not json",
        b"[1, 2]",
        b'{"stamp": 1.0}',
        b'{"stamp": 1, "vehicle": {"position": [1], "velocity": [0, 0], "yaw": 0},'
        b' "obstacles": {"positions": [], "velocities": [], "radii": []}}',
    ],
)
def test_bad_payloads_raise_decode_error(payload: bytes) -> None:
    with pytest.raises(SchemaDecodeError):
        SimTruth.from_json(payload)


def test_mismatched_lengths_rejected() -> None:
    with pytest.raises(SchemaDecodeError):
        SimTruth(
            stamp=0.0,
            vehicle=VehicleTruth((0, 0), (0, 0), 0.0),
            obstacle_positions=[[1, 1]],
            obstacle_velocities=[],
            obstacle_radii=[1.0],
        )
    with pytest.raises(SchemaDecodeError):
        Plan.from_dict({**_plan().to_dict(), "status": "flying"})


def test_stamps_in_nanoseconds() -> None:
    assert stamp_ns(SAMPLES["sim/truth"]) == 12_500_000_000
    assert stamp_ns(SAMPLES["fmu/out/vehicle_status"]) == 2_000_000_000


def test_unknown_topic_and_bad_key_are_user_errors() -> None:
    with pytest.raises(SwerveError, match="unknown topic"):
        message_type("sim/nothing")
    assert split_key("swerve/v1/fmu/out/vehicle_status") == ("v1", "fmu/out/vehicle_status")
    with pytest.raises(SwerveError):
        split_key("other/v1/x")


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(-1e3, 1e3), st.floats(-1e3, 1e3), st.floats(-10, 10), st.floats(0.1, 5)
        ),
        max_size=8,
    )
)
def test_truth_round_trip_property(rows: list[tuple[float, float, float, float]]) -> None:
    arr = np.array(rows, dtype=float).reshape(-1, 4)
    truth = SimTruth(
        stamp=1.0,
        vehicle=VehicleTruth((1.0, 2.0), (0.0, 0.0), 0.0),
        obstacle_positions=arr[:, :2],
        obstacle_velocities=arr[:, 2:3].repeat(2, axis=1),
        obstacle_radii=arr[:, 3],
    )
    back = SimTruth.from_json(truth.to_json())
    np.testing.assert_array_equal(back.obstacle_positions, truth.obstacle_positions)
    np.testing.assert_array_equal(back.obstacle_radii, truth.obstacle_radii)
