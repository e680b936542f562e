from __future__ import annotations

import numpy as np

from autonomy.mapping.tracker import Tracker, TrackerConfig
from bridge.schemas.perception import Detection, Detections


def _detections(t: float, positions, radius: float = 1.0) -> Detections:
    return Detections(t, tuple(Detection((float(x), float(y)), radius) for x, y in positions))


def test_recovers_a_constant_velocity_from_noisy_detections():
    rng = np.random.default_rng(3)
    tracker = Tracker(TrackerConfig(measurement_noise=0.05**2))
    v = np.array([2.0, -1.0])
    for k in range(60):
        t = 0.1 * k
        z = np.array([10.0, 30.0]) + v * t + rng.normal(0, 0.05, 2)
        tracks = tracker.update(_detections(t, [z]))
    assert len(tracks) == 1
    assert np.allclose(tracks.velocities[0], v, atol=0.15)
    assert np.allclose(tracks.predict(t + 1.0)[0, 0], [10.0, 30.0] + v * (t + 1.0), atol=0.2)
    assert tracks.covariances[0, 0, 0] < 0.05


def test_keeps_identities_through_a_crossing():
    tracker = Tracker()
    a0, va = np.array([10.0, 20.0]), np.array([3.0, 0.0])
    b0, vb = np.array([20.0, 14.0]), np.array([0.0, 3.0])  # both reach (20, 20) at t = 2 s
    ids_a, ids_b = set(), set()
    for k in range(40):
        t = 0.1 * k
        a, b = a0 + va * t, b0 + vb * t
        order = [b, a] if k % 2 else [a, b]  # detections come unlabeled, in any order
        tracks = tracker.update(_detections(t, order, 0.5))
        ia = tracks.ids[np.argmin(np.linalg.norm(tracks.positions - a, axis=1))]
        ib = tracks.ids[np.argmin(np.linalg.norm(tracks.positions - b, axis=1))]
        if k > 3:
            ids_a.add(int(ia))
            ids_b.add(int(ib))
    assert len(tracks) == 2
    assert len(ids_a) == 1 and len(ids_b) == 1 and ids_a != ids_b


def test_tracks_are_born_and_dropped_when_unseen_or_off_the_map():
    tracker = Tracker(TrackerConfig(map_size=(50.0, 50.0)))
    for k in range(6):  # the second obstacle moves +x at 4 m/s toward the border
        tracker.update(_detections(0.1 * k, [(25.0, 25.0), (46.0 + 0.4 * k, 10.0)]))
    assert len(tracker.tracks) == 2
    # Unseen: the right one coasts off the map within a second; the other's variance grows.
    tracks = tracker.update(Detections(1.5))
    assert len(tracks) == 1
    assert np.allclose(tracks.positions[0], [25.0, 25.0], atol=1e-6)
    t, alive = 1.5, 1
    while alive and t < 60.0:
        t += 0.1
        alive = len(tracker.update(Detections(t)))
    assert alive == 0
    # With the paper's process noise 0.001 a well-tracked track's position variance reaches
    # 150 only after tens of seconds unseen.
    assert 10.0 < t < 60.0
