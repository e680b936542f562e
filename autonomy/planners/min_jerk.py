"""Minimum-jerk (quintic) segments between full states, vectorised over many candidates.

The closed-form optimum of integrated squared jerk with fixed duration T and fixed position,
velocity and acceleration at both ends; used by the local motion primitives.
"""

from __future__ import annotations

import numpy as np


def quintic_coefficients(
    p0: np.ndarray,
    v0: np.ndarray,
    a0: np.ndarray,
    pf: np.ndarray,
    vf: np.ndarray,
    af: np.ndarray,
    duration: np.ndarray,
) -> np.ndarray:
    """Coefficients (B, 6, 2) of p(t) = sum c_n t^n for B segments of durations (B,)."""
    t = np.asarray(duration, dtype=np.float64)[:, None]
    p0, v0, a0 = (np.broadcast_to(x, pf.shape) for x in (p0, v0, a0))
    dp = pf - p0 - v0 * t - 0.5 * a0 * t**2
    dv = vf - v0 - a0 * t
    da = af - a0
    c3 = (10 * dp - 4 * dv * t + 0.5 * da * t**2) / t**3
    c4 = (-15 * dp + 7 * dv * t - da * t**2) / t**4
    c5 = (6 * dp - 3 * dv * t + 0.5 * da * t**2) / t**5
    return np.stack((p0, v0, 0.5 * a0, c3, c4, c5), axis=1)


def evaluate(coefficients: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, ...]:
    """Position, velocity, acceleration (B, K, 2) of B segments at local times t (B, K)."""
    c = coefficients
    t = t[:, :, None]
    one = np.ones_like(t)
    basis_p = np.stack((one, t, t**2, t**3, t**4, t**5), axis=2)  # (B, K, 6, 1)
    basis_v = np.stack((0 * t, one, 2 * t, 3 * t**2, 4 * t**3, 5 * t**4), axis=2)
    basis_a = np.stack((0 * t, 0 * t, 2 * one, 6 * t, 12 * t**2, 20 * t**3), axis=2)
    p = np.einsum("bkn,bni->bki", basis_p[..., 0], c)
    v = np.einsum("bkn,bni->bki", basis_v[..., 0], c)
    a = np.einsum("bkn,bni->bki", basis_a[..., 0], c)
    return p, v, a
