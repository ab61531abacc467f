"""``stewart-l1 reproduce``: the paper end to end (:func:`stewart_l1.paper.reproduce`), with the
toolkit's quick benchmark (:func:`stewart_l1.bench.tiny_benchmark`)."""

from __future__ import annotations

import argparse

from ._common import run_output

#: A kernel of the quick benchmark that no step before it compiles: its cache index says the
#: benchmark's kernels are cached (:func:`compile_benchmark` then does nothing).
BENCHMARK_KERNELS = ("plant.forward",)

NAME = "reproduce"
RUN_DIRECTORY = "out"  # the option naming the run directory (checked before the work)
HELP = "reproduce the paper end to end on the shipped platform: fidelity, L1 design, closed loop, playback, report"
ORDER = 5


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", default="reproduction", metavar="DIR", help="output directory (default reproduction)")
    parser.add_argument("--quick", action="store_true", help="short runs and a tiny benchmark")


def compile_benchmark() -> None:
    """Compile the quick benchmark's kernels, untimed: every case of
    :func:`~stewart_l1.bench.tiny_benchmark` timed per call built and called
    once (its batched and closed-loop cases run kernels the reproduction has
    compiled by then: the fidelity's batches, the scenario runs', the peak
    claim's); nothing on a warm kernel cache (:data:`BENCHMARK_KERNELS` listed). The reproduction
    calls it while the peak claim's worker still runs (its ``meanwhile``): on a
    first run the main process has that time to spare and the worker's path is
    the longer (docs/performance.md, "A first reproduce"), where the benchmark
    compiled its kernels after the claim, alone. A case that fails here is
    left to the benchmark (which reports it)."""
    from ..kernels._jit import cache_enabled, cache_lists  # noqa: PLC0415 - after the command's imports

    if cache_enabled() and cache_lists(*BENCHMARK_KERNELS):
        return
    from ..bench.cases import build_cases  # noqa: PLC0415 - a first run only

    cases, _ = build_cases(None, quick=True, tiny=True)  # (tiny_benchmark's: run_suite(quick=True, tiny=True))
    for case in (c for c in cases if c.per == "call"):
        try:
            case.fn()
        except Exception:  # noqa: BLE001, S112 - the benchmark meets it again and reports it
            continue


def run(args: argparse.Namespace) -> int:
    from ..bench import tiny_benchmark
    from ..paper import reproduce

    with run_output(args, args.out) as out:
        rep = reproduce(out.stage, quick=args.quick, benchmark=tiny_benchmark, meanwhile=compile_benchmark)
    print(rep.ledger.to_markdown())
    print(f"report: {out.final / 'report.md'} and {out.final / 'report.html'}")
    return 0
