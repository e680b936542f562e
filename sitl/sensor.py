"""A planar ray-cast range sensor with a limited field of view, centred on the vehicle yaw.

Each ray returns the range to the nearest obstacle disc, static block or wall within `range`.
Detections are the obstacles that the rays actually see (first hit along at least one ray),
as position and radius with optional Gaussian noise, and no identity.

With `sample_step` (the `reference` profile, `autonomy.profile: reference`) a ray is marched
as the paper's code does instead: samples every `sample_step` m along the ray's major axis
(0.9-1.27 m apart), stopping at the first sample inside an obstacle disc or an occupied cell
of the static map (its 1 m wall band included); a disc between two samples is not seen.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from bridge.scenario import SensorConfig
from bridge.schemas.perception import Detection, Detections, Scan
from sitl.world import World

KIND_NONE, KIND_STATIC, KIND_DYNAMIC = 0, 1, 2


REFERENCE_SAMPLE_STEP = 0.9  # m: the reference code's ray step (one 0.1 m pixel short of a cell)


def sample_step_for(profile: str) -> float | None:
    """The ray marching step of an `autonomy.profile` (None: exact ray casting)."""
    return REFERENCE_SAMPLE_STEP if profile == "reference" else None


class RaySensor:
    def __init__(self, config: SensorConfig, sample_step: float | None = None) -> None:
        self.config = config
        self.sample_step = sample_step
        self._offsets = ray_offsets(config.fov_deg, config.rays)
        self._cos, self._sin = np.cos(self._offsets), np.sin(self._offsets)
        self.last_kinds = np.zeros(config.rays, dtype=np.int8)
        self.last_owner = np.full(config.rays, -1)

    def scan(
        self, world: World, xy: tuple[float, float], yaw: float, stamp: float | None = None
    ) -> Scan:
        yaw = math.atan2(math.sin(yaw), math.cos(yaw))
        angles = yaw + self._offsets
        cy, sy = math.cos(yaw), math.sin(yaw)
        directions = np.column_stack(
            (cy * self._cos - sy * self._sin, sy * self._cos + cy * self._sin)
        )
        origin = np.asarray(xy, dtype=np.float64)
        if self.sample_step is None:
            ranges, kinds, owner = cast_rays(world, origin, directions, self.config.range)
        else:
            ranges, kinds, owner = march_rays(
                world, origin, directions, self.config.range, self.sample_step
            )
        self.last_kinds, self.last_owner = kinds, owner
        return Scan(
            stamp=world.time if stamp is None else stamp,
            origin=(float(xy[0]), float(xy[1])),
            angles=angles,
            ranges=ranges,
            hits=kinds != KIND_NONE,
            max_range=self.config.range,
        )

    def detect(self, world: World, rng: np.random.Generator | None = None) -> Detections:
        """Obstacles seen by the last scan, unlabeled; noisy positions if `noise > 0`."""
        seen = np.array(
            sorted(set(self.last_owner[self.last_kinds == KIND_DYNAMIC].tolist())), dtype=int
        )
        state = world.obstacles
        positions = state.positions[seen]
        if self.config.noise > 0.0:
            rng = rng if rng is not None else np.random.default_rng(0)
            positions = positions + rng.normal(0.0, self.config.noise, size=positions.shape)
        items = tuple(
            Detection((float(p[0]), float(p[1])), float(r))
            for p, r in zip(positions, state.radii[seen], strict=True)
        )
        return Detections(stamp=world.time, items=items)


def ray_offsets(fov_deg: float, rays: int) -> np.ndarray:
    """Ray directions relative to the yaw: spread over the FOV, or all around for 360."""
    fov = np.deg2rad(fov_deg)
    if fov_deg >= 360.0:
        return -np.pi + 2.0 * np.pi * np.arange(rays) / rays
    if rays == 1:
        return np.zeros(1)
    return np.linspace(-fov / 2.0, fov / 2.0, rays)


def cast_rays(
    world: World, origin: np.ndarray, d: np.ndarray, max_range: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ranges, hit kinds and the index of the obstacle hit (-1 if none) for unit rays d (R, 2)."""
    n_rays = len(d)
    ranges = np.minimum(_static_ranges(world, origin, d), max_range)
    kinds = np.where(ranges < max_range, KIND_STATIC, KIND_NONE).astype(np.int8)
    owner = np.full(n_rays, -1)

    state = world.obstacles
    rel = state.positions - origin  # (N, 2)
    dist2 = np.einsum("ij,ij->i", rel, rel)
    # Only discs that reach into the sensor range can be hit.
    near = np.flatnonzero(dist2 < (max_range + state.radii) ** 2)
    if len(near):
        rel = rel[near]
        b = d @ rel.T  # (R, n): projection of each centre on each ray
        c = dist2[near] - state.radii[near] ** 2  # (n,): < 0 when the origin is inside
        disc = b * b - c
        t = np.where(c < 0.0, 0.0, b - np.sqrt(np.maximum(disc, 0.0)))
        t[(disc < 0.0) | ((b < 0.0) & (c >= 0.0))] = np.inf
        nearest = np.argmin(t, axis=1)
        t_dyn = t[np.arange(n_rays), nearest]
        closer = t_dyn < ranges
        ranges = np.where(closer, t_dyn, ranges)
        kinds[closer] = KIND_DYNAMIC
        owner[closer] = near[nearest[closer]]
    return ranges, kinds, owner


def march_rays(
    world: World, origin: np.ndarray, d: np.ndarray, max_range: float, step: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`cast_rays` by the reference code's sampling: the range of the first sample (every
    `step` m along the major axis) inside a disc or an occupied static cell."""
    static, state = world.static, world.obstacles
    return _march(
        np.array(origin, dtype=np.float64),
        np.ascontiguousarray(d, dtype=np.float64),
        float(step),
        int(np.ceil(max_range / step)) + 2,
        float(max_range),
        static.occupancy,
        float(static.resolution),
        state.positions,
        state.radii,
    )


_NEAR_MARGIN = 1e-3  # m: far more than the rounding of a sample's position or its gap


@numba.njit(cache=True)
def _march(
    origin: np.ndarray,
    d: np.ndarray,
    step: float,
    k_end: int,
    max_range: float,
    occupancy: np.ndarray,
    resolution: float,
    positions: np.ndarray,
    radii: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each ray's samples k * spacing (k = 1 .. k_end - 1, while short of `max_range`;
    spacing = `step` along the ray's major axis) in order, stopping at the first inside a
    disc (the lowest-numbered one it is in) or an occupied cell (off the map counts as
    occupied). One compiled pass instead of (R, K, N) arrays; the same operations on each
    sample, so the same bits. A ray tests only the discs that come within `_NEAR_MARGIN` of
    its segment (in index order): no sample can lie in the others."""
    n_rays, n_obs = d.shape[0], radii.shape[0]
    ni, nj = occupancy.shape
    ranges = np.full(n_rays, max_range)
    kinds = np.zeros(n_rays, dtype=np.int8)
    owner = np.full(n_rays, -1, dtype=np.int64)
    r2 = radii * radii
    near = np.empty(n_obs, dtype=np.int64)
    n_near = 0
    for n in range(n_obs):  # discs that reach into the sensor's range at all
        cx, cy = positions[n, 0] - origin[0], positions[n, 1] - origin[1]
        if np.sqrt(cx * cx + cy * cy) <= max_range + radii[n] + _NEAR_MARGIN:
            near[n_near] = n
            n_near += 1
    ray_near = np.empty(n_near, dtype=np.int64)
    for r in range(n_rays):
        dx, dy = d[r, 0], d[r, 1]
        spacing = step / max(max(abs(dx), abs(dy)), 1e-12)
        m = 0
        for q in range(n_near):  # discs that come close to this ray's segment
            n = near[q]
            cx, cy = positions[n, 0] - origin[0], positions[n, 1] - origin[1]
            reach = radii[n] + _NEAR_MARGIN
            along = cx * dx + cy * dy
            if abs(cx * dy - cy * dx) <= reach and -reach <= along <= max_range + reach:
                ray_near[m] = n
                m += 1
        for k in range(1, k_end):
            dist = spacing * k
            if not dist < max_range:
                break  # the samples only get further
            px = origin[0] + dist * dx
            py = origin[1] + dist * dy
            hit = -1
            for q in range(m):
                n = ray_near[q]
                gx = px - positions[n, 0]
                gy = py - positions[n, 1]
                if gx * gx + gy * gy <= r2[n]:
                    hit = n
                    break
            if hit >= 0:
                ranges[r], kinds[r], owner[r] = dist, KIND_DYNAMIC, hit
                break
            i = np.int64(np.floor(px / resolution))
            j = np.int64(np.floor(py / resolution))
            if not (0 <= i < ni and 0 <= j < nj) or occupancy[i, j]:
                ranges[r], kinds[r] = dist, KIND_STATIC
                break
    return ranges, kinds, owner


def _static_ranges(world: World, origin: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Distance along each ray to the first wall or static block (inf if none)."""
    static = world.static
    t = np.full(len(d), np.inf)
    if static.walls:
        # Distance to the wall each ray heads for, per axis; the nearer axis wins.
        gap = np.where(d > 0.0, np.asarray(static.size) - origin, origin)
        along = np.abs(d)
        exit_t = np.divide(gap, along, out=np.full_like(gap, np.inf), where=along > 0.0)
        t = np.maximum(exit_t.min(axis=1), 0.0)
    if len(static.rects):
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = 1.0 / d
            lo = (static.rects[None, :, :2] - origin) * inv[:, None, :]  # (R, M, 2)
            hi = (static.rects[None, :, 2:] - origin) * inv[:, None, :]
            t_near = np.nanmax(np.minimum(lo, hi), axis=2)
            t_far = np.nanmin(np.maximum(lo, hi), axis=2)
        hit = (t_far >= np.maximum(t_near, 0.0)) & (t_far >= 0.0)
        t_rect = np.where(hit, np.maximum(t_near, 0.0), np.inf).min(axis=1)
        t = np.minimum(t, t_rect)
    return t
