"""`swerve analyze --plot`: a top-down picture of a logged flight and its time series.

Left: the map seen from above with north up and east to the right: walls, static blocks,
each obstacle's path as a faint trail and the vehicle's path, both coloured by the time
since OFFBOARD, and the obstacles and vehicle drawn at one named moment (the collision, or
else the closest approach). Right: speed, clearance and yaw against the same clock.
The figure is `PLOT_SIZE` pixels, whatever the map.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from bridge.errors import SwerveError
from scenarios.analyze import FlightReport, clearance_series, window_start
from scenarios.flight_log import FlightLog

PLOT_SIZE = (1400, 700)  # pixels
_DPI = 100
_TIME_CMAP = "viridis"


def named_moment(log: FlightLog, report: FlightReport) -> tuple[int, str]:
    """The truth sample the picture shows the obstacles at, and its caption: the first
    collision if there was one, else the closest approach inside the flight."""
    start = window_start(log)
    if report.outcome.endswith("collision"):
        i = int(np.clip(np.searchsorted(log.t, report.outcome_time_s - 1e-9), 0, len(log.t) - 1))
        return i, f"collision at {log.t[i] - start:.1f} s"
    inside = np.flatnonzero((log.t >= start - 1e-9) & (log.t <= report.outcome_time_s + 1e-9))
    if not len(inside):
        inside = np.arange(len(log.t))
    gaps = clearance_series(log)[inside]
    if not np.isfinite(gaps).any():
        return int(inside[-1]), f"end at {log.t[inside[-1]] - start:.1f} s"
    i = int(inside[np.nanargmin(np.where(np.isfinite(gaps), gaps, np.nan))])
    gap = float(clearance_series(log)[i])
    return i, f"closest approach {gap:.1f} m at {log.t[i] - start:.1f} s"


def plot_flight(log: FlightLog, report: FlightReport, out: str | Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle

    out = Path(out)
    fig = plt.figure(figsize=(PLOT_SIZE[0] / _DPI, PLOT_SIZE[1] / _DPI), dpi=_DPI)
    grid = fig.add_gridspec(3, 2, width_ratios=(1.0, 1.1), wspace=0.25, hspace=0.35)
    ax = fig.add_subplot(grid[:, 0])
    scenario = log.scenario
    north, east = scenario.map.size
    ax.add_patch(Rectangle((0, 0), east, north, fill=False, lw=2, ec="black"))
    for rect in scenario.map.static:
        ax.add_patch(
            Rectangle(
                (rect.min[1], rect.min[0]),
                rect.max[1] - rect.min[1],
                rect.max[0] - rect.min[0],
                color="dimgray",
            )
        )
    start = window_start(log)
    since = log.t - start  # one clock everywhere: seconds since OFFBOARD
    flight = (log.t >= start - 1e-9) & (log.t <= report.outcome_time_s + 1e-9)
    if flight.sum() < 2:
        flight = np.ones(len(log.t), dtype=bool)
    norm = plt.Normalize(0.0, max(float(since[flight][-1]), 1e-3))
    _obstacle_trails(ax, log, flight, since, norm)
    moment, caption = named_moment(log, report)
    for j, centre in enumerate(log.obstacles[moment]):
        if np.isfinite(centre).all():
            ax.add_patch(
                Circle((centre[1], centre[0]), log.radii[j], fc="tab:red", ec="darkred", alpha=0.6)
            )
    points = log.position[flight][:, ::-1].reshape(-1, 1, 2)
    path = _segments(ax, points, since[flight], norm, width=2.5)
    fig.colorbar(path, ax=ax, fraction=0.04, pad=0.02, label="time since OFFBOARD (s)")
    here = log.position[moment]
    ax.add_patch(
        Circle((here[1], here[0]), log.vehicle_radius, fc="none", ec="tab:blue", lw=2, zorder=4)
    )
    sx, sy = scenario.vehicle.start
    gx, gy = scenario.vehicle.goal
    ax.plot(sy, sx, "o", color="tab:blue", ms=9, label="start")
    ax.plot(gy, gx, "*", color="gold", mec="black", ms=16, label="goal")
    ax.add_patch(Circle((gy, gx), scenario.run.goal_tolerance, fill=False, ls="--", ec="goldenrod"))
    ax.plot([], [], "o", color="tab:red", alpha=0.6, ms=9, label=f"obstacles, {caption}")
    ax.plot([], [], "o", mfc="none", mec="tab:blue", mew=2, ms=9, label="vehicle then")
    if report.outcome.endswith("collision"):
        ax.plot(here[1], here[0], "X", color="red", ms=14, label="collision", zorder=5)
    ax.set_xlim(0, east)
    ax.set_ylim(0, north)
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_title(
        f"{scenario.name}: {report.outcome} {report.time_s:.1f} s after OFFBOARD\n"
        f"obstacles drawn at the {caption}",
        fontsize=11,
    )
    ax.legend(loc="upper left", fontsize=8)

    speed = np.linalg.norm(log.velocity, axis=1)
    series = (
        ("speed (m/s)", speed),
        ("clearance (m)", clearance_series(log)),
        ("yaw (deg)", np.degrees(np.unwrap(log.yaw))),
    )
    for row, (label, values) in enumerate(series):
        panel = fig.add_subplot(grid[row, 1])
        panel.plot(since, np.where(np.isfinite(values), values, np.nan), lw=1.2)
        panel.set_ylabel(label)
        panel.axvline(report.time_s, color="red", lw=0.8, ls=":")
        panel.axvspan(report.time_s, max(float(since[-1]), report.time_s), color="0.92")
        panel.axvline(since[moment], color="tab:red", lw=0.8, alpha=0.5)
        if label.startswith("clearance"):
            panel.axhline(0.0, color="black", lw=0.6)
        panel.grid(alpha=0.3)
    panel.set_xlabel(
        "time since OFFBOARD (s); dotted: the outcome (grey after it), solid: the moment drawn"
    )
    fig.subplots_adjust(left=0.05, right=0.97, top=0.92, bottom=0.08)
    try:
        fig.savefig(out, dpi=_DPI)
    except OSError as exc:
        raise SwerveError(f"{out}: cannot write the plot: {exc.strerror}") from None
    finally:
        plt.close(fig)
    return out


def _segments(ax: Any, points: np.ndarray, times: np.ndarray, norm: Any, **style: Any) -> Any:
    """A polyline (K, 1, 2) coloured by time, one segment per sample."""
    from matplotlib.collections import LineCollection

    lines = LineCollection(
        np.concatenate([points[:-1], points[1:]], axis=1),
        cmap=_TIME_CMAP,
        norm=norm,
        linewidths=style.get("width", 1.0),
        alpha=style.get("alpha"),
    )
    lines.set_array(times[:-1])
    ax.add_collection(lines)
    return lines


def _obstacle_trails(
    ax: Any, log: FlightLog, flight: np.ndarray, since: np.ndarray, norm: Any
) -> None:
    """Each obstacle's path during the flight as a faint trail in the same time colours as
    the vehicle's, so where both were at one moment reads off the colour."""
    times = since[flight]
    for j in range(log.obstacles.shape[1]):
        track = log.obstacles[flight, j, ::-1]
        ok = np.isfinite(track).all(axis=1)
        if ok.sum() >= 2:
            _segments(ax, track[ok].reshape(-1, 1, 2), times[ok], norm, width=1.5, alpha=0.35)
