"""numba settings for the flight kernel, and the digest that keys its on-disk cache.

numba's cache checks only the source file of the cached function, not the jitted functions
it calls from other modules, so a changed helper would silently run stale machine code. So
the helpers are compiled uncached (`kernel`), and only the entry points are cached, built in
`cached_entry` with the digest of every kernel source in their closure, which numba puts in
the cache key. No fastmath anywhere: results stay bit-identical.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable
from functools import cache
from pathlib import Path
from typing import Any

import numba

KERNEL_SOURCES = (
    "_ctrl_layout.py",
    "_quat.py",
    "params.py",
    "physics.py",
    "_smoothing.py",
    "_poscontrol.py",
    "_attcontrol.py",
    "estimator.py",
    "control.py",
    "vehicle.py",
)

kernel = numba.njit(cache=False)


@cache
def kernel_digest() -> str:
    """sha256 over the kernel's source files."""
    here = Path(__file__).parent
    h = hashlib.sha256()
    for name in KERNEL_SOURCES:
        h.update((here / name).read_bytes())
    return h.hexdigest()


def cached_entry(factory: Callable[[str], Callable[..., Any]]) -> Any:
    """The cached jitted function `factory(digest)` returns (it must use the digest)."""
    return numba.njit(cache=True)(factory(kernel_digest()))
