"""`swerve survivability SCENARIO.yaml` and `swerve metrics DIR`."""

from __future__ import annotations

import argparse
from pathlib import Path

from scenarios.metric_profiles import DEFAULT_PROFILE, PROFILES

_PROFILE_HELP = (
    "metric definitions: default (DESIGN.md) or reference (survivability and global "
    "survivability exactly as the paper's code computes them)"
)


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    surv = subparsers.add_parser(
        "survivability",
        help="survivability of one map (JSON on stdout)",
        description="Survivability of one map: mean time a static MAV on a sample grid "
        "survives the moving obstacles (capped at 12 s). Prints JSON.",
    )
    surv.add_argument("scenario", type=Path, metavar="SCENARIO.yaml")
    surv.add_argument("--dense", action="store_true", help="3 m sample spacing (256 samples)")
    surv.add_argument("--seed", type=_seed, help="override the scenario's seed")
    surv.add_argument("--profile", choices=PROFILES, default=DEFAULT_PROFILE, help=_PROFILE_HELP)
    surv.set_defaults(func=_survivability)

    metrics = subparsers.add_parser(
        "metrics",
        help="difficulty metrics and their evaluation over a finished batch",
        description="Computes every difficulty metric for the maps of a finished batch "
        "(DIR/flights.csv, DIR/dataset.yaml), writes DIR/maps.csv, DIR/evaluation.csv and "
        "plots, and prints SRCC / CV per metric as the paper's results table.",
    )
    metrics.add_argument("directory", type=Path, metavar="DIR")
    metrics.add_argument("--dataset", type=Path, help="dataset file (default DIR/dataset.yaml)")
    metrics.add_argument(
        "--fit-on",
        type=Path,
        metavar="DIR1",
        help="a finished Dataset I batch: fit success vs survivability there and report the "
        "share of this batch's maps within 1/2/3 sigma (Dataset II)",
    )
    metrics.add_argument(
        "--also",
        type=Path,
        action="append",
        default=[],
        metavar="DIR2",
        help="count this batch's flights too: the same maps and trial list with other trials "
        "(e.g. another trials.seed); a trial flown in both counts once (repeatable)",
    )
    metrics.add_argument(
        "--resamples", type=int, default=500, help="bootstrap resamples for CIs (0: none)"
    )
    metrics.add_argument("--no-plots", action="store_true", help="skip the PNG plots")
    metrics.add_argument(
        "--html",
        type=Path,
        metavar="FILE",
        help="also write one self-contained HTML report (tables, plots, provenance) to FILE",
    )
    metrics.add_argument("--profile", choices=PROFILES, default=DEFAULT_PROFILE, help=_PROFILE_HELP)
    metrics.set_defaults(func=_metrics)


def _seed(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


def _survivability(args: argparse.Namespace) -> int:
    import json

    from bridge.scenario import scenario_from_arg

    scenario, _which = scenario_from_arg(args.scenario, args.seed)  # before the heavy imports

    from scenarios.metrics import reference
    from scenarios.metrics.base import MapView
    from scenarios.metrics.survivability import DENSE, SPARSE, survivability

    view = MapView(scenario)
    if args.profile == DEFAULT_PROFILE:
        config = DENSE if args.dense else SPARSE
        result = survivability(view, config)
        offset = config.offset
        survived = config.t_max
    else:
        config = reference.DENSE if args.dense else reference.SPARSE
        result = reference.reference_survivability(view, config)
        offset = float(result.xs[0]) if len(result.xs) else 0.0
        survived = config.t_max - config.dt  # the reference scores a survivor T - dt
    out = {
        "survivability_s": round(result.survivability_s, 6),
        "profile": args.profile,
        "samples": result.samples,
        "dense": bool(args.dense),
        "spacing_m": config.spacing,
        "offset_m": offset,
        "t_max_s": config.t_max,
        "dt_s": config.dt,
        "min_survival_s": round(float(result.times.min()), 6) if result.samples else None,
        "share_surviving_t_max": round(float((result.times >= survived).mean()), 6)
        if result.samples
        else None,
        "scenario": scenario.name,
        "seed": scenario.seed,
        "motion": scenario.obstacles.motion,
        "obstacles": len(view.initial),
        "vehicle_radius_m": view.vehicle_radius,
    }
    print(json.dumps(out))
    return 0


def _metrics(args: argparse.Namespace) -> int:
    from bridge.errors import SwerveError
    from scenarios.batch_metrics import MetricsOptions, run_metrics

    if args.resamples < 0:
        raise SwerveError(f"--resamples: expected an integer >= 0, got {args.resamples}")
    options = MetricsOptions(
        directory=args.directory,
        dataset=args.dataset,
        fit_on=args.fit_on,
        also=tuple(args.also),
        resamples=args.resamples,
        plots=not args.no_plots,
        html=args.html,
        profile=args.profile,
    )
    print(run_metrics(options))
    return 0
