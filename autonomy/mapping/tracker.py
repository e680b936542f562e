"""Multi-object tracking of moving obstacles from unlabeled detections.

One constant-velocity Kalman filter per obstacle (state [px, py, vx, vy], map frame), run for
all tracks at once as stacked arrays. Detections are associated to predicted tracks by a
gated Mahalanobis cost and `scipy.optimize.linear_sum_assignment`; unmatched detections start
tracks; a track is dropped when its position variance reaches the threshold (unseen for too
long) or when its centre leaves the map. Defaults are the paper's.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np
from scipy.optimize import linear_sum_assignment

from bridge.schemas.perception import Detections

_H = np.hstack((np.eye(2), np.zeros((2, 2))))


@dataclass(frozen=True)
class TrackerConfig:
    process_noise: float = 0.001  # variance added per step to every state component
    measurement_noise: float = 0.01  # detection position variance (m^2)
    initial_covariance: tuple[float, float, float, float] = (1.0, 1.0, 10.0, 10.0)
    gate: float = 3.5  # association gate, in standard deviations of the innovation
    min_gate_distance: float = 1.0  # always accept this close (reflections off walls) (m)
    max_gate_distance: float = 4.0  # and never further than this (m)
    max_position_variance: float = 150.0
    map_size: tuple[float, float] = (50.0, 50.0)
    radius_smoothing: float = 0.3  # weight of a new radius measurement

    def __post_init__(self) -> None:
        if self.process_noise < 0 or self.measurement_noise <= 0 or self.gate <= 0:
            raise ValueError(f"tracker: noise and gate must be positive, got {self}")


@dataclass(frozen=True, eq=False)
class Tracks:
    """A snapshot of the active tracks at `stamp`; arrays are indexed alike."""

    stamp: float
    ids: np.ndarray  # (N,) int64
    positions: np.ndarray  # (N, 2)
    velocities: np.ndarray  # (N, 2)
    radii: np.ndarray  # (N,)
    covariances: np.ndarray  # (N, 4, 4)

    @classmethod
    def empty(cls, stamp: float = 0.0) -> Tracks:
        return cls(
            stamp,
            np.zeros(0, np.int64),
            np.zeros((0, 2)),
            np.zeros((0, 2)),
            np.zeros(0),
            np.zeros((0, 4, 4)),
        )

    def __len__(self) -> int:
        return int(self.ids.size)

    def predict(self, times: np.ndarray | float) -> np.ndarray:
        """Constant-velocity positions at absolute times: (K, N, 2) for K times."""
        dt = np.atleast_1d(np.asarray(times, dtype=np.float64)) - self.stamp
        return self.positions[None, :, :] + dt[:, None, None] * self.velocities[None, :, :]

    def nearest(self, xy: np.ndarray, count: int) -> Tracks:
        """The `count` tracks whose discs are closest to `xy`."""
        if len(self) <= count:
            return self
        gap = np.linalg.norm(self.positions - np.asarray(xy), axis=1) - self.radii
        keep = np.sort(np.argsort(gap, kind="stable")[:count])
        return self.subset(keep)

    def subset(self, index: np.ndarray) -> Tracks:
        return Tracks(
            self.stamp,
            self.ids[index],
            self.positions[index],
            self.velocities[index],
            self.radii[index],
            self.covariances[index],
        )


class Tracker:
    """Keeps one Kalman filter per obstacle seen; call `update` once per detection message."""

    def __init__(self, config: TrackerConfig | None = None) -> None:
        self.config = config or TrackerConfig()
        self._q = self.config.process_noise * np.eye(4)
        self.reset()

    def reset(self) -> None:
        self._x = np.zeros((0, 4))
        self._p = np.zeros((0, 4, 4))
        self._r = np.zeros(0)
        self._ids = np.zeros(0, np.int64)
        self._next_id = 0
        self._stamp: float | None = None

    @property
    def tracks(self) -> Tracks:
        stamp = 0.0 if self._stamp is None else self._stamp
        return Tracks(
            stamp,
            self._ids.copy(),
            self._x[:, :2].copy(),
            self._x[:, 2:].copy(),
            self._r.copy(),
            self._p.copy(),
        )

    def update(self, detections: Detections, time: float | None = None) -> Tracks:
        """Predict every track to the detection time, associate, correct, spawn, prune."""
        stamp = detections.stamp if time is None else float(time)
        if self._stamp is not None:
            self._predict(max(stamp - self._stamp, 0.0))
        self._stamp = stamp
        z = detections.positions()
        radii = detections.radii()
        rows, cols, s_inv = self._associate(z)
        if rows.size:
            self._correct(rows, z[cols], s_inv[rows])
            a = self.config.radius_smoothing
            self._r[rows] = (1 - a) * self._r[rows] + a * radii[cols]
        taken = np.zeros(len(z), dtype=bool)
        taken[cols] = True
        unmatched = np.flatnonzero(~taken)  # as np.setdiff1d, without its sort
        if unmatched.size:
            self._spawn(z[unmatched], radii[unmatched])
        self._prune()
        return self.tracks

    def _predict(self, dt: float) -> None:
        if dt <= 0 or not len(self._x):
            return
        f = np.eye(4)
        f[0, 2] = f[1, 3] = dt
        self._x = self._x @ f.T
        self._p = f @ self._p @ f.T + self._q

    def _innovation_cov(self) -> np.ndarray:
        return self._p[:, :2, :2] + self.config.measurement_noise * np.eye(2)

    def _associate(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Matched track rows and detection columns, and every track's inverse innovation
        covariance (the correction reuses it: each matrix is inverted on its own)."""
        none = np.zeros(0, np.int64)
        if not len(self._x) or not len(z):
            return none, none, np.zeros((0, 2, 2))
        diff = z[None, :, :] - self._x[:, None, :2]  # (N, M, 2)
        s_inv = np.linalg.inv(self._innovation_cov())
        maha = np.einsum("nmi,nij,nmj->nm", diff, s_inv, diff)
        cfg = self.config
        allowed, cost, some = _gate(
            maha, diff, cfg.gate**2, cfg.min_gate_distance, cfg.max_gate_distance
        )
        if not some:
            return none, none, s_inv
        rows, cols = linear_sum_assignment(cost)
        ok = allowed[rows, cols]
        return rows[ok], cols[ok], s_inv

    def _correct(self, rows: np.ndarray, z: np.ndarray, s_inv: np.ndarray) -> None:
        """Kalman update of the tracks `rows` (distinct) with positions z, given their
        inverse innovation covariances."""
        p = self._p[rows]
        gain = p[:, :, :2] @ s_inv  # (K, 4, 2)
        innovation = z - self._x[rows, :2]
        self._x[rows] += np.einsum("kij,kj->ki", gain, innovation)
        updated = p - gain @ (_H @ p)
        self._p[rows] = 0.5 * (updated + np.transpose(updated, (0, 2, 1)))

    def _spawn(self, z: np.ndarray, radii: np.ndarray) -> None:
        n = len(z)
        x = np.hstack((z, np.zeros((n, 2))))
        p = np.broadcast_to(np.diag(self.config.initial_covariance), (n, 4, 4)).copy()
        ids = np.arange(self._next_id, self._next_id + n, dtype=np.int64)
        self._next_id += n
        self._x = np.vstack((self._x, x))
        self._p = np.concatenate((self._p, p))
        self._r = np.concatenate((self._r, radii))
        self._ids = np.concatenate((self._ids, ids))

    def _prune(self) -> None:
        if not len(self._x):
            return
        size = self.config.map_size
        keep, everyone = _kept(
            self._x, self._p, float(size[0]), float(size[1]), self.config.max_position_variance
        )
        if not everyone:
            self._x, self._p = self._x[keep], self._p[keep]
            self._r, self._ids = self._r[keep], self._ids[keep]


@numba.njit(cache=True)
def _gate(
    maha: np.ndarray, diff: np.ndarray, gate2: float, min_distance: float, max_distance: float
) -> tuple[np.ndarray, np.ndarray, bool]:
    """Which track-detection pairs (N, M) may match, the assignment cost of each, and
    whether any may: within the gate (or `min_distance`) and never beyond `max_distance`;
    cost min(maha, 1e6) where allowed, 1e9 elsewhere. One compiled pass over what was a
    dozen NumPy calls, each number computed as they computed it."""
    n, m = maha.shape
    allowed = np.empty((n, m), dtype=np.bool_)
    cost = np.empty((n, m))
    some = False
    for i in range(n):
        for j in range(m):
            dx, dy = diff[i, j, 0], diff[i, j, 1]
            dist = np.sqrt(dx * dx + dy * dy)
            q = maha[i, j]
            ok = (q <= gate2 or dist <= min_distance) and dist <= max_distance
            allowed[i, j] = ok
            some |= ok
            cost[i, j] = (q if (q <= 1e6 or q != q) else 1e6) if ok else 1e9
    return allowed, cost, some


@numba.njit(cache=True)
def _kept(
    x: np.ndarray, p: np.ndarray, width: float, height: float, max_variance: float
) -> tuple[np.ndarray, bool]:
    """Tracks to keep: position variance (the larger axis) below `max_variance` and the
    centre inside [0, width] x [0, height]; and whether that is all of them."""
    keep = np.empty(x.shape[0], dtype=np.bool_)
    everyone = True
    for i in range(x.shape[0]):
        inside = 0.0 <= x[i, 0] <= width and 0.0 <= x[i, 1] <= height
        keep[i] = p[i, 0, 0] < max_variance and p[i, 1, 1] < max_variance and inside
        everyone &= keep[i]
    return keep, everyone
