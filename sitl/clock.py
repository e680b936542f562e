"""How simulation time advances against wall time: real time, `--speed F`, or lockstep.

All MAVLink timestamps (time_boot_ms, time_usec) are simulation time.

Real time (`RealTimeClock`): the simulation may reach ``speed * (wall - wall0)``; the node
runs its scheduler up to that instant and sleeps until the next deadline. Deadlines
accumulate; if the process falls more than `max_lag` wall seconds behind (a stall, a flood),
the clock re-bases instead of bursting to catch up.

Lockstep (`LockstepClock`), the protocol between `swerve sitl --lockstep` and an autonomy:

1. The world advances in control periods of `run.dt` (0.1 s; 25 physics steps inside).
2. After each period the SITL sends telemetry stamped with the new simulation time, in one
   datagram: LOCAL_POSITION_NED, ATTITUDE and ODOMETRY (less those the client switched off
   with SET_MESSAGE_INTERVAL -1, unless it switched off all three), plus any stream due then.
   While it waits for the token it repeats those three every 0.1 s wall (same time, same
   state), so a late joiner or a lost datagram does not stall the protocol.
3. The autonomy answers with a SET_POSITION_TARGET_LOCAL_NED on the API link whose
   `time_boot_ms` equals the SITL's current simulation time_boot_ms (the newest telemetry
   stamp). That setpoint is the token: it is applied and the world advances one period.
   Setpoints with other stamps are still taken as setpoints but do not advance the world.
   Clients stream setpoints before OFFBOARD (as MAVSDK does), so tokens also pace takeoff.
4. If no token arrives for `timeout` wall seconds (`--lockstep-timeout`, 2 s), the SITL
   advances by itself at real time (one period per period) until a token arrives, so a dead
   autonomy meets the offboard-loss failsafe (COM_OF_LOSS_T, in simulation time) instead of
   hanging the simulation.

With the same scenario, seed and setpoint sequence, a lockstep flight is bit-identical.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Protocol


class Clock(Protocol):
    def allowed_us(self, sim_us: int, wall: float) -> int:
        """The simulation time the world may advance to now."""
        ...

    def wake_at(self, sim_us: int, next_event_us: int, wall: float) -> float:
        """Wall time at which the node should next try to advance."""
        ...

    def stepped(self, sim_us: int, wall: float) -> None:
        """The world has advanced to `sim_us`."""
        ...


class RealTimeClock:
    """Simulation time = speed x wall time, re-based after stalls longer than `max_lag`."""

    def __init__(self, speed: float = 1.0, max_lag: float = 0.5) -> None:
        if not speed > 0:
            raise ValueError(f"speed must be positive, got {speed}")
        self.speed = speed
        self.max_lag = max_lag
        self._wall0: float | None = None
        self._sim0 = 0
        self.rebases = 0

    def start(self, sim_us: int, wall: float) -> None:
        self._wall0, self._sim0 = wall, sim_us

    def allowed_us(self, sim_us: int, wall: float) -> int:
        if self._wall0 is None:
            self.start(sim_us, wall)
        assert self._wall0 is not None
        target = self._sim0 + int((wall - self._wall0) * self.speed * 1e6)
        if (target - sim_us) / 1e6 / self.speed > self.max_lag:
            self.rebases += 1
            self.start(sim_us, wall - self.max_lag)
            target = self._sim0 + int(self.max_lag * self.speed * 1e6)
        return target

    def wake_at(self, sim_us: int, next_event_us: int, wall: float) -> float:
        if self._wall0 is None:
            return wall
        return self._wall0 + (next_event_us - self._sim0) / 1e6 / self.speed

    def stepped(self, sim_us: int, wall: float) -> None:
        pass


class LockstepClock:
    """Advance one period per token; free-run at real time after `timeout` without one."""

    def __init__(self, period_us: int, timeout: float = 2.0) -> None:
        self.period_us = period_us
        self.timeout = timeout
        self._token = False
        self._last_step_wall: float | None = None
        self._free_running = False
        self.tokens = 0
        self.free_steps = 0

    def offer(self, time_boot_ms: int, sim_us: int) -> bool:
        """A setpoint stamped `time_boot_ms` arrived: is it the token for `sim_us`?"""
        if time_boot_ms == sim_us // 1000:
            self._token = True
            self.tokens += 1
            return True
        return False

    def allowed_us(self, sim_us: int, wall: float) -> int:
        if self._last_step_wall is None:
            self._last_step_wall = wall
        if self._token:
            return sim_us + self.period_us
        wait = self.period_us / 1e6 if self._free_running else self.timeout
        if wall - self._last_step_wall >= wait:
            return sim_us + self.period_us
        return sim_us

    def wake_at(self, sim_us: int, next_event_us: int, wall: float) -> float:
        if self._token:
            return wall
        if self._last_step_wall is None:
            return wall
        wait = self.period_us / 1e6 if self._free_running else self.timeout
        return self._last_step_wall + wait

    def stepped(self, sim_us: int, wall: float) -> None:
        if self._token:
            self._free_running = False
            self._last_step_wall = wall
        else:
            self.free_steps += 1
            if self._free_running and self._last_step_wall is not None:
                self._last_step_wall += self.period_us / 1e6  # keep real-time deadlines
            else:
                self._free_running = True
                self._last_step_wall = wall
        self._token = False


WallClock = Callable[[], float]
monotonic: WallClock = time.monotonic
