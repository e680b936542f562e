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

from bridge.errors import SwerveError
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
    try:
        fig.savefig(out, dpi=_DPI)
    except OSError as exc:
        raise SwerveError(f"{out}: cannot write the plot: {exc.strerror}") from None
    finally:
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


def animate_flight(log: FlightLog, out: str | Path, fps: int = 10, max_frames: int = 100) -> Path:
    """`--gif`: the flight from above, obstacles and vehicle moving, the path drawn so far."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation, PillowWriter

    out = Path(out)
    frames = np.unique(np.linspace(0, len(log.t) - 1, min(max_frames, len(log.t))).astype(int))
    scenario = log.scenario
    north, east = scenario.map.size
    fig, ax = plt.subplots(figsize=(5, 5), dpi=80)
    ax.set_xlim(0, east)
    ax.set_ylim(0, north)
    ax.set_aspect("equal")
    ax.set_xlabel("east (m)")
    ax.set_ylabel("north (m)")
    gx, gy = scenario.vehicle.goal
    ax.plot(gy, gx, "*", color="gold", mec="black", ms=14)
    (path,) = ax.plot([], [], color="tab:blue", lw=1.5)
    size = (72.0 * 5 / east) ** 2  # marker area for 1 m radius at this scale (pt^2)
    obstacles = ax.scatter([], [], s=[], color="tab:red", alpha=0.6)
    vehicle = ax.scatter([], [], s=[size * log.vehicle_radius**2], color="tab:blue")
    title = ax.set_title("")

    def draw(i: int) -> tuple:
        path.set_data(log.position[: i + 1, 1], log.position[: i + 1, 0])
        obstacles.set_offsets(log.obstacles[i][:, ::-1])
        obstacles.set_sizes(size * log.radii**2)
        vehicle.set_offsets(log.position[i : i + 1, ::-1])
        title.set_text(f"t = {log.t[i]:5.1f} s")
        return path, obstacles, vehicle, title

    animation = FuncAnimation(fig, draw, frames=frames.tolist(), blit=False)
    try:
        animation.save(out, writer=PillowWriter(fps=fps))
    except OSError as exc:
        raise SwerveError(f"{out}: cannot write the animation: {exc.strerror}") from None
    finally:
        plt.close(fig)
    return out
