"""The node's first tick: the newest instant of an autopilot, not one from inside a burst.

The links here stand in for the autopilot (the node is the thing under test): one replays
what a lockstepped SITL sends after connect answered it (a period's samples, then its clock
holds), one a vehicle in real time whose clock keeps running.
"""

from __future__ import annotations

import time

from autonomy.link.base import (
    AutopilotInfo,
    Limits,
    LinkCounters,
    Setpoint,
    VehicleLink,
    VehicleState,
    VehicleStatus,
)
from autonomy.node import SETTLE_QUIET, Brain, FlightNode, NodeConfig


class ScriptedLink(VehicleLink):
    """Telemetry times (s) handed out one per `spacing` of wall time, then held."""

    def __init__(self, times: list[float], spacing: float) -> None:
        self.counters = LinkCounters()
        self._times, self._spacing = times, spacing
        self._start = time.monotonic()
        self._state: VehicleState | None = self._at(0)

    def _at(self, i: int) -> VehicleState:
        return VehicleState(self._times[i], (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0)

    def poll(self, timeout: float) -> bool:
        time.sleep(timeout)
        due = int((time.monotonic() - self._start) / self._spacing)
        fresh = self._at(min(due, len(self._times) - 1))
        new = fresh.time != self._state.time
        self._state = fresh
        return new

    def state(self) -> VehicleState | None:
        return self._state

    def connect(self, timeout: float) -> AutopilotInfo:
        return AutopilotInfo(1, 1, 2, 12, True, True)

    def status(self) -> VehicleStatus:
        return VehicleStatus()

    def read_limits(self, timeout: float) -> Limits:
        return Limits()

    def send_setpoint(self, setpoint: Setpoint) -> None:
        self.counters.setpoints_sent += 1

    def command(self, command: int, params: tuple[float, ...], timeout: float = 3.0) -> int:
        return 0

    def fileno(self) -> int:
        return -1

    def close(self) -> None:
        pass


def _node(link: VehicleLink) -> FlightNode:
    return FlightNode(link, Brain(), NodeConfig(goal=(10.0, 0.0)), log=lambda _m: None)


def test_a_lockstep_burst_is_waited_out_and_the_held_instant_is_the_first_tick() -> None:
    # connect saw 4 ms (the first sample of the burst the period 0 -> 100 ms sends); the
    # rest come 30 ms apart here (a loaded machine), then the clock holds at 100 ms.
    link = ScriptedLink([0.004, 0.036, 0.068, 0.100], spacing=0.03)
    node = _node(link)
    t0 = time.monotonic()
    node._settle()
    assert link.state().time == 0.100
    assert time.monotonic() - t0 >= SETTLE_QUIET  # it waited for the clock to stand still


def test_a_running_clock_settles_within_a_period() -> None:
    # a vehicle in real time: telemetry every 20 ms of wall and autopilot time, for ever
    link = ScriptedLink([0.02 * i for i in range(1000)], spacing=0.02)
    node = _node(link)
    t0 = time.monotonic()
    node._settle()
    assert link.state().time >= 0.1 - 1e-9  # one period past what connect saw
    assert time.monotonic() - t0 < SETTLE_QUIET + 0.5


class HeldLink(ScriptedLink):
    """A clock that has stood still for a second already (parameters were read meanwhile)."""

    polls = 0

    def telemetry_age(self) -> float | None:
        return 1.0

    def poll(self, timeout: float) -> bool:
        self.polls += 1
        return super().poll(timeout)


def test_a_clock_the_link_saw_hold_costs_no_wait() -> None:
    link = HeldLink([0.100], spacing=0.03)
    node = _node(link)
    t0 = time.monotonic()
    node._settle()
    assert link.polls == 0  # not one wait for telemetry
    assert time.monotonic() - t0 < SETTLE_QUIET / 2
    assert link.state().time == 0.100
