"""PNG plots of a metric evaluation: success vs each metric (Figs. 2-4 of the paper), SRCC
and CV bars per metric, and success by obstacle count, size and speed.

Each function takes plain arrays and a path, draws one figure with the Agg backend and
closes it, so plotting never needs a display.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence
from pathlib import Path
from typing import BinaryIO

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from scenarios.evaluation import MetricScore, SuccessCurve, fit_success_curve

_COLOURS = plt.rcParams["axes.prop_cycle"].by_key()["color"]


def _colour(j: int) -> str:
    return _COLOURS[j % len(_COLOURS)]


def success_vs_metrics(
    path: Path,
    difficulties: dict[str, np.ndarray],
    success: np.ndarray,
    combinations: Sequence[str],
) -> None:
    """One panel per metric: success rate against 0-10 difficulty per planner, with a
    logistic fit per planner."""
    names = list(difficulties)
    cols = min(4, len(names))
    rows = int(np.ceil(len(names) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4 * cols, 3.4 * rows), squeeze=False)
    grid = np.linspace(0.0, 10.0, 101)
    for ax, name in zip(axes.flat, names, strict=False):
        d = difficulties[name]
        for j, combo in enumerate(combinations):
            ax.scatter(d, success[:, j], s=8, alpha=0.5, color=_colour(j), label=combo)
            if np.ptp(d) > 0:
                ax.plot(grid, fit_success_curve(d, success[:, j])(grid), color=_colour(j))
        ax.set_title(name)
        ax.set_xlabel("difficulty (0-10)")
        ax.set_ylabel("success rate")
        ax.set_ylim(-0.05, 1.05)
    for ax in axes.flat[len(names) :]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def success_vs_survivability(
    path: Path,
    survivability: np.ndarray,
    success: np.ndarray,
    combinations: Sequence[str],
    curves: dict[str, SuccessCurve] | None = None,
) -> None:
    """Success rate against raw survivability (s); with reference curves (fitted on
    Dataset I) drawn with their 1 sigma band, as the Dataset II figures."""
    fig, ax = plt.subplots(figsize=(6, 4.2))
    lo = min(float(np.min(survivability)), 0.0)
    grid = np.linspace(lo, 12.0, 121)
    for j, combo in enumerate(combinations):
        colour = _colour(j)
        ax.scatter(survivability, success[:, j], s=10, alpha=0.6, color=colour, label=combo)
        curve = (curves or {}).get(combo) or fit_success_curve(survivability, success[:, j])
        y = curve(grid)
        ax.plot(grid, y, color=colour)
        ax.fill_between(grid, y - curve.sigma, y + curve.sigma, color=colour, alpha=0.12)
    ax.set_xlabel("survivability S (s)")
    ax.set_ylabel("success rate")
    ax.set_ylim(-0.05, 1.05)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def success_vs_survivability_panels(
    path: Path | BinaryIO,
    survivability: np.ndarray,
    success: np.ndarray,
    combinations: Sequence[str],
) -> None:
    """One panel per combination: success rate against survivability (s), the logistic fit
    on these maps and its 1 and 2 sigma bands (sigma: the maps' spread around the fit)."""
    cols = min(3, len(combinations))
    rows = int(np.ceil(len(combinations) / cols))
    fig, axes = plt.subplots(
        rows, cols, figsize=(4.6 * cols, 3.6 * rows), squeeze=False, sharey=True
    )
    grid = np.linspace(min(float(np.min(survivability)), 0.0), 12.0, 121)
    for j, (ax, combo) in enumerate(zip(axes.flat, combinations, strict=False)):
        colour = _colour(j)
        keep = np.isfinite(success[:, j])
        curve = fit_success_curve(survivability[keep], success[keep, j])
        y = curve(grid)
        for k, alpha in ((2, 0.10), (1, 0.22)):
            ax.fill_between(
                grid,
                np.clip(y - k * curve.sigma, 0, 1),
                np.clip(y + k * curve.sigma, 0, 1),
                color=colour,
                alpha=alpha,
                lw=0,
                label=f"{k} sigma",
            )
        ax.plot(grid, y, color=colour, label="logistic fit")
        ax.scatter(survivability[keep], success[keep, j], s=14, color="black", label="map")
        ax.set_title(f"{combo} (sigma {curve.sigma:.2f})", fontsize=10)
        ax.set_xlabel("survivability S (s)")
        ax.set_ylim(-0.05, 1.05)
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("success rate")
    for ax in axes.flat[len(combinations) :]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path, dpi=100, format="png")
    plt.close(fig)


def srcc_cv_bars(path: Path, scores: Sequence[MetricScore], labels: Sequence[str]) -> None:
    """SRCC (higher is better) and CV (lower is better) per metric, mean +- std."""
    fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
    x = np.arange(len(scores))
    left.bar(x, [s.srcc_mean for s in scores], yerr=[s.srcc_std for s in scores], capsize=3)
    right.bar(
        x, [s.cv_mean for s in scores], yerr=[s.cv_std for s in scores], capsize=3, color=_colour(1)
    )
    for ax, title in ((left, "SRCC (higher is better)"), (right, "CV (lower is better)")):
        ax.set_xticks(x, labels, rotation=35, ha="right", fontsize=8)
        ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _bins(values: np.ndarray, most: int = 6) -> tuple[np.ndarray, list[str]]:
    """Group index per map: the distinct values if few, else equal-count bins."""
    rounded = np.round(values, 1)  # Dataset I: jittered radii still group by setting
    distinct = np.unique(rounded)
    if len(distinct) <= most:
        return np.searchsorted(distinct, rounded), [f"{v:g}" for v in distinct]
    edges = np.quantile(values, np.linspace(0, 1, most + 1))
    index = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, most - 1)
    return index, [f"{(a + b) / 2:.2g}" for a, b in itertools.pairwise(edges)]


def success_by_setting(
    path: Path,
    settings: dict[str, np.ndarray],
    success: np.ndarray,
    combinations: Sequence[str],
) -> None:
    """Mean success rate per planner against each obstacle setting (count, size, speed)."""
    fig, axes = plt.subplots(1, len(settings), figsize=(4.2 * len(settings), 3.4), squeeze=False)
    for ax, (name, values) in zip(axes.flat, settings.items(), strict=True):
        index, ticks = _bins(values)
        for j, combo in enumerate(combinations):
            means = [
                np.mean(success[index == k, j]) if np.any(index == k) else np.nan
                for k in range(len(ticks))
            ]
            ax.plot(range(len(ticks)), means, marker="o", color=_colour(j), label=combo)
        ax.set_xticks(range(len(ticks)), ticks)
        ax.set_xlabel(name)
        ax.set_ylabel("success rate")
        ax.set_ylim(-0.05, 1.05)
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
