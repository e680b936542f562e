"""`swerve analyze --animate`: a logged flight played back from the log alone.

Each frame shows the map from above (north up, east right), the obstacles at their true
positions with short fading trails, the tracker's estimates (dashed rings), the sensor cone
and its rays, the planned trajectory, the vehicle and its path so far, and a clock in
simulation time since OFFBOARD; the last frame names the outcome and stays up a while.

The still parts are drawn once; each frame restores them and draws only the moving artists
(Agg blitting). Frames are written as a GIF with
Pillow, or as an MP4 through `ffmpeg` when the name ends in `.mp4`. Playback speeds the
flight up so that it lasts at most `MAX_SECONDS`.
"""

from __future__ import annotations

import math
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bridge.errors import SwerveError
from scenarios.analyze import FlightReport, window_start
from scenarios.flight_log import FlightLog

MAX_SECONDS = 8.5  # of motion, however long the flight (then the outcome, held)
FPS = 10
HOLD_S = 1.5  # the outcome frame stays this long: 10 s in all at most
TRAIL_S = 2.0  # obstacle trails: this much of the past, fading out
SIZE_PX = 560
_DPI = 80


@dataclass(frozen=True)
class Playback:
    """Which simulation instants become frames."""

    times: np.ndarray  # simulation time of each frame (s)
    speedup: float  # simulation seconds per playback second


def playback(start: float, end: float, fps: int = FPS, longest: float = MAX_SECONDS) -> Playback:
    span = max(end - start, 0.0)
    speedup = max(1.0, span / longest)
    frames = max(2, math.ceil(span / speedup * fps) + 1)
    return Playback(np.linspace(start, end, frames), speedup)


def _latest(stamps: np.ndarray, t: float) -> int | None:
    """Index of the last sample at or before `t`, if any."""
    i = int(np.searchsorted(stamps, t + 1e-9, side="right")) - 1
    return i if i >= 0 else None


class _Scene:
    """The figure and every moving artist; `draw(t)` moves them to simulation time `t`."""

    def __init__(self, log: FlightLog, report: FlightReport, start: float) -> None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.collections import EllipseCollection, LineCollection
        from matplotlib.patches import Circle, Rectangle, Wedge

        self.log, self.report, self.start = log, report, start
        scenario = log.scenario
        north, east = scenario.map.size
        self.fig = plt.figure(figsize=(SIZE_PX / _DPI, SIZE_PX / _DPI), dpi=_DPI)
        ax = self.fig.add_axes((0.09, 0.08, 0.88, 0.84))
        self.ax = ax
        ax.set(xlim=(0, east), ylim=(0, north), xlabel="east (m)", ylabel="north (m)")
        ax.set_aspect("equal")
        ax.add_patch(Rectangle((0, 0), east, north, fill=False, lw=2, ec="black"))
        for rect in scenario.map.static:
            w, h = rect.max[1] - rect.min[1], rect.max[0] - rect.min[0]
            ax.add_patch(Rectangle((rect.min[1], rect.min[0]), w, h, color="dimgray"))
        (sx, sy), (gx, gy) = scenario.vehicle.start, scenario.vehicle.goal
        ax.plot(sy, sx, "o", color="tab:blue", ms=7)
        ax.plot(gy, gx, "*", color="gold", mec="black", ms=15)
        ax.add_patch(Circle((gy, gx), scenario.run.goal_tolerance, fill=False, ls="--"))

        sensor = scenario.sensor
        self.cone = Wedge((0, 0), sensor.range, 0, sensor.fov_deg, color="tab:cyan", alpha=0.15)
        ax.add_patch(self.cone)
        self.rays = LineCollection([], colors="tab:cyan", linewidths=0.6, alpha=0.7)
        ax.add_collection(self.rays)
        self.trails = LineCollection([], linewidths=1.5)
        ax.add_collection(self.trails)
        diameters = 2.0 * np.nan_to_num(log.radii)
        self.obstacles = EllipseCollection(
            diameters, diameters, np.zeros_like(diameters), units="xy",
            offsets=np.zeros((len(diameters), 2)), offset_transform=ax.transData,
            facecolors="tab:red", edgecolors="darkred", linewidths=0.8,
        )  # fmt: skip
        ax.add_collection(self.obstacles)
        self.tracks = EllipseCollection(
            [], [], [], units="xy", offsets=np.zeros((0, 2)), offset_transform=ax.transData,
            facecolors="none", edgecolors="darkorange", linestyles="--", linewidths=1.3,
        )  # fmt: skip
        ax.add_collection(self.tracks)
        (self.flown,) = ax.plot([], [], color="tab:blue", lw=1.2, alpha=0.6)
        (self.plan,) = ax.plot([], [], color="tab:green", lw=2.2)
        self.vehicle = Circle((0, 0), log.vehicle_radius, color="tab:blue", zorder=5)
        ax.add_patch(self.vehicle)
        (self.heading,) = ax.plot([], [], color="white", lw=2, zorder=6)
        self.clock = ax.set_title("", loc="left", fontsize=11, family="monospace")
        ax.set_title(scenario.name, loc="right", fontsize=10)
        self.banner = ax.text(
            0.5, 0.5, "", transform=ax.transAxes, ha="center", va="center", fontsize=18,
            weight="bold", zorder=10,
            bbox={"boxstyle": "round", "fc": "white", "ec": "black", "alpha": 0.85},
        )  # fmt: skip
        self.banner.set_visible(False)
        ax.plot([], [], color="tab:red", lw=6, label="obstacle (true)")
        ax.plot([], [], color="darkorange", ls="--", label="tracked")
        ax.plot([], [], color="tab:green", lw=2, label="plan")
        ax.plot([], [], color="tab:cyan", lw=4, alpha=0.4, label="sensor")
        ax.legend(loc="upper left", fontsize=7, framealpha=0.8)
        self.moving = (
            self.cone, self.rays, self.trails, self.obstacles, self.tracks, self.flown,
            self.plan, self.vehicle, self.heading, self.clock, self.banner,
        )  # fmt: skip
        for artist in self.moving:
            artist.set_animated(True)
        self.fig.canvas.draw()  # everything that stays, once
        self.background = self.fig.canvas.copy_from_bbox(self.fig.bbox)

    def draw(self, t: float, final: bool = False) -> np.ndarray:
        log = self.log
        i = _latest(log.t, t) or 0
        here = log.position[i]
        self.obstacles.set_offsets(np.nan_to_num(log.obstacles[i][:, ::-1], nan=-1e3))
        self._trails(i)
        self.flown.set_data(log.position[: i + 1, 1], log.position[: i + 1, 0])
        self.vehicle.set_center((here[1], here[0]))
        yaw = float(log.yaw[i])
        r = log.vehicle_radius
        self.heading.set_data(
            [here[1], here[1] + r * math.sin(yaw)], [here[0], here[0] + r * math.cos(yaw)]
        )
        centre_deg = 90.0 - math.degrees(yaw)  # map yaw is from north toward east
        half = log.scenario.sensor.fov_deg / 2.0
        self.cone.set_center((here[1], here[0]))
        self.cone.set_theta1(centre_deg - half)
        self.cone.set_theta2(centre_deg + half)
        k = _latest(log.scan_t, t) if len(log.scan_t) else None
        if k is not None:
            origin, ends = log.scan_origin[k][::-1], log.scan_endpoints[k][:, ::-1]
            self.rays.set_segments([np.vstack((origin, end)) for end in ends])
        p = _latest(log.plan_t, t) if len(log.plan_t) else None
        if p is not None:
            path = log.plan_paths[p]
            self.plan.set_data(path[:, 1], path[:, 0]) if len(path) else self.plan.set_data([], [])
            if log.plan_tracks:
                tracks = log.plan_tracks[p]
                self.tracks.set_offsets(tracks[:, 1::-1].reshape(-1, 2))
                self.tracks.set_widths(2.0 * tracks[:, 2])
                self.tracks.set_heights(2.0 * tracks[:, 2])
                self.tracks.set_angles(np.zeros(len(tracks)))
        since = t - self.start
        self.clock.set_text(f"t = {since:5.1f} s since OFFBOARD")
        if final:
            report = self.report
            self.banner.set_text(f"{report.outcome.replace('_', ' ')} at {report.time_s:.1f} s")
            self.banner.set_color("darkgreen" if report.outcome == "success" else "darkred")
            self.banner.set_visible(True)
        canvas = self.fig.canvas
        canvas.restore_region(self.background)
        for artist in self.moving:
            self.fig.draw_artist(artist)
        return np.asarray(self.fig.canvas.buffer_rgba())[..., :3].copy()

    def _trails(self, i: int) -> None:
        log = self.log
        first = _latest(log.t, log.t[i] - TRAIL_S) or 0
        track = log.obstacles[first : i + 1, :, ::-1]  # (K, N, 2), plot order
        if len(track) < 2:
            self.trails.set_segments([])
            return
        segments = np.stack((track[:-1], track[1:]), axis=2)  # (K-1, N, 2, 2)
        alpha = np.linspace(0.0, 0.6, len(track) - 1)
        colours = np.zeros((len(track) - 1, track.shape[1], 4))
        colours[..., 0], colours[..., 1], colours[..., 2] = 0.84, 0.15, 0.16
        colours[..., 3] = alpha[:, None]
        keep = np.isfinite(segments).all(axis=(2, 3)).reshape(-1)
        self.trails.set_segments(segments.reshape(-1, 2, 2)[keep])
        self.trails.set_color(colours.reshape(-1, 4)[keep])

    def close(self) -> None:
        import matplotlib.pyplot as plt

        plt.close(self.fig)


def animate_flight(log: FlightLog, report: FlightReport, out: str | Path) -> Path:
    """Write the animation (GIF, or MP4 for a `.mp4` name); returns the path."""
    out = Path(out)
    if out.suffix.lower() not in (".gif", ".mp4"):
        raise SwerveError(f"--animate: {out}: expected a .gif or .mp4 file name")
    ffmpeg = shutil.which("ffmpeg")
    if out.suffix.lower() == ".mp4" and ffmpeg is None:
        raise SwerveError(f"--animate: {out}: writing MP4 needs ffmpeg on PATH; write a .gif")
    start = window_start(log)
    end = min(float(log.t[-1]), report.outcome_time_s + 0.3)
    play = playback(start, max(end, start))
    scene = _Scene(log, report, start)
    try:
        frames = [scene.draw(t) for t in play.times[:-1]]
        frames.append(scene.draw(float(play.times[-1]), final=True))
    finally:
        scene.close()
    tmp = out.with_name(out.name + ".part" + out.suffix)
    try:
        if out.suffix.lower() == ".mp4":
            _write_mp4(frames, tmp, str(ffmpeg))
        else:
            _write_gif(frames, tmp)
        tmp.replace(out)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise SwerveError(f"{out}: cannot write the animation: {exc.strerror or exc}") from None
    return out


def _write_gif(frames: list[np.ndarray], path: Path) -> None:
    from PIL import Image

    images = [
        Image.fromarray(f).quantize(colors=64, method=Image.Quantize.MEDIANCUT) for f in frames
    ]
    durations = [round(1000 / FPS)] * (len(images) - 1) + [round(HOLD_S * 1000)]
    images[0].save(
        path, format="GIF", save_all=True, append_images=images[1:], duration=durations, loop=0
    )


def _write_mp4(frames: list[np.ndarray], path: Path, ffmpeg: str) -> None:
    height, width, _ = frames[0].shape
    hold = [frames[-1]] * round(HOLD_S * FPS)
    command = [
        ffmpeg, "-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24",
        "-s", f"{width}x{height}", "-r", str(FPS), "-i", "-", "-an", "-c:v", "libx264",
        "-pix_fmt", "yuv420p", "-f", "mp4", str(path),
    ]  # fmt: skip
    result = subprocess.run(
        command, input=b"".join(f.tobytes() for f in [*frames, *hold]), capture_output=True
    )
    if result.returncode != 0:
        message = result.stderr.decode(errors="replace").strip().splitlines()
        raise OSError(f"ffmpeg failed: {message[-1] if message else result.returncode}")
