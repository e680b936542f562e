"""`swerve table DIR`: the paper's planner table for a finished batch."""

from __future__ import annotations

import argparse
from pathlib import Path

from bridge.errors import SwerveError


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    table = subparsers.add_parser(
        "table",
        help="the paper's success table for a finished batch",
        description="Success, dynamic collision and deadlock shares per planner combination, "
        "by obstacle speed and count, each with its 95 %% (Wilson) interval, beside the "
        "values the paper published (DIR/flights.csv, DIR/dataset.yaml).",
    )
    table.add_argument("directory", type=Path, metavar="DIR")
    table.add_argument("--dataset", type=Path, help="dataset file (default DIR/dataset.yaml)")
    table.add_argument(
        "--also",
        type=Path,
        action="append",
        default=[],
        metavar="DIR2",
        help="count this batch's flights too (same maps); a trial in both counts once",
    )
    table.add_argument(
        "--against",
        type=Path,
        metavar="DIR2",
        help="a batch of the same trials (another vehicle, say): each combination's change "
        "in success and which of DIR2's orderings hold in DIR, paired trial by trial",
    )
    table.set_defaults(func=_table)


def _table(args: argparse.Namespace) -> int:
    from scenarios.table import format_table
    from scenarios.table_compare import compare_batches, format_comparison
    from scenarios.table_io import batch_rows, batch_table

    print(format_table(batch_table(args.directory, args.dataset, tuple(args.also))))
    if args.against is not None:
        this = batch_rows(args.directory, tuple(args.also))
        changes, orderings = compare_batches(this, batch_rows(args.against))
        if not changes:
            raise SwerveError(f"{args.against}: no trial in common with {args.directory}")
        print()
        print(format_comparison(changes, orderings, str(args.against)))
    return 0
