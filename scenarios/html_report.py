"""`swerve metrics DIR --html report.html`: one self-contained page to share a batch.

The page holds the metric table with its intervals, success against survivability per
combination with the fitted curve and 1 / 2 sigma bands, the planner success table beside
the paper's, and the batch's provenance. Plots are embedded as base64 PNG, styles inline:
no file beside it, no network, no script.
"""

from __future__ import annotations

import base64
import dataclasses
import html
import io
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bridge.errors import SwerveError
from scenarios.datasets import Dataset
from scenarios.evaluation import MetricScore
from scenarios.runner.store import FlightRow
from scenarios.success import SuccessTable
from scenarios.table import Rate, TableRow, planner_table
from scenarios.table_io import map_settings

# The paper's SRCC / CV per metric (reference/PAPER.md), by the metric labels of swerve.
PAPER_METRICS: dict[str, str] = {
    "obstacle density": "0.501 / 0.571",
    "traversability": "0.511 / 0.568",
    "dynamic traversability": "0.551 / 0.516",
    "survivability (sparse)": "0.932 / 0.230",
    "survivability (dense)": "0.941 / 0.211",
    "global survivability": "0.607 / 0.242",
    "VO feasibility (sparse)": "0.651 / 0.461",
    "VO feasibility (dense)": "0.658 / 0.473",
}


@dataclass(frozen=True, eq=False)
class ReportData:
    """Everything the page shows, computed by `swerve metrics`."""

    dataset: str
    dataset_file: str
    swerve_version: str
    maps: int
    flights: int
    trials_per_map: int
    combinations: tuple[str, ...]
    scores: tuple[MetricScore, ...]
    labels: tuple[str, ...]
    ms_per_map: tuple[float, ...]
    survivability: np.ndarray  # (M,) s
    success: np.ndarray  # (M, J) rates
    planners: tuple[TableRow, ...]  # the paper's planner table for this batch
    batch_wall_s: float | None  # first to last flight log written
    metrics_wall_s: float = math.nan

    def with_wall(self, seconds: float) -> ReportData:
        return dataclasses.replace(self, metrics_wall_s=seconds)


def report_data(
    dataset: Dataset,
    directory: Path,
    rows: Sequence[FlightRow],
    table: SuccessTable,
    scores: Sequence[MetricScore],
    labels: Sequence[str],
    ms_per_map: Sequence[float],
    survivability: np.ndarray,
) -> ReportData:
    """The page's content from what `swerve metrics` computed for its tables."""
    from scenarios.cli import _version

    return ReportData(
        dataset=dataset.name,
        dataset_file=str(dataset.source),
        swerve_version=_version(),
        maps=len(table.map_ids),
        flights=int(table.trials.sum()),
        trials_per_map=int(np.median(table.trials)),
        combinations=tuple(table.combinations),
        scores=tuple(scores),
        labels=tuple(labels),
        ms_per_map=tuple(float(m) for m in ms_per_map),
        survivability=np.asarray(survivability, dtype=float),
        success=table.success,
        planners=planner_table(rows, map_settings(dataset)),
        batch_wall_s=batch_wall_time([directory / row.log for row in rows if row.log]),
    )


def _fmt(value: float, digits: int = 3) -> str:
    return f"{value:.{digits}f}" if math.isfinite(value) else "-"


def _png(draw) -> str:
    """An <img> of the figure `draw(file)` writes, inline as base64."""
    buffer = io.BytesIO()
    draw(buffer)
    data = base64.b64encode(buffer.getvalue()).decode("ascii")
    return f'<img alt="plot" src="data:image/png;base64,{data}">'


def _table(header: Sequence[str] | None, rows: Sequence[Sequence[str]], caption: str) -> str:
    """A table; without a header, each row's first cell heads the row."""
    body = "".join(
        "<tr>"
        + "".join(
            f"<th>{html.escape(c)}</th>"
            if header is None and i == 0
            else f"<td>{html.escape(c)}</td>"
            for i, c in enumerate(row)
        )
        + "</tr>"
        for row in rows
    )
    head = ""
    if header is not None:
        head = "<thead><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in header)
        head += "</tr></thead>"
    return f"<table><caption>{html.escape(caption)}</caption>{head}<tbody>{body}</tbody></table>"


def metric_table(data: ReportData) -> str:
    rows = []
    for s, label, ms in zip(data.scores, data.labels, data.ms_per_map, strict=True):
        rows.append(
            [
                label,
                f"{_fmt(s.srcc_mean)} ± {_fmt(s.srcc_std)}",
                f"[{_fmt(s.srcc_ci[0])}, {_fmt(s.srcc_ci[1])}]",
                f"{_fmt(s.cv_mean)} ± {_fmt(s.cv_std)}",
                str(s.groups),
                f"{ms:.2f} ms",
                PAPER_METRICS.get(label, "-"),
            ]
        )
    return _table(
        [
            "metric",
            "SRCC",
            "95% CI (maps bootstrap)",
            "CV",
            "groups with 2+ maps",
            "time/map",
            "paper SRCC / CV",
        ],
        rows,
        "Difficulty metrics: SRCC (higher is better) and CV (lower is better); '-' where a "
        "value is undefined (CV needs a difficulty group holding two maps or more)",
    )


def _rate(rate: Rate) -> str:
    low, high = rate.interval
    return f"{_fmt(rate.value)} [{_fmt(low, 2)}, {_fmt(high, 2)}]"


def planners_table(data: ReportData) -> str:
    rows = []
    for r in data.planners:
        paper = r.published or (math.nan,) * 3
        speeds = ", ".join(f"{v:g}: {_fmt(rate.value, 2)}" for v, rate in r.by_speed)
        rows.append(
            [
                r.combination,
                str(r.flights),
                _rate(r.success),
                _fmt(paper[0]),
                _rate(r.dynamic_collision),
                _fmt(paper[1]),
                _rate(r.deadlock),
                _fmt(paper[2]),
                speeds or "-",
            ]
        )
    return _table(
        [
            "combination",
            "flights",
            "success [95% Wilson]",
            "paper",
            "dynamic collision",
            "paper",
            "deadlock",
            "paper",
            "success by obstacle speed (m/s)",
        ],
        rows,
        "Planner outcomes over every counted flight of this batch, beside the paper's "
        "Dataset I values ('-' where the paper has none)",
    )


def provenance(data: ReportData) -> str:
    wall = f"{data.batch_wall_s:.0f} s" if data.batch_wall_s is not None else "-"
    rows = [
        ["swerve version", data.swerve_version],
        ["dataset", f"{data.dataset} ({data.dataset_file})"],
        ["maps", str(data.maps)],
        ["flights", f"{data.flights} ({data.trials_per_map} per map and combination)"],
        ["combinations", ", ".join(data.combinations)],
        ["batch wall time", f"{wall} (first to last flight log written)"],
        ["metrics wall time", f"{data.metrics_wall_s:.1f} s"],
    ]
    return _table(None, rows, "Where these numbers come from")


_STYLE = """
body { font-family: sans-serif; margin: 2em auto; max-width: 70em; color: #222; }
table { border-collapse: collapse; margin: 1em 0 2em; }
caption { text-align: left; font-weight: bold; padding-bottom: 0.4em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.7em; text-align: left; }
th { background: #eee; }
img { max-width: 100%; border: 1px solid #ddd; }
"""


def render(data: ReportData) -> str:
    """The page as one HTML string."""
    from scenarios import plots

    curve_plot = _png(
        lambda f: plots.success_vs_survivability_panels(
            f, data.survivability, data.success, data.combinations
        )
    )
    title = f"swerve metrics: {data.dataset}"
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<link rel="icon" href="data:,">
<title>{html.escape(title)}</title><style>{_STYLE}</style></head>
<body>
<h1>{html.escape(title)}</h1>
<p>{data.maps} maps, {data.flights} flights, {len(data.combinations)} combinations.</p>
<h2>Difficulty metrics</h2>
{metric_table(data)}
<h2>Success against survivability</h2>
<p>One panel per combination: each map's success rate against its survivability, the
logistic fit, and its 1 and 2 sigma bands (sigma: the spread of the maps around the fit).</p>
{curve_plot}
<h2>Planners</h2>
{planners_table(data)}
<h2>Provenance</h2>
{provenance(data)}
</body></html>
"""


def write_report(path: Path, data: ReportData) -> Path:
    """Write the page atomically; a one-line error when it cannot be written."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        tmp.write_text(render(data), encoding="utf-8")
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise SwerveError(f"--html: {path}: cannot write: {exc.strerror}") from None
    return path


def batch_wall_time(logs: Sequence[Path]) -> float | None:
    """From the first to the last flight log written (file times), if there are two."""
    times = sorted(p.stat().st_mtime for p in logs if p.exists())
    return times[-1] - times[0] if len(times) >= 2 else None
