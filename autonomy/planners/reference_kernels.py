"""Compiled forms of the reference rules' hot path (reference.py): the local planner's
segments and their five-point check, one candidate at a time in try order, in one call.

`reference.local_segments` + `reference.unsafe_five_points` in chunks of candidates cost
most of a reference-profile control step in NumPy calls on small arrays. The kernel does the
same floating-point operations in the same order on each number (no fastmath; powers,
sines and cosines come in from NumPy, whose SIMD versions can differ from libm's in the last
bit), so it picks the same segment to the bit; tests/autonomy/test_reference_kernels.py
checks it against the NumPy formulation.
"""

from __future__ import annotations

import numba
import numpy as np

from autonomy.mapping.grid import OCCUPIED, OccupancyGrid
from autonomy.mapping.tracker import Tracks
from autonomy.planners.reference import (
    LOCAL_DISTANCE,
    LOCAL_END_SPEED,
    LOCAL_HEADINGS,
    STATIC_OFFSET,
    TRACK_MARGIN,
    local_duration,
)

_COS, _SIN = np.cos(LOCAL_HEADINGS), np.sin(LOCAL_HEADINGS)


def first_free_local_segment(
    position: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    target: np.ndarray,
    v_max: float,
    dt: float,
    order: np.ndarray,
    grid: OccupancyGrid,
    tracks: Tracks,
    time: float,
    radius: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
    """p, v, a (K, 2) of the first segment toward `order`'s headings (indices into
    LOCAL_HEADINGS) that passes the five-point check at times `time` + t[1:], or None: what
    `local_segments` and `unsafe_five_points` over `order` in any chunks choose."""
    duration = local_duration(v_max)
    steps = int(np.floor(duration / dt))
    t = dt * np.arange(0, steps + 1)
    powers = np.asarray([duration], dtype=np.float64)[:, None]
    times = time + t[1:]
    if len(tracks):
        predicted = tracks.predict(times)  # (K - 1, N, 2)
        reach = radius + tracks.radii + TRACK_MARGIN
    else:
        predicted, reach = np.zeros((len(times), 0, 2)), np.zeros(0)
    p, v, a = (np.empty((len(t), 2)) for _ in range(3))
    found = _first_free(
        np.array((position, velocity, acceleration, target), dtype=np.float64),
        LOCAL_END_SPEED * v_max,
        duration,
        float((powers**3)[0, 0]),
        float((powers**4)[0, 0]),
        float((powers**5)[0, 0]),
        t,
        np.ascontiguousarray(order, dtype=np.int64),
        grid.values,
        float(grid.resolution),
        radius + STATIC_OFFSET,
        np.ascontiguousarray(predicted, dtype=np.float64),
        np.ascontiguousarray(reach, dtype=np.float64),
        p,
        v,
        a,
    )
    return (p, v, a) if found else None


@numba.njit(cache=True)
def _first_free(
    state: np.ndarray,
    end_speed: float,
    duration: float,
    t3: float,
    t4: float,
    t5: float,
    t: np.ndarray,
    order: np.ndarray,
    values: np.ndarray,
    resolution: float,
    offset: float,
    predicted: np.ndarray,
    reach: np.ndarray,
    p: np.ndarray,
    v: np.ndarray,
    a: np.ndarray,
) -> bool:
    """Fill p, v, a with the first heading of `order` whose samples are all safe; `state`
    holds the start position, velocity, acceleration and the target, a row each."""
    p0, v0, a0, target = state[0], state[1], state[2], state[3]
    ni, nj = values.shape
    c = np.empty((6, 2))
    probe_dx = (0.0, -offset, offset, 0.0, 0.0)
    probe_dy = (0.0, 0.0, 0.0, -offset, offset)
    tt = duration * duration
    for h in order:
        pf = (p0[0] + LOCAL_DISTANCE * _COS[h], p0[1] + LOCAL_DISTANCE * _SIN[h])
        gx, gy = target[0] - pf[0], target[1] - pf[1]
        dist = max(np.sqrt(gx * gx + gy * gy), 1e-9)
        vf = (end_speed * gx / dist, end_speed * gy / dist)
        for i in range(2):  # quintic_coefficients, as its array expressions evaluate
            dp = pf[i] - p0[i] - v0[i] * duration - 0.5 * a0[i] * tt
            dv = vf[i] - v0[i] - a0[i] * duration
            da = 0.0 - a0[i]
            c[0, i], c[1, i], c[2, i] = p0[i], v0[i], 0.5 * a0[i]
            c[3, i] = (10.0 * dp - 4.0 * dv * duration + 0.5 * da * tt) / t3
            c[4, i] = (-15.0 * dp + 7.0 * dv * duration - da * tt) / t4
            c[5, i] = (6.0 * dp - 3.0 * dv * duration + 0.5 * da * tt) / t5
        for k in range(t.shape[0]):  # evaluate's Horner passes, zero terms included
            s = t[k]
            for i in range(2):
                pos, vel, acc = c[5, i], 0.0, 0.0
                vel = vel * s + 5.0 * c[5, i]
                acc = acc * s + 0.0
                acc = acc * s + 20.0 * c[5, i]
                for n in range(4, -1, -1):
                    pos = pos * s + c[n, i]
                    if n >= 1:
                        vel = vel * s + n * c[n, i]
                    if n >= 2:
                        acc = acc * s + (n * (n - 1)) * c[n, i]
                p[k, i], v[k, i], a[k, i] = pos, vel, acc
        safe = True
        for k in range(1, t.shape[0]):  # unsafe_five_points on samples 1 ..
            x, y = p[k, 0], p[k, 1]
            for q in range(5):
                i = np.int64(np.floor((x + probe_dx[q]) / resolution))
                j = np.int64(np.floor((y + probe_dy[q]) / resolution))
                if not (0 <= i < ni and 0 <= j < nj) or values[i, j] == OCCUPIED:
                    safe = False
                    break
            if not safe:
                break
            for n in range(reach.shape[0]):
                dx = x - predicted[k - 1, n, 0]
                dy = y - predicted[k - 1, n, 1]
                if np.sqrt(dx * dx + dy * dy) <= reach[n]:
                    safe = False
                    break
            if not safe:
                break
        if safe:
            return True
    return False
