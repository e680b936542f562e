"""`swerve demo`: a newcomer's first command (see `scenarios.demo`)."""

from __future__ import annotations

import argparse


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "demo",
        help="fly the built-in scenario: swerve sitl --lockstep + swerve fly, log and pictures",
        description="Start `swerve sitl --lockstep` and `swerve fly` as separate processes on "
        "the built-in scenario, fly it to the goal, write flight.mcap, flight.png and "
        "flight.gif, print the outcome, the map's survivability and how the same stack fares "
        "on a hard map, and stop everything.",
    )
    p.add_argument("--out", metavar="DIR", default="swerve-demo", help="output directory")
    which = p.add_mutually_exclusive_group()
    which.add_argument("--scenario", metavar="FILE", help="another scenario YAML instead")
    which.add_argument(
        "--hard", action="store_true", help="fly the hard map (scenarios/maps/hard.yaml) instead"
    )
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
    from bridge.mavlink import add_signing_argument

    add_signing_argument(p)
    p.set_defaults(func=run_demo_command)


def run_demo_command(args: argparse.Namespace) -> int:
    from pathlib import Path

    from bridge.mavlink import share_signing_key
    from bridge.scenario import load_scenario
    from scenarios.demo import DEMO_MAP, HARD_MAP, DemoConfig, fly_hard_maps, run_demo

    share_signing_key(args.signing_key)  # the sitl and fly it starts sign with it

    built_in = not (args.scenario or args.hard)
    scenario = load_scenario(args.scenario or (HARD_MAP if args.hard else DEMO_MAP))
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
    # the autonomy judges from what a real vehicle knows; the log's ground truth may disagree
    agree = "agrees" if result.fly_outcome == result.outcome else f"says {result.outcome}"
    print(f"demo: swerve fly reported {result.fly_outcome}; the ground truth {agree}")
    print(
        f"demo: outcome {result.outcome} in {result.flight_time:.1f} s, path "
        f"{result.path_length:.1f} m, min clearance {result.min_clearance:.2f} m, "
        f"{result.collisions} collision(s)"
    )
    if result.survivability is not None:
        print(f"demo: map survivability {result.survivability:.2f} s (higher is easier)")
    if built_in:
        hard = fly_hard_maps(args.planner, args.gaze)
        print(
            f"demo: on a hard map (survivability {hard.survivability:.2f} s) the same stack "
            f"reaches the goal in {hard.successes} of {hard.flights} flights (maps of its "
            f"setting, seeds {hard.seeds[0]}-{hard.seeds[1]}, flown in-process); "
            "`swerve demo --hard` flies it"
        )
    written = [str(result.png)]
    written += [str(p) for p in (result.animation, result.mcap) if p is not None]
    print(f"demo: wrote {', '.join(written)}")
    return 0  # the demo ran; a collision is an outcome to show, not an error
