"""``stewart-l1 omct``: the Objective Motion Cueing Test through the whole
chain, the cueing algorithm alone (a) and flown by L1 and/or MRAC on the
nonlinear platform (b), on a dask cluster (:mod:`stewart_l1.cueing.omct_study`)."""

from __future__ import annotations

import argparse
import sys

from ._common import (
    add_json_argument,
    add_params_argument,
    comma_list,
    nonnegative_int,
    positive_float,
    print_json,
    run_output,
)

NAME = "omct"
RUN_DIRECTORY = "out"  # the option naming the run directory (checked before the work)
HELP = "Objective Motion Cueing Test: the cueing algorithm alone and through L1/MRAC on the platform"
DESCRIPTION = (
    "Drive the cueing algorithm with the ten OMCT tests at the twelve frequencies 0.1 10^(k/5) rad/s and fit "
    "the simulator's cue at the pilot's head (gain, phase, residual of a least-squares sine fit over whole "
    "periods): (a) as if the platform followed exactly, (b) flown by L1 and/or MRAC on the nonlinear plant. "
    "Writes a table (test x frequency x measurement), the checks ((a) against python-control's analytic "
    "response; where (b) - (a) exceeds 3 dB or 20 deg) and a Bode figure per test. Runs on a local dask "
    "cluster of --workers processes (0: in this process), or on an existing cluster at --scheduler "
    "tcp://HOST:PORT. The output directory is a run directory: built beside, swapped in when complete."
)
ORDER = 57


def _indices(text: str) -> tuple[int, ...]:
    try:
        ks = tuple(int(n) for n in comma_list(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated integers from 0 to 11, got {text!r}") from None
    if any(not 0 <= k <= 11 for k in ks) or len(set(ks)) < len(ks):
        raise argparse.ArgumentTypeError(f"expected distinct integers from 0 to 11, got {text!r}")
    return ks


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--cueing",
        default="classical",
        metavar="NAME|FILE.toml",
        help="cueing algorithm: classical (default), predictive, or a parameter TOML file",
    )
    parser.add_argument("--controller", default="both", choices=("l1", "mrac", "both"), help="measurement (b)")
    parser.add_argument("--tests", type=comma_list, default=None, metavar="LIST", help="OMCT tests (default all ten)")
    parser.add_argument(
        "--k", type=_indices, default=None, metavar="LIST", help="frequency indices k of 0.1 10^(k/5) (default 0..11)"
    )
    parser.add_argument(
        "--head", nargs=3, type=float, default=(0.0, 0.0, 0.8), metavar=("X", "Y", "Z"),
        help="the pilot's head in the platform frame relative to the motion reference point [m] (0 0 0.8)",
    )  # fmt: skip
    parser.add_argument(
        "--min-fit", type=positive_float, default=None, metavar="S",
        help="shortest fit [s] (whole periods, at least one; default 10)",
    )  # fmt: skip
    parser.add_argument(
        "--lead", type=positive_float, default=None, metavar="S",
        help="closed-loop run before the fit, on the reference [s] (default 5)",
    )  # fmt: skip
    parser.add_argument("--plant", default="virtual-work", choices=("virtual-work", "pinocchio"), help="plant")
    cluster = parser.add_mutually_exclusive_group()
    cluster.add_argument(
        "--workers", type=nonnegative_int, default=None, metavar="W",
        help="local cluster size (default: the cores; 0: in this process)",
    )  # fmt: skip
    cluster.add_argument(
        "--scheduler", default=None, metavar="ADDRESS", help="an existing dask scheduler, tcp://HOST:PORT"
    )
    parser.add_argument(
        "--timeout", type=positive_float, default=10.0, metavar="S", help="seconds to reach the scheduler (10)"
    )
    parser.add_argument("--out", default="omct", metavar="DIR", help="output directory (default omct)")
    parser.add_argument("--csv", action="store_true", help="write the table as CSV instead of Parquet")
    parser.add_argument("--no-plot", action="store_true", help="do not write figures")
    parser.add_argument(
        "--progress", action=argparse.BooleanOptionalAction, default=None, help="progress bar (default: if a TTY)"
    )
    add_params_argument(parser)
    add_json_argument(parser)


def run(args: argparse.Namespace) -> int:
    from ..cueing.omct import OMCT_FREQUENCIES, OMCT_TESTS
    from ..cueing.omct_figures import summary_markdown
    from ..cueing.omct_study import OmctSpec, cueing_source, run_omct_study
    from ..model.params import load_params

    kind, data = cueing_source(args.cueing)
    spec = OmctSpec(
        cueing=kind,
        cueing_params=data,
        controllers=("l1", "mrac") if args.controller == "both" else (args.controller,),
        tests=args.tests or tuple(OMCT_TESTS),
        frequencies=tuple(float(OMCT_FREQUENCIES[k]) for k in (args.k or range(12))),
        params=load_params(args.params).to_dict(),
        head=tuple(args.head),
        plant=args.plant,
        **({} if args.min_fit is None else {"min_fit_s": args.min_fit}),
        **({} if args.lead is None else {"lead_s": args.lead}),
    )
    with run_output(args, args.out) as out:  # built beside, swapped in when complete (io.rundir)
        study = run_omct_study(
            spec, workers=args.workers, scheduler=args.scheduler, progress=args.progress,
            connect_timeout=args.timeout,
        )  # fmt: skip
        study.save(out.stage, table_format="csv" if args.csv else "parquet", figures=not args.no_plot)
    if args.json:
        print_json({"summary": study.summary(), "info": study.info, "out": args.out})
        return 0
    info = study.info
    sys.stdout.write(summary_markdown(study.summary()))
    sys.stdout.write(
        f"\n{info['points']} points on {info['workers']} workers ({info['scheduler']}), "
        f"{info['wall_time_s']:.1f} s wall; written to {args.out}/\n"
    )
    return 0
