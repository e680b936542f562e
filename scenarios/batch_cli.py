"""`swerve run DATASET.yaml --out DIR`: a batch of real flights."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "run",
        help="fly every trial of a dataset (sitl --lockstep + fly pairs), results to DIR",
        description="Fly every trial of a dataset through the real MAVLink/Zenoh pipeline: "
        "each worker keeps one `swerve sitl --lockstep` + autonomy pair and resets it per "
        "trial. Results go to DIR/flights.sqlite (the record, one transaction per flight), "
        "DIR/flights.csv and DIR/logs/*.mcap.",
    )
    p.add_argument("dataset", metavar="DATASET.yaml", type=Path)
    p.add_argument("--out", metavar="DIR", type=Path, required=True, help="output directory")
    p.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="local sitl+fly pairs (default: the number of cores)",
    )
    p.add_argument(
        "--ray",
        metavar="ADDRESS",
        help="run on a Ray cluster instead (`auto`, `ray://host:10001`, or `local`)",
    )
    p.add_argument(
        "--resume", action="store_true", help="finish a stopped batch: fly only missing trials"
    )
    p.add_argument(
        "--first-instance",
        type=int,
        default=100,
        help="SITL instance of the first worker; worker k uses instance +k (ports, namespace)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    from bridge.mavlink import add_signing_argument

    add_signing_argument(p)
    p.set_defaults(func=run)


def _interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    import signal

    from bridge.mavlink import share_signing_key
    from scenarios.runner.batch import BatchOptions, run_batch

    share_signing_key(args.signing_key)  # every worker's sitl and fly sign with it

    # A terminated batch stops like an interrupted one: finished flights stay, CSV is written.
    signal.signal(signal.SIGTERM, _interrupt)

    summary = run_batch(
        BatchOptions(
            dataset=args.dataset,
            out=args.out,
            workers=args.workers,
            ray_address=args.ray,
            resume=args.resume,
            first_instance=args.first_instance,
            progress=not args.quiet,
        )
    )
    counts = ", ".join(f"{k} {v}" for k, v in sorted(summary.outcomes.items())) or "nothing new"
    state = "interrupted" if summary.interrupted else "done"
    print(f"run: {state}: flew {summary.flown} this time ({counts}); results in {summary.csv}")
    if summary.interrupted:
        return 130
    if summary.errors:
        print(error_line(summary, args.out), file=sys.stderr)
        return 1
    return 0


def error_line(summary, out: Path) -> str:
    """One line: how many flights errored, the commonest reason, where the others are."""
    line = f"swerve: run: {summary.errors} of {summary.flown} flights errored"
    if summary.reasons:
        reason, count = summary.reasons[0]
        line += f"; {count} tries failed with: {reason}"
        if len(summary.reasons) > 1:
            line += f" (and {len(summary.reasons) - 1} other reasons)"
    return line + f"; every reason in {out / 'errors.log'}"
