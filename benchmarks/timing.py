"""Small timing helpers shared by the benchmarks."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np


def time_calls(fn: Callable[[], object], repeats: int, warmup: int = 10) -> np.ndarray:
    """Wall time of each call, in seconds."""
    for _ in range(warmup):
        fn()
    out = np.empty(repeats)
    for i in range(repeats):
        t0 = time.perf_counter()
        fn()
        out[i] = time.perf_counter() - t0
    return out


def spin(seconds: float) -> None:
    """Stay busy (not asleep) for `seconds`: stands in for a planner's or a SITL's work."""
    end = time.perf_counter() + seconds
    while time.perf_counter() < end:
        pass


def summary_us(samples: np.ndarray) -> str:
    us = samples * 1e6
    return f"median {np.median(us):8.1f} us   p95 {np.percentile(us, 95):8.1f} us"


def summary_ms(samples: np.ndarray) -> str:
    ms = samples * 1e3
    return f"median {np.median(ms):7.3f} ms   p95 {np.percentile(ms, 95):7.3f} ms"
