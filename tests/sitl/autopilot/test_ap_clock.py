"""The clocks with a fake wall clock: real time with a speed factor, and lockstep tokens."""

from __future__ import annotations

from sitl.clock import LockstepClock, RealTimeClock

PERIOD = 100_000


def test_real_time_clock_scales_and_rebases_after_a_stall() -> None:
    clock = RealTimeClock(speed=10.0, max_lag=0.5)
    assert clock.allowed_us(0, 100.0) == 0
    assert clock.allowed_us(0, 100.2) == 2_000_000  # 0.2 s wall x 10
    assert clock.wake_at(2_000_000, 2_004_000, 100.2) == 100.2 + 0.0004
    # Stalled for 3 s with the world at 2 s: no 30 s burst, at most max_lag of catching up.
    assert clock.allowed_us(2_000_000, 103.2) == 2_000_000 + 5_000_000
    assert clock.rebases == 1


def test_lockstep_advances_per_token_then_free_runs_at_real_time() -> None:
    clock = LockstepClock(PERIOD, timeout=2.0)
    sim = 0
    assert clock.allowed_us(sim, 10.0) == sim  # no token yet
    assert not clock.offer(time_boot_ms=50, sim_us=sim)  # a stale stamp is not the token
    assert clock.offer(time_boot_ms=0, sim_us=sim)
    assert clock.allowed_us(sim, 10.01) == sim + PERIOD
    sim += PERIOD
    clock.stepped(sim, 10.01)
    assert clock.allowed_us(sim, 11.5) == sim  # waiting, within the timeout
    assert clock.allowed_us(sim, 12.02) == sim + PERIOD  # timed out: one step by itself
    sim += PERIOD
    clock.stepped(sim, 12.02)
    assert clock.allowed_us(sim, 12.05) == sim  # free-running at real time: 0.1 s per step
    assert clock.allowed_us(sim, 12.13) == sim + PERIOD
    sim += PERIOD
    clock.stepped(sim, 12.13)
    assert clock.free_steps == 2
    assert clock.offer(time_boot_ms=sim // 1000, sim_us=sim)  # the autonomy is back
    assert clock.allowed_us(sim, 12.14) == sim + PERIOD
    clock.stepped(sim + PERIOD, 12.14)
    assert clock.allowed_us(sim + PERIOD, 13.0) == sim + PERIOD  # back to waiting for tokens
