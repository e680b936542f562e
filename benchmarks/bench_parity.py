"""PX4 SIH parity: swerve's answer to PX4's recorded step tests, figure by figure, beside PX4's
three runs (the baseline), their band (spread + 15 %) and the ratio to PX4's mean.

Run: ``.venv/bin/python -m benchmarks parity``. Flies in process as `swerve sitl` does (on
EKF2's estimate, SWV_EST_EKF2 = 1); prints the Markdown table of the README's "PX4 SIH
parity" section and its takeoff/landing table (sitl.parity_takeoff).
"""

from __future__ import annotations

import numpy as np

from sitl import parity, parity_takeoff


def _summary(rows: list[parity.Row], what: str) -> str:
    inside = sum(r.ok for r in rows)
    ratios = [r.swerve / np.mean(r.px4) for r in rows if abs(np.mean(r.px4)) > 1e-6]
    return (
        f"\n{inside} of {len(rows)} {what} inside PX4's band; swerve / PX4 mean: "
        f"median x{np.median(ratios):.2f}, range x{min(ratios):.2f} .. x{max(ratios):.2f}\n"
    )


def main() -> None:
    swerve: dict[str, parity.Figures] = {}
    for name, test in parity.TESTS.items():
        swerve.update(parity.swerve_figures(name, *parity.fly_in_process(test)))
    rows = parity.compare(swerve, parity.px4_figures())
    print(parity.table(rows))
    print(_summary(rows, "figures"))
    takeoff = parity_takeoff.rows(parity_takeoff.fly())
    print(parity.table(takeoff, "PX4 SIH (1 run)"))
    print(_summary(takeoff, "takeoff and landing figures"))


if __name__ == "__main__":
    main()
