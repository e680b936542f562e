"""PX4 SIH parity: swerve's answer to PX4's recorded step tests, figure by figure, beside PX4's
three runs (the baseline), their band (spread + 15 %) and the ratio to PX4's mean.

Run: ``.venv/bin/python -m benchmarks parity``. Flies in process as `swerve sitl` does (on
EKF2's estimate, SWV_EST_EKF2 = 1); prints the Markdown table of the README's "PX4 SIH
parity" section and the takeoff/landing figures.
"""

from __future__ import annotations

import math
import sys

import numpy as np

from sitl import parity


def _takeoff_and_landing() -> list[str]:
    sys.path.insert(0, "tests/sitl/autopilot")
    from ap_harness import Harness  # the in-process autopilot of the unit tests
    from pymavlink.dialects.v20 import common as mavlink

    from sitl.autopilot.commander import BOOT_TIME

    h = Harness()
    h.run(BOOT_TIME + 0.1)
    h.command(mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 1)
    h.command(mavlink.MAV_CMD_NAV_TAKEOFF)
    start, first, t90, top = h.now, math.nan, math.nan, 0.0
    while h.now - start < 12.0:
        h.run(0.02)
        alt = -h.state.position[2]
        first = h.now - start if math.isnan(first) and alt > 0.02 else first
        t90 = h.now - start if math.isnan(t90) and alt >= 0.9 * 2.5 else t90
        top = max(top, -h.state.velocity[2])
    h.command(mavlink.MAV_CMD_NAV_LAND)
    high, low = [], []
    while not h.ap.commander.landed and h.now - start < 40.0:
        h.run(0.1)
        alt, vz = -h.state.position[2], h.state.velocity[2]
        (high if 1.2 < alt < 2.3 else low if 0.1 < alt < 0.9 else []).append(vz)
    return [
        f"| takeoff (MIS_TAKEOFF_ALT 2.5) | first motion after the ACK | 4.2 s | {first:.2f} s |",
        f"| | 90 % of the climb | 7.6 s | {t90:.2f} s |",
        f"| | first motion to 90 % | 3.4 s | {t90 - first:.2f} s |",
        f"| | top climb rate | 0.97 m/s | {top:.2f} m/s |",
        f"| landing | descent above 1 m | 0.6 m/s | {np.mean(high):.2f} m/s |",
        f"| | descent in the last metre | 0.37 m/s | {np.mean(low):.2f} m/s |",
    ]


def main() -> None:
    swerve: dict[str, parity.Figures] = {}
    for name, test in parity.TESTS.items():
        swerve.update(parity.swerve_figures(name, *parity.fly_in_process(test)))
    rows = parity.compare(swerve, parity.px4_figures())
    print(parity.table(rows))
    inside = sum(r.ok for r in rows)
    ratios = [r.swerve / np.mean(r.px4) for r in rows if abs(np.mean(r.px4)) > 1e-6]
    print(
        f"\n{inside} of {len(rows)} figures inside PX4's band; swerve / PX4 mean: "
        f"median x{np.median(ratios):.2f}, range x{min(ratios):.2f} .. x{max(ratios):.2f}\n"
    )
    print("| manoeuvre | figure | PX4 SIH | swerve |\n|---|---|---|---|")
    print("\n".join(_takeoff_and_landing()))


if __name__ == "__main__":
    main()
