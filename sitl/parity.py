"""The step tests recorded on a real PX4 SIH, their figures, and PX4's bands for each.

Three offboard tests from a 3 m hover, SET_POSITION_TARGET_LOCAL_NED at 20 Hz in LOCAL_NED:
`vel2` (vx 2 m/s for 8 s with z held by position, then vx 0 for 4 s), `pos10` (x + 10 m held
10 s) and `yaw` (yaw rate 1 rad/s with the position held, 3 s, then yaw rate 0 for 4 s).
`figures` turns a flight's time series into the figures PX4's recordings carry; the parity
suite flies the same commands on swerve (in process with `fly_in_process`, or over MAVLink)
and checks each figure against PX4's run-to-run spread widened by BAND_SLACK: the true
flight against SIH's ground truth, and what a client sees (LOCAL_POSITION_NED, the estimate
of sitl.estimator) against what PX4 published ("vel2 client", "pos10 client").
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sitl.control import Setpoint
from sitl.params import McParams
from sitl.stepresponse import decay_time, step_figures, window_mean
from sitl.vehicle import Vehicle, VehicleState

HOVER = (0.0, 0.0, -3.0)  # m NED, where every test starts
SETTLE_S = 6.0  # s of hover before the step
SETPOINT_HZ = 20.0
BAND_SLACK = 0.15  # share of a figure added to PX4's spread on either side
REFERENCE_DIR = Path(__file__).resolve().parents[1] / "tests" / "sitl" / "px4_sih"
RUNS = ("", "_r2", "_r3")

# SET_POSITION_TARGET_LOCAL_NED type masks of the tests (set bit = field ignored)
MASK_VX_HOLD_Z = 0x0DE3  # vx, vy; z position; no yaw
MASK_POSITION_NO_YAW = 0x0DF8
MASK_POSITION_YAW_RATE = 0x05F8


def _offboard(mask: int, x=0.0, y=0.0, z=0.0, vx=0.0, yaw_rate=0.0) -> Setpoint:
    return Setpoint.from_type_mask(mask, x, y, z, vx, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, yaw_rate)


@dataclass(frozen=True)
class Phase:
    duration: float  # s
    setpoint: Setpoint


@dataclass(frozen=True)
class StepTest:
    name: str
    phases: tuple[Phase, ...]  # from the step command on

    @property
    def duration(self) -> float:
        return sum(p.duration for p in self.phases)


HOLD = _offboard(MASK_POSITION_NO_YAW, *HOVER)
TESTS: dict[str, StepTest] = {
    "vel2": StepTest(
        "vel2",
        (
            Phase(8.0, _offboard(MASK_VX_HOLD_Z, z=HOVER[2], vx=2.0)),
            Phase(4.0, _offboard(MASK_VX_HOLD_Z, z=HOVER[2], vx=0.0)),
        ),
    ),
    "pos10": StepTest(
        "pos10", (Phase(10.0, _offboard(MASK_POSITION_NO_YAW, HOVER[0] + 10.0, 0.0, HOVER[2])),)
    ),
    "yaw": StepTest(
        "yaw",
        (
            Phase(3.0, _offboard(MASK_POSITION_YAW_RATE, *HOVER, yaw_rate=1.0)),
            Phase(4.0, _offboard(MASK_POSITION_YAW_RATE, *HOVER, yaw_rate=0.0)),
        ),
    ),
}


@dataclass(frozen=True)
class Trace:
    """A flight's time series, t in s from the step command (NED, rad, rad/s)."""

    t: np.ndarray
    x: np.ndarray
    vx: np.ndarray
    pitch: np.ndarray
    yaw: np.ndarray  # unwrapped
    yawspeed: np.ndarray


def _pitch_yaw(q: tuple[float, float, float, float]) -> tuple[float, float]:
    w, x, y, z = q
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    return pitch, math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def trace_from_states(times: list[float], states: list[VehicleState]) -> Trace:
    """A Trace of vehicle states (yaw rate: the body z rate, as ATTITUDE.yawspeed)."""
    py = [_pitch_yaw(s.attitude) for s in states]
    return Trace(
        t=np.asarray(times),
        x=np.array([s.position[0] for s in states]),
        vx=np.array([s.velocity[0] for s in states]),
        pitch=np.array([p for p, _ in py]),
        yaw=np.unwrap(np.array([y for _, y in py])),
        yawspeed=np.array([s.angular_velocity[2] for s in states]),
    )


SITL_PARAMS = McParams(SWV_EST_EKF2=1.0)  # as `swerve sitl` flies: on EKF2's estimate


def fly_in_process(test: StepTest, vehicle: Vehicle | None = None) -> tuple[Trace, Trace]:
    """Fly `test` on a Vehicle (from a settled hover), sampled every physics step: the true
    flight and what a client sees (the published estimate)."""
    v = vehicle or Vehicle(mc=SITL_PARAMS, position=HOVER)
    v.arm()
    v.step(HOLD, SETTLE_S - 1.0)
    times: list[float] = []
    states: list[VehicleState] = []
    seen: list[VehicleState] = []
    t0 = v.time + 1.0

    def fly(sp: Setpoint, seconds: float) -> None:
        for _ in range(round(seconds * v.rate_hz)):
            v.step(sp, v.dt)
            times.append(v.time - t0)
            states.append(v.state)
            seen.append(v.estimate)

    fly(HOLD, 1.0)
    for phase in test.phases:
        fly(phase.setpoint, phase.duration)
    return trace_from_states(times, states), trace_from_states(times, seen)


Figures = dict[str, float]


def _vel2(tr: Trace) -> Figures:
    f = step_figures(tr.t, tr.vx, 2.0, None, (5.0, 8.0), 8.0)
    t, pitch = tr.t, np.degrees(tr.pitch)
    return {
        "t10_s": f.t10,
        "t50_s": f.t50,
        "t90_s": f.t90,
        "overshoot_pct": f.overshoot_pct,
        "steady_mps": f.steady,
        "stop_t50_s": decay_time(t, tr.vx, 8.0, 0.5),
        "min_pitch_accel_deg": float(pitch[(t >= 0.0) & (t < 2.0)].min()),
        "mean_pitch_cruise_deg": window_mean(t, pitch, 5.0, 8.0),
        "max_pitch_brake_deg": float(pitch[t >= 8.0].max()),
    }


def _pos10(tr: Trace) -> Figures:
    f = step_figures(tr.t, tr.x, None, 10.0, (7.0, 10.0), 10.0)
    step = tr.t >= 0.0
    i = int(np.argmax(np.where(step, tr.vx, -np.inf)))
    return {
        "t10_s": f.t10,
        "t50_s": f.t50,
        "t90_s": f.t90,
        "overshoot_pct": f.overshoot_pct,
        "peak_vx_mps": float(tr.vx[i]),
        "t_peak_vx_s": float(tr.t[i]),
        "min_pitch_deg": float(np.degrees(tr.pitch[step].min())),
    }


def _yaw(tr: Trace) -> Figures:
    f = step_figures(tr.t, tr.yawspeed, 1.0, None, (1.5, 3.0), 3.0)
    t = tr.t
    return {
        "t10_s": f.t10,
        "t50_s": f.t50,
        "t90_s": f.t90,
        "overshoot_pct": f.overshoot_pct,
        "steady_radps": f.steady,
        "stop_t50_s": decay_time(t, tr.yawspeed, 3.0, 0.5),
        "stop_t90_s": decay_time(t, tr.yawspeed, 3.0, 0.1),
        "extra_yaw_rad": float(tr.yaw[-1] - np.interp(3.0, t, tr.yaw)),
    }


FIGURES: dict[str, Callable[[Trace], Figures]] = {"vel2": _vel2, "pos10": _pos10, "yaw": _yaw}
FIGURE_NAMES: dict[str, tuple[str, ...]] = {
    "vel2": (
        "t10_s",
        "t50_s",
        "t90_s",
        "overshoot_pct",
        "steady_mps",
        "stop_t50_s",
        "min_pitch_accel_deg",
        "mean_pitch_cruise_deg",
        "max_pitch_brake_deg",
    ),
    "pos10": (
        "t10_s",
        "t50_s",
        "t90_s",
        "overshoot_pct",
        "peak_vx_mps",
        "t_peak_vx_s",
        "min_pitch_deg",
    ),
    "yaw": (
        "t10_s",
        "t50_s",
        "t90_s",
        "overshoot_pct",
        "steady_radps",
        "stop_t50_s",
        "stop_t90_s",
        "extra_yaw_rad",
    ),
}


# What a client sees, compared with PX4's LOCAL_POSITION_NED (step_metrics.json "lpn").
CLIENT_FIGURES: dict[str, dict[str, str]] = {  # our figure: its key in the recording
    "vel2": {"t10_s": "t10_s", "t50_s": "t50_s", "steady_mps": "steady_state"},
    "pos10": {"t10_s": "t10_s", "t50_s": "t50_s", "t90_s": "t90_s"},
}


def figures(test: str, trace: Trace) -> Figures:
    return FIGURES[test](trace)


def swerve_figures(name: str, truth: Trace, seen: Trace) -> dict[str, Figures]:
    """The figures of one flight as the parity table keys them (truth and client view)."""
    out = {name: figures(name, truth)}
    if name in CLIENT_FIGURES:
        view = figures(name, seen)
        out[f"{name} client"] = {k: view[k] for k in CLIENT_FIGURES[name]}
    return out


def _load_csv(path: Path) -> Trace:
    with path.open() as f:
        rows = list(csv.DictReader(f))
    col = {k: np.array([float(r[k]) for r in rows]) for k in rows[0]}
    return Trace(
        col["t"], col["x"], col["vx"], col["pitch"], np.unwrap(col["yaw"]), col["yawspeed"]
    )


def px4_figures(reference_dir: Path = REFERENCE_DIR) -> dict[str, list[Figures]]:
    """PX4's figures per test, one dict per recorded run: from the SIH ground truth with the
    same `figures`; the yaw test from PX4's ATTITUDE stream (its 100 Hz rates, as recorded in
    step_metrics.json: the 50 Hz ground truth is too coarse for the rate's rise)."""
    metrics = json.loads((reference_dir / "step_metrics.json").read_text())
    out: dict[str, list[Figures]] = {}
    for test in ("vel2", "pos10"):
        out[test] = [
            figures(test, _load_csv(reference_dir / f"step_{test}{run}_groundtruth.csv"))
            for run in RUNS
        ]
    for test, keys in CLIENT_FIGURES.items():
        out[f"{test} client"] = [
            {ours: metrics[f"{test}{run}"]["lpn"][theirs] for ours, theirs in keys.items()}
            for run in RUNS
        ]
    out["yaw"] = []
    for run in RUNS:
        rate = metrics[f"yaw{run}"]["attitude"]["rate_phase"]
        hold = metrics[f"yaw{run}"]["attitude"]["hold_phase"]
        out["yaw"].append(
            {
                "t10_s": rate["t10_s"],
                "t50_s": rate["t50_s"],
                "t90_s": rate["t90_s"],
                "overshoot_pct": rate["overshoot_pct"],
                "steady_radps": rate["steady_state"],
                "stop_t50_s": hold["t50_decay_s"],
                "stop_t90_s": hold["t90_decay_s"],
                "extra_yaw_rad": hold["extra_yaw_after_cmd_rad"],
            }
        )
    return out


# Absolute slack per unit, for figures near zero (an overshoot of 0 %, a small angle).
ABS_SLACK = {"pct": 1.0, "deg": 1.0, "s": 0.02, "mps": 0.02, "radps": 0.02, "rad": 0.02}


def band(name: str, values: list[float]) -> tuple[float, float]:
    """PX4's spread of a figure widened by BAND_SLACK of its size (at least ABS_SLACK)."""
    lo, hi = min(values), max(values)
    floor = ABS_SLACK[name.rsplit("_", 1)[-1]]
    return (
        lo - max(BAND_SLACK * abs(lo), floor),
        hi + max(BAND_SLACK * abs(hi), floor),
    )


@dataclass(frozen=True)
class Row:
    test: str
    figure: str
    px4: tuple[float, ...]
    low: float
    high: float
    swerve: float

    @property
    def ok(self) -> bool:
        return self.low <= self.swerve <= self.high


def compare(swerve: Mapping[str, Figures], px4: Mapping[str, list[Figures]]) -> list[Row]:
    rows = []
    for test, runs in px4.items():
        for name in runs[0]:
            values = [r[name] for r in runs]
            lo, hi = band(name, values)
            rows.append(Row(test, name, tuple(values), lo, hi, swerve[test][name]))
    return rows


def table(rows: list[Row], px4: str = "PX4 SIH (3 runs)") -> str:
    """The side-by-side table, Markdown (`px4`: the heading of PX4's column)."""
    lines = [
        f"| test | figure | {px4} | band | swerve | |",
        "|---|---|---|---|---|---|",
    ]
    for r in rows:
        px4 = f"{min(r.px4):.3g} ... {max(r.px4):.3g}"
        lines.append(
            f"| {r.test} | {r.figure} | {px4} | {r.low:.3g} ... {r.high:.3g} "
            f"| {r.swerve:.3g} | {'ok' if r.ok else 'OUT'} |"
        )
    return "\n".join(lines)
