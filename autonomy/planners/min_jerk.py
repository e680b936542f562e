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


_DV = np.arange(1, 6, dtype=np.float64)[None, :, None]  # d/dt of t^n: n t^(n-1)
_DA = (np.arange(2, 6) * np.arange(1, 5)).astype(np.float64)[None, :, None]


def evaluate(coefficients: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, ...]:
    """Position, velocity, acceleration (B, K, 2) of B segments at local times t (B, K).

    One Horner pass over the stacked coefficients of p, dp/dt and d2p/dt2.
    """
    c = coefficients
    stacked = np.zeros((3, *c.shape))
    stacked[0] = c
    stacked[1, :, :5] = c[:, 1:] * _DV
    stacked[2, :, :4] = c[:, 2:] * _DA
    tt = t[None, :, :, None]
    out = np.broadcast_to(stacked[:, :, -1, None, :], (3, *t.shape, 2)).copy()
    for n in range(c.shape[1] - 2, -1, -1):
        out *= tt
        out += stacked[:, :, n, None, :]
    return out[0], out[1], out[2]
