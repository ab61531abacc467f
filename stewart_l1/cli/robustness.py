"""``stewart-l1 robustness``: a Monte Carlo study of L1 vs MRAC over an
uncertainty description, paired runs on a dask cluster
(:mod:`stewart_l1.robustness`)."""

from __future__ import annotations

import argparse
import sys

from ..robustness.runner import MAX_SAMPLES
from ._common import (
    add_json_argument,
    add_params_argument,
    add_scenario_arguments,
    bounded_int,
    checked_scenario,
    comma_list,
    nonnegative_int,
    positive_float,
    positive_int,
    print_json,
    run_output,
    scenario_scale,
)

NAME = "robustness"
RUN_DIRECTORY = "out"  # the option naming the run directory (checked before the work)
HELP = "Monte Carlo robustness of L1 vs MRAC: paired runs over sampled plants, on a dask cluster"
DESCRIPTION = (
    "Sample N plants from an uncertainty description (payload, legs, gravity-hold error, actuators, sensor "
    "noise, initial state), the scenario placed at the platform's home with its own start and --scale (as "
    "simulate, and refused before the study when the nominal path leaves the workspace; a sample whose start "
    "is infeasible is refused, reported and not counted as a divergence), run every controller on each (paired), "
    "and write one table (a row per sample and "
    "controller), a summary (p5/p50/p95, bootstrap confidence intervals of the paired peak-force reduction, "
    "divergence rates) and figures. Runs on a local dask cluster of --workers processes, or on an existing "
    "cluster at --scheduler tcp://HOST:PORT (every worker needs the same stewart-l1 installed). The same seed "
    "gives the same table whatever the cluster. The output directory is a run directory: built beside, swapped "
    "in when the study completes; an interrupted study leaves the previous one untouched."
)
ORDER = 55


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--n", type=bounded_int(1, MAX_SAMPLES), default=100, metavar="N", help="number of sampled plants (default 100)"
    )
    add_scenario_arguments(parser, scenario="step")
    parser.add_argument(
        "--force", action="store_true", help="run even if the nominal reference path leaves the workspace"
    )
    parser.add_argument("--duration", type=positive_float, default=3.0, metavar="S", help="run length [s] (3)")
    parser.add_argument("--dt", type=positive_float, default=1e-3, metavar="S", help="controller period [s]")
    parser.add_argument("--gamma", type=positive_float, default=1000.0, metavar="G", help="adaptation gain (1000)")
    parser.add_argument(
        "--uncertainty",
        default=None,
        metavar="FILE.toml",
        help="uncertainty description: a TOML file, 'default' (the shipped one, relative to the platform: "
        "stewart_l1/data/uncertainty_default.toml) or 'paper' (the paper platform's absolute one)",
    )
    parser.add_argument(
        "--controllers", type=comma_list, default=("mrac", "l1"), metavar="LIST", help="controllers (l1,mrac)"
    )
    cluster = parser.add_mutually_exclusive_group()
    cluster.add_argument(
        "--workers", type=positive_int, default=None, metavar="W", help="local cluster size (default: the cores)"
    )
    cluster.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="an existing dask scheduler, tcp://HOST:PORT"
    )
    parser.add_argument(
        "--timeout", type=positive_float, default=10.0, metavar="S", help="seconds to reach the scheduler (10)"
    )
    parser.add_argument("--seed", type=nonnegative_int, default=1, metavar="S", help="study seed (default 1)")
    parser.add_argument("--plant", default="virtual-work", choices=("virtual-work", "pinocchio"), help="plant")
    parser.add_argument("--out", default="robustness", metavar="DIR", help="output directory (default robustness)")
    parser.add_argument("--csv", action="store_true", help="write the table as CSV instead of Parquet")
    parser.add_argument("--no-plot", action="store_true", help="do not write figures")
    parser.add_argument(
        "--progress", action=argparse.BooleanOptionalAction, default=None, help="progress bar (default: if a TTY)"
    )
    add_params_argument(parser)
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from ..platform import load_platform
    from ..robustness.runner import StudySpec
    from ..robustness.study import run_study
    from ..robustness.uncertainty import load_uncertainty

    platform = load_platform(args.params)
    spec = StudySpec(
        uncertainty=load_uncertainty(args.uncertainty),
        n=args.n,
        seed=args.seed,
        scenario=args.scenario,
        duration=args.duration,
        dt=args.dt,
        gamma=args.gamma,
        controllers=args.controllers,
        plant=args.plant,
        params=platform.params.to_dict(),
        scale=scenario_scale(args, platform.params),
        initial_pose=args.initial_pose,
        initial_velocity=args.initial_velocity,
    )  # (validates the options first: the duration and the period, the start)
    # the same scenario and pre-check as simulate: refused before any work when the nominal path does not fit
    checked_scenario(
        args, platform, spec.duration, max(2, min(2001, spec.ticks)), force=args.force, hint="use --force to run anyway"
    )
    with run_output(args, args.out) as out:  # built beside, swapped in when complete (io.rundir)
        study = run_study(
            spec,
            out=out.stage,
            table_format="csv" if args.csv else "parquet",
            figures=not args.no_plot,
            workers=args.workers,
            scheduler=args.scheduler,
            progress=args.progress,
            connect_timeout=args.timeout,
        )
    summary = study.summary()
    if args.json:
        print_json({"summary": summary.to_dict(), "info": study.info, "out": args.out})
        return 0
    sys.stdout.write(summary.to_text() + "\n")
    info = study.info
    refused = info.get("refused_at_start", [0])[0]
    if refused:
        sys.stdout.write(f"{refused} of {args.n} samples refused before the study: infeasible at t = 0\n")
    sys.stdout.write(
        f"{info['workers']} workers ({info['scheduler']}), {info['wall_time_s']:.1f} s wall "
        f"({info['startup_s']:.1f} s start-up); written to {args.out}/\n"
    )
    return 0
