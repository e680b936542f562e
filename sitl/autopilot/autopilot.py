"""The autopilot of one vehicle: routes MAVLink messages to the commander, parameter,
mission and offboard handlers, and produces the telemetry each link is due.

It knows nothing of sockets or clocks: the node feeds it messages tagged with the link they
came in on and asks it what to send, at simulation time.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from pymavlink.dialects.v20 import common as mavlink

from sitl.autopilot import ftp
from sitl.autopilot.commander import Commander
from sitl.autopilot.commands import handle_command, handle_set_mode
from sitl.autopilot.geo import Home
from sitl.autopilot.manual import Sticks
from sitl.autopilot.mission import MissionStore
from sitl.autopilot.offboard import OffboardInput
from sitl.autopilot.params import AutopilotParams, ParamStore
from sitl.autopilot.streams import StreamSchedule
from sitl.autopilot.telemetry import BUILDERS, Target, TelemetryFrame
from sitl.params import McParams, SihParams
from sitl.simulation import VehicleView

_PARAM_MESSAGES = frozenset({"PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET"})
_MISSION_MESSAGES = frozenset(
    {
        "MISSION_COUNT",
        "MISSION_ITEM_INT",
        "MISSION_ITEM",
        "MISSION_REQUEST_LIST",
        "MISSION_REQUEST_INT",
        "MISSION_REQUEST",
        "MISSION_CLEAR_ALL",
        "MISSION_SET_CURRENT",
        "MISSION_ACK",
    }
)


class Autopilot:
    """Commander + parameters + mission + offboard input + per-link streams."""

    def __init__(
        self,
        vehicle: VehicleView,
        home: Home,
        link_rates: Sequence[dict[str, float]],
        system_id: int = 1,
    ) -> None:
        self.vehicle = vehicle
        self.home = home
        self.params = ParamStore(
            [replace(AutopilotParams(), MAV_SYS_ID=system_id), vehicle.sih, vehicle.mc],
            on_change=self._param_changed,
        )
        self.mission = MissionStore()
        self.offboard = OffboardInput()
        self.commander = Commander(vehicle, self.params, self.mission, self.offboard, home)
        self.streams = [StreamSchedule(rates) for rates in link_rates]
        self._time_us = 0
        self._frame: TelemetryFrame | None = None
        self._built: dict[str, Any] = {}  # messages built for the current frame
        self.on_offboard_setpoint: Any = None  # hook: (msg) -> None, for the lockstep clock

    # -- identity and time ----------------------------------------------------------------
    @property
    def system_id(self) -> int:
        return int(self.params.get("MAV_SYS_ID"))

    def now_us(self) -> int:
        return self._time_us

    def set_time(self, time_us: int) -> None:
        if time_us != self._time_us:
            self._time_us = time_us
            self._invalidate()

    def _invalidate(self) -> None:
        self._frame = None
        self._built.clear()

    def _param_changed(self, group: Any) -> None:
        if isinstance(group, SihParams):
            self.vehicle.set_params(sih=group)
        elif isinstance(group, McParams):
            self.vehicle.set_params(mc=group)

    def reset(self) -> None:
        """After the simulation reset: disarmed, Hold, offboard and streams restarted."""
        self.offboard.reset()
        self.commander.reset()
        self._time_us = 0
        self._frame = None
        self._built.clear()
        for s in self.streams:
            s.reset(0)

    # -- the control tick -----------------------------------------------------------------
    def update(self, dt: float) -> Any:
        """Run the commander at the current time; returns the Setpoint (or None) to fly."""
        self._invalidate()
        return self.commander.update(self._time_us / 1e6, dt)

    # -- incoming -------------------------------------------------------------------------
    def handle(self, msg: Any, link: int) -> list[Any]:
        """Process one message from `link`; returns the replies for that link."""
        kind = msg.get_type()
        if kind == "HEARTBEAT":
            if msg.type == mavlink.MAV_TYPE_GCS:
                self.commander.heartbeat_from_gcs()
            return []
        if kind == "SET_POSITION_TARGET_LOCAL_NED":
            if msg.target_system in (0, self.system_id):
                s = self.vehicle.state
                self.offboard.receive(msg, self._time_us / 1e6, s.position, s.yaw)
                if self.on_offboard_setpoint is not None:
                    self.on_offboard_setpoint(msg)
            return []
        if kind == "MANUAL_CONTROL":
            if msg.target in (0, self.system_id):
                sticks = Sticks.from_message(msg, self._time_us / 1e6)
                if sticks is not None:
                    self.commander.sticks = sticks
            return []
        if kind == "SET_ATTITUDE_TARGET":
            if msg.target_system in (0, self.system_id):
                hover = float(self.params.get("MPC_THR_HOVER"))
                self.offboard.receive_attitude(msg, self._time_us / 1e6, hover)
                if self.on_offboard_setpoint is not None:
                    self.on_offboard_setpoint(msg)
            return []
        self._invalidate()  # the message may change what telemetry says
        if kind in ("COMMAND_LONG", "COMMAND_INT"):
            return handle_command(self, msg, self.streams[link])
        if kind == "SET_MODE":
            handle_set_mode(self, msg)
            return []
        if kind in _PARAM_MESSAGES:
            if getattr(msg, "target_system", 0) not in (0, self.system_id):
                return []
            return self.params.handle(msg)
        if kind in _MISSION_MESSAGES:
            if msg.target_system not in (0, self.system_id):
                return []
            return self.mission.handle(msg)
        if kind == "PING" and msg.target_system == 0:
            return [
                mavlink.MAVLink_ping_message(
                    msg.time_usec, msg.seq, msg.get_srcSystem(), msg.get_srcComponent()
                )
            ]
        if kind == "FILE_TRANSFER_PROTOCOL":
            reply = ftp.nak(msg, self.system_id)
            return [reply] if reply is not None else []
        if kind == "TIMESYNC" and msg.tc1 == 0:
            return [mavlink.MAVLink_timesync_message(self._time_us * 1000, msg.ts1)]
        return []

    # -- outgoing -------------------------------------------------------------------------
    def drain_broadcast(self) -> list[Any]:
        """STATUSTEXTs and events for every link, oldest first."""
        c = self.commander
        out = [mavlink.MAVLink_statustext_message(sev, text.encode()) for sev, text in c.texts]
        out.extend(c.outbox)
        c.texts.clear()
        c.outbox.clear()
        return out

    def due(self, link: int, force: Sequence[str] = ()) -> list[Any]:
        """The stream messages `link` is due now, plus the `force`d ones (once each) that its
        client has not switched off; all of them if it switched off every one."""
        return self.build(self.due_names(link, force))

    def due_names(self, link: int, force: Sequence[str] = ()) -> list[str]:
        """What `due` builds, by name (advancing the streams' deadlines as `due` does)."""
        schedule = self.streams[link]
        names = schedule.due(self._time_us)
        for name in schedule.forced(force):
            if name not in names:
                names.append(name)
        return names

    def build(self, names: Sequence[str]) -> list[Any]:
        """The messages `names` for the current frame (each built once per frame)."""
        if not names:
            return []
        f = self.frame()
        built = self._built
        out = []
        for name in names:  # a message due on both links at once is built once
            msg = built.get(name)
            if msg is None:
                msg = built[name] = BUILDERS[name](f)
            out.append(msg)
        return out

    def next_due_us(self) -> int | None:
        times = [t for s in self.streams if (t := s.next_due_us()) is not None]
        return min(times) if times else None

    def frame(self) -> TelemetryFrame:
        if self._frame is None:
            self._frame = self._make_frame()
        return self._frame

    def _make_frame(self) -> TelemetryFrame:
        s = self.vehicle.state
        seen = self.vehicle.estimate  # EKF2's output, as PX4 publishes it (SWV_EST_EKF2)
        c = self.commander
        t = c.target
        return TelemetryFrame(
            time_us=self._time_us,
            position=seen.position,
            velocity=seen.velocity,
            acceleration=s.acceleration,
            quaternion=s.attitude,
            rates=s.angular_velocity,
            armed=c.armed,
            mode=c.mode,
            landed_state=int(c.landed_state),
            system_status=c.system_status,
            health_ok=c.health_ok,
            home=self.home,
            battery_cells=int(self.params.get("BAT1_N_CELLS")),
            throttle=s.thrust,
            motors=s.motors,
            target=Target(t.position, t.velocity, t.acceleration, t.yaw, t.yaw_rate),
            mission_seq=self.mission.current_seq,
            mission_count=len(self.mission.mission),
        )
