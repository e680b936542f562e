"""The ``swerve`` console script: one subcommand per job.

Each package contributes its subcommands through ``add_parsers(subparsers)`` in its own
``cli`` module. Handlers import their heavy dependencies lazily, so ``swerve --help`` is fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from bridge.errors import SwerveError

# Modules that contribute subcommands, in the order `swerve --help` lists them.
_COMMAND_MODULES = (
    "scenarios.demo_cli",
    "sitl.cli",
    "autonomy.cli",
    "bridge.cli",
    "scenarios.batch_cli",
    "scenarios.metrics_cli",
    "scenarios.table_cli",
    "scenarios.analyze_cli",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="swerve",
        description="Fly obstacle-avoidance autonomy against a simulated PX4 autopilot "
        "and score how hard an environment is.",
    )
    parser.add_argument("--version", action="version", version=f"swerve {_version()}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in _COMMAND_MODULES:
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as exc:
            if exc.name != name:
                raise
            continue
        module.add_parsers(sub)
    for command in sub.choices.values():  # every command opens its Zenoh sessions from it
        command.add_argument(
            "--zenoh-config",
            metavar="FILE",
            help="Zenoh configuration file (Zenoh's JSON5: access control, user/password "
            "authentication, TLS) every Zenoh session starts from; passed on to the "
            "processes this command starts",
        )
    return parser


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("swerve")
    except PackageNotFoundError:
        return "0+unknown"


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        from bridge.zenoh import use_config_file

        use_config_file(getattr(args, "zenoh_config", None))
        result = args.func(args)
    except SwerveError as exc:
        print(f"swerve: {exc}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print("swerve: interrupted", file=sys.stderr)
        return 130
    return int(result or 0)


if __name__ == "__main__":
    sys.exit(main())
