"""`swerve bridge`: MAVLink <-> Zenoh for any PX4-style autopilot."""

from __future__ import annotations

import argparse


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "bridge",
        help="MAVLink <-> Zenoh: any MAVLink PX4 as PX4's ROS 2 interface (rmw_zenoh form)",
        description="Serve PX4's ROS 2 topics for every MAVLink PX4 heard: /fmu/out/"
        "{vehicle_odometry, vehicle_status_v1, vehicle_local_position_v1, vehicle_attitude, "
        "vehicle_land_detected, vehicle_command_ack, timesync_status} and /fmu/in/"
        "{offboard_control_mode, trajectory_setpoint, vehicle_command}, as rmw_zenoh puts "
        "them on Zenoh. Sysid S is PX4 instance S-1: namespace /px4_<S-1> (none for sysid 1).",
    )
    p.add_argument(
        "--connect",
        metavar="URL",
        action="append",
        help="MAVSDK-style connection string; repeat for several links "
        "(default udpin://0.0.0.0:14540+INSTANCE)",
    )
    p.add_argument("--instance", type=int, default=0, help="instance I for the default ports")
    p.add_argument(
        "--zenoh",
        metavar="ENDPOINT",
        help="join the Zenoh hub at ENDPOINT (e.g. a running `swerve sitl`) instead of being it",
    )
    p.add_argument(
        "--listen", metavar="ENDPOINT", help="hub endpoint to listen on (tcp/127.0.0.1:7447+I)"
    )
    p.add_argument("--router", metavar="ENDPOINT", help="use a zenohd router instead")
    p.add_argument("--domain", type=int, default=0, help="ROS 2 domain id (default 0)")
    from bridge.mavlink import add_signing_argument

    add_signing_argument(p)
    p.set_defaults(func=run_bridge_command)


def run_bridge_command(args: argparse.Namespace) -> int:
    import signal
    import threading

    from bridge.errors import SwerveError
    from bridge.mavlink import signing_secret_or_none
    from bridge.mavlink_zenoh import run_bridge
    from bridge.ros2.topics import check_domain
    from bridge.zenoh import SessionConfig, default_endpoint, open_session

    check_domain(args.domain)
    urls = args.connect or [f"udpin://0.0.0.0:{14540 + args.instance}"]
    signing_key = signing_secret_or_none(args.signing_key)
    if args.zenoh:
        config = SessionConfig(connect=(args.zenoh,), router=args.router)
        session = open_session(config)
    else:
        listen = args.listen or default_endpoint(args.instance)
        config = SessionConfig(listen=(listen,), router=args.router)
        try:
            session = open_session(config)
        except SwerveError:  # the hub is taken, e.g. by `swerve sitl`: join it instead
            config = SessionConfig(connect=(listen,), router=args.router, connect_timeout=3.0)
            session = open_session(config)
    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda *_: stop.set())
    if args.router:
        where = f"router {args.router}"
    elif config.connect:  # it listens too, on a port of the system's choosing: not news
        where = f"joined {', '.join(config.connect)}"
    else:
        where = f"listening on {', '.join(config.listen)}"
    try:
        stats = run_bridge(
            urls,
            session,
            stop,
            domain=args.domain,
            on_vehicle=lambda v: print(f"bridge: vehicle {v} (domain {args.domain})", flush=True),
            on_ready=lambda: print(
                f"bridge: MAVLink {', '.join(urls)} <-> Zenoh {where}", flush=True
            ),
            signing_key=signing_key,
        )
    finally:
        session.close()
    print(
        f"bridge: stopped; {stats.telemetry} telemetry out, {stats.setpoints} setpoints and "
        f"{stats.commands} commands in",
        flush=True,
    )
    return 0
