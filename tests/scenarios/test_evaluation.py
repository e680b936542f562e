"""SRCC, CV, the Dataset II fit and bootstrap CIs against direct computation."""

from __future__ import annotations

import numpy as np
import pytest

from scenarios.evaluation import (
    bootstrap_success_rate,
    cv_values,
    difficulty_groups,
    fit_success_curve,
    noise_ceiling,
    normalised_difficulty,
    sampling_ceiling,
    score_metric,
    sigma_shares,
    srcc_per_planner,
)


def _table(seed: int = 4, maps: int = 40, planners: int = 3):
    rng = np.random.default_rng(seed)
    metric = rng.permutation(maps).astype(float) + 0.5  # distinct, no ties
    noise = rng.normal(0.0, 0.1, size=(maps, planners))
    success = np.clip(1.0 - metric[:, None] / maps + noise, 0.0, 1.0)
    success += 1e-6 * rng.random((maps, planners))  # break ties for the textbook formula
    return metric, success


def _textbook_srcc(x: np.ndarray, y: np.ndarray) -> float:
    rx, ry = np.argsort(np.argsort(x)), np.argsort(np.argsort(y))
    n = len(x)
    return 1.0 - 6.0 * np.sum((rx - ry) ** 2) / (n * (n * n - 1))


def test_normalised_difficulty_spans_0_to_10_and_reverses() -> None:
    values = np.array([1.73, 5.0, 10.64])
    np.testing.assert_allclose(normalised_difficulty(values, True), [0, 10 * 3.27 / 8.91, 10])
    np.testing.assert_allclose(normalised_difficulty(values, False), [10, 10 - 10 * 3.27 / 8.91, 0])
    assert np.all(normalised_difficulty(np.ones(3), True) == 0)


def test_srcc_matches_the_supplementary_formula_signed_positive() -> None:
    metric, success = _table()
    difficulty = normalised_difficulty(metric, True)
    srcc = srcc_per_planner(difficulty, success)
    expected = [-_textbook_srcc(difficulty, success[:, j]) for j in range(3)]
    np.testing.assert_allclose(srcc, expected, atol=1e-12)
    assert np.all(srcc > 0.5)
    # A metric pointing the wrong way scores negative; reversing it fixes the sign.
    reversed_srcc = srcc_per_planner(normalised_difficulty(metric, False), success)
    np.testing.assert_allclose(reversed_srcc, -srcc)


def test_cv_per_integer_group_matches_direct_loops() -> None:
    metric, success = _table(maps=60)
    difficulty = normalised_difficulty(metric, True)
    values, groups = cv_values(difficulty, success)
    expected = []
    used = 0
    for k in range(10):
        rows = [i for i, d in enumerate(difficulty) if k <= d < k + 1 or (k == 9 and d == 10)]
        if len(rows) < 2:
            continue
        used += 1
        for j in range(success.shape[1]):
            column = [success[i, j] for i in rows]
            mean = sum(column) / len(column)
            std = (sum((c - mean) ** 2 for c in column) / len(column)) ** 0.5
            if mean > 0:
                expected.append(std / mean)
    assert groups == used == 10
    np.testing.assert_allclose(sorted(values), sorted(expected))
    assert difficulty_groups(np.array([0.0, 9.99, 10.0])).tolist() == [0, 9, 9]


def test_score_metric_summarises_with_a_bootstrap_ci() -> None:
    metric, success = _table()
    score = score_metric("m", metric, True, success, resamples=200, seed=1)
    assert score.srcc_mean == pytest.approx(np.mean(score.srcc))
    assert score.srcc_std == pytest.approx(np.std(score.srcc))
    assert score.cv_mean == pytest.approx(np.mean(score.cv))
    low, high = score.srcc_ci
    assert low <= score.srcc_mean <= high and high - low < 0.3
    assert score_metric("m", metric, True, success, 200, 1) == score  # seeded


def test_bootstrap_success_rate_weights_by_trials() -> None:
    rate, low, high = bootstrap_success_rate(np.array([1.0, 0.0]), np.array([3, 1]), 500, 2)
    assert rate == 0.75 and 0.0 <= low <= rate <= high <= 1.0


def test_success_curve_recovers_a_logistic_and_its_sigma_shares() -> None:
    rng = np.random.default_rng(0)
    s = rng.uniform(1.5, 11.0, 400)
    truth = 1.0 / (1.0 + np.exp(-(-3.0 + 0.6 * s)))
    y = truth + rng.normal(0.0, 0.05, 400)
    curve = fit_success_curve(s, y)
    assert curve.a == pytest.approx(-3.0, abs=0.3) and curve.b == pytest.approx(0.6, abs=0.06)
    assert curve.sigma == pytest.approx(0.05, abs=0.01)
    within = sigma_shares(curve, s, y)
    assert within[0] == pytest.approx(0.68, abs=0.06) and within[1] == pytest.approx(0.95, abs=0.03)
    far = sigma_shares(curve, s, y + 0.5)
    assert far[2] < 0.05


def test_noise_ceiling_rises_with_trials_per_map() -> None:
    s = np.linspace(2.0, 11.0, 60)
    probability = np.column_stack([1.0 / (1.0 + np.exp(-(-3.0 + 0.6 * s)))] * 2)
    few, many = noise_ceiling(s, False, probability, 6), noise_ceiling(s, False, probability, 5000)
    assert few[0] < many[0] and many[0] > 0.98
    assert few[1] > many[1]


def test_sampling_ceiling_of_noisy_rates_matches_the_fitted_truth() -> None:
    rng = np.random.default_rng(4)
    s = np.linspace(2.0, 11.0, 80)
    truth = 1.0 / (1.0 + np.exp(-(-3.0 + 0.6 * s)))
    observed = np.column_stack([rng.binomial(24, truth) / 24 for _ in range(3)])
    fitted = sampling_ceiling(s, observed, 24)
    exact = noise_ceiling(s, False, np.column_stack([truth] * 3), 24, repeats=20)
    assert fitted[0] == pytest.approx(exact[0], abs=0.03)
    assert fitted[1] == pytest.approx(exact[1], rel=0.25)
    assert sampling_ceiling(s, observed, 2000)[0] > 0.98
