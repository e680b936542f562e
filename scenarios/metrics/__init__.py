"""Difficulty metrics of a map, one module each; this registry lists them in table order.

Each module defines `METRICS`, a tuple of `Metric` (name, label, direction, pure function of
a `MapView`). Adding a metric is adding a module and its name here.

A metric profile (`scenarios.metric_profiles`) chooses the definitions: `default` is
DESIGN.md's; `reference` computes survivability (sparse and dense) and global
survivability exactly as the paper's code does (`reference.py`), the others unchanged.
"""

from __future__ import annotations

import importlib

from scenarios.metric_profiles import DEFAULT_PROFILE, PROFILES, REFERENCE_PROFILE
from scenarios.metrics.base import MapView, Metric

_MODULES = (
    "density",
    "traversability",
    "survivability",
    "global_survivability",
    "vo",
)
_PROFILE_MODULES = {REFERENCE_PROFILE: "reference"}  # module whose METRICS replace by name


def all_metrics(profile: str = DEFAULT_PROFILE) -> tuple[Metric, ...]:
    """Every registered metric under `profile`, in the order of the paper's results table."""
    if profile not in PROFILES:
        raise ValueError(f"profile: expected one of {', '.join(PROFILES)}, got {profile!r}")
    found: list[Metric] = []
    for name in _MODULES:
        found.extend(importlib.import_module(f"scenarios.metrics.{name}").METRICS)
    if profile in _PROFILE_MODULES:
        module = importlib.import_module(f"scenarios.metrics.{_PROFILE_MODULES[profile]}")
        swap = {metric.name: metric for metric in module.METRICS}
        found = [swap.get(metric.name, metric) for metric in found]
    return tuple(found)


def get_metric(name: str, profile: str = DEFAULT_PROFILE) -> Metric:
    for metric in all_metrics(profile):
        if metric.name == name:
            return metric
    known = ", ".join(m.name for m in all_metrics(profile))
    raise KeyError(f"unknown metric {name!r} (known: {known})")


__all__ = ["PROFILES", "MapView", "Metric", "all_metrics", "get_metric"]
