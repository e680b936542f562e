"""vehicle_command -> COMMAND_LONG: what MAVLink cannot carry is rejected before sending."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from bridge.ros2 import topics
from bridge.ros2.fmu import CommandRejected, command_message
from bridge.ros2.types import build


def command(**fields):
    return build(topics.VEHICLE_COMMAND.type, target_system=1, target_component=1, **fields)


@pytest.mark.parametrize(
    ("fields", "needle"),
    [
        ({"command": 400, "param5": 1e300}, "param5: 1e\\+300"),
        ({"command": 400, "param6": -3.5e38}, "param6"),
        ({"command": 70_000}, "command: expected a MAV_CMD id 0-65535, got 70000"),
    ],
)
def test_what_command_long_cannot_carry_is_rejected(fields: dict, needle: str) -> None:
    with pytest.raises(CommandRejected, match=needle):
        command_message(command(**fields))


def test_nan_inf_and_the_float32_edge_pass_as_mavlink_carries_them() -> None:
    msg = command_message(command(command=400, param1=math.inf, param5=-3.4e38, param6=math.nan))
    assert msg.command == 400 and msg.param1 == math.inf and msg.param5 == -3.4e38
    assert math.isnan(msg.param6)
    assert len(msg.pack(mavlink.MAVLink(None))) > 0  # it packs
