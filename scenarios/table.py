"""The paper's planner table for a batch: outcome shares per combination with 95 % intervals,
beside the published values.

`planner_table(rows, settings)` is a pure function of the batch's flight rows and each map's
setting (obstacle speed and count); `format_table` prints it. Intervals are Wilson score
intervals on the flight counts (flights of one map are not independent, so these are a little
narrow for a batch of few maps). A flight whose outcome is `error` (the pipeline failed, not
the planner) counts in no share.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from scenarios.datasets import combination_name
from scenarios.runner.store import FlightRow

Z95 = 1.959963984540054

# Published success / dynamic collision / deadlock on Dataset I (PAPER.md), by gaze+planner.
PUBLISHED: dict[str, tuple[float, float, float]] = {
    "fullrange+local_primitives": (0.728, 0.241, 0.030),
    "lookahead+local_primitives": (0.629, 0.361, 0.010),
    "owl+local_primitives": (0.561, 0.429, 0.010),
    "fullrange+mpc": (0.483, 0.466, 0.047),
    "fullrange+global_primitives": (0.445, 0.352, 0.202),
    "lookgoal+global_primitives": (0.393, 0.487, 0.119),
    "lookahead+global_primitives": (0.392, 0.483, 0.123),
    "owl+global_primitives": (0.367, 0.521, 0.110),
    "finean+global_primitives": (0.342, 0.562, 0.095),
}
# Published success by obstacle speed (m/s), where the paper gives it.
PUBLISHED_BY_SPEED: dict[str, dict[float, float]] = {
    "fullrange+local_primitives": {2.0: 0.91, 4.0: 0.74, 6.0: 0.53},
}


@dataclass(frozen=True)
class Rate:
    """k of n flights, with the Wilson 95 % interval."""

    k: int
    n: int

    @property
    def value(self) -> float:
        return self.k / self.n if self.n else math.nan

    @property
    def interval(self) -> tuple[float, float]:
        return wilson(self.k, self.n)

    def contains(self, x: float) -> bool:
        low, high = self.interval
        return low <= x <= high


@dataclass(frozen=True)
class TableRow:
    combination: str  # gaze+planner
    flights: int  # counted (every outcome but error)
    errors: int
    success: Rate
    dynamic_collision: Rate
    static_collision: Rate
    deadlock: Rate
    timeout: Rate
    by_speed: tuple[tuple[float, Rate], ...]  # success per obstacle speed (m/s)
    by_count: tuple[tuple[int, Rate], ...]  # success per obstacle count
    published: tuple[float, float, float] | None  # success, dynamic collision, deadlock
    published_by_speed: tuple[tuple[float, float], ...]


@dataclass(frozen=True)
class Setting:
    """What the table splits by: a map's obstacle speed (m/s) and count."""

    speed: float
    count: int


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Wilson score interval of a binomial share k / n (NaN, NaN for n = 0)."""
    if n <= 0:
        return (math.nan, math.nan)
    p = k / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    return (0.0 if k == 0 else max(0.0, centre - half), 1.0 if k == n else min(1.0, centre + half))


def planner_table(
    rows: Iterable[FlightRow], settings: Mapping[int, Setting]
) -> tuple[TableRow, ...]:
    """One row per combination, best success first. `settings` maps map_id to its setting;
    a row of a map it does not know is an error (the table would silently lose it)."""
    groups: dict[str, list[FlightRow]] = {}
    for row in rows:
        if row.map_id not in settings:
            raise ValueError(f"flight of map {row.map_id} has no setting")
        groups.setdefault(combination_name(row.planner, row.gaze), []).append(row)
    out = [_row(name, flights, settings) for name, flights in groups.items()]
    return tuple(sorted(out, key=lambda r: (-r.success.value, r.combination)))


def _row(name: str, flights: list[FlightRow], settings: Mapping[int, Setting]) -> TableRow:
    counted = [f for f in flights if f.outcome != "error"]
    n = len(counted)

    def rate(outcome: str, subset: Sequence[FlightRow] = counted) -> Rate:
        return Rate(sum(f.outcome == outcome for f in subset), len(subset))

    speeds = sorted({settings[f.map_id].speed for f in counted})
    counts = sorted({settings[f.map_id].count for f in counted})
    by_speed = tuple(
        (s, rate("success", [f for f in counted if settings[f.map_id].speed == s])) for s in speeds
    )
    by_count = tuple(
        (c, rate("success", [f for f in counted if settings[f.map_id].count == c])) for c in counts
    )
    return TableRow(
        combination=name,
        flights=n,
        errors=len(flights) - n,
        success=rate("success"),
        dynamic_collision=rate("dynamic_collision"),
        static_collision=rate("static_collision"),
        deadlock=rate("deadlock"),
        timeout=rate("timeout"),
        by_speed=by_speed,
        by_count=by_count,
        published=PUBLISHED.get(name),
        published_by_speed=tuple(sorted(PUBLISHED_BY_SPEED.get(name, {}).items())),
    )


def _cell(rate: Rate) -> str:
    low, high = rate.interval
    return f"{rate.value:.3f} [{low:.2f},{high:.2f}]"


def format_table(table: Sequence[TableRow]) -> str:
    """The table as text: shares with intervals, the published value in parentheses."""
    lines = [
        f"{'combination':<28}{'flights':>8}  {'success':<19}{'paper':>7}  "
        f"{'dynamic coll.':<19}{'paper':>7}  {'deadlock':<19}{'paper':>7}  "
        f"{'static':>7}{'timeout':>8}"
    ]
    for r in table:
        pub = r.published or (math.nan, math.nan, math.nan)
        lines.append(
            f"{r.combination:<28}{r.flights:>8}  {_cell(r.success):<19}{_pub(pub[0])}  "
            f"{_cell(r.dynamic_collision):<19}{_pub(pub[1])}  "
            f"{_cell(r.deadlock):<19}{_pub(pub[2])}  "
            f"{r.static_collision.value:>7.3f}{r.timeout.value:>8.3f}"
        )
    lines.append("")
    lines.append("success by obstacle speed (paper in parentheses) | by obstacle count")
    for r in table:
        paper = dict(r.published_by_speed)
        speed = "  ".join(
            f"v={s:g}: {_cell(rate)}" + (f" ({paper[s]:.2f})" if s in paper else "")
            for s, rate in r.by_speed
        )
        count = "  ".join(f"N={c}: {rate.value:.3f}" for c, rate in r.by_count)
        lines.append(f"{r.combination:<28}{speed} | {count}")
    return "\n".join(lines)


def _pub(x: float) -> str:
    return f"{'-':>7}" if math.isnan(x) else f"{x:>7.3f}"
