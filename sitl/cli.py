"""``swerve sitl``: the simulator and PX4-compatible autopilot as a process."""

from __future__ import annotations

import argparse
from typing import Any

from bridge.mavlink import add_signing_argument


def add_parsers(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "sitl",
        help="run the simulated world and a PX4-compatible MAVLink autopilot",
        description="Simulate one multirotor in a scenario's world behind a PX4-compatible "
        "MAVLink autopilot (API link 14580+I -> 14540+I, GCS link 18570+I -> 14550).",
    )
    p.add_argument("scenario", nargs="?", help="scenario YAML (default: the built-in map)")
    p.add_argument("--instance", "-i", type=int, default=0, help="instance I: ports +I, sysid 1+I")
    p.add_argument("--speed", type=float, default=1.0, help="simulation speed factor (real time 1)")
    p.add_argument("--lockstep", action="store_true", help="advance only on autonomy steps")
    p.add_argument(
        "--lockstep-timeout",
        type=float,
        default=2.0,
        help="wall seconds without a lockstep token before advancing at real time",
    )
    p.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    add_signing_argument(p)
    p.add_argument("--bind", default="127.0.0.1", help="address to bind (default loopback)")
    p.add_argument("--gcs-port", type=int, default=14550, help="GCS link target port")
    p.add_argument("--home", default=None, help="home position LAT,LON,ALT (deg, deg, m AMSL)")
    p.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="set an autopilot parameter at boot (repeatable)",
    )
    # Perception and truth on Zenoh (sitl/perception_pub.py), and --follow (sitl/follow.py).
    p.add_argument("--zenoh", metavar="ENDPOINT", help="Zenoh endpoint (tcp/127.0.0.1:7447+I)")
    p.add_argument("--router", metavar="ENDPOINT", help="publish through a zenohd router instead")
    p.add_argument("--follow", metavar="URL", help="no own physics: sense around this autopilot")
    from bridge.ros2.topics import add_ros2_arguments

    add_ros2_arguments(p)
    p.add_argument(
        "--no-fmu",
        action="store_true",
        help="do not serve PX4's /fmu topics on Zenoh (when `swerve bridge` serves them)",
    )
    from bridge.recorder import add_recording_arguments

    add_recording_arguments(p)
    p.set_defaults(func=run_sitl)


def _parse_params(items: list[str]) -> dict[str, float]:
    from bridge.errors import SwerveError

    out: dict[str, float] = {}
    for item in items:
        name, sep, value = item.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise SwerveError(f"--param: expected NAME=NUMBER, got {item!r}") from None
        if not sep or not name.strip():
            raise SwerveError(f"--param: expected NAME=NUMBER, got {item!r}")
    return out


def run_sitl(args: argparse.Namespace) -> int:
    """Check the arguments, heartbeat (sitl.boot), then load the flight kernels and fly."""
    import sys

    from bridge.errors import SwerveError
    from bridge.scenario import scenario_from_arg

    if not args.speed > 0 or args.speed > 1000:
        raise SwerveError(f"--speed: expected a factor in (0, 1000], got {args.speed}")
    if not args.lockstep_timeout > 0:
        raise SwerveError(f"--lockstep-timeout: expected > 0, got {args.lockstep_timeout}")
    if not 0 < args.gcs_port < 65536:
        raise SwerveError(f"--gcs-port: expected 1..65535, got {args.gcs_port}")
    # The scenario is checked before the simulator's heavy imports, so a bad file fails fast.
    scenario, which = scenario_from_arg(args.scenario, args.seed)
    params = _parse_params(args.param)
    from sitl.autopilot.param_ranges import RANGES, in_range

    for name, value in params.items():
        if name in RANGES and not in_range(name, value):
            lo, hi = RANGES[name]
            raise SwerveError(f"--param: {name}: expected {lo:g}..{hi:g}, got {value:g}")
    beacon = None
    if not args.follow:  # heartbeat from here on, before the heavy imports
        from bridge.mavlink import signing_secret_or_none
        from sitl.boot import BootBeacon
        from sitl.endpoint import instance_links

        key = signing_secret_or_none(args.signing_key)
        links = instance_links(args.instance, args.bind, args.gcs_port)
        beacon = BootBeacon(links, 1 + args.instance, key)
    try:
        from bridge.ros2.topics import Graph

        graph = Graph.for_instance(args.instance, args.domain, args.namespace)
        if args.follow:
            from sitl.follow import run_follow

            print(f"sitl: scenario {which}", file=sys.stderr, flush=True)
            return run_follow(scenario, args.follow, args.instance, args.zenoh, args.router)
        return _run(args, beacon, scenario, which, params, graph)
    finally:
        if beacon is not None:
            beacon.close()


def _run(
    args: argparse.Namespace, beacon: Any, scenario: Any, which: str, params: dict, graph: Any
) -> int:
    import signal
    import sys

    from bridge.errors import SwerveError
    from sitl.autopilot.geo import Home, parse_home
    from sitl.node import NodeConfig, SitlNode

    config = NodeConfig(
        instance=args.instance,
        speed=args.speed,
        lockstep=args.lockstep,
        lockstep_timeout=args.lockstep_timeout,
        bind=args.bind,
        gcs_port=args.gcs_port,
        signing_key=beacon.signing_key,
        home=parse_home(args.home) if args.home else Home(),
    )
    node = SitlNode(scenario, config, beacon.sockets)
    perception = recorder = fmu = None
    try:
        from sitl.perception_pub import PerceptionService
        from sitl.ros2_interface import Ros2Interface

        perception = PerceptionService(node, args.instance, args.zenoh, args.router, graph)
        if not args.no_fmu:
            fmu = Ros2Interface(node, perception.session, graph)
        recorder = _start_recorder(args, node, scenario, perception.session, graph)
        store = node.autopilot.params
        for name, value in params.items():
            if name not in store:
                raise SwerveError(f"--param: {name}: unknown parameter, got {value:g}")
            if not store.set(name, value):  # its dataclass bounds (ranges were checked first)
                raise SwerveError(f"--param: {name}: out of bounds, got {value:g}")
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, lambda *_: node.stop())
        print(node.banner() + (f" | {fmu.banner()}" if fmu else ""), flush=True)
        print(f"sitl: scenario {which}", file=sys.stderr, flush=True)
        beacon.stop()  # the node heartbeats from here on
        node.run()
        print(node.summary(), file=sys.stderr, flush=True)
    finally:
        if recorder is not None:
            recorder.close()
        if fmu is not None:
            fmu.close()
        if perception is not None:
            perception.close()
        node.close()
    return 0


def _start_recorder(args: argparse.Namespace, node, scenario, session, graph):
    """`--record` / `--foxglove`: the SITL's own MAVLink traffic plus every Zenoh key."""
    from bridge.mavlink import split_frames
    from bridge.recorder import RecordingInfo, recorder_from_args
    from bridge.scenario import scenario_to_dict
    from bridge.zenoh import vehicle_name

    vehicle = vehicle_name(args.instance)
    recorder = recorder_from_args(args, RecordingInfo(vehicle=vehicle, seed=scenario.seed))
    if recorder is None:
        return None
    recorder.record_scenario(scenario_to_dict(scenario))
    recorder.attach_zenoh(session, vehicle, graph)
    api = node.links[0]

    def tap(datagram: bytes, _outgoing: bool) -> None:
        stamp = node.sim.time_us * 1000
        for frame in split_frames(datagram):
            recorder.record_mavlink(frame, stamp)

    api.tap = tap
    return recorder
