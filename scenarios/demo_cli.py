"""`swerve demo`: a newcomer's first command (see `scenarios.demo`)."""

from __future__ import annotations

import argparse


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "demo",
        help="fly the built-in scenario: swerve sitl --lockstep + swerve fly, log and picture",
        description="Start `swerve sitl --lockstep` and `swerve fly` as separate processes on "
        "the built-in scenario, fly it to the goal, write flight.mcap and flight.png, print "
        "the outcome and the map's survivability, and stop everything.",
    )
    p.add_argument("--out", metavar="DIR", default="swerve-demo", help="output directory")
    p.add_argument("--scenario", metavar="FILE", help="another scenario YAML instead")
    p.add_argument("--instance", type=int, default=0, help="SITL instance (ports +I)")
    p.add_argument("--zenoh", metavar="ENDPOINT", help="Zenoh hub endpoint of the SITL")
    p.add_argument("--gcs-port", type=int, default=14550, help="the SITL's GCS link target port")
    p.add_argument("--planner", help="trajectory planner (scenario's default)")
    p.add_argument("--gaze", help="gaze planner (scenario's default)")
    p.add_argument("--no-record", dest="record", action="store_false", help="skip flight.mcap")
    p.add_argument("--timeout", type=float, default=300.0, help="wall-clock limit, s")
    p.add_argument(
        "--foxglove",
        metavar="PORT",
        type=int,
        nargs="?",
        const=8765,
        help="serve the flight live to Foxglove on ws://127.0.0.1:PORT (default 8765)",
    )
    p.set_defaults(func=run_demo_command)


def run_demo_command(args: argparse.Namespace) -> int:
    from pathlib import Path

    from bridge.scenario import default_scenario, load_scenario
    from scenarios.demo import DemoConfig, run_demo

    scenario = load_scenario(args.scenario) if args.scenario else default_scenario()
    result = run_demo(
        DemoConfig(
            out=Path(args.out),
            scenario=scenario,
            instance=args.instance,
            zenoh=args.zenoh,
            gcs_port=args.gcs_port,
            planner=args.planner,
            gaze=args.gaze,
            record=args.record,
            wall_timeout=args.timeout,
            foxglove=args.foxglove,
        )
    )
    if result.fly_outcome != result.outcome:  # the autonomy cannot see the truth
        print(f"demo: swerve fly reported {result.fly_outcome}; the ground truth: {result.outcome}")
    print(
        f"demo: outcome {result.outcome} in {result.flight_time:.1f} s, path "
        f"{result.path_length:.1f} m, min clearance {result.min_clearance:.2f} m, "
        f"{result.collisions} collision(s)"
    )
    if result.survivability is not None:
        print(f"demo: map survivability {result.survivability:.2f} s (higher is easier)")
    written = [str(result.png)] + ([str(result.mcap)] if result.mcap else [])
    print(f"demo: wrote {', '.join(written)}")
    return 0  # the demo ran; a collision is an outcome to show, not an error
