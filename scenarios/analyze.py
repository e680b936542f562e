"""`swerve analyze`: the outcome and statistics of one flight, recomputed from its log alone.

The trial window runs from the switch to OFFBOARD (or the first truth sample, if the log
has no modes) to the trial's first event: success (the vehicle within `goal_tolerance` of
the goal), a static or dynamic collision (recorded contacts, and contacts recomputed from
the truth), deadlock (a plan says so, or `deadlock_replans` failed replans in a row at rest,
the paper's rule) or timeout (`run.timeout` s in the window).

Path length and clearance are taken over that window (closed by the first truth sample at
or after the event), from `sim/truth`; the setpoint stream, tracking error and
field-of-view shares over the whole flight after the switch to OFFBOARD, and the time in
each mode over the whole log. Field names follow the result columns of `swerve run`
(`outcome`, `time_s`, `path_length_m`, `min_clearance_m`).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from bridge.channels import METADATA_NAME
from bridge.errors import SwerveError
from scenarios.flight_log import FlightLog, load_flight

OUTCOMES = ("success", "static_collision", "dynamic_collision", "deadlock", "timeout")


@dataclass(frozen=True)
class SetpointStats:
    """`rate_hz` is the stream's nominal rate (median step); `mean_rate_hz` counts gaps in."""

    count: int
    rate_hz: float
    mean_rate_hz: float
    max_gap_s: float
    gaps: tuple[tuple[float, float], ...]  # (start time, length) of each gap, s


@dataclass(frozen=True)
class Spread:
    """Summary of a sample: mean, median, 95th percentile and max."""

    count: int
    mean: float
    median: float
    p95: float
    max: float

    @classmethod
    def of(cls, values: np.ndarray) -> Spread | None:
        values = values[np.isfinite(values)]
        if not len(values):
            return None
        return cls(
            count=len(values),
            mean=float(np.mean(values)),
            median=float(np.median(values)),
            p95=float(np.percentile(values, 95)),
            max=float(np.max(values)),
        )


@dataclass(frozen=True)
class FlightReport:
    file: str
    swerve_version: str
    planner: str
    gaze: str
    seed: str
    outcome: str
    outcome_time_s: float
    reported_outcome: str | None
    time_s: float
    path_length_m: float
    min_clearance_m: float
    collisions: int
    time_in_mode_s: dict[str, float]
    setpoints: SetpointStats
    tracking_error_m: Spread | None
    planner_cycle_ms: Spread | None
    fov_fraction: tuple[float, ...]

    def to_dict(self) -> dict[str, Any]:
        data = asdict(self)
        data["min_clearance_m"] = _finite_or_none(self.min_clearance_m)
        return data

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), indent=2)


def _finite_or_none(value: float) -> float | None:
    return value if math.isfinite(value) else None


def window_start(log: FlightLog) -> float:
    """When the autonomy took over: the first OFFBOARD sample, else the first truth sample."""
    for t, mode in zip(log.mode_t.tolist(), log.mode, strict=True):
        if mode == "OFFBOARD":
            return float(t)
    return float(log.t[0])


def clearance_series(log: FlightLog) -> np.ndarray:
    """Gap between the vehicle disc and the nearest obstacle disc at each truth sample."""
    if log.obstacles.shape[1] == 0:
        return np.full(len(log.t), np.inf)
    d = np.linalg.norm(log.obstacles - log.position[:, None, :], axis=2)
    gaps = d - log.radii[None, :] - log.vehicle_radius
    return np.nanmin(np.where(np.isnan(gaps), np.inf, gaps), axis=1)


def static_contact(log: FlightLog) -> np.ndarray:
    """Truth samples where the vehicle disc touches a wall or a static block."""
    x, y = log.position[:, 0], log.position[:, 1]
    r = log.vehicle_radius
    world = log.scenario.map
    hit = np.zeros(len(log.t), dtype=bool)
    if world.walls:
        hit |= (x < r) | (y < r) | (x > world.size[0] - r) | (y > world.size[1] - r)
    for rect in world.static:
        cx = np.clip(x, rect.min[0], rect.max[0])
        cy = np.clip(y, rect.min[1], rect.max[1])
        hit |= (cx - x) ** 2 + (cy - y) ** 2 < r * r
    return hit


def first_events(log: FlightLog, start: float) -> list[tuple[float, str]]:
    """Every kind of trial-ending event at its first occurrence after `start`, in time order."""
    events: list[tuple[float, str]] = []
    after = log.t >= start - 1e-9
    goal = np.asarray(log.scenario.vehicle.goal)
    reached = after & (
        np.linalg.norm(log.position - goal, axis=1) <= log.scenario.run.goal_tolerance
    )
    if reached.any():
        events.append((float(log.t[np.argmax(reached)]), "success"))
    for kind in ("static", "dynamic"):
        times = [t for t, k, _ in log.collisions if k == kind and t >= start - 1e-9]
        if kind == "dynamic":
            touching = after & (clearance_series(log) < 0.0)
        else:
            touching = after & static_contact(log)
        if touching.any():
            times.append(float(log.t[np.argmax(touching)]))
        if times:
            events.append((min(times), f"{kind}_collision"))
    deadlock = deadlock_time(log, start)
    if deadlock is not None:
        events.append((deadlock, "deadlock"))
    timeout = start + log.scenario.run.timeout
    if log.t[-1] >= timeout:
        events.append((timeout, "timeout"))
    return sorted(events)


def deadlock_time(log: FlightLog, start: float) -> float | None:
    """When the planner gave up: a plan that says `deadlock`, or the paper's rule recomputed
    from the plans (`deadlock_replans` failed replans in a row with the vehicle at rest)."""
    if "deadlock" not in log.plan_status and "no_solution" not in log.plan_status:
        return None
    from autonomy.planners.base import PlannerLimits  # scipy-heavy: only when needed

    limits = PlannerLimits()
    failed = 0
    speed = np.linalg.norm(log.velocity, axis=1)
    for t, status in zip(log.plan_t.tolist(), log.plan_status, strict=True):
        if t < start - 1e-9:
            continue
        if status == "deadlock":
            return float(t)
        at_rest = float(np.interp(t, log.t, speed)) < limits.rest_speed
        failed = failed + 1 if status == "no_solution" and at_rest else 0
        if failed >= limits.deadlock_replans:
            return float(t)
    return None


def time_in_modes(log: FlightLog, end: float) -> dict[str, float]:
    """Seconds spent in each flight mode, each sample lasting until the next (or `end`)."""
    out: dict[str, float] = {}
    if not len(log.mode_t):
        return out
    bounds = np.append(log.mode_t, max(end, float(log.mode_t[-1])))
    for mode, length in zip(log.mode, np.diff(bounds).tolist(), strict=True):
        out[mode] = out.get(mode, 0.0) + max(length, 0.0)
    return {mode: round(seconds, 6) for mode, seconds in out.items()}


def setpoint_stats(times: np.ndarray, start: float, end: float) -> SetpointStats:
    """Rate and gaps of the setpoint stream inside the window (repeated stamps count once)."""
    inside = np.unique(times[(times >= start - 1e-9) & (times <= end + 1e-9)])
    if len(inside) < 2:
        return SetpointStats(len(inside), 0.0, 0.0, 0.0, ())
    steps = np.diff(inside)
    median = float(np.median(steps))
    threshold = max(3.0 * median, 0.1)
    gaps = tuple((float(inside[i]), float(steps[i])) for i in np.flatnonzero(steps > threshold))
    mean_rate = (len(inside) - 1) / float(inside[-1] - inside[0])
    return SetpointStats(len(inside), 1.0 / median, mean_rate, float(steps.max()), gaps)


def tracking_error(log: FlightLog, start: float, end: float) -> Spread | None:
    """Horizontal distance between each position setpoint and the vehicle at that time."""
    keep = (log.setpoint_t >= start - 1e-9) & (log.setpoint_t <= end + 1e-9)
    keep &= np.isfinite(log.setpoint_ned[:, :2]).all(axis=1)
    if not keep.any():
        return None
    t = log.setpoint_t[keep]
    if len(log.odometry_t) >= 2:
        order = np.argsort(log.odometry_t, kind="stable")
        source_t, source_ne = log.odometry_t[order], log.odometry_ned[order, :2]
    else:
        source_t, source_ne = log.t, log.position - np.asarray(log.scenario.vehicle.start)
    vehicle = np.column_stack([np.interp(t, source_t, source_ne[:, i]) for i in range(2)])
    return Spread.of(np.linalg.norm(log.setpoint_ned[keep, :2] - vehicle, axis=1))


def fov_fraction(log: FlightLog, start: float, end: float) -> tuple[float, ...]:
    """Per obstacle: the share of truth samples in the window with its disc inside the
    sensor's field of view and range (occlusion by other obstacles is not considered)."""
    keep = (log.t >= start - 1e-9) & (log.t <= end + 1e-9)
    if not keep.any() or log.obstacles.shape[1] == 0:
        return ()
    sensor = log.scenario.sensor
    rel = log.obstacles[keep] - log.position[keep, None, :]
    d = np.linalg.norm(rel, axis=2)
    in_range = d - log.radii[None, :] <= sensor.range
    if sensor.fov_deg >= 360.0:
        seen = in_range
    else:
        bearing = np.arctan2(rel[..., 1], rel[..., 0]) - log.yaw[keep, None]
        off = np.abs((bearing + np.pi) % (2 * np.pi) - np.pi)
        width = np.arcsin(np.clip(log.radii[None, :] / np.maximum(d, 1e-9), 0.0, 1.0))
        seen = in_range & (off <= math.radians(sensor.fov_deg) / 2.0 + width)
    return tuple(
        round(float(f), 6) for f in np.nanmean(np.where(np.isnan(d), np.nan, seen), axis=0)
    )


def check_own_truth(log: FlightLog, start: float) -> None:
    """Refuse to score a log whose ground truth is not all of this one flight's.

    A batch flies trial after trial on one simulator, reset in between; a log that begins
    away from the mission's start, repeats an instant, or ends before the trial window holds
    another flight's samples or lost its own, and scoring it would make up an outcome (a
    success in 0 s from a truth that stopped before OFFBOARD).
    """
    v, where = log.scenario.vehicle, f"{log.path}: sim/truth"
    off = math.dist(log.position[0], v.start)
    if off > log.scenario.run.goal_tolerance:
        x, y = log.position[0]
        raise SwerveError(
            f"{where}: the first vehicle pose ({x:.2f}, {y:.2f}) at t={log.t[0]:.2f} s is "
            f"{off:.2f} m from the start ({v.start[0]:g}, {v.start[1]:g}); not scored"
        )
    repeats = np.flatnonzero(np.diff(log.t) <= 0.0)
    if len(repeats):
        raise SwerveError(
            f"{where}: two samples at t={log.t[repeats[0]]:.2f} s (another flight's?); not scored"
        )
    if log.t[-1] < start - 1e-9:
        raise SwerveError(
            f"{where}: ends at t={log.t[-1]:.2f} s, before the trial window opens at "
            f"t={start:.2f} s (the log lost the flight); not scored"
        )


def analyze(log: FlightLog) -> FlightReport:
    """The report of one flight; a SwerveError for a log that cannot be scored honestly."""
    start = window_start(log)
    check_own_truth(log, start)
    events = first_events(log, start)
    reported = log.reported.get("outcome")
    if events:
        end, outcome = events[0]
    else:
        end = float(log.t[-1])
        outcome = reported if reported in OUTCOMES else "timeout"
    last = float(max(log.t[-1], end))
    # up to the first truth sample at or after the event: a contact found between samples
    # (the simulator checks at its physics rate) then shows in the clearance
    closing = log.t[log.t >= end - 1e-9]
    window = (log.t >= start - 1e-9) & (log.t <= (closing[0] if len(closing) else end) + 1e-9)
    path = log.position[window]
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))) if len(path) > 1 else 0.0
    clearance = clearance_series(log)[window]
    info = log.metadata.get(METADATA_NAME, {})
    cycles = Spread.of(log.plan_cycle * 1e3) if len(log.plan_cycle) else None
    return FlightReport(
        file=str(log.path),
        swerve_version=info.get("swerve_version", ""),
        planner=info.get("planner", ""),
        gaze=info.get("gaze", ""),
        seed=info.get("seed", ""),
        outcome=outcome,
        outcome_time_s=end,
        reported_outcome=reported,
        time_s=max(end - start, 0.0),
        path_length_m=length,
        min_clearance_m=float(clearance.min()) if len(clearance) else math.inf,
        collisions=len(log.collisions),
        time_in_mode_s=time_in_modes(log, last),
        setpoints=setpoint_stats(log.setpoint_t, start, last),
        tracking_error_m=tracking_error(log, start, last),
        planner_cycle_ms=cycles,
        fov_fraction=fov_fraction(log, start, last),
    )


def analyze_file(path: str | Path) -> FlightReport:
    return analyze(load_flight(path))


def format_report(report: FlightReport) -> str:
    """A short human-readable table."""
    sp = report.setpoints
    said = f" (flying process said: {report.reported_outcome})" if report.reported_outcome else ""
    rows = [
        ("file", report.file),
        (
            "planner / gaze",
            f"{report.planner or '?'} / {report.gaze or '?'} (seed {report.seed or '?'})",
        ),
        (
            "outcome",
            f"{report.outcome} {report.time_s:.2f} s after OFFBOARD "
            f"(simulation time {report.outcome_time_s:.2f} s){said}",
        ),
        ("flight time", f"{report.time_s:.2f} s (OFFBOARD to the outcome)"),
        ("path length", f"{report.path_length_m:.2f} m"),
        ("min clearance", f"{report.min_clearance_m:.2f} m"),
        ("collisions", str(report.collisions)),
        (
            "time in mode",
            ", ".join(f"{m} {s:.1f} s" for m, s in report.time_in_mode_s.items()) or "-",
        ),
        (
            "setpoints",
            f"{sp.count} at {sp.rate_hz:.1f} Hz (mean {sp.mean_rate_hz:.1f}), "
            f"max gap {sp.max_gap_s:.3f} s, {len(sp.gaps)} gaps",
        ),
    ]
    if report.tracking_error_m is not None:
        e = report.tracking_error_m
        rows.append(
            ("tracking error", f"mean {e.mean:.2f} m, p95 {e.p95:.2f} m, max {e.max:.2f} m")
        )
    if report.planner_cycle_ms is not None:
        c = report.planner_cycle_ms
        rows.append(
            ("planner cycle", f"median {c.median:.1f} ms, p95 {c.p95:.1f} ms, max {c.max:.1f} ms")
        )
    if report.fov_fraction:
        fractions = np.asarray(report.fov_fraction)
        rows.append(
            (
                "in field of view",
                f"{len(fractions)} obstacles: mean {fractions.mean():.0%}, "
                f"max {fractions.max():.0%}, never seen {int(np.sum(fractions == 0))}",
            )
        )
    width = max(len(name) for name, _ in rows)
    return "\n".join(f"{name:<{width}}  {value}" for name, value in rows)
