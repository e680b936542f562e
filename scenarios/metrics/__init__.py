"""Difficulty metrics of a map, one module each; this registry lists them in table order.

Each module defines `METRICS`, a tuple of `Metric` (name, label, direction, pure function of
a `MapView`). Adding a metric is adding a module and its name here.
"""

from __future__ import annotations

import importlib

from scenarios.metrics.base import MapView, Metric

_MODULES = (
    "density",
    "traversability",
    "survivability",
    "global_survivability",
    "vo",
)


def all_metrics() -> tuple[Metric, ...]:
    """Every registered metric, in the order of the paper's results table."""
    found: list[Metric] = []
    for name in _MODULES:
        found.extend(importlib.import_module(f"scenarios.metrics.{name}").METRICS)
    return tuple(found)


def get_metric(name: str) -> Metric:
    for metric in all_metrics():
        if metric.name == name:
            return metric
    known = ", ".join(m.name for m in all_metrics())
    raise KeyError(f"unknown metric {name!r} (known: {known})")


__all__ = ["MapView", "Metric", "all_metrics", "get_metric"]
