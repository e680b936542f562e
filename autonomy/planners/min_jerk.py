"""Minimum-jerk (quintic) segments between full states, vectorised over many candidates.

The closed-form optimum of integrated squared jerk with fixed duration T and fixed position,
velocity and acceleration at both ends; used by the local motion primitives.
"""

from __future__ import annotations

import numba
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
    """Coefficients (B, 6, 2) of p(t) = sum c_n t^n for B segments of durations (B,).

    c3..c5 = (10 dp - 4 dv T + da T^2 / 2) / T^3, (-15 dp + 7 dv T - da T^2) / T^4,
    (6 dp - 3 dv T + da T^2 / 2) / T^5 with dp = pf - p0 - v0 T - a0 T^2 / 2,
    dv = vf - v0 - a0 T, da = af - a0; compiled (`_quintic`), the powers T^3..T^5 from NumPy.
    """
    t = np.asarray(duration, dtype=np.float64)[:, None]
    starts = (np.array(x, dtype=np.float64, ndmin=2) for x in (p0, v0, a0))
    ends = (np.ascontiguousarray(x, dtype=np.float64) for x in (pf, vf, af))
    return _quintic(*starts, *ends, t, t**3, t**4, t**5)


@numba.njit(cache=True)
def _quintic(
    p0: np.ndarray,
    v0: np.ndarray,
    a0: np.ndarray,
    pf: np.ndarray,
    vf: np.ndarray,
    af: np.ndarray,
    t: np.ndarray,
    t3: np.ndarray,
    t4: np.ndarray,
    t5: np.ndarray,
) -> np.ndarray:
    """The coefficients with every number computed as the array expressions
    ``dp = pf - p0 - v0 * t - 0.5 * a0 * t**2`` etc. compute it (t**2 is t * t there).
    Start rows p0, v0, a0 (S, 2) broadcast over the B segments: S is 1 or B; t.. (B, 1)."""
    out = np.empty((pf.shape[0], 6, 2))
    for b in range(pf.shape[0]):
        tb = t[b, 0]
        tt = tb * tb
        s0, s1, s2 = b % p0.shape[0], b % v0.shape[0], b % a0.shape[0]
        for i in range(2):
            x0, xv, xa = p0[s0, i], v0[s1, i], a0[s2, i]
            dp = pf[b, i] - x0 - xv * tb - 0.5 * xa * tt
            dv = vf[b, i] - xv - xa * tb
            da = af[b, i] - xa
            out[b, 0, i] = x0
            out[b, 1, i] = xv
            out[b, 2, i] = 0.5 * xa
            out[b, 3, i] = (10 * dp - 4 * dv * tb + 0.5 * da * tt) / t3[b, 0]
            out[b, 4, i] = (-15 * dp + 7 * dv * tb - da * tt) / t4[b, 0]
            out[b, 5, i] = (6 * dp - 3 * dv * tb + 0.5 * da * tt) / t5[b, 0]
    return out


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


@numba.njit(cache=True)
def sample_segments(
    coefficients: np.ndarray,
    p_end: np.ndarray,
    v_end: np.ndarray,
    duration: np.ndarray,
    t: np.ndarray,
    a_max: float,
    brake: bool,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """p, v, a (B, K, 2) of B segments at local times t (K,), continued past each segment's
    end by braking at `a_max` along its end velocity (`brake`) or by coasting at it.

    One compiled pass: the local primitives sample 288 candidates every cycle, and this is
    what `evaluate` plus the numpy tail cost most of a lockstepped control step.
    """
    b_count, k_count = coefficients.shape[0], t.shape[0]
    p = np.empty((b_count, k_count, 2))
    v = np.empty((b_count, k_count, 2))
    a = np.empty((b_count, k_count, 2))
    for b in range(b_count):
        c = coefficients[b]
        vx, vy = v_end[b, 0], v_end[b, 1]
        speed = np.sqrt(vx * vx + vy * vy)
        unit = (vx / max(speed, 1e-9), vy / max(speed, 1e-9))
        t_stop = speed / a_max
        for k in range(k_count):
            s = t[k]
            if s <= duration[b]:
                for i in range(2):
                    pos = c[5, i]
                    vel = 5.0 * c[5, i]
                    acc = 20.0 * c[5, i]
                    for n in range(4, -1, -1):
                        pos = pos * s + c[n, i]
                        if n >= 1:
                            vel = vel * s + n * c[n, i]
                        if n >= 2:
                            acc = acc * s + n * (n - 1) * c[n, i]
                    p[b, k, i], v[b, k, i], a[b, k, i] = pos, vel, acc
            elif brake:
                tau = s - duration[b]
                tc = min(tau, t_stop)
                dec = -a_max if tau < t_stop else 0.0
                for i in range(2):
                    p[b, k, i] = p_end[b, i] + v_end[b, i] * tc - 0.5 * a_max * unit[i] * tc * tc
                    v[b, k, i] = v_end[b, i] - a_max * unit[i] * tc
                    a[b, k, i] = dec * unit[i]
            else:
                tau = s - duration[b]
                for i in range(2):
                    p[b, k, i] = p_end[b, i] + v_end[b, i] * tau
                    v[b, k, i] = v_end[b, i]
                    a[b, k, i] = 0.0
    return p, v, a


def peak_norms(x: np.ndarray) -> np.ndarray:
    """Per path (B, K, 2), the largest vector norm after the first sample (the start state is
    given, not planned): the same bits as ``np.linalg.norm(x[:, 1:], axis=2).max(axis=1)``."""
    return _peak_norms(np.ascontiguousarray(x, dtype=np.float64))


@numba.njit(cache=True)
def _peak_norms(x: np.ndarray) -> np.ndarray:
    out = np.empty(x.shape[0])
    for b in range(x.shape[0]):
        best = -np.inf
        for k in range(1, x.shape[1]):
            sq = x[b, k, 0] * x[b, k, 0] + x[b, k, 1] * x[b, k, 1]
            if sq != sq:  # NaN wins, as in np.max
                best = sq
                break
            if sq > best:
                best = sq
        out[b] = np.sqrt(best)  # the root of the largest square is the largest root
    return out
