"""swerve flies PX4 SIH's recorded step tests as PX4 did: every figure inside PX4's band.

The recordings (tests/sitl/px4_sih/) are a real PX4 v1.17 SITL with SIH, three runs per test.
The band of a figure is PX4's run-to-run spread widened by 15 % (sitl.parity.band): a change
to the controller that moves any figure out of it fails here.
"""

from __future__ import annotations

import json
from functools import cache

import pytest

from sitl import parity, parity_takeoff
from sitl.parity import (
    CLIENT_FIGURES,
    REFERENCE_DIR,
    TESTS,
    band,
    compare,
    fly_in_process,
    px4_figures,
    swerve_figures,
)

ROWS = [(t, f) for t in TESTS for f in parity.FIGURE_NAMES[t]] + [
    (f"{t} client", f) for t, keys in CLIENT_FIGURES.items() for f in keys
]


@cache
def _rows() -> dict[tuple[str, str], parity.Row]:
    swerve: dict[str, parity.Figures] = {}
    for name, test in TESTS.items():
        swerve.update(swerve_figures(name, *fly_in_process(test)))
    return {(r.test, r.figure): r for r in compare(swerve, px4_figures())}


def test_reference_figures_reproduce_the_recorded_metrics() -> None:
    """Our figure definitions give PX4's own numbers from its ground truth."""
    metrics = json.loads((REFERENCE_DIR / "step_metrics.json").read_text())
    px4 = px4_figures()
    for i, run in enumerate(parity.RUNS):
        for test in ("vel2", "pos10"):
            rec = metrics[f"{test}{run}"]["groundtruth"]
            ours = px4[test][i]
            for key in ("t10_s", "t50_s", "t90_s"):
                assert ours[key] == pytest.approx(rec[key], abs=0.01)
            assert ours["overshoot_pct"] == pytest.approx(rec["overshoot_pct"], abs=0.25)
        assert px4["vel2"][i]["steady_mps"] == pytest.approx(
            metrics[f"vel2{run}"]["groundtruth"]["steady_state"], abs=0.005
        )
        assert px4["pos10"][i]["peak_vx_mps"] == pytest.approx(
            metrics[f"pos10{run}"]["groundtruth"]["peak_vx"], abs=0.01
        )


def test_band_is_the_spread_plus_fifteen_percent() -> None:
    assert band("t50_s", [1.0, 2.0]) == pytest.approx((0.85, 2.3))
    assert band("overshoot_pct", [0.0, 0.0]) == pytest.approx((-1.0, 1.0))  # absolute floor


@cache
def _takeoff_rows() -> dict[tuple[str, str], parity.Row]:
    return {(r.test, r.figure): r for r in parity_takeoff.rows(parity_takeoff.fly())}


TAKEOFF_ROWS = [(t, f) for t, runs in parity_takeoff.PX4.items() for f in runs[0]]


@pytest.mark.parametrize(("test", "figure"), TAKEOFF_ROWS)
def test_takeoff_and_landing_figure_is_inside_px4s_band(test: str, figure: str) -> None:
    """NAV_TAKEOFF / NAV_LAND through the autopilot: PX4's takeoff ramp and land speeds."""
    row = _takeoff_rows()[(test, figure)]
    assert row.ok, (
        f"{test} {figure}: swerve {row.swerve:.3g}, PX4 band {row.low:.3g}..{row.high:.3g}"
    )


@pytest.mark.parametrize(("test", "figure"), ROWS)
def test_figure_is_inside_px4s_band(test: str, figure: str) -> None:
    row = _rows()[(test, figure)]
    assert row.ok, (
        f"{test} {figure}: swerve {row.swerve:.3g}, PX4 band {row.low:.3g}..{row.high:.3g}"
    )
