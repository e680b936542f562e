"""`swerve analyze FLIGHT.mcap [--plot out.png] [--animate out.gif] [--json] [--recover]`."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    parser = subparsers.add_parser(
        "analyze",
        help="outcome and statistics of one logged flight",
        description="Recompute a flight's outcome, flight time, path length, clearance, time "
        "in each mode, setpoint rate and gaps, tracking error, planner cycle times and "
        "field-of-view coverage from its MCAP log alone.",
    )
    parser.add_argument("flight", type=Path, help="the flight log (.mcap)")
    parser.add_argument("--plot", type=Path, metavar="PNG", help="write a picture of the flight")
    parser.add_argument(
        "--animate",
        type=Path,
        metavar="GIF",
        help="play the flight back from the log: a GIF, or an MP4 (needs ffmpeg) for .mp4",
    )
    parser.add_argument("--json", action="store_true", help="print JSON instead of a table")
    parser.add_argument(
        "--recover",
        action="store_true",
        help="salvage a log cut short (SIGKILL, crash) into FLIGHT.recovered.mcap first",
    )
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import sys

    from scenarios.analyze import analyze, format_report
    from scenarios.flight_log import load_flight

    path: Path = args.flight
    if args.recover:
        from bridge.recover import recover

        target = path.with_name(path.stem + ".recovered.mcap")
        result = recover(path, target)
        state = "was complete" if result.complete else "was cut short or damaged"
        lost = ""
        if result.corrupt_chunks or result.lost_bytes or result.orphans:
            lost = (
                f" ({result.corrupt_chunks} corrupt chunks skipped, {result.lost_bytes} bytes"
                f" unreadable, {result.orphans} messages without their channel)"
            )
        print(
            f"analyze: {path} {state}; {result.messages} messages on {result.channels} "
            f"channels saved to {target}{lost}",
            file=sys.stderr,
        )
        path = target
    log = load_flight(path, scans=args.animate is not None)
    report = analyze(log)
    print(report.to_json() if args.json else format_report(report))
    if args.plot is not None:
        from scenarios.analyze_plot import plot_flight

        plot_flight(log, report, args.plot)
        if not args.json:
            print(f"{'plot':<16}  {args.plot}")
    if args.animate is not None:
        from scenarios.animate import animate_flight

        animate_flight(log, report, args.animate)
        if not args.json:
            print(f"{'animation':<16}  {args.animate}")
    return 0
