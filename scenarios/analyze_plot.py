"""`swerve analyze --plot`: a top-down picture of a logged flight and its time series.

Left: the map seen from above with north up and east to the right (walls, static blocks,
obstacle tracks fading from faint (early) to solid (late), the vehicle path coloured by
speed, start, goal and the first collision). Right: speed, clearance and yaw over time.
The figure is `PLOT_SIZE` pixels, whatever the map.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from scenarios.analyze import FlightReport, clearance_series
from scenarios.flight_log import FlightLog

PLOT_SIZE = (1400, 700)  # pixels
_DPI = 100


def plot_flight(log: FlightLog, report: FlightReport, out: str | Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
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
    _obstacle_tracks(ax, log, LineCollection)
    speed = np.linalg.norm(log.velocity, axis=1)
    points = log.position[:, ::-1].reshape(-1, 1, 2)
    if len(points) > 1:
        path = LineCollection(np.concatenate([points[:-1], points[1:]], axis=1), cmap="viridis")
        path.set_array(speed[:-1])
        path.set_linewidth(2.5)
        ax.add_collection(path)
        fig.colorbar(path, ax=ax, fraction=0.04, pad=0.02, label="speed (m/s)")
    sx, sy = scenario.vehicle.start
    gx, gy = scenario.vehicle.goal
    ax.plot(sy, sx, "o", color="tab:blue", ms=9, label="start")
    ax.plot(gy, gx, "*", color="gold", mec="black", ms=16, label="goal")
    ax.add_patch(Circle((gy, gx), scenario.run.goal_tolerance, fill=False, ls="--", ec="goldenrod"))
    if log.collisions:
        t_hit = log.collisions[0][0]
        i = int(np.clip(np.searchsorted(log.t, t_hit), 0, len(log.t) - 1))
        ax.plot(log.position[i, 1], log.position[i, 0], "X", color="red", ms=14, label="collision")
    ax.set_xlim(0, east)
    ax.set_ylim(0, north)
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    ax.set_title(f"{scenario.name}: {report.outcome} at {report.outcome_time_s:.1f} s")
    ax.legend(loc="upper left", fontsize=8)

    series = (
        ("speed (m/s)", speed),
        ("clearance (m)", clearance_series(log)),
        ("yaw (deg)", np.degrees(np.unwrap(log.yaw))),
    )
    for row, (label, values) in enumerate(series):
        panel = fig.add_subplot(grid[row, 1])
        panel.plot(log.t, np.where(np.isfinite(values), values, np.nan), lw=1.2)
        panel.set_ylabel(label)
        panel.axvline(report.outcome_time_s, color="red", lw=0.8, ls=":")
        if label.startswith("clearance"):
            panel.axhline(0.0, color="black", lw=0.6)
        panel.grid(alpha=0.3)
    panel.set_xlabel("simulation time (s)")
    fig.subplots_adjust(left=0.05, right=0.97, top=0.94, bottom=0.08)
    fig.savefig(out, dpi=_DPI)
    plt.close(fig)
    return out


def _obstacle_tracks(ax: Any, log: FlightLog, line_collection: Any) -> None:
    """Each obstacle's path, fading in over time, and its disc at the end of the log."""
    from matplotlib.patches import Circle

    T = len(log.t)
    if T < 2 or log.obstacles.shape[1] == 0:
        return
    alpha = np.linspace(0.05, 0.6, T - 1)
    for j in range(log.obstacles.shape[1]):
        track = log.obstacles[:, j, ::-1].reshape(-1, 1, 2)
        segments = np.concatenate([track[:-1], track[1:]], axis=1)
        colors = np.zeros((T - 1, 4))
        colors[:, 0], colors[:, 3] = 0.8, alpha
        ax.add_collection(line_collection(segments, colors=colors, linewidths=1.0))
        last = log.obstacles[-1, j]
        if np.isfinite(last).all():
            ax.add_patch(Circle((last[1], last[0]), log.radii[j], color="tab:red", alpha=0.5))
