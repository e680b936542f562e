"""The reference metric profile: survivability as the paper's code computes it.

The three fixtures are maps the paper's code generated, with the values that code printed
for them; the other cases are hand-built maps whose contact times follow from the
documented rules (grid {2, 8, ..., 44} m, one step before the first check, each check
before the next step, first contact k dt - dt clipped at 0, 11.9 s for a survivor,
turning at [1 + r, 49 - r] in the same step); global survivability's from the code's
global rules (the [::2, ::2] sub-grid, 240 checks, releases every 40 checks scoring the
checks to the next recorded contact, contacts filed under int(t / 0.1)).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from bridge.scenario import load_scenario, parse_scenario
from scenarios.cli import main
from scenarios.metrics import PROFILES, all_metrics
from scenarios.metrics.base import MapView
from scenarios.metrics.reference import (
    DENSE,
    filed_checks,
    reference_global_survivability,
    reference_grid,
    reference_survivability,
    static_contact,
)
from scenarios.metrics.rollout import reference_rollout, reference_rollout_stepped
from scenarios.metrics.survivability import survivability
from sitl.motion import ObstacleState

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "refcode-maps"


@pytest.mark.parametrize(
    ("name", "expected"),
    [
        ("ref_N10_r05_v2", 9.6484375),
        ("ref_N20_r10_v4", 5.5984375),
        ("ref_N30_r15_v6", 2.4359375),
    ],
)
def test_the_reference_codes_values_on_its_maps(name: str, expected: float) -> None:
    view = MapView(load_scenario(FIXTURES / f"{name}.yaml"))
    value = reference_survivability(view).survivability_s
    assert value == pytest.approx(expected, rel=1e-3)  # the target: within 0.1 %
    assert value == pytest.approx(expected, abs=1e-9)  # and in fact to float precision


def one_obstacle(position, velocity, radius, static=()) -> MapView:
    data = {
        "map": {"size": [50.0, 50.0], "resolution": 1.0, "walls": True, "static": list(static)},
        "obstacles": {"items": [{"position": position, "velocity": velocity, "radius": radius}]},
        "vehicle": {"radius": 1.0},
    }
    return MapView(parse_scenario(data, "hand"))


def test_the_grid_stops_short_of_48_m() -> None:
    view = one_obstacle([25.0, 25.0], [0.0, 0.0], 0.5)
    xs, ys = reference_grid(view, 6.0)
    np.testing.assert_allclose(xs, [2, 8, 14, 20, 26, 32, 38, 44])
    np.testing.assert_allclose(ys, xs)
    dense, _ = reference_grid(view, DENSE.spacing)
    np.testing.assert_allclose(dense, np.arange(2.0, 48.0, 3.0))  # 2, 5, ..., 47


def test_a_hand_built_map_scores_its_contact_times() -> None:
    """One disc (r 0.5) at (20, 26) moving -x at 2 m/s; reach r + R = 1.5 m.

    Row y = 26 of the grid: x = 14 is touched after 23 steps (20 - 0.2 * 23 = 15.4 < 15.5)
    -> 2.2 - 0.1 = 2.1 s; x = 8 after 53 -> 5.1 s; x = 2 after 83 -> 8.1 s; x = 20 at the
    first check -> 0 (clipped); the cells ahead of it never -> 11.9 s, like the 56 others.
    """
    result = reference_survivability(one_obstacle([20.0, 26.0], [-2.0, 0.0], 0.5))
    times = result.times.reshape(8, 8)
    np.testing.assert_allclose(times[:, 4], [8.1, 5.1, 2.1, 0.0, 11.9, 11.9, 11.9, 11.9])
    assert np.all(np.delete(times, 4, axis=1) == pytest.approx(11.9))
    assert result.survivability_s == pytest.approx((8.1 + 5.1 + 2.1 + 60 * 11.9) / 64)


def test_an_empty_map_scores_the_horizon_less_one_step() -> None:
    view = one_obstacle([25.0, 29.0], [0.0, 0.0], 0.5)  # between rows 26 and 32: 3 m away
    assert reference_survivability(view).survivability_s == pytest.approx(11.9)


def test_static_blocks_do_not_count() -> None:
    """Only moving obstacles are checked: a block over samples changes nothing."""
    block = {"min": [30.0, 0.0], "max": [40.0, 10.0]}
    plain = one_obstacle([20.0, 26.0], [-2.0, 0.0], 0.5)
    blocked = one_obstacle([20.0, 26.0], [-2.0, 0.0], 0.5, static=[block])
    assert reference_survivability(blocked).samples == 64
    assert (
        reference_survivability(blocked).survivability_s
        == reference_survivability(plain).survivability_s
    )
    assert survivability(blocked).samples < 64  # the default leaves blocked samples out


def test_obstacles_turn_in_the_same_step_at_the_wall_band() -> None:
    """x: r 1 at 3.0 m moving -4 m/s turns where 1.8 would pass 1 + r = 2 (2.2 -> 2.6);
    r 1.5 starting at 2.1, outside [2.5, 47.5], walks in; one at 47.9 moving out turns."""
    state = ObstacleState(
        np.array([[3.0, 26.0], [2.1, 10.0], [47.9, 30.0]]),
        np.array([[-4.0, 0.0], [-4.0, 0.0], [4.0, 0.0]]),
        np.array([1.0, 1.5, 1.5]),
    )
    for roll in (reference_rollout, reference_rollout_stepped):
        x = roll(state, (50.0, 50.0), 1.0, 0.1, 6)[:, :, 0]
        np.testing.assert_allclose(x[:, 0], [3.0, 2.6, 2.2, 2.6, 3.0, 3.4], atol=1e-12)
        np.testing.assert_allclose(x[:, 1], [2.1, 2.5, 2.9, 3.3, 3.7, 4.1], atol=1e-12)
        np.testing.assert_allclose(x[:, 2], [47.9, 47.5, 47.1, 46.7, 46.3, 45.9], atol=1e-12)


def test_the_closed_form_walk_equals_stepping_the_rule() -> None:
    rng = np.random.default_rng(4)
    for _ in range(50):
        n = 30
        radii = rng.uniform(0.3, 1.7, n)
        speed, heading = rng.uniform(0.0, 6.0, n), rng.uniform(0.0, 2 * np.pi, n)
        velocities = np.column_stack((speed * np.cos(heading), speed * np.sin(heading)))
        velocities[::5, 1] = 0.0
        state = ObstacleState(rng.uniform(2.0, 48.0, (n, 2)), velocities, radii)
        closed = reference_rollout(state, (50.0, 50.0), 1.0, 0.1, 241)
        stepped = reference_rollout_stepped(state, (50.0, 50.0), 1.0, 0.1, 241)
        np.testing.assert_allclose(closed, stepped, atol=1e-9)


def test_global_survivability_of_a_hand_built_map() -> None:
    """The same disc against the 4 x 4 sub-grid {2, 14, 26, 38}^2 over 24 s of checks.

    Contacts (checks k, after k + 1 steps): x = 14 for k 22-36, x = 2 for k 82-100; it
    turns after 92 steps (1.6 m), then meets x = 14 for k 146-160 and x = 26 for k
    206-220. Releases at k 0, 40, ..., 200 wait 22, 42, 2, 26, 0, 6 checks (no step
    subtracted; the early filing of checks 86, 91 moves nothing here): 98 / 6 checks.
    """
    view = one_obstacle([20.0, 26.0], [-2.0, 0.0], 0.5)
    assert reference_global_survivability(view) == pytest.approx(98 / 6 * 0.1)


def test_global_survivability_files_some_checks_one_early() -> None:
    """int(t / 0.1) over arange(0, 24, 0.1) gives k - 1 for these k (and k elsewhere)."""
    filed = filed_checks(240, 0.1)
    early = [k for k in range(240) if filed[k] != k]
    assert early == [43, 81, 86, 91, 162, 167, 172, 177, 182, 187]
    assert all(filed[k] == k - 1 for k in early)


def test_global_survivability_counts_an_early_filed_contact_early() -> None:
    """A disc (r 0.5) at (24.2, 26) moving -x at 2 m/s; reach 1.5 m.

    x = 14 is touched at checks 43-57 (after 44 steps: 15.4 m), x = 2 at 103-121 (it
    turns after 114 steps, 1.6 -> 1.8 m), x = 14 again at 167-181 and x = 26 from 227.
    Contacts at checks 43 and 167 are filed under 42 and 166, so the releases at 0, 40,
    ..., 200 wait 42, 2, 23, 0, 6, 27 checks (43, 3, 23, 0, 7, 27 by the checks alone).
    """
    view = one_obstacle([24.2, 26.0], [-2.0, 0.0], 0.5)
    assert reference_global_survivability(view) == pytest.approx(100 / 6 * 0.1)


def test_global_survivability_of_an_empty_map_is_the_record_left() -> None:
    """No contact: each release scores to the record's end, 24, 20, ..., 4 s."""
    view = one_obstacle([25.0, 29.0], [0.0, 0.0], 0.5)  # 3 m from every row of the sub-grid
    assert reference_global_survivability(view) == pytest.approx(np.mean([24, 20, 16, 12, 8, 4]))


def test_global_survivability_ignores_cells_outside_the_sub_grid() -> None:
    """A disc sitting on (8, 8), a cell of the full grid but not of the sub-grid."""
    view = one_obstacle([8.0, 8.0], [0.0, 0.0], 0.5)
    assert reference_survivability(view).times.reshape(8, 8)[1, 1] == 0.0
    assert reference_global_survivability(view) == pytest.approx(np.mean([24, 20, 16, 12, 8, 4]))


def test_global_survivability_never_counts_a_mav_in_static_contact() -> None:
    """The code flags a static contact first: a MAV at (14, 14) inside a block is never
    touched by the disc sitting on it; the wall band touches none of {2, ..., 38}."""
    block = {"min": [13.0, 13.0], "max": [15.0, 15.0]}
    plain = one_obstacle([14.0, 14.0], [0.0, 0.0], 0.5)
    blocked = one_obstacle([14.0, 14.0], [0.0, 0.0], 0.5, static=[block])
    assert reference_global_survivability(plain) == 0.0
    assert reference_global_survivability(blocked) == pytest.approx(np.mean([24, 20, 16, 12, 8, 4]))
    xs, ys = reference_grid(plain, 6.0)
    assert not static_contact(plain, xs[::2], ys[::2]).any()
    assert static_contact(blocked, xs[::2], ys[::2]).sum() == 1


def test_the_reference_profile_swaps_exactly_the_survivability_metrics() -> None:
    default, reference = all_metrics("default"), all_metrics("reference")
    assert PROFILES == ("default", "reference")
    assert [m.name for m in default] == [m.name for m in reference]
    swapped = {d.name for d, r in zip(default, reference, strict=True) if d != r}
    assert swapped == {"survivability", "survivability_dense", "global_survivability"}
    view = MapView(load_scenario(FIXTURES / "ref_N20_r10_v4.yaml"))
    by_name = {m.name: m.compute(view) for m in reference}
    assert by_name["survivability"] == pytest.approx(5.5984375)
    with pytest.raises(ValueError, match="profile: expected one of default, reference"):
        all_metrics("paper")


def test_swerve_survivability_profile_reference(capsys: pytest.CaptureFixture) -> None:
    path = str(FIXTURES / "ref_N30_r15_v6.yaml")
    assert main(["survivability", path, "--profile", "reference"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["profile"] == "reference" and out["samples"] == 64
    assert out["survivability_s"] == pytest.approx(2.4359375, abs=1e-6)
    assert main(["survivability", path]) == 0
    assert json.loads(capsys.readouterr().out)["survivability_s"] != out["survivability_s"]


def test_an_unknown_profile_is_a_usage_error(capsys: pytest.CaptureFixture) -> None:
    path = str(FIXTURES / "ref_N10_r05_v2.yaml")
    with pytest.raises(SystemExit) as info:
        main(["survivability", path, "--profile", "paper"])
    assert info.value.code == 2
    assert "--profile: invalid choice: 'paper'" in capsys.readouterr().err


def test_rvo_maps_move_with_the_worlds_model() -> None:
    data = {"seed": 1, "obstacles": {"motion": "rvo", "random": {"count": 10}}}
    view = MapView(parse_scenario(data, "rvo"))
    np.testing.assert_array_equal(view.reference_positions(30, 0.1), view.positions(30, 0.1))
    assert 0.0 <= reference_survivability(view).survivability_s <= 11.9
