"""Per-map success rates from flight rows."""

from __future__ import annotations

import numpy as np
import pytest

from bridge.errors import SwerveError
from scenarios.runner.store import FlightRow
from scenarios.success import success_table


def _row(map_id: int, trial: int, planner: str, outcome: str) -> FlightRow:
    return FlightRow(map_id, trial, planner, "fullrange", "4,4", "46,46", 4.0, outcome, 1, 1, 1, "")


def test_rates_leave_errors_out_and_complete_drops_partial_maps() -> None:
    rows = [
        _row(0, 0, "mpc", "success"),
        _row(0, 1, "mpc", "dynamic_collision"),
        _row(0, 2, "mpc", "error"),
        _row(0, 0, "local_primitives", "success"),
        _row(3, 0, "mpc", "deadlock"),  # map 3 has no local_primitives flight
    ]
    table = success_table(rows, ["fullrange+local_primitives"])
    assert table.combinations == ("fullrange+local_primitives", "fullrange+mpc")
    assert table.map_ids.tolist() == [0, 3]
    np.testing.assert_array_equal(table.trials, [[1, 2], [0, 1]])
    np.testing.assert_allclose(table.success[0], [1.0, 0.5])
    assert np.isnan(table.success[1, 0]) and table.errors == 1
    complete = table.complete()
    assert complete.map_ids.tolist() == [0]
    np.testing.assert_allclose(table.outcome_share("deadlock"), [0.0, 1 / 3])


def test_unknown_outcome_is_a_user_error() -> None:
    with pytest.raises(SwerveError, match="outcome"):
        success_table([_row(0, 0, "mpc", "crashed")])
