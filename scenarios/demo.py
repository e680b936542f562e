"""`swerve demo`: the whole system on the built-in scenario, as separate processes.

Starts `swerve sitl --lockstep` and `swerve fly` exactly as a user would, watches the ground
truth on Zenoh, and when the flight ends stops the simulator with SIGINT, then writes the
picture and the animation and prints the outcome (the trial's first event: success, a
collision, deadlock or timeout) with the map's survivability. The built-in map is
`maps/demo.yaml`; `maps/hard.yaml` is the hard one it compares with.
"""

from __future__ import annotations

import contextlib
import math
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import yaml

from bridge.errors import SwerveError
from bridge.scenario import Scenario, scenario_to_dict
from bridge.schemas.truth import SimTruth

MAPS = Path(__file__).resolve().parent / "maps"
DEMO_MAP = MAPS / "demo.yaml"  # the default stack flies it to the goal, obstacles close by
HARD_MAP = MAPS / "hard.yaml"  # `swerve demo --hard`
HARD_SEEDS = 8  # maps of the hard map's setting flown in-process for the comparison line

STOP_GRACE = 5.0  # s for a process to exit after SIGINT before it is killed
LOCKSTEP_TIMEOUT = 10.0  # wall s the SITL waits for the autonomy before running on its own


@dataclass(frozen=True)
class DemoConfig:
    out: Path
    scenario: Scenario
    instance: int = 0
    zenoh: str | None = None  # the SITL's hub endpoint; default tcp/127.0.0.1:7447+I
    planner: str | None = None
    gaze: str | None = None
    record: bool = True
    gcs_port: int = 14550
    wall_timeout: float = 300.0
    quiet: bool = False
    foxglove: int | None = None  # live view port, served by the autonomy process


@dataclass
class TruthLog:
    """The ground truth of the flight, gathered from `sim/truth` as it happens."""

    stamps: list[float] = field(default_factory=list)
    vehicle: list[tuple[float, float]] = field(default_factory=list)
    speed: list[float] = field(default_factory=list)
    obstacles: list[np.ndarray] = field(default_factory=list)
    radii: np.ndarray | None = None
    collisions: list = field(default_factory=list)
    clearance: list[float] = field(default_factory=list)
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def add(self, truth: SimTruth) -> None:
        with self._lock:
            if self.stamps and truth.stamp < self.stamps[-1]:  # the simulator was reset
                return
            v = truth.vehicle
            self.stamps.append(truth.stamp)
            self.vehicle.append(v.position)
            self.speed.append(math.hypot(*v.velocity))
            self.obstacles.append(np.array(truth.obstacle_positions))
            self.radii = np.array(truth.obstacle_radii)
            self.collisions.extend(truth.collisions)
            if len(truth.obstacle_radii):
                gaps = (
                    np.hypot(*(truth.obstacle_positions - np.asarray(v.position)).T)
                    - truth.obstacle_radii
                    - v.radius
                )
                self.clearance.append(float(gaps.min()))


@dataclass(frozen=True)
class DemoResult:
    outcome: str
    fly_outcome: str
    flight_time: float
    path_length: float
    collisions: int
    min_clearance: float
    survivability: float | None
    png: Path
    mcap: Path | None
    animation: Path | None = None


@dataclass(frozen=True)
class HardMapResult:
    """How the same stack fares on maps of the hard map's setting (in-process flights)."""

    survivability: float
    successes: int
    flights: int
    seeds: tuple[int, int]


def fly_hard_maps(planner: str | None, gaze: str | None, seeds: int = HARD_SEEDS):
    """The hard map and `seeds - 1` more of its setting (consecutive seeds), each flown by
    the in-process closed loop: a quick, deterministic measure beside the demo's flight."""
    import dataclasses

    from autonomy.closed_loop import run_closed_loop
    from bridge.scenario import load_scenario
    from scenarios.metrics.base import MapView
    from scenarios.metrics.survivability import survivability as survivability_of

    hard = load_scenario(HARD_MAP)
    first = hard.seed
    wins = 0
    for seed in range(first, first + seeds):
        flight = run_closed_loop(dataclasses.replace(hard, seed=seed), planner, gaze)
        wins += flight.outcome == "success"
    s = survivability_of(MapView(hard)).survivability_s
    return HardMapResult(s, wins, seeds, (first, first + seeds - 1))


def vehicle_params(scenario: Scenario) -> list[str]:
    """`--param` flags giving the autopilot the scenario's yaw-rate limit (PX4 units: deg/s),
    as the in-process closed loop does; the node then reads it back like any PX4 limit."""
    return ["--param", f"MPC_YAWRAUTO_MAX={math.degrees(scenario.vehicle.max_yaw_rate):.6g}"]


def _swerve(*args: str) -> list[str]:
    return [sys.executable, "-m", "scenarios.cli", *args]


def _stop(process: subprocess.Popen) -> None:
    if process.poll() is not None:
        return
    process.send_signal(signal.SIGINT)
    try:
        process.wait(STOP_GRACE)
    except subprocess.TimeoutExpired:
        process.kill()
        process.wait(STOP_GRACE)


def parse_summary(lines: list[str]) -> dict[str, str]:
    """The `fly: outcome=... key=value` line that `swerve fly` prints last."""
    for line in reversed(lines):
        if line.startswith("fly: outcome="):
            return dict(part.split("=", 1) for part in line[5:].split() if "=" in part)
    return {}


def run_demo(config: DemoConfig) -> DemoResult:
    """Fly the demo; raises SwerveError when a process cannot start or the flight hangs."""
    from bridge.zenoh import SessionConfig, TypedSubscriber, default_endpoint, open_session

    out = config.out
    out.mkdir(parents=True, exist_ok=True)
    scenario_path = out / "scenario.yaml"
    scenario_path.write_text(yaml.safe_dump(scenario_to_dict(config.scenario), sort_keys=False))
    endpoint = config.zenoh or default_endpoint(config.instance)
    vehicle = f"v{config.instance}"
    mcap = out / "flight.mcap" if config.record else None
    say = (lambda _m: None) if config.quiet else (lambda m: print(m, flush=True))

    log = TruthLog()
    session = open_session(SessionConfig(connect=(endpoint,)))
    truth_sub = TypedSubscriber(session, vehicle, "sim/truth", log.add)
    instance = str(config.instance)
    sitl_cmd = _swerve(
        "sitl",
        str(scenario_path),
        "--lockstep",
        "--lockstep-timeout",
        str(LOCKSTEP_TIMEOUT),
        "--instance",
        instance,
        "--zenoh",
        endpoint,
        "--gcs-port",
        str(config.gcs_port),
        *vehicle_params(config.scenario),
    )
    fly_cmd = _swerve(
        "fly",
        "--connect",
        f"udpin://127.0.0.1:{14540 + config.instance}",
        "--instance",
        instance,
        "--scenario",
        str(scenario_path),
        "--zenoh",
        endpoint,
        "--timeout",
        "60",
    )
    for flag, value in (("--planner", config.planner), ("--gaze", config.gaze)):
        if value:
            fly_cmd += [flag, value]
    if mcap is not None:
        fly_cmd += ["--record", str(mcap)]
    if config.foxglove is not None:
        fly_cmd += ["--foxglove", str(config.foxglove)]
    say(f"demo: {config.scenario.name}: swerve sitl --lockstep + swerve fly, logs in {out}")
    # The autonomy starts first and listens: a lockstepped SITL holds still at t = 0 until the
    # first answer, so the flight does not depend on how fast either process started.
    fly_lines: list[str] = []
    fly = subprocess.Popen(fly_cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    reader = threading.Thread(
        target=_pump, args=(fly, fly_lines, out / "fly.log", say), daemon=True
    )
    reader.start()
    _wait_listening(fly, fly_lines, out)
    with (out / "sitl.log").open("w") as sitl_log:
        sitl = subprocess.Popen(sitl_cmd, stdout=sitl_log, stderr=subprocess.STDOUT)
        try:
            fly.wait(config.wall_timeout)
        except subprocess.TimeoutExpired:
            raise SwerveError(
                f"demo: the flight did not end within {config.wall_timeout:g} s "
                f"(see {out / 'fly.log'})"
            ) from None
        finally:
            for process in (fly, sitl):
                _stop(process)
            reader.join(5.0)
            truth_sub.close()
            session.close()
    if sitl.returncode not in (0, -signal.SIGINT, 130) and not log.stamps:
        raise SwerveError(f"demo: swerve sitl failed (see {out / 'sitl.log'})")
    summary = parse_summary(fly_lines)
    if not summary:
        tail = fly_lines[-1] if fly_lines else "no output"
        raise SwerveError(f"demo: swerve fly failed: {tail}")
    return _result(config, log, summary, out / "flight.png", mcap)


def _wait_listening(fly: subprocess.Popen, lines: list[str], out: Path, timeout: float = 60.0):
    """Until `swerve fly` has bound its port (so the SITL's first heartbeat is not lost)."""
    deadline = time.monotonic() + timeout
    while not any(line.startswith("fly: listening") for line in lines):
        if fly.poll() is not None or time.monotonic() > deadline:
            _stop(fly)
            tail = lines[-1] if lines else "no output"
            raise SwerveError(f"demo: swerve fly did not start: {tail} (see {out / 'fly.log'})")
        time.sleep(0.02)


def _pump(process: subprocess.Popen, lines: list[str], path: Path, say) -> None:
    with path.open("w") as f:
        for line in process.stdout:  # type: ignore[union-attr]
            line = line.rstrip("\n")
            lines.append(line)
            f.write(line + "\n")
            say(f"  {line}")


def _result(
    config: DemoConfig, log: TruthLog, summary: dict[str, str], png: Path, mcap: Path | None
) -> DemoResult:
    """The outcome: from the flight log as `swerve analyze` reads it when there is one (the
    same numbers a user gets later), else from the truth watched live."""
    fly_outcome = summary.get("outcome", "error")
    survivability = None
    with contextlib.suppress(ImportError):
        from scenarios.metrics.base import MapView
        from scenarios.metrics.survivability import survivability as survivability_of

        survivability = survivability_of(MapView(config.scenario)).survivability_s
    if mcap is not None and mcap.exists():
        with contextlib.suppress(ImportError):
            from scenarios.analyze import analyze
            from scenarios.analyze_plot import plot_flight as plot_log
            from scenarios.animate import animate_flight
            from scenarios.flight_log import load_flight

            flight = load_flight(mcap, scans=True)
            report = analyze(flight)
            plot_log(flight, report, png)
            gif = animate_flight(flight, report, png.with_suffix(".gif"))
            return DemoResult(
                outcome=report.outcome,
                fly_outcome=fly_outcome,
                flight_time=report.time_s,
                path_length=report.path_length_m,
                collisions=report.collisions,
                min_clearance=report.min_clearance_m,
                survivability=survivability,
                png=png,
                mcap=mcap,
                animation=gif,
            )
    outcome = f"{log.collisions[0].kind}_collision" if log.collisions else fly_outcome
    path = np.asarray(log.vehicle)
    length = float(np.sum(np.hypot(*np.diff(path, axis=0).T))) if len(path) > 1 else 0.0
    plot_flight(config.scenario, log, png, outcome)
    return DemoResult(
        outcome=outcome,
        fly_outcome=fly_outcome,
        flight_time=float(summary.get("time_s", "nan")),
        path_length=length,
        collisions=len(log.collisions),
        min_clearance=min(log.clearance) if log.clearance else math.inf,
        survivability=survivability,
        png=png,
        mcap=None,
    )


def plot_flight(scenario: Scenario, log: TruthLog, path: Path, outcome: str) -> None:
    """Top-down picture: walls and blocks, obstacle tracks fading in time, the vehicle path
    coloured by speed, start and goal, and the first collision."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle, Rectangle

    fig, ax = plt.subplots(figsize=(7, 7), dpi=110)
    sx, sy = scenario.map.size
    ax.add_patch(Rectangle((0, 0), sy, sx, fill=False, lw=2, ec="black"))
    for rect in scenario.map.static:
        w, h = rect.max[1] - rect.min[1], rect.max[0] - rect.min[0]
        ax.add_patch(Rectangle((rect.min[1], rect.min[0]), w, h, color="dimgray"))
    if log.obstacles:
        tracks = np.stack(log.obstacles)  # (T, N, 2)
        for i in range(tracks.shape[1]):
            ax.plot(tracks[:, i, 1], tracks[:, i, 0], color="tab:red", alpha=0.25, lw=1)
            r = float(log.radii[i]) if log.radii is not None else 1.0
            ax.add_patch(
                Circle((tracks[-1, i, 1], tracks[-1, i, 0]), r, color="tab:red", alpha=0.5)
            )
    if log.vehicle:
        v = np.asarray(log.vehicle)
        points = ax.scatter(v[:, 1], v[:, 0], c=log.speed, cmap="viridis", s=6, zorder=3)
        fig.colorbar(points, ax=ax, shrink=0.7, label="speed (m/s)")
    start, goal = scenario.vehicle.start, scenario.vehicle.goal
    ax.plot(start[1], start[0], "s", color="tab:blue", ms=9, label="start")
    ax.plot(goal[1], goal[0], "*", color="gold", mec="black", ms=15, label="goal")
    if log.collisions:
        c = log.collisions[0]
        ax.plot(c.position[1], c.position[0], "x", color="black", ms=14, mew=3, label="collision")
    ax.set(xlim=(-1, sy + 1), ylim=(-1, sx + 1), xlabel="east (m)", ylabel="north (m)")
    ax.set_aspect("equal")
    ax.set_title(f"{scenario.name}: {outcome}")
    ax.legend(loc="upper left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
