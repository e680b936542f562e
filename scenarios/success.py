"""Per-map success rates of each planner combination, from the rows of `flights.csv`.

A flight whose outcome is `error` (the pipeline failed, not the planner) is left out of the
rates and counted apart. Combinations are named `gaze+planner` as in the paper.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from bridge.errors import SwerveError
from scenarios.datasets import combination_name as label
from scenarios.runner.store import OUTCOMES, FlightRow


@dataclass(frozen=True, eq=False)
class SuccessTable:
    map_ids: np.ndarray  # (M,) sorted
    combinations: tuple[str, ...]  # (J,) gaze+planner
    outcomes: np.ndarray  # (M, J, len(OUTCOMES)) flight counts per outcome

    @property
    def trials(self) -> np.ndarray:
        """(M, J) flights that count toward the rates (every outcome but error)."""
        return self.outcomes[:, :, : OUTCOMES.index("error")].sum(axis=-1)

    @property
    def success(self) -> np.ndarray:
        """(M, J) success rate; NaN where a map has no counted flight of a combination."""
        wins = self.outcomes[:, :, OUTCOMES.index("success")]
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(self.trials > 0, wins / np.maximum(self.trials, 1), np.nan)

    @property
    def errors(self) -> int:
        return int(self.outcomes[:, :, OUTCOMES.index("error")].sum())

    def complete(self) -> SuccessTable:
        """Only the maps on which every combination has at least one counted flight."""
        keep = (self.trials > 0).all(axis=1)
        return SuccessTable(self.map_ids[keep], self.combinations, self.outcomes[keep])

    def outcome_share(self, outcome: str) -> np.ndarray:
        """(J,) share of counted flights with this outcome, over all maps."""
        counts = self.outcomes[:, :, OUTCOMES.index(outcome)].sum(axis=0)
        return counts / np.maximum(self.trials.sum(axis=0), 1)


def success_table(
    rows: Sequence[FlightRow], combinations: Sequence[str] | None = None
) -> SuccessTable:
    """Count outcomes per map and combination (combinations in the given or first-seen order)."""
    order = list(combinations) if combinations is not None else []
    for row in rows:
        if row.outcome not in OUTCOMES:
            raise SwerveError(
                f"flights.csv: outcome: expected one of {', '.join(OUTCOMES)}, got {row.outcome!r}"
            )
        name = label(row.planner, row.gaze)
        if name not in order:
            order.append(name)
    map_ids = np.array(sorted({row.map_id for row in rows}), dtype=int)
    index = {m: i for i, m in enumerate(map_ids)}
    column = {name: j for j, name in enumerate(order)}
    counts = np.zeros((len(map_ids), len(order), len(OUTCOMES)), dtype=int)
    for row in rows:
        counts[
            index[row.map_id], column[label(row.planner, row.gaze)], OUTCOMES.index(row.outcome)
        ] += 1
    return SuccessTable(map_ids, tuple(order), counts)
