"""The paper's reference code's planning rules, for the `reference` profile (autonomy/profile.py).

Read from the public experiment code (`traj_planner.py`: `is_free`, `Jerk_Primitive`,
`Primitive`), restated in metres (it works in 0.1 m pixels):

- Safety check (`is_free`): a sample is unsafe when any of five points (the centre and
  +-(radius + 1 m) along each axis) lies in a known occupied cell or off the map (unexplored
  counts as free), or when a track's constant-velocity prediction comes within
  radius + r + 0.5 m of the centre. No swept disc, no braking tail, no speed or
  acceleration check.
- Local segments (`Jerk_Primitive`): 72 headings 5 degrees apart, tried in order of their
  angle to the goal; a minimum-jerk segment to the point 3 m away, ending at half v_max
  toward the goal with zero acceleration, lasting 1.2 * 3 m / v_max (at least 0.5 s),
  checked at dt, 2 dt, ..., floor(T / dt) dt (the end itself is not checked when T is not a
  whole number of steps). The first heading that passes is flown, replanned every step. These
  segments break the nominal limits (up to 6.1 m/s and 19.9 m/s^2 at 4 / 4 nominal).
- Global lattice (`Primitive`): per-axis accelerations np.arange(-a_max, a_max, step) with
  step 0.4 v_max - 0.5 m/s^2 (for v_max <= 4 m/s, so 1.1 at 4 m/s) or 0.4 m/s^2 above; node
  cost sum(|a|^2 + 10) per 2 s primitive, heuristic 5 |p - g| + |v| (the code's
  0.5 |p - g| + 0.1 |v| in pixels); a search that does not reach the goal within its
  expansions fails (the vehicle brakes) instead of flying its best partial path.
"""

from __future__ import annotations

import numpy as np

from autonomy.mapping.grid import OCCUPIED, OccupancyGrid
from autonomy.mapping.tracker import Tracks
from autonomy.planners.min_jerk import evaluate, quintic_coefficients

TRACK_MARGIN = 0.5  # m added to radius + r in the track check
STATIC_OFFSET = 1.0  # m beyond the radius of the four outer static-check points
LOCAL_HEADINGS = np.deg2rad(np.arange(0.0, 360.0, 5.0))
LOCAL_DISTANCE = 3.0  # m to the temporary target
LOCAL_TIME_FACTOR = 1.2
LOCAL_MIN_DURATION = 0.5  # s
LOCAL_END_SPEED = 0.5  # of v_max, toward the goal


def unsafe_five_points(
    grid: OccupancyGrid,
    tracks: Tracks,
    points: np.ndarray,
    times: np.ndarray,
    radius: float,
) -> np.ndarray:
    """(B, K) mask of unsafe samples of paths (B, K, 2) at absolute times (K,)."""
    d = radius + STATIC_OFFSET
    offsets = np.array([[0.0, 0.0], [-d, 0.0], [d, 0.0], [0.0, -d], [0.0, d]])
    probes = points[:, :, None, :] + offsets  # (B, K, 5, 2)
    unsafe = (grid.value_at(probes) == OCCUPIED).any(axis=2)
    if len(tracks):
        predicted = tracks.predict(times)  # (K, N, 2)
        dist = np.linalg.norm(points[:, :, None, :] - predicted[None], axis=3)  # (B, K, N)
        unsafe |= (dist <= radius + tracks.radii + TRACK_MARGIN).any(axis=2)
    return unsafe


def local_order(position: np.ndarray, target: np.ndarray) -> np.ndarray:
    """Heading indices in the order the reference tries them: by squared angle to the goal."""
    to_goal = np.degrees(np.arctan2(target[1] - position[1], target[0] - position[0]))
    diff = np.abs(np.degrees(LOCAL_HEADINGS) % 360.0 - to_goal % 360.0)
    diff = np.where(diff <= 180.0, diff, 360.0 - diff)
    return np.argsort(diff**2, kind="stable")


def local_duration(v_max: float) -> float:
    return max(LOCAL_TIME_FACTOR * LOCAL_DISTANCE / v_max, LOCAL_MIN_DURATION)


def local_segments(
    position: np.ndarray,
    velocity: np.ndarray,
    acceleration: np.ndarray,
    target: np.ndarray,
    v_max: float,
    dt: float,
    headings: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Local times (K,) and p, v, a (B, K, 2) of the segments toward `headings` (indices
    into LOCAL_HEADINGS); the first sample is the start state at t = 0, then dt ...
    floor(T / dt) dt."""
    theta = LOCAL_HEADINGS[headings]
    pf = position + LOCAL_DISTANCE * np.column_stack((np.cos(theta), np.sin(theta)))
    to_goal = target - pf
    dist = np.linalg.norm(to_goal, axis=1, keepdims=True)
    vf = LOCAL_END_SPEED * v_max * to_goal / np.maximum(dist, 1e-9)
    duration = local_duration(v_max)
    steps = int(np.floor(duration / dt))
    t = dt * np.arange(0, steps + 1)
    n = len(pf)
    coeff = quintic_coefficients(
        position, velocity, acceleration, pf, vf, np.zeros_like(pf), np.full(n, duration)
    )
    p, v, a = evaluate(coeff, np.broadcast_to(t, (n, len(t))))
    return t, p, v, a


def global_accelerations(a_max: float, v_max: float) -> np.ndarray:
    """(A, 2) per-axis acceleration pairs of the reference lattice (every x with every y)."""
    step = 0.4 * v_max - 0.5 if v_max <= 4.0 else 0.4
    axis = np.arange(-a_max, a_max, step)
    ax, ay = np.meshgrid(axis, axis, indexing="ij")
    return np.column_stack((ax.ravel(), ay.ravel()))


def global_heuristic(p: np.ndarray, v: np.ndarray, target: np.ndarray) -> np.ndarray:
    """5 |p - g| + |v| for nodes (M, 2): the code's pixel heuristic in metres."""
    return 5.0 * np.linalg.norm(target - p, axis=1) + np.linalg.norm(v, axis=1)
