"""Two batches of the same trials side by side: each combination's change in success, and
which of the other batch's orderings of the combinations hold in this one.

The question it answers is the paper's ranking on another vehicle: the same trials flown on
the kinematic vehicle and on the PX4-like one. Because both batches fly the same trials, and
every combination of one batch flies the same trials too, each comparison is paired: a
flight is matched with the same trial's flight (in the other batch, or of the other
combination), and the interval is the Wald interval of the mean paired difference. Pairing
removes the maps' own spread, so the intervals are narrower than two independent Wilson
intervals would suggest. A trial that is an `error` in either flight of a pair counts in
neither.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from itertools import combinations

from scenarios.datasets import combination_name
from scenarios.runner.store import FlightRow
from scenarios.table import Z95

TrialKey = tuple[int, int]  # map_id, trial


@dataclass(frozen=True)
class Difference:
    """Mean paired difference of two success indicators over `n` pairs, with its 95 %."""

    value: float
    low: float
    high: float
    n: int

    @property
    def clear(self) -> bool:
        """Whether the interval excludes zero (the sign is beyond sampling noise)."""
        return self.low > 0.0 or self.high < 0.0


@dataclass(frozen=True)
class RowChange:
    combination: str
    this: float  # success in this batch, over the paired trials
    other: float  # success in the other batch, same trials
    change: Difference  # this - other


@dataclass(frozen=True)
class Ordering:
    """Combination `above` beat `below` in the other batch (by `there`); `here` is the same
    difference in this batch."""

    above: str
    below: str
    there: Difference
    here: Difference

    @property
    def verdict(self) -> str:
        if not self.here.clear:
            return "within noise"
        return "kept" if self.here.value > 0 else "reversed"


def paired_difference(pairs: Sequence[tuple[bool, bool]]) -> Difference:
    """Mean of a - b over the pairs, with the Wald 95 % interval of that mean."""
    n = len(pairs)
    if n == 0:
        return Difference(math.nan, math.nan, math.nan, 0)
    d = [float(a) - float(b) for a, b in pairs]
    mean = sum(d) / n
    var = sum((x - mean) ** 2 for x in d) / (n - 1) if n > 1 else 0.0
    half = Z95 * math.sqrt(var / n)
    return Difference(mean, mean - half, mean + half, n)


def _successes(rows: Iterable[FlightRow]) -> dict[str, dict[TrialKey, bool]]:
    """Per combination, each trial's success (errors left out)."""
    out: dict[str, dict[TrialKey, bool]] = {}
    for row in rows:
        if row.outcome == "error":
            continue
        name = combination_name(row.planner, row.gaze)
        out.setdefault(name, {})[(row.map_id, row.trial)] = row.outcome == "success"
    return out


def _pairs(a: dict[TrialKey, bool], b: dict[TrialKey, bool]) -> list[tuple[bool, bool]]:
    return [(a[k], b[k]) for k in sorted(a.keys() & b.keys())]


def compare_batches(
    this: Iterable[FlightRow], other: Iterable[FlightRow]
) -> tuple[tuple[RowChange, ...], tuple[Ordering, ...]]:
    """Per combination flown in both, the change in success; and every ordering of two
    combinations in the other batch (best first there), judged here on the same trials."""
    mine, theirs = _successes(this), _successes(other)
    names = sorted(mine.keys() & theirs.keys())
    changes = []
    for name in names:
        pairs = _pairs(mine[name], theirs[name])
        if not pairs:
            continue
        here = sum(a for a, _ in pairs) / len(pairs)
        there = sum(b for _, b in pairs) / len(pairs)
        changes.append(RowChange(name, here, there, paired_difference(pairs)))
    changes.sort(key=lambda c: (-c.other, c.combination))
    ranked = [c.combination for c in changes]
    orderings = []
    for first, second in combinations(ranked, 2):
        there = paired_difference(_pairs(theirs[first], theirs[second]))
        here = paired_difference(_pairs(mine[first], mine[second]))
        orderings.append(Ordering(first, second, there, here))
    return tuple(changes), tuple(orderings)


def _diff(d: Difference) -> str:
    return f"{d.value:+.3f} [{d.low:+.2f},{d.high:+.2f}]"


def format_comparison(
    changes: Sequence[RowChange], orderings: Sequence[Ordering], other_name: str
) -> str:
    """The comparison as text: rows in the other batch's order, then its orderings."""
    lines = [
        f"against {other_name} (same trials, paired; change = this - other, 95 % interval)",
        f"{'combination':<28}{'pairs':>7}{'this':>8}{'other':>8}  {'change':<22}",
    ]
    for c in changes:
        lines.append(
            f"{c.combination:<28}{c.change.n:>7}{c.this:>8.3f}{c.other:>8.3f}  {_diff(c.change)}"
        )
    lines.append("")
    lines.append(f"orderings of {other_name} (row above row there), here on the same trials:")
    for o in orderings:
        note = "" if o.there.clear else " (within noise there too)"
        lines.append(
            f"{o.above} > {o.below}: there {_diff(o.there)}, here {_diff(o.here)}: "
            f"{o.verdict}{note}"
        )
    counts = {v: sum(o.verdict == v for o in orderings) for v in ("kept", "reversed")}
    clear = [o for o in orderings if o.there.clear]
    kept_clear = sum(o.verdict == "kept" for o in clear)
    lines.append(
        f"{counts['kept']} kept, {counts['reversed']} reversed, "
        f"{len(orderings) - counts['kept'] - counts['reversed']} within noise of "
        f"{len(orderings)}; of the {len(clear)} beyond noise there, {kept_clear} kept"
    )
    return "\n".join(lines)
