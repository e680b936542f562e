"""Ray sensor: ranges against analytic geometry, occlusion, and detections without ids."""

from __future__ import annotations

import numpy as np
import pytest

from bridge.scenario import parse_scenario
from sitl.sensor import KIND_DYNAMIC, KIND_STATIC, RaySensor, march_rays, ray_offsets
from sitl.world import World


def world(items=(), static=(), walls=True, size=(50.0, 50.0)):
    return World(
        parse_scenario(
            {
                "map": {"size": list(size), "walls": walls, "static": list(static)},
                "obstacles": {"items": list(items)},
            }
        )
    )


def test_ray_offsets_cover_the_field_of_view():
    o = ray_offsets(90.0, 50)
    assert o[0] == pytest.approx(-np.pi / 4) and o[-1] == pytest.approx(np.pi / 4)
    full = ray_offsets(360.0, 36)
    assert len(np.unique(np.round(np.mod(full, 2 * np.pi), 9))) == 36


def test_range_to_a_disc_matches_geometry():
    w = world(items=[{"position": [20.0, 10.0], "radius": 1.5}])
    sensor = RaySensor(
        parse_scenario({"sensor": {"rays": 3, "fov_deg": 10.0, "range": 30.0}}).sensor
    )
    scan = sensor.scan(w, (10.0, 10.0), 0.0)
    assert scan.ranges[1] == pytest.approx(10.0 - 1.5)
    a = np.deg2rad(5.0)
    # The off-axis ray: solve |o + t d - c| = r for the nearest t.
    b = 10.0 * np.cos(a)
    expected = b - np.sqrt(b * b - (100.0 - 1.5**2))
    assert scan.ranges[2] == pytest.approx(expected)
    assert sensor.last_kinds[1] == KIND_DYNAMIC


def test_range_to_walls_and_blocks():
    w = world(static=[{"min": [10.0, 0.0], "max": [12.0, 50.0]}])
    sensor = RaySensor(parse_scenario({"sensor": {"rays": 1, "range": 50.0}}).sensor)
    assert sensor.scan(w, (5.0, 20.0), 0.0).ranges[0] == pytest.approx(5.0)
    assert sensor.last_kinds[0] == KIND_STATIC
    assert sensor.scan(w, (5.0, 20.0), np.pi).ranges[0] == pytest.approx(5.0)  # the wall x=0
    assert sensor.scan(w, (5.0, 20.0), np.pi / 4).ranges[0] == pytest.approx(5.0 * np.sqrt(2))
    open_map = world(walls=False)
    scan = sensor.scan(open_map, (5.0, 20.0), np.pi)
    assert scan.ranges[0] == 50.0 and not scan.hits[0]


def test_out_of_range_and_occluded_obstacles_are_not_detected():
    w = world(
        items=[
            {"position": [15.0, 10.0], "radius": 1.0},  # seen
            {"position": [20.0, 10.0], "radius": 0.5},  # hidden behind the first
            {"position": [10.0, 30.0], "radius": 1.0},  # out of range
        ]
    )
    sensor = RaySensor(parse_scenario({"sensor": {"rays": 21, "fov_deg": 30.0}}).sensor)
    scan = sensor.scan(w, (10.0, 10.0), 0.0)
    dets = sensor.detect(w)
    assert [d.position for d in dets.items] == [(15.0, 10.0)]
    assert scan.hits.sum() >= 1
    assert not hasattr(dets.items[0], "id")


def test_detection_noise_is_seeded():
    w = world(items=[{"position": [15.0, 10.0], "radius": 1.0}])
    sensor = RaySensor(parse_scenario({"sensor": {"noise": 0.2}}).sensor)
    sensor.scan(w, (10.0, 10.0), 0.0)
    a = sensor.detect(w, np.random.default_rng(1)).items[0].position
    b = sensor.detect(w, np.random.default_rng(1)).items[0].position
    assert a == b and a != (15.0, 10.0)
    assert np.hypot(a[0] - 15.0, a[1] - 10.0) < 1.5


def test_scan_endpoints_lie_on_the_hit_surfaces():
    w = world(items=[{"position": [25.0, 25.0], "radius": 2.0}])
    sensor = RaySensor(parse_scenario({"sensor": {"fov_deg": 360.0, "rays": 72}}).sensor)
    scan = sensor.scan(w, (25.0, 30.0), 0.0)
    ends = scan.endpoints()[sensor.last_kinds == KIND_DYNAMIC]
    assert len(ends) > 0
    assert np.allclose(np.linalg.norm(ends - [25.0, 25.0], axis=1), 2.0)


def test_reference_sampled_rays_step_past_small_discs_and_stop_in_the_wall_band():
    config = parse_scenario({"sensor": {"rays": 1, "fov_deg": 10.0, "range": 8.0}}).sensor
    small = world(items=[{"position": [12.35, 10.0], "radius": 0.3}])  # between 0.9 m samples
    exact, sampled = RaySensor(config), RaySensor(config, sample_step=0.9)
    assert exact.scan(small, (10.0, 10.0), 0.0).ranges[0] == pytest.approx(2.05)
    missed = sampled.scan(small, (10.0, 10.0), 0.0)
    assert missed.ranges[0] == 8.0 and not missed.hits[0]
    assert len(sampled.detect(small).items) == 0
    big = world(items=[{"position": [12.6, 10.0], "radius": 0.6}])  # sample 3 at 12.7 m
    seen = sampled.scan(big, (10.0, 10.0), 0.0)
    assert seen.ranges[0] == pytest.approx(2.7) and sampled.last_kinds[0] == KIND_DYNAMIC
    assert len(sampled.detect(big).items) == 1
    diagonal = sampled.scan(world(), (46.0, 46.0), np.pi / 4)  # 1.27 m apart, into the band
    assert diagonal.ranges[0] == pytest.approx(4 * 0.9 * np.sqrt(2))  # 49.6 m: cell 49
    assert sampled.last_kinds[0] == KIND_STATIC


def _march_rays_arrays(world, origin, d, max_range, step):
    """The array formulation the compiled `march_rays` replaced: (R, K, N) at once."""
    spacing = step / np.maximum(np.abs(d).max(axis=1), 1e-12)
    k = np.arange(1, int(np.ceil(max_range / step)) + 2)
    dist = spacing[:, None] * k[None, :]
    valid = dist < max_range
    pts = origin + dist[..., None] * d[:, None, :]
    static = world.static
    cells = np.floor(pts / static.resolution).astype(np.int64)
    shape = static.occupancy.shape
    inside_map = (cells >= 0).all(axis=2) & (cells[..., 0] < shape[0]) & (cells[..., 1] < shape[1])
    occupied = np.ones(valid.shape, dtype=bool)
    occupied[inside_map] = static.occupancy[cells[inside_map][:, 0], cells[inside_map][:, 1]]
    owner_k = np.full(valid.shape, -1)
    state = world.obstacles
    if len(state.radii):
        gap2 = ((pts[:, :, None, :] - state.positions[None, None]) ** 2).sum(axis=3)
        inside = gap2 <= state.radii**2
        owner_k = np.where(inside.any(axis=2), inside.argmax(axis=2), -1)
    dynamic = (owner_k >= 0) & valid
    stop = dynamic | (occupied & valid)
    any_stop, first = stop.any(axis=1), stop.argmax(axis=1)
    rows = np.arange(len(d))
    ranges = np.where(any_stop, dist[rows, first], max_range)
    is_dyn = any_stop & dynamic[rows, first]
    kinds = np.where(is_dyn, KIND_DYNAMIC, np.where(any_stop, KIND_STATIC, 0))
    return ranges, kinds.astype(np.int8), np.where(is_dyn, owner_k[rows, first], -1)


def test_marched_rays_are_the_array_formulation_to_the_bit():
    """The compiled march gives exactly what the (R, K, N) array formulation gives: ranges,
    kinds and owners, over crowded, overlapping and empty worlds, from in and off the map."""
    rng = np.random.default_rng(5)
    for case in range(60):
        n = 0 if case % 10 == 0 else int(rng.integers(1, 40))
        items = [
            {"position": [float(x), float(y)], "radius": float(r)}
            for x, y, r in zip(
                rng.uniform(1, 49, n), rng.uniform(1, 49, n), rng.uniform(0.3, 2.5, n),
                strict=True,
            )
        ]  # fmt: skip
        blocks = [{"min": [20.0, 5.0], "max": [23.5, 30.0]}] if case % 3 == 0 else []
        w = world(items=items, static=blocks, walls=case % 4 != 1)
        origin = rng.uniform(-2.0, 52.0, 2) if case % 7 == 0 else rng.uniform(1.0, 49.0, 2)
        angles = rng.uniform(-np.pi, np.pi, 50)
        d = np.column_stack((np.cos(angles), np.sin(angles)))
        max_range = float(rng.choice([8.0, 12.5, 30.0]))
        got = march_rays(w, origin, d, max_range, 0.9)
        want = _march_rays_arrays(w, origin, d, max_range, 0.9)
        for g, x in zip(got, want, strict=True):
            assert g.dtype == x.dtype and np.array_equal(g.view(np.uint8), x.view(np.uint8))
