"""Every scenario and dataset file that ships with swerve loads and expands."""

from __future__ import annotations

from pathlib import Path

import pytest

from bridge.scenario import load_scenario
from scenarios.datasets import expand_maps, load_dataset
from sitl.world import World

ROOT = Path(__file__).resolve().parents[2] / "scenarios"


@pytest.mark.parametrize("path", sorted((ROOT / "maps").glob("*.yaml")), ids=lambda p: p.name)
def test_shipped_scenarios_load_and_build_a_world(path):
    scenario = load_scenario(path)
    world = World(scenario)
    assert len(world.obstacles) > 0
    assert world.check_collision(scenario.vehicle.start, scenario.vehicle.radius) is None


@pytest.mark.parametrize("path", sorted(ROOT.glob("*.yaml")), ids=lambda p: p.name)
def test_shipped_datasets_load(path):
    dataset = load_dataset(path)
    assert dataset.map_count > 0 and dataset.combinations
    if dataset.map_count <= 60:
        assert len(expand_maps(dataset)) == dataset.map_count
