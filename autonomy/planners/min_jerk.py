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


def _horner(coefficients: np.ndarray, t: np.ndarray) -> np.ndarray:
    """sum_n c[:, n] t^n for coefficients (B, N, 2) at times t (B, K, 1)."""
    out = np.broadcast_to(coefficients[:, -1, None, :], (*t.shape[:2], 2)).copy()
    for n in range(coefficients.shape[1] - 2, -1, -1):
        out *= t
        out += coefficients[:, n, None, :]
    return out


_DV = np.arange(1, 6, dtype=np.float64)[None, :, None]  # d/dt of t^n: n t^(n-1)
_DA = (np.arange(2, 6) * np.arange(1, 5)).astype(np.float64)[None, :, None]


def evaluate(coefficients: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, ...]:
    """Position, velocity, acceleration (B, K, 2) of B segments at local times t (B, K)."""
    tt = t[:, :, None]
    c = coefficients
    return _horner(c, tt), _horner(c[:, 1:] * _DV, tt), _horner(c[:, 2:] * _DA, tt)
