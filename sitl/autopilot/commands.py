"""COMMAND_LONG / COMMAND_INT handling with COMMAND_ACK, as PX4 answers them.

Commands addressed to this system (or broadcast) and to component 0 or 1 are executed; the
ACK always comes from 1/1 and names the command and the sender. Retries and duplicates are
just executed again: every handler is idempotent. Unknown commands are UNSUPPORTED.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

from pymavlink.dialects.v20 import common as mavlink

from sitl.autopilot import modes
from sitl.autopilot.commander import ACCEPTED, MAGIC_FORCE_DISARM, Commander, Result
from sitl.autopilot.geo import Home
from sitl.autopilot.streams import StreamSchedule
from sitl.autopilot.telemetry import (
    BUILDERS,
    MESSAGE_IDS,
    NAMES_BY_ID,
    TelemetryFrame,
    autopilot_version,
)
from sitl.autopilot.wire_fit import fit

AUTOPILOT_VERSION_ID = mavlink.MAVLINK_MSG_ID_AUTOPILOT_VERSION
INT32_MAX = 2**31 - 1
_GLOBAL_FRAMES = (
    mavlink.MAV_FRAME_GLOBAL,
    mavlink.MAV_FRAME_GLOBAL_INT,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT,
    mavlink.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
)


@dataclass(frozen=True)
class CommandArgs:
    """A COMMAND_LONG or COMMAND_INT in one shape (COMMAND_INT x/y as degrees)."""

    command: int
    p1: float
    p2: float
    p3: float
    p4: float
    p5: float
    p6: float
    p7: float
    frame: int = mavlink.MAV_FRAME_GLOBAL
    source: tuple[int, int] = (0, 0)

    @classmethod
    def from_message(cls, msg: Any) -> CommandArgs:
        src = (msg.get_srcSystem(), msg.get_srcComponent())
        if msg.get_type() == "COMMAND_INT":
            return cls(
                msg.command,
                msg.param1,
                msg.param2,
                msg.param3,
                msg.param4,
                msg.x / 1e7,
                msg.y / 1e7,
                msg.z,
                msg.frame,
                src,
            )
        return cls(
            msg.command,
            msg.param1,
            msg.param2,
            msg.param3,
            msg.param4,
            msg.param5,
            msg.param6,
            msg.param7,
            mavlink.MAV_FRAME_GLOBAL,
            src,
        )


@dataclass(frozen=True)
class Reply:
    """The result and the messages to send before the ACK (requested messages)."""

    result: Result
    before_ack: tuple[Any, ...] = field(default_factory=tuple)


class CommandContext(Protocol):
    commander: Commander
    home: Home
    system_id: int

    def frame(self) -> TelemetryFrame: ...
    def now_us(self) -> int: ...


Handler = Callable[[CommandContext, CommandArgs, StreamSchedule], Reply]


def _r(result: Result) -> Reply:
    return Reply(result)


def _code(code: int) -> Reply:
    return Reply(Result(code))


def arm_disarm(ctx: CommandContext, c: CommandArgs, _s: StreamSchedule) -> Reply:
    force = c.p2 == MAGIC_FORCE_DISARM
    if c.p1 >= 0.5:
        if force and not ctx.commander.armed:
            ctx.commander.crashed = False
        return _r(ctx.commander.arm())
    return _r(ctx.commander.disarm(force=force))


def nav_takeoff(ctx: CommandContext, c: CommandArgs, _s: StreamSchedule) -> Reply:
    return _r(ctx.commander.takeoff(c.p7))


def nav_land(ctx: CommandContext, _c: CommandArgs, _s: StreamSchedule) -> Reply:
    return _r(ctx.commander.set_mode(modes.LAND))


def nav_rtl(ctx: CommandContext, _c: CommandArgs, _s: StreamSchedule) -> Reply:
    return _r(ctx.commander.set_mode(modes.RTL))


def nav_loiter(ctx: CommandContext, _c: CommandArgs, _s: StreamSchedule) -> Reply:
    return _r(ctx.commander.set_mode(modes.LOITER))


def mission_start(ctx: CommandContext, c: CommandArgs, _s: StreamSchedule) -> Reply:
    mission = ctx.commander.mission
    if math.isfinite(c.p1) and 0 <= int(c.p1) < len(mission.mission):
        mission.current_seq = int(c.p1)
    return _r(ctx.commander.set_mode(modes.MISSION))


def do_set_mode(ctx: CommandContext, c: CommandArgs, _s: StreamSchedule) -> Reply:
    base = int(c.p1) if math.isfinite(c.p1) else 0
    if not base & modes.MODE_FLAG_CUSTOM_MODE_ENABLED:
        return _code(mavlink.MAV_RESULT_UNSUPPORTED)
    mode = modes.mode_from_request(c.p2, c.p3)
    if mode is None:
        return _code(mavlink.MAV_RESULT_UNSUPPORTED)
    return _r(ctx.commander.set_mode(mode))


def do_reposition(ctx: CommandContext, c: CommandArgs, _s: StreamSchedule) -> Reply:
    here = ctx.commander.vehicle.state.position
    if math.isfinite(c.p5) and math.isfinite(c.p6) and c.frame in _GLOBAL_FRAMES:
        north, east, _ = ctx.home.to_local(c.p5, c.p6, ctx.home.alt)
    else:
        north, east = here[0], here[1]
    if not math.isfinite(c.p7):
        down = here[2]
    elif c.frame in (mavlink.MAV_FRAME_GLOBAL, mavlink.MAV_FRAME_GLOBAL_INT):
        down = ctx.home.alt - c.p7
    else:
        down = -c.p7
    return _r(ctx.commander.reposition((north, east, down), c.p4))


def change_speed(ctx: CommandContext, c: CommandArgs, _s: StreamSchedule) -> Reply:
    return _r(ctx.commander.change_speed(c.p2))


def flight_termination(ctx: CommandContext, c: CommandArgs, _s: StreamSchedule) -> Reply:
    if c.p1 >= 0.5:
        return _r(ctx.commander.terminate())
    return _r(ACCEPTED)


def _message(ctx: CommandContext, msg_id: int) -> Any | None:
    if msg_id == AUTOPILOT_VERSION_ID:
        return autopilot_version(ctx.frame(), ctx.system_id)
    name = NAMES_BY_ID.get(msg_id)
    return BUILDERS[name](ctx.frame()) if name is not None else None


def request_message(ctx: CommandContext, c: CommandArgs, _s: StreamSchedule) -> Reply:
    msg = _message(ctx, int(c.p1)) if math.isfinite(c.p1) else None
    if msg is None:
        return _code(mavlink.MAV_RESULT_DENIED)
    return Reply(ACCEPTED, (msg,))


def request_capabilities(ctx: CommandContext, _c: CommandArgs, _s: StreamSchedule) -> Reply:
    return Reply(ACCEPTED, (_message(ctx, AUTOPILOT_VERSION_ID),))


def get_home_position(ctx: CommandContext, _c: CommandArgs, _s: StreamSchedule) -> Reply:
    return Reply(ACCEPTED, (_message(ctx, mavlink.MAVLINK_MSG_ID_HOME_POSITION),))


def set_message_interval(ctx: CommandContext, c: CommandArgs, s: StreamSchedule) -> Reply:
    # MESSAGE_INTERVAL reports the interval as an int32: a longer one could never be read back.
    if not math.isfinite(c.p1) or not math.isfinite(c.p2) or c.p2 > INT32_MAX:
        return _code(mavlink.MAV_RESULT_DENIED)
    msg_id = int(c.p1)
    if msg_id == mavlink.MAVLINK_MSG_ID_HEARTBEAT:
        return _code(mavlink.MAV_RESULT_FAILED)
    if msg_id not in NAMES_BY_ID:
        return _code(mavlink.MAV_RESULT_DENIED)
    s.set_interval(msg_id, c.p2, ctx.now_us())
    return _r(ACCEPTED)


def get_message_interval(ctx: CommandContext, c: CommandArgs, s: StreamSchedule) -> Reply:
    name = NAMES_BY_ID.get(int(c.p1)) if math.isfinite(c.p1) else None
    if name is None:
        return _code(mavlink.MAV_RESULT_DENIED)
    interval = s.interval_us(name)
    reply = mavlink.MAVLink_message_interval_message(MESSAGE_IDS[name], interval or -1)
    return Reply(ACCEPTED, (fit(reply),))


HANDLERS: dict[int, Handler] = {
    mavlink.MAV_CMD_COMPONENT_ARM_DISARM: arm_disarm,
    mavlink.MAV_CMD_NAV_TAKEOFF: nav_takeoff,
    mavlink.MAV_CMD_NAV_LAND: nav_land,
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH: nav_rtl,
    mavlink.MAV_CMD_NAV_LOITER_UNLIM: nav_loiter,
    mavlink.MAV_CMD_MISSION_START: mission_start,
    mavlink.MAV_CMD_DO_SET_MODE: do_set_mode,
    mavlink.MAV_CMD_DO_REPOSITION: do_reposition,
    mavlink.MAV_CMD_DO_FLIGHTTERMINATION: flight_termination,
    mavlink.MAV_CMD_DO_CHANGE_SPEED: change_speed,
    mavlink.MAV_CMD_REQUEST_MESSAGE: request_message,
    mavlink.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: request_capabilities,
    mavlink.MAV_CMD_GET_HOME_POSITION: get_home_position,
    mavlink.MAV_CMD_SET_MESSAGE_INTERVAL: set_message_interval,
    mavlink.MAV_CMD_GET_MESSAGE_INTERVAL: get_message_interval,
}


def is_for_us(msg: Any, system_id: int) -> bool:
    return msg.target_system in (0, system_id) and msg.target_component in (0, 1)


def handle_command(ctx: CommandContext, msg: Any, streams: StreamSchedule) -> list[Any]:
    """Execute a COMMAND_LONG/INT; returns the messages to send back, ACK last."""
    if not is_for_us(msg, ctx.system_id):
        return []
    args = CommandArgs.from_message(msg)
    handler = HANDLERS.get(args.command)
    reply = handler(ctx, args, streams) if handler else _code(mavlink.MAV_RESULT_UNSUPPORTED)
    out = list(reply.before_ack)
    if reply.result.text:
        ctx.commander.say(reply.result.text, mavlink.MAV_SEVERITY_CRITICAL)
    out.append(
        mavlink.MAVLink_command_ack_message(
            args.command, reply.result.code, 0, 0, args.source[0], args.source[1]
        )
    )
    return out


def handle_set_mode(ctx: CommandContext, msg: Any) -> None:
    """The legacy SET_MODE message: custom_mode carries main/sub mode as on the wire."""
    if msg.target_system not in (0, ctx.system_id):
        return
    if not msg.base_mode & modes.MODE_FLAG_CUSTOM_MODE_ENABLED:
        return
    mode = modes.mode_from_custom(msg.custom_mode)
    if mode is not None:
        ctx.commander.set_mode(mode)
