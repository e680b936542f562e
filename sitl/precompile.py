"""Fill numba's on-disk cache with every flight and autonomy kernel, ahead of the first run.

`make` runs it once after installing (`python -m sitl.precompile`), so the first `swerve
sitl`, `swerve fly` or `swerve demo` of a fresh clone loads machine code instead of compiling
it for tens of seconds. Honours NUMBA_CACHE_DIR like every numba cache.
"""

from __future__ import annotations

import sys
import time


def precompile() -> float:
    """Compile (or load) every cached kernel; the seconds it took."""
    start = time.perf_counter()
    import dataclasses

    from autonomy.profile import NAMES
    from autonomy.stack import AvoidanceStack, stack_config
    from bridge.scenario import default_scenario
    from sitl.simulation import Simulation

    default = default_scenario()
    for profile in NAMES:  # each profile has kernels of its own (sampled rays, its planner)
        autonomy = dataclasses.replace(default.autonomy, profile=profile)
        scenario = dataclasses.replace(default, autonomy=autonomy)
        Simulation(scenario).warm_up()
        AvoidanceStack(stack_config(scenario, None, None)).warm_up()
    return time.perf_counter() - start


def main() -> int:
    seconds = precompile()
    print(f"swerve: flight and autonomy kernels compiled and cached ({seconds:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
