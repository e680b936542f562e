"""`swerve fly`: the autonomy process, flying a PX4-style autopilot through its link."""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

from bridge.errors import SwerveError

TERM_GRACE_S = 5.0  # `fly --serve`: seconds from SIGTERM to a forced exit

PLANNERS = ("global_primitives", "local_primitives", "mpc")
GAZES = ("lookahead", "lookgoal", "rotating", "finean", "owl", "fullrange")


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "fly",
        help="fly the avoidance stack on a PX4-style autopilot (MAVLink or Zenoh)",
        description="Connect to a PX4-style autopilot, take off (or take over in the air), "
        "fly the avoidance stack to the goal in OFFBOARD, then Hold and land or hover. "
        "Perception comes from Zenoh (`swerve/<v>/perception/...`).",
    )
    p.add_argument(
        "--connect",
        metavar="URL",
        help="MAVSDK-style connection string (udpin://0.0.0.0:14540, udpout://, tcpout://, "
        "serial:///dev/ttyACM0:921600) or `zenoh` for PX4's ROS 2 topics (/fmu/in, /fmu/out "
        "in rmw_zenoh form) of `swerve sitl`, `swerve bridge` or a PX4; default "
        "udpin://0.0.0.0:14540+INSTANCE",
    )
    p.add_argument("--instance", type=int, default=0, help="vehicle instance I (ports +I, v<I>)")
    p.add_argument("--scenario", metavar="FILE", help="scenario YAML (map, goal, limits)")
    p.add_argument("--planner", choices=PLANNERS, help="trajectory planner (scenario's default)")
    p.add_argument("--gaze", choices=GAZES, help="gaze planner (scenario's default)")
    p.add_argument(
        "--profile",
        choices=("swerve", "reference"),
        help="planner rules: swerve's or the paper's reference code's (scenario's default)",
    )
    p.add_argument("--goal", metavar="N,E", help="goal in local NED metres (scenario's goal)")
    p.add_argument("--altitude", type=float, help="flight altitude, m (scenario's)")
    p.add_argument("--max-speed", type=float, help="horizontal speed limit, m/s")
    p.add_argument(
        "--zenoh",
        metavar="ENDPOINT",
        help="Zenoh endpoint of the vehicle's hub (tcp/127.0.0.1:7447+INSTANCE)",
    )
    p.add_argument("--router", metavar="ENDPOINT", help="use a zenohd router instead")
    from bridge.ros2.topics import add_ros2_arguments

    add_ros2_arguments(p)
    p.add_argument(
        "--fence", metavar="N0,E0,N1,E1", help="geofence box in local NED (default: the map)"
    )
    from bridge.recorder import add_recording_arguments

    add_recording_arguments(p)
    end = p.add_mutually_exclusive_group()
    end.add_argument(
        "--land", dest="land", action="store_true", default=True, help="land (default)"
    )
    end.add_argument("--hover", dest="land", action="store_false", help="hover in Hold at the end")
    p.add_argument("--timeout", type=float, default=10.0, help="connect/health timeout, s")
    from bridge.mavlink import add_signing_argument

    add_signing_argument(p)
    p.add_argument(
        "--serve",
        action="store_true",
        help="stay up and serve the ROS 2 service /swerve/autonomy/mission (batch runner)",
    )
    p.add_argument(
        "--log-dir",
        metavar="DIR",
        type=Path,
        help="--serve: where missions' logs go; a mission names its log relative to DIR and "
        "never overwrites one (without it, missions that ask to record are refused)",
    )
    p.set_defaults(func=run_fly)


def parse_goal(text: str) -> tuple[float, float]:
    try:
        n, e = (float(v) for v in text.split(","))
    except ValueError:
        raise SwerveError(f"--goal: expected N,E in metres, got {text!r}") from None
    return n, e


def run_fly(args: argparse.Namespace) -> int:
    import contextlib
    import os
    import signal
    import threading

    from autonomy.mission import FlyOptions, Mission, fly_once, serve, summary
    from bridge.mavlink import signing_secret_or_none
    from bridge.scenario import default_scenario, load_scenario
    from bridge.zenoh import SessionConfig, open_session, vehicle_name

    scenario = load_scenario(args.scenario) if args.scenario else default_scenario()
    if args.profile is not None:
        autonomy = dataclasses.replace(scenario.autonomy, profile=args.profile)
        scenario = dataclasses.replace(scenario, autonomy=autonomy)
    args.connect = args.connect or f"udpin://0.0.0.0:{14540 + args.instance}"
    options = FlyOptions(
        connect=args.connect,
        vehicle=vehicle_name(args.instance),
        land=args.land,
        connect_timeout=args.timeout,
        fence=args.fence,
        altitude=args.altitude,
        max_speed=args.max_speed,
        log_dir=args.log_dir,
        log=lambda m: print(m, flush=True),
        signing_key=signing_secret_or_none(args.signing_key),
        ros_domain=args.domain,
        ros_namespace=args.namespace,
    )
    if args.connect == "zenoh":  # a bad domain or namespace: one line, before any session
        from autonomy.link.zenoh import graph_of

        graph_of(options.vehicle, args.domain, args.namespace)
    hub = SessionConfig.spoke(args.instance, router=args.router, connect=args.zenoh)
    with contextlib.ExitStack() as stack:
        session = open_session(hub)
        stack.callback(session.close)
        if args.serve:
            stop = threading.Event()

            def on_term(_signum: int, _frame: object) -> None:
                # End the flight in the air the way Ctrl-C does (hand back to Hold), then exit;
                # a process that cannot wind down in time must not linger and keep answering
                # missions on the vehicle's keys.
                stop.set()
                deadline = threading.Timer(TERM_GRACE_S, os._exit, args=(143,))
                deadline.daemon = True
                deadline.start()
                signal.raise_signal(signal.SIGINT)

            signal.signal(signal.SIGTERM, on_term)
            with contextlib.suppress(KeyboardInterrupt):
                serve(options, session, stop)
            return 0
        mission = Mission(
            scenario=scenario,
            planner=args.planner or scenario.autonomy.planner,
            gaze=args.gaze or scenario.autonomy.gaze,
            goal=parse_goal(args.goal) if args.goal else None,
            record=str(args.record) if args.record else None,
            foxglove=args.foxglove,
        )
        result = fly_once(mission, options, session)
    reason = f" ({result.reason})" if result.reason else ""
    print(
        "fly: " + " ".join(f"{k}={val}" for k, val in summary(result).items()) + reason,
        flush=True,
    )
    if result.outcome == "interrupted":
        return 130
    return 0 if result.outcome == "success" else 3
