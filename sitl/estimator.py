"""What PX4's EKF2 makes of SIH's flight: the estimate the controller flies and clients see.

PX4 flies, and publishes in LOCAL_POSITION_NED, its EKF2 output, not the truth. Recorded on a
real PX4 SIH (tests/sitl/px4_sih), that estimate reads the horizontal velocity low in steady
flight (1.77 m/s for a true 2.00 at a 2 m/s setpoint) and the position a little behind, and
carries hover noise. Since the controller closes its loops on the estimate, the true
vehicle flies faster than the estimate says: 2.0 m/s where PX4 thinks 1.77. This models it:

- velocity: truth minus EST_VBIAS_GAIN times the truth low-passed at EST_VBIAS_TAU
  (horizontal only): the steady under-read, building up with the motion, not in a step;
- position: integrates the estimated velocity and is pulled to the truth at EST_POS_GAIN
  (the GNSS fusion), so it trails while the under-read lasts;
- noise (published only, not flown): first-order Gauss-Markov per NED axis with the hover
  standard deviations of the recordings (`hover_noise_pre_step`), from a per-vehicle
  Park-Miller generator, deterministic given the seed.

With SWV_EST_EKF2 = 0 the estimate is the truth, bit for bit (the shipped datasets, as the
paper's experiments, fly without it); `swerve sitl` turns it on, as PX4 SITL runs EKF2.
"""

from __future__ import annotations

import math

import numpy as np

from sitl import params as P
from sitl._jit import kernel
from sitl.physics import GROUNDED, POS, VEL

EST_VBIAS_GAIN = 0.115  # share of the (low-passed) true velocity the estimate reads low
EST_VBIAS_TAU = 1.0  # s
EST_POS_GAIN = 1.5  # 1/s, position estimate pulled to the truth
# Hover noise of the published estimate, NED, from the six recorded hovers (mean std).
NOISE_POS_STD = (0.033, 0.202, 0.044)  # m
NOISE_VEL_STD = (0.040, 0.089, 0.049)  # m/s
NOISE_POS_TAU = 2.0  # s, correlation time (a slow wander, as recorded)
NOISE_VEL_TAU = 0.2  # s

# Estimator memory layout.
E_VLP, E_POS, E_NOISE_P, E_NOISE_V, E_RNG, E_INIT = 0, 3, 6, 9, 12, 13
EST_SIZE = 14
_PM_M = 2147483647.0  # Park-Miller modulus (2^31 - 1); 48271 * state stays exact in float64
_PM_A = 48271.0


def estimator_memory(seed: int = 0) -> np.ndarray:
    """Fresh estimator memory; the estimate starts at the truth on the first step."""
    e = np.zeros(EST_SIZE)
    e[E_RNG] = float(1 + seed % (int(_PM_M) - 1))
    return e


@kernel
def _uniform(e: np.ndarray) -> float:
    e[E_RNG] = (_PM_A * e[E_RNG]) % _PM_M
    return e[E_RNG] / _PM_M


@kernel
def _gauss(e: np.ndarray) -> float:
    """A standard normal sample (Box-Muller, one of the pair)."""
    u1 = max(_uniform(e), 1e-12)
    u2 = _uniform(e)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(2.0 * math.pi * u2)


@kernel
def estimate_step(x: np.ndarray, e: np.ndarray, mc: np.ndarray, dt: float) -> None:
    """Advance the estimate by dt alongside the truth `x` (after the physics step)."""
    if e[E_INIT] < 0.5:
        for i in range(3):
            e[E_POS + i] = x[POS + i]
            e[E_VLP + i] = x[VEL + i]
        e[E_INIT] = 1.0
    if mc[P.SWV_EST_EKF2] < 0.5:
        return
    alpha = dt / (EST_VBIAS_TAU + dt)
    for i in range(3):
        e[E_VLP + i] += alpha * (x[VEL + i] - e[E_VLP + i])
    for i in range(3):
        v_hat = x[VEL + i] - (EST_VBIAS_GAIN * e[E_VLP + i] if i < 2 else 0.0)
        e[E_POS + i] += (v_hat + EST_POS_GAIN * (x[POS + i] - e[E_POS + i])) * dt
    if x[GROUNDED] > 0.5:  # the recorded hover wander is the flying vehicle's: none landed
        for i in range(3):
            e[E_NOISE_P + i] = 0.0
            e[E_NOISE_V + i] = 0.0
        return
    ap, av = math.exp(-dt / NOISE_POS_TAU), math.exp(-dt / NOISE_VEL_TAU)
    for i in range(3):
        sp = NOISE_POS_STD[i] * math.sqrt(1.0 - ap * ap)
        sv = NOISE_VEL_STD[i] * math.sqrt(1.0 - av * av)
        e[E_NOISE_P + i] = ap * e[E_NOISE_P + i] + sp * _gauss(e)
        e[E_NOISE_V + i] = av * e[E_NOISE_V + i] + sv * _gauss(e)


@kernel
def flown_state(x: np.ndarray, e: np.ndarray, mc: np.ndarray, xe: np.ndarray) -> np.ndarray:
    """The state the position controller sees: the truth with the estimated position and
    velocity (no noise: that is for the published estimate), in the scratch array `xe`;
    the truth itself when the estimate is off."""
    if mc[P.SWV_EST_EKF2] < 0.5 or e[E_INIT] < 0.5:
        return x
    xe[:] = x
    for i in range(3):
        xe[POS + i] = e[E_POS + i]
        xe[VEL + i] = x[VEL + i] - (EST_VBIAS_GAIN * e[E_VLP + i] if i < 2 else 0.0)
    return xe


def published(
    x: np.ndarray, e: np.ndarray, enabled: bool
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(position, velocity) as LOCAL_POSITION_NED carries them: estimate plus noise."""
    if not enabled or e[E_INIT] < 0.5:
        return tuple(x[POS : POS + 3].tolist()), tuple(x[VEL : VEL + 3].tolist())
    vlp = e[E_VLP : E_VLP + 3]
    pos = e[E_POS : E_POS + 3] + e[E_NOISE_P : E_NOISE_P + 3]
    vel = x[VEL : VEL + 3] - EST_VBIAS_GAIN * np.array((vlp[0], vlp[1], 0.0))
    vel = vel + e[E_NOISE_V : E_NOISE_V + 3]
    return tuple(pos.tolist()), tuple(vel.tolist())
