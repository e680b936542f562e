"""`swerve fly`: the autonomy process, flying a PX4-style autopilot through its link."""

from __future__ import annotations

import argparse

from bridge.errors import SwerveError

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
        "serial:///dev/ttyACM0:921600) or `zenoh` for the fmu/in, fmu/out keys of "
        "`swerve bridge`; default udpin://0.0.0.0:14540+INSTANCE",
    )
    p.add_argument("--instance", type=int, default=0, help="vehicle instance I (ports +I, v<I>)")
    p.add_argument("--scenario", metavar="FILE", help="scenario YAML (map, goal, limits)")
    p.add_argument("--planner", choices=PLANNERS, help="trajectory planner (scenario's default)")
    p.add_argument("--gaze", choices=GAZES, help="gaze planner (scenario's default)")
    p.add_argument("--goal", metavar="N,E", help="goal in local NED metres (scenario's goal)")
    p.add_argument("--altitude", type=float, help="flight altitude, m (scenario's)")
    p.add_argument("--max-speed", type=float, help="horizontal speed limit, m/s")
    p.add_argument(
        "--zenoh",
        metavar="ENDPOINT",
        help="Zenoh endpoint of the vehicle's hub (tcp/127.0.0.1:7447+INSTANCE)",
    )
    p.add_argument("--router", metavar="ENDPOINT", help="use a zenohd router instead")
    p.add_argument(
        "--fence", metavar="N0,E0,N1,E1", help="geofence box in local NED (default: the map)"
    )
    p.add_argument("--record", metavar="FILE.mcap", help="record the flight to MCAP")
    end = p.add_mutually_exclusive_group()
    end.add_argument(
        "--land", dest="land", action="store_true", default=True, help="land (default)"
    )
    end.add_argument("--hover", dest="land", action="store_false", help="hover in Hold at the end")
    p.add_argument("--timeout", type=float, default=10.0, help="connect/health timeout, s")
    p.set_defaults(func=run_fly)


def parse_goal(text: str) -> tuple[float, float]:
    try:
        n, e = (float(v) for v in text.split(","))
    except ValueError:
        raise SwerveError(f"--goal: expected N,E in metres, got {text!r}") from None
    return n, e


def run_fly(args: argparse.Namespace) -> int:
    import contextlib

    from autonomy.link.base import Limits
    from autonomy.link.guard import Fence
    from autonomy.link.perception import PerceptionFeed
    from autonomy.node import FlightNode, NodeConfig, StackBrain
    from bridge.zenoh import SessionConfig, open_session, vehicle_name
    from sitl.scenario import default_scenario, load_scenario

    scenario = load_scenario(args.scenario) if args.scenario else default_scenario()
    v = scenario.vehicle
    start = v.start
    goal = parse_goal(args.goal) if args.goal else (v.goal[0] - start[0], v.goal[1] - start[1])
    vehicle = vehicle_name(args.instance)
    fence = (
        Fence.parse(args.fence)
        if args.fence
        else Fence.from_map(scenario.map.size, start, v.radius)
    )
    args.connect = args.connect or f"udpin://0.0.0.0:{14540 + args.instance}"
    config = NodeConfig(
        goal=goal,
        altitude=args.altitude or v.altitude,
        start=start,
        goal_tolerance=scenario.run.goal_tolerance,
        flight_timeout=scenario.run.timeout,
        period=scenario.run.dt,
        land=args.land,
        fence=fence,
        requested=Limits(
            max_speed=args.max_speed or v.max_speed,
            max_accel=v.max_accel,
            max_yaw_rate=v.max_yaw_rate,
        ),
        connect_timeout=args.timeout,
        health_timeout=args.timeout,
    )
    hub = SessionConfig.spoke(args.instance, router=args.router, connect=args.zenoh)
    with contextlib.ExitStack() as stack:
        session = open_session(hub)
        stack.callback(session.close)
        link = _make_link(args.connect, session, vehicle)
        stack.callback(link.close)
        print(f"fly: listening on {args.connect}, waiting for the autopilot", flush=True)
        feed = PerceptionFeed()
        handles = feed.subscribe(session, vehicle)
        stack.callback(lambda: [h.close() for h in handles])
        planner = args.planner or scenario.autonomy.planner
        gaze = args.gaze or scenario.autonomy.gaze
        brain = StackBrain(scenario, planner, gaze, goal, session=session, vehicle=vehicle)
        recorder = None
        if args.record:
            recorder = _start_recorder(args.record, scenario, session, vehicle, planner, gaze, link)
            stack.callback(recorder.close)
        node = FlightNode(link, brain, config, feed=feed, log=lambda m: print(m, flush=True))
        result = node.run()
        summary = {
            "outcome": result.outcome,
            "time_s": round(result.flight_time, 3),
            "path_m": round(result.path_length, 3),
            "ticks": result.ticks,
            "setpoints": result.setpoints,
        }
        if recorder is not None:
            recorder.record_result(summary | {"reason": result.reason})
        reason = f" ({result.reason})" if result.reason else ""
        print(
            "fly: " + " ".join(f"{k}={val}" for k, val in summary.items()) + reason,
            flush=True,
        )
    if result.outcome == "interrupted":
        return 130
    return 0 if result.outcome == "success" else 3


def _make_link(url: str, session, vehicle: str):
    if url == "zenoh":
        from autonomy.link.zenoh import ZenohLink

        return ZenohLink(session, vehicle)
    from autonomy.link.mavlink import MavlinkLink

    return MavlinkLink(url, on_status_text=lambda text: print(f"fly: autopilot: {text}"))


def _start_recorder(path, scenario, session, vehicle, planner, gaze, link):
    from bridge.recorder import Recorder, RecordingInfo
    from sitl.scenario import scenario_to_dict

    recorder = Recorder.to_file(
        path, RecordingInfo(vehicle=vehicle, seed=scenario.seed, planner=planner, gaze=gaze)
    )
    recorder.record_scenario(scenario_to_dict(scenario))
    recorder.attach_zenoh(session, vehicle)

    def on_mavlink(raw: bytes, _outgoing: bool) -> None:
        state = link.state()
        recorder.record_mavlink(raw, round(state.time * 1e9) if state else 0)

    link.set_message_hook(on_mavlink)
    return recorder
