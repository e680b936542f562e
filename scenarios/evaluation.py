"""Scoring a difficulty metric against planners' success rates, as the paper does.

- Difficulty: each metric min-max normalised to [0, 10] over the map pool, reversed for
  metrics where a higher value means an easier map (survivability, traversability, ...).
- SRCC_j: Spearman rank correlation between difficulty and planner j's per-map success rate,
  signed so that a good metric scores positive (success falls as difficulty grows); reported
  as mean +- std over planners.
- CV_jk = std / mean of planner j's success rate over the maps of integer difficulty group
  k (D = 10 joins group 9, so [9, 10] is closed as in the paper); groups with fewer than two
  maps or a zero mean are skipped; reported as mean +- std over every (j, k).
- Bootstrap CIs resample maps with replacement (seeded).
- Dataset II: a logistic curve of success rate against survivability is fitted on Dataset I
  per planner; residuals give a Gaussian spread sigma; a Dataset II map is "within k sigma"
  when |SR - curve(S)| <= k sigma.

Every function here is pure: arrays in, numbers out.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
from scipy import optimize, stats
from scipy.special import expit


@dataclass(frozen=True)
class MetricScore:
    metric: str
    srcc: tuple[float, ...]  # per planner
    cv: tuple[float, ...]  # per (planner, group) with a defined CV
    srcc_ci: tuple[float, float]  # bootstrap CI of the mean SRCC
    groups: int  # difficulty groups with >= 2 maps

    @property
    def srcc_mean(self) -> float:
        return _mean(self.srcc)

    @property
    def srcc_std(self) -> float:
        return _std(self.srcc)

    @property
    def cv_mean(self) -> float:
        return _mean(self.cv)

    @property
    def cv_std(self) -> float:
        return _std(self.cv)


@dataclass(frozen=True)
class SuccessCurve:
    """Success rate = 1 / (1 + exp(-(a + b S))), with the residual spread on its data."""

    a: float
    b: float
    sigma: float

    def __call__(self, s: np.ndarray) -> np.ndarray:
        return _logistic(np.asarray(s, dtype=np.float64), self.a, self.b)


def _mean(values: tuple[float, ...]) -> float:
    return float(np.mean(values)) if values else float("nan")


def _std(values: tuple[float, ...]) -> float:
    return float(np.std(values)) if values else float("nan")


def normalised_difficulty(values: np.ndarray, harder_when_higher: bool) -> np.ndarray:
    """Min-max normalise to [0, 10]; reversed when a higher value means an easier map."""
    values = np.asarray(values, dtype=np.float64)
    lo, hi = float(np.min(values)), float(np.max(values))
    if hi == lo:
        return np.zeros_like(values)
    scaled = 10.0 * (values - lo) / (hi - lo)
    return scaled if harder_when_higher else 10.0 - scaled


def srcc_per_planner(difficulty: np.ndarray, success: np.ndarray) -> np.ndarray:
    """-rho(difficulty, success_j) for each column j of success (maps x planners)."""
    out = np.full(success.shape[1], np.nan)
    for j in range(success.shape[1]):
        column = success[:, j]
        if np.ptp(column) == 0 or np.ptp(difficulty) == 0:
            continue
        out[j] = -stats.spearmanr(difficulty, column).statistic
    return out


def difficulty_groups(difficulty: np.ndarray) -> np.ndarray:
    """Integer group of each map: floor(D), with D = 10 in group 9."""
    return np.minimum(np.floor(difficulty), 9).astype(int)


def cv_values(difficulty: np.ndarray, success: np.ndarray) -> tuple[np.ndarray, int]:
    """Every defined CV_jk (std / mean, population std), and the number of groups used."""
    groups = difficulty_groups(difficulty)
    values = []
    used = 0
    for k in np.unique(groups):
        members = success[groups == k]
        if len(members) < 2:
            continue
        used += 1
        mean = members.mean(axis=0)
        std = members.std(axis=0)
        values.extend(float(s / m) for s, m in zip(std, mean, strict=True) if m > 0)
    return np.array(values), used


def bootstrap_mean_srcc(
    difficulty: np.ndarray,
    success: np.ndarray,
    resamples: int = 500,
    seed: int = 0,
    level: float = 0.95,
) -> tuple[float, float]:
    """Percentile CI of the planner-mean SRCC, resampling maps with replacement."""
    rng = np.random.default_rng(seed)
    n = len(difficulty)
    means = []
    for _ in range(resamples):
        pick = rng.integers(0, n, size=n)
        values = srcc_per_planner(difficulty[pick], success[pick])
        if np.any(np.isfinite(values)):
            means.append(np.nanmean(values))
    if not means:
        return (float("nan"), float("nan"))
    tail = 100.0 * (1.0 - level) / 2.0
    return (float(np.percentile(means, tail)), float(np.percentile(means, 100.0 - tail)))


def bootstrap_success_rate(
    success: np.ndarray,
    weights: np.ndarray | None = None,
    resamples: int = 1000,
    seed: int = 0,
    level: float = 0.95,
) -> tuple[float, float, float]:
    """Overall success rate of one planner and its percentile CI, resampling maps.

    `success` is per map; `weights` (trials per map) make it the rate over all trials.
    """
    success = np.asarray(success, dtype=np.float64)
    weights = np.ones_like(success) if weights is None else np.asarray(weights, dtype=np.float64)
    rate = float(np.sum(success * weights) / np.sum(weights))
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, len(success), size=(resamples, len(success)))
    rates = np.sum(success[picks] * weights[picks], axis=1) / np.sum(weights[picks], axis=1)
    tail = 100.0 * (1.0 - level) / 2.0
    return rate, float(np.percentile(rates, tail)), float(np.percentile(rates, 100.0 - tail))


def score_metric(
    name: str,
    values: np.ndarray,
    harder_when_higher: bool,
    success: np.ndarray,
    resamples: int = 500,
    seed: int = 0,
) -> MetricScore:
    """SRCC and CV of one metric over a map pool (values per map, success maps x planners)."""
    difficulty = normalised_difficulty(values, harder_when_higher)
    srcc = srcc_per_planner(difficulty, success)
    cv, groups = cv_values(difficulty, success)
    ci = bootstrap_mean_srcc(difficulty, success, resamples, seed) if resamples else (np.nan,) * 2
    return MetricScore(
        name,
        tuple(float(v) for v in srcc if np.isfinite(v)),
        tuple(float(v) for v in cv),
        (float(ci[0]), float(ci[1])),
        groups,
    )


def _logistic(s: np.ndarray, a: float, b: float) -> np.ndarray:
    return expit(a + b * s)  # no overflow warnings for steep fits


def fit_success_curve(survivability: np.ndarray, success: np.ndarray) -> SuccessCurve:
    """Least-squares logistic fit of success rate on survivability, with residual sigma."""
    s = np.asarray(survivability, dtype=np.float64)
    y = np.asarray(success, dtype=np.float64)
    slope0 = 1.0 / max(float(np.std(s)), 1e-6)
    start = (-slope0 * float(np.mean(s)), slope0)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", optimize.OptimizeWarning)
            (a, b), _ = optimize.curve_fit(_logistic, s, y, p0=start, maxfev=10000)
    except (RuntimeError, ValueError):
        a, b = start
    residual = y - _logistic(s, a, b)
    return SuccessCurve(float(a), float(b), float(np.std(residual)))


def sigma_shares(
    curve: SuccessCurve, survivability: np.ndarray, success: np.ndarray
) -> tuple[float, float, float]:
    """Share of maps within 1, 2 and 3 sigma of the fitted curve."""
    residual = np.abs(np.asarray(success) - curve(survivability))
    if curve.sigma == 0:
        within = residual == 0
        return (float(within.mean()),) * 3
    return tuple(float(np.mean(residual <= k * curve.sigma)) for k in (1, 2, 3))  # type: ignore[return-value]


def noise_ceiling(
    values: np.ndarray,
    harder_when_higher: bool,
    probability: np.ndarray,
    trials: int,
    repeats: int = 5,
    seed: int = 0,
) -> tuple[float, float]:
    """Mean SRCC and CV a metric would score if `probability` (maps x planners) were each
    map's true success probability and every map had `trials` flights per planner.

    Binomial sampling alone keeps a perfect metric below SRCC 1 and above CV 0: this says
    how many trials per map a batch needs before a target such as SRCC >= 0.9 is reachable.
    """
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(repeats):
        success = rng.binomial(trials, probability) / trials
        score = score_metric("ceiling", values, harder_when_higher, success, resamples=0)
        out.append((score.srcc_mean, score.cv_mean))
    return _finite_mean([s for s, _ in out]), _finite_mean([c for _, c in out])


def _finite_mean(values: list[float]) -> float:
    """Mean of the defined values; NaN, without a warning, when none is (e.g. no CV group)."""
    finite = [v for v in values if np.isfinite(v)]
    return float(np.mean(finite)) if finite else float("nan")


def sampling_ceiling(
    survivability: np.ndarray, success: np.ndarray, trials: int, repeats: int = 20
) -> tuple[float, float]:
    """`noise_ceiling` with each map's success probability taken from the logistic fit of
    each combination's success on survivability (maps x combinations).

    What a batch of `trials` flights per map can show at best: the SRCC and CV that a metric
    ranking every map exactly by its true difficulty would score from success rates that
    carry only binomial noise.
    """
    s = np.asarray(survivability, dtype=np.float64)
    truth = np.column_stack(
        [fit_success_curve(s, success[:, j])(s) for j in range(success.shape[1])]
    )
    return noise_ceiling(s, False, truth, max(int(trials), 1), repeats)
