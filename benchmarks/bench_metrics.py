"""Difficulty metrics: survivability of one Dataset I map (targets: < 2 ms sparse, 64
samples; < 10 ms dense, 256 samples; one core), under the default and the reference
definitions in the same run, and every metric on all 540 Dataset I maps (target: under one
minute), with the time of each metric per map.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np

from benchmarks.timing import summary_ms
from scenarios.datasets import expand_maps, grid3x3, load_dataset
from scenarios.evaluation import noise_ceiling
from scenarios.metrics import reference
from scenarios.metrics.base import MapView
from scenarios.metrics.survivability import DENSE, SPARSE, survivability
from scenarios.metrics.table import compute_map_metrics

DATASET1 = Path(__file__).resolve().parents[1] / "scenarios" / "dataset1.yaml"


def _survivability_times(maps, config, compute=survivability) -> np.ndarray:
    """Per map: a fresh view (so the obstacle rollout is paid) and the survivability."""
    out = np.empty(len(maps))
    for i, (spec, initial) in enumerate(maps):
        start = time.perf_counter()
        compute(MapView(spec.scenario, initial), config)
        out[i] = time.perf_counter() - start
    return out


def _linear_fit(maps, values: np.ndarray) -> str:
    """The paper's fit of survivability difficulty on the settings (its R^2 = 0.95)."""
    d = 10.0 - 10.0 * (values - values.min()) / (values.max() - values.min())
    x = np.array([[1.0, *(float(v) for _, v in m.setting)] for m in maps])
    coef, *_ = np.linalg.lstsq(x, d, rcond=None)
    r2 = 1.0 - np.sum((x @ coef - d) ** 2) / np.sum((d - d.mean()) ** 2)
    return (
        f"D ~ {coef[0]:.2f} + {coef[1]:.3f} N + {coef[2]:.2f} r + {coef[3]:.2f} v  (R^2 {r2:.2f})"
    )


def _compare_profiles(maps, default: np.ndarray) -> None:
    """The default and reference definitions on the same 540 maps."""
    from scipy.stats import spearmanr

    ref = np.array([reference.reference_survivability(MapView(m.scenario)).survivability_s
                    for m in maps])  # fmt: skip
    diff = ref - default
    print(f"reference survivability range {ref.min():.2f} .. {ref.max():.2f} s; "
          f"reference - default: median {np.median(diff):+.3f} s, "
          f"mean |.| {np.mean(np.abs(diff)):.3f} s, max |.| {np.max(np.abs(diff)):.3f} s, "
          f"SRCC {spearmanr(default, ref).statistic:.4f}")  # fmt: skip
    speeds = np.array([dict(m.setting)["obstacles.random.speed"] for m in maps])
    for v in np.unique(speeds):
        rel = diff[speeds == v] / default[speeds == v]
        print(f"  at {v:g} m/s: reference - default {np.mean(rel) * 100:+.1f} % "
              f"(mean |.| {np.mean(np.abs(rel)) * 100:.1f} %)")  # fmt: skip


def _compare_draws(maps) -> None:
    """per_trial: how far the maps the trials fly are from the map the metric measures."""
    from scipy.stats import spearmanr

    from sitl.obstacles import generate_obstacles

    starts = sorted({pair.start for pair in grid3x3((50.0, 50.0))})
    shared, measured, flown = [], [], []
    for spec in maps:
        base = generate_obstacles(spec.scenario)
        measured.append(reference.reference_survivability(MapView(spec.scenario, base)))
        values = []
        for start in starts:
            vehicle = dataclasses.replace(spec.scenario.vehicle, start=start)
            scenario = dataclasses.replace(spec.scenario, vehicle=vehicle)
            state = generate_obstacles(scenario)
            shared.append(np.mean(np.all(np.isclose(state.positions, base.positions), axis=1)))
            values.append(reference.reference_survivability(MapView(scenario, state)))
        flown.append(np.mean([v.survivability_s for v in values]))
    m = np.array([v.survivability_s for v in measured])
    f = np.array(flown)
    print(f"per_trial draws from the 9 starts: {np.mean(shared) * 100:.0f} % of obstacles as on "
          f"the (5, 5) map the metric measures; reference survivability there vs the mean over "
          f"the starts' maps: mean |.| {np.mean(np.abs(m - f) / f) * 100:.1f} %, "
          f"SRCC {spearmanr(m, f).statistic:.4f}")  # fmt: skip


def main() -> None:
    maps = expand_maps(load_dataset(DATASET1))
    pool = [(m, MapView(m.scenario).initial) for m in maps[::5]]  # 108 maps, every setting
    _survivability_times(pool[:10], SPARSE)  # warm-up
    ref = reference.reference_survivability
    _survivability_times(pool[:10], reference.SPARSE, ref)
    sparse = _survivability_times(pool, SPARSE)
    print("survivability, sparse (64)  ", summary_ms(sparse), "  target < 2 ms")
    print("survivability, dense (256)  ", summary_ms(_survivability_times(pool, DENSE)),
          "  target < 10 ms")  # fmt: skip
    ref_sparse = _survivability_times(pool, reference.SPARSE, ref)
    print("reference survivability, sparse (64)", summary_ms(ref_sparse), "  target < 2 ms",
          f"  ({np.median(ref_sparse) / np.median(sparse):.2f}x the default's median)")  # fmt: skip
    ref_dense = _survivability_times(pool, reference.DENSE, ref)
    print("reference survivability, dense (256)", summary_ms(ref_dense), "  target < 10 ms")

    start = time.perf_counter()
    table = compute_map_metrics(maps)
    total = time.perf_counter() - start
    print(f"all {len(maps)} Dataset I maps, every metric: {total:.1f} s   target < 60 s")
    print(f"  {'map generation + rollout':<26} {np.median(table.setup_seconds) * 1e3:7.2f} ms/map")
    for j, metric in enumerate(table.metrics):
        print(f"  {metric.label:<26} {np.median(table.seconds[:, j]) * 1e3:7.2f} ms/map (median)")
    s = table.column("survivability")
    print(f"survivability range {s.min():.2f} .. {s.max():.2f} s (paper: 1.73 .. 10.64 s)")
    _compare_profiles(maps, s)
    _compare_draws(maps)
    print("fit on the settings:", _linear_fit(maps, s))
    print("  (paper: D ~ -6.01 + 0.226 N + 2.65 r + 1.10 v, R^2 0.95)")
    # If success probability were exactly a logistic of survivability (three planners of
    # different skill), how well could a batch with n trials per map per planner score it?
    p = 1.0 / (1.0 + np.exp(-(-3.0 + 0.6 * s)))
    probability = np.column_stack([np.clip(p * f, 0.0, 1.0) for f in (1.15, 1.0, 0.8)])
    ceilings = [(n, *noise_ceiling(s, False, probability, n)) for n in (12, 24, 48, 72, 216)]
    print("trials needed: SRCC / CV of a perfect metric under binomial noise, by trials/map:")
    print("  " + "   ".join(f"{n}: {r:.3f} / {c:.3f}" for n, r, c in ceilings))


if __name__ == "__main__":
    main()
