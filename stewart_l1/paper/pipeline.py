"""``stewart-l1 reproduce``: the paper, end to end, on the shipped platform.

Stage of the data flow: every stage of the toolkit -> **the reproduction**
(the paper's front door): ``report.md`` and ``report.html``, led by the
claims ledger.

Steps (each reports progress, its wall time and this process's CPU time):

1. write the URDF and loop file of the shipped parameters;
2. build the closed-chain model and run the fidelity report against Eq. 31
   (M0, C0, G0, inconsistencies, identification of the leg c.o.g. offsets;
   :func:`~.comparison.validate`);
3. the L1 design condition: ``lambda = ||G||_L1 L`` over the filter gain
   (the paper's Fig. 5) at k = 80, L = 150000;
4. the step and sine scenarios with the L1 controller and the MRAC baseline
   on the nonlinear Pinocchio plant (Figs. 7-8), metrics, figures, the
   per-leg actuator-peak comparison (the 39.95 % claim), and that claim as
   a distribution: from rest and from Table 2's moving start, over Gamma on
   the nominal plant and over the default uncertainty at the design gain
   (:mod:`.claims`: 240 runs on a local dask cluster of one worker process,
   submitted after step 1 and run on the other core while this process does
   steps 2-4, collected at the end of step 4);
5. the playback HTML of the L1 step run (meshcat, self-contained);
6. a quick benchmark, when the caller passes one (``stewart-l1 reproduce``
   passes :func:`stewart_l1.bench.tiny_benchmark`);
7. ``report.md`` and ``report.html`` (figures embedded), leading with the
   claims ledger.

``--quick`` shortens the runs and the benchmark. ``stewart-l1 bench
--reproduce`` times the full run against its target.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from ..control import ReferenceModel, lambda_sweep, plot_lambda_sweep
from ..conventions import conventions_dict
from ..io import Document, ensure_dir, load_trajectory, write_json, write_text
from ..model import load_params, write_urdf
from ..platform import Platform, load_platform
from ..robustness import dask_cluster
from ..sim import (
    Payload,
    check_path,
    compare_peaks,
    compute_metrics,
    platform_scenario,
    plot_comparison,
    run_scenario,
    save_run,
)
from ..viz import export_html
from . import values as pv
from .claims import START_TEXT, PeakClaim, PeakClaimRuns
from .comparison import validate
from .ledger import Ledger
from .report import PaperFidelityReport
from .sweeps import gamma_sweep

__all__ = ["BENCHMARK_FILES", "PROMISED_FILES", "Benchmark", "Reproduction", "reproduce"]

#: Files every reproduction writes (relative to its output directory).
PROMISED_FILES = (
    "report.md",
    "report.html",
    "reproduce.json",
    "urdf/stewart_paper.urdf",
    "urdf/stewart_paper_loops.yaml",
    "validation/report.md",
    "validation/fidelity.json",
    "validation/fidelity_errors.png",
    "lambda_sweep.png",
    "step/comparison.png",
    "step/comparison.json",
    "step/l1/run.npz",
    "step/l1/metrics.json",
    "step/mrac/run.npz",
    "step/mrac/metrics.json",
    "sine/comparison.png",
    "sine/comparison.json",
    "sine/l1/run.npz",
    "sine/mrac/run.npz",
    "gamma_sweep.json",
    "peak_claim.json",
    "playback_step_l1.html",
    "bench.md",
    "bench.json",
)
#: The files of the benchmark step (written only when a benchmark is passed).
BENCHMARK_FILES = ("bench.md", "bench.json")

#: A benchmark the reproduction runs: no arguments, returns its JSON report
#: (with the ``"targets"`` verdicts) and its table as text.
Benchmark = Callable[[], tuple[dict[str, Any], str]]

_T = TypeVar("_T")

#: Worker processes of the peak claim's cluster: one, for the other core of a
#: 2-core machine (this process keeps the first busy meanwhile).
CLAIM_WORKERS = 1


@dataclass
class Reproduction:
    """What a reproduction produced: output directory, ledger, timings (wall,
    and this process's CPU time: the claim's worker runs beside it) [s], numbers."""

    out: Path
    ledger: Ledger | None
    timings: dict[str, float] = field(default_factory=dict)
    cpu_timings: dict[str, float] = field(default_factory=dict)
    numbers: dict[str, Any] = field(default_factory=dict)


def _stderr(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


class _Steps:
    """Numbered steps with progress lines, wall and CPU times (into ``rep.timings``, ``rep.cpu_timings``)."""

    def __init__(self, rep: Reproduction, n: int, say: Callable[[str], None]):
        self.rep, self.n, self.say = rep, n, say
        self.i = 0
        self.t_start = time.perf_counter()

    def run(self, key: str, title: str, work: Callable[[], _T]) -> _T:
        self.i += 1
        self.say(f"[{self.i}/{self.n}] {title} ...")
        t0, c0 = time.perf_counter(), time.process_time()
        result = work()
        self.rep.timings[key] = time.perf_counter() - t0
        self.rep.cpu_timings[key] = time.process_time() - c0
        total = time.perf_counter() - self.t_start
        self.say(
            f"      done in {self.rep.timings[key]:.1f} s (this process's CPU {self.rep.cpu_timings[key]:.1f} s; "
            f"total {total:.1f} s)"
        )
        return result


def reproduce(
    out_dir: str | Path = "reproduction",
    quick: bool = False,
    progress: Callable[[str], None] | None = _stderr,
    benchmark: Benchmark | None = None,
    meanwhile: Callable[[], None] | None = None,
) -> Reproduction:
    """Run every step (module docstring) and write the report into ``out_dir``.

    Args:
        out_dir: Output directory (created if needed).
        quick: Short runs (``--quick``).
        progress: Receives one line per step and its time (default: stderr; ``None``: quiet).
        benchmark: The quick benchmark of step 6 (skipped when ``None``).
        meanwhile: Called once, at the end of step 4, while the peak claim's
            worker may still run and before its runs are waited for (the CLI
            compiles the benchmark's kernels there on a cold kernel cache:
            docs/performance.md); it writes nothing into the report.
    """
    out = ensure_dir(out_dir)
    say = progress or (lambda _msg: None)
    rep = Reproduction(out, None)
    steps = _Steps(rep, 7 if benchmark is not None else 6, say)

    platform = steps.run("urdf", "URDF and loop closures of the shipped paper platform", lambda: _platform(out))
    # The peak claim's runs go to one worker process now (spawned, not waited for) and run on the other
    # core while this process does the fidelity report, the lambda sweep and the scenario runs.
    with dask_cluster(CLAIM_WORKERS, wait=False) as conn:
        claim_runs = PeakClaimRuns(conn, platform.params, **_claim_settings(quick))
        fidelity, fidelity_files = steps.run(
            "fidelity",
            "fidelity report against the paper's M0, C0, G0 (Eq. 31) and identification",
            lambda: _fidelity(rep, platform, quick),
        )
        sweep = steps.run(
            "lambda",
            "L1 condition lambda = ||G||_L1 L over the filter gain (Fig. 5)",
            lambda: _lambda_sweep(rep, quick),
        )
        runs = steps.run(
            "closed loop",
            "closed loop: step and sine scenarios, L1 and MRAC, nonlinear Pinocchio plant",
            lambda: _closed_loop(rep, platform, quick, say, claim_runs, meanwhile),
        )
        steps.run("playback", "meshcat playback HTML of the L1 step run", lambda: _playback(out, platform))
    bench = None if benchmark is None else steps.run("benchmark", "quick benchmark", lambda: _benchmark(rep, benchmark))
    rep.timings["total"] = time.perf_counter() - steps.t_start
    steps.run(
        "report",
        "report.md and report.html",
        lambda: _write_report(rep, fidelity, fidelity_files, sweep, runs, bench, quick),
    )
    say(f"reproduction complete in {time.perf_counter() - steps.t_start:.1f} s")  # (out may be a staging directory)
    return rep


def _platform(out: Path) -> Platform:
    """The shipped paper platform, its URDF and loop file written into ``out / "urdf"``."""
    params = load_params()
    write_urdf(params, out / "urdf")
    return load_platform(params)


def _fidelity(rep: Reproduction, platform: Platform, quick: bool) -> tuple[PaperFidelityReport, dict[str, Path]]:
    """The fidelity report against Eq. 31, written into ``validation/``; its ledger becomes the reproduction's."""
    fidelity = validate(platform.params, n_starts=4 if quick else 12, explore=not quick)
    rep.ledger = fidelity.ledger
    return fidelity, fidelity.write(rep.out / "validation")


def _lambda_sweep(rep: Reproduction, quick: bool) -> Any:
    ref = ReferenceModel(pv.PAPER_M0, pv.PAPER_WN, pv.PAPER_ZETA)
    omegas = np.linspace(0.2, 2.0, 7 if quick else 19)
    omegas = np.unique(np.concatenate([omegas, [pv.PAPER_FILTER_OMEGA]]))
    sweep = lambda_sweep(omegas, pv.PAPER_K, pv.PAPER_L, ref.A_m, ref.b, rtol=1e-6)
    plot_lambda_sweep(sweep, rep.out / "lambda_sweep.png", design_omega=pv.PAPER_FILTER_OMEGA)
    lam_design = float(sweep.lam[np.argmin(np.abs(sweep.omegas - pv.PAPER_FILTER_OMEGA))])
    rep.numbers["lambda_sweep"] = {"omega": sweep.omegas, "lambda": sweep.lam, "lambda_design": lam_design}
    return sweep


def _closed_loop(
    rep: Reproduction,
    platform: Platform,
    quick: bool,
    say: Callable[[str], None],
    claim_runs: PeakClaimRuns,
    meanwhile: Callable[[], None] | None = None,
) -> dict[str, Any]:
    """The scenario runs, the Gamma sweep, ``meanwhile()``, the peak claim over starts and plants (its
    runs already on the cluster: collected last); fills the ledger."""
    out = rep.out
    runs = _run_scenarios(platform, out, quick, say)
    rep.numbers["runs"] = runs
    gammas = (300.0, 1000.0) if quick else (100.0, 300.0, 1000.0, 3000.0, 10000.0)
    say(f"      Gamma sweep on the step: {', '.join(f'{g:g}' for g in gammas)}")
    sweep_gamma = gamma_sweep(platform, platform_scenario(platform.params, "step"), gammas, 0.5 if quick else 1.5)
    write_json(out / "gamma_sweep.json", sweep_gamma.to_dict())
    rep.numbers["gamma_sweep"] = sweep_gamma
    settings = _claim_settings(quick)
    say(
        f"      peak claim: nominal plant from rest and moving, and {settings['n']} plants of the default "
        f"uncertainty (on {CLAIM_WORKERS} worker process since step 2)"
    )
    if meanwhile is not None:  # (this process's work while the worker runs the claim: its slack on a first run)
        t0, c0 = time.perf_counter(), time.process_time()
        meanwhile()
        rep.timings["meanwhile"] = time.perf_counter() - t0
        rep.cpu_timings["meanwhile"] = time.process_time() - c0
    t0 = time.perf_counter()
    claim = claim_runs.result()
    rep.timings["peak claim (waited for)"] = time.perf_counter() - t0
    rep.cpu_timings["peak claim (the worker's runs)"] = claim_runs.info.get("cpu_s", 0.0)
    write_json(out / "peak_claim.json", claim.to_dict())
    rep.numbers["peak_claim"] = claim
    _fill_peak_claim(rep.ledger, runs, claim)
    _fill_sigma_claim(rep.ledger, runs)
    return runs


def _playback(out: Path, platform: Platform) -> None:
    export_html(load_trajectory(out / "step" / "l1" / "run.npz"), platform, out / "playback_step_l1.html")


def _benchmark(rep: Reproduction, benchmark: Benchmark) -> tuple[dict[str, Any], str]:
    report, table = benchmark()
    write_json(rep.out / "bench.json", report)
    write_text(rep.out / "bench.md", table)
    rep.numbers["bench_targets"] = report["targets"]
    return report, table


def _write_report(
    rep: Reproduction,
    fidelity: PaperFidelityReport,
    fidelity_files: dict[str, Path],
    sweep: Any,
    runs: dict[str, Any],
    bench: tuple[dict[str, Any], str] | None,
    quick: bool,
) -> None:
    out = rep.out
    files = [f for f in PROMISED_FILES if bench is not None or f not in BENCHMARK_FILES]
    doc = _document(rep, fidelity, sweep, runs, None if bench is None else bench[1], fidelity_files, files, quick)
    write_text(out / "report.md", doc.to_markdown(out))
    write_text(out / "report.html", doc.to_html())
    write_json(
        out / "reproduce.json",
        {
            "conventions": conventions_dict(fidelity.params.gravity),
            "quick": quick,
            "ledger": rep.ledger.to_list(),
            "timings_s": rep.timings,
            "cpu_timings_s": rep.cpu_timings,
            "lambda_design": rep.numbers["lambda_sweep"]["lambda_design"],
            "runs": runs,
            "files": files,
        },
    )


def _first_failure_text(path: dict[str, Any]) -> str:
    """``"; first rejected at t = ... s (kind: limit)"`` of a ``PathCheck.to_dict()``, or ``""``."""
    first = path.get("first_failure")
    if not first:
        return ""
    t, kind, detail = first
    count = f"{path.get('n_failures', 0)} of {path.get('samples', '?')} samples rejected"
    return f"; {count}, the first at t = {t:.4g} s ({kind}: {detail})"


def _scenario_plan(quick: bool, params: Any = None) -> dict[str, tuple[Any, float]]:
    """The runs of the report: key -> (scenario, duration [s]), each the platform's scenario
    (:func:`~stewart_l1.sim.platform_scenario`: the paper's set starts with Table 2's x0_dot)."""
    params = load_params() if params is None else params

    def make_scenario(name: str, **options: Any) -> Any:
        return platform_scenario(params, name, **options)

    plan = {
        # Fig. 7: the step as printed in the caption, r = [0.2 0.3 0.78 0.25 0.5 1.0].
        "step": (make_scenario("step"), 1.0 if quick else 3.0),
        # Fig. 8: the full-amplitude sine crosses a singularity of this geometry
        # (see the path check below); the run uses 0.8 of every amplitude.
        "sine": (make_scenario("sine", amplitude_scale=0.8), 1.0 if quick else 4.0),
    }
    if not quick:
        # Sec. 4.4 also writes the step's angles as pi/12, pi/6, pi/3: the claim's wording.
        plan["step-pi"] = (make_scenario("step-pi"), 3.0)
        # Model uncertainty, what adaptation is for: a 10 kg payload the design does not know.
        plan["step-payload"] = (make_scenario("step", payload=Payload(10.0, [0.2, 0.2, 0.3])), 3.0)
    return plan


def _run_scenarios(platform: Platform, out: Path, quick: bool, say: Callable[[str], None]) -> dict[str, Any]:
    full_sine = check_path(platform, platform_scenario(platform.params, "sine"), 4.0, n=2001)
    runs: dict[str, Any] = {"sine_full_amplitude_path": full_sine.to_dict()}
    for key, (scenario, duration) in _scenario_plan(quick, platform.params).items():
        runs[key] = _run_pair(platform, out / key, key, scenario, duration, say)
    return runs


def _run_pair(
    platform: Platform, out: Path, key: str, scenario: Any, duration: float, say: Callable[[str], None]
) -> dict[str, Any]:
    """MRAC and L1 on one scenario: runs, metrics, the peak comparison and its figure, into ``out``."""
    path = check_path(platform, scenario, duration, n=2001)
    results, metrics = {}, {}
    for name in ("mrac", "l1"):
        say(f"      {key}: {name} for {duration:g} s")
        res = run_scenario(platform, name, scenario, duration)
        m = compute_metrics(res)
        m["path_check"] = path.to_dict()
        save_run(res, out / name, m)
        results[name], metrics[name] = res, m
    sigma = results["l1"].estimates.get("sigma_hat")
    comparison = pv.paper_peak_comparison(compare_peaks(metrics["mrac"], metrics["l1"]))
    write_json(out / "comparison.json", comparison)
    plot_comparison(results["mrac"], results["l1"], out / "comparison.png")
    return {
        "max_abs_sigma_hat": None if sigma is None else np.max(np.abs(sigma), axis=0),
        "scenario": scenario.to_dict(),
        "duration": duration,
        "path_check": path.to_dict(),
        "comparison": comparison,
        "actuator_limit_flags": {
            n: (r.metadata.get("actuator_limits") or {}).get("flags", []) for n, r in results.items()
        },
        "metrics": {
            n: {k: metrics[n][k] for k in ("final_error", "rmse", "max_abs_error", "peak_leg_force", "peak_u")}
            | {
                "u_hf_fraction": metrics[n]["smoothness"]["u_hf_fraction"],
                "real_time_factor": metrics[n].get("timing", {}).get("real_time_factor"),
            }
            for n in metrics
        },
    }


def _claim_settings(quick: bool) -> dict[str, Any]:
    """The peak claim from rest and from Table 2's moving start: over Gamma on
    the nominal plant, over the default uncertainty at Gamma = 1000."""
    return {
        "n": 8 if quick else 50,
        "nominal_gammas": (1e3,) if quick else (1e2, 3e2, 1e3, 3e3, 1e4),
        "distribution_gammas": (1e3,),  # (the design gain; over Gamma on the nominal plant: a 20 s budget)
        "duration": 1.0 if quick else 3.0,
    }


def _fill_peak_claim(ledger: Ledger, runs: dict[str, Any], claim: PeakClaim) -> None:
    key = "step-pi" if "step-pi" in runs else "step"
    c = runs[key]["comparison"]
    leg2 = c["leg2_reduction_percent"]
    reproduced = leg2 is not None and abs(leg2 - 39.95) <= 5.0
    ledger.update(
        "actuator_peak_reduction",
        model=(
            claim.ledger_text(key, 1000.0)
            + f" Per leg from {START_TEXT['moving']}: reduction "
            + ", ".join(f"{v:+.1f}" for v in c["peak_leg_force"]["reduction_percent"])
            + " %."
        ),
        status="reproduced" if reproduced else "not reproduced",
        note=(
            "Reduction = 100 (MRAC - L1) / MRAC: > 0 when L1's peak is lower (the paper's 39.95 %), < 0 when it is "
            f"higher. Scenario '{key}' (Fig. 7), {runs[key]['duration']:g} s, same reference model and adaptation "
            "gain for both controllers (Gamma not given by the paper); the runs of this report start from Table 2's "
            "x0_dot = [0, 1, 0] m/s. The sign of the leg-2 result follows the initial state, not the controller: "
            "see 'The peak claim as a distribution' (peak_claim.json) for both starts over Gamma "
            f"{', '.join(f'{g:g}' for g in claim.settings['nominal_gammas'])} (nominal plant) and over the default "
            f"uncertainty at Gamma {', '.join(f'{g:g}' for g in claim.settings['distribution_gammas'])}. "
            "Reproduced means leg 2 within 5 points of 39.95 % from Table 2's start."
            + (_other_step_note(claim) if key != "step" else "")
            + _limits_note(runs[key])
        ),
    )


def _limits_note(run: dict[str, Any]) -> str:
    """The flag of the ledger row when an actuator limit of the set acted in the runs (else nothing)."""
    flags = [f"{name}: {flag}" for name, items in run.get("actuator_limit_flags", {}).items() for flag in items]
    if not flags:
        return ""
    return " ACTUATOR LIMITS acted (the peaks are those of saturating actuators): " + "; ".join(flags[:6]) + "."


def _other_step_note(claim: PeakClaim) -> str:
    parts = []
    for start in ("moving", "rest"):
        r = claim.nominal_row("step", start, 1000.0)
        if r is not None:
            parts.append(
                f"from {START_TEXT[start]} leg 2 {r['leg2_mrac']:.0f} -> {r['leg2_l1']:.0f} N "
                f"({r['leg2_reduction']:+.1f} %), largest {r['largest_reduction']:+.1f} %"
            )
    return " With the angles as printed in the caption (0.25, 0.5, 1.0 rad): " + "; ".join(parts) + "."


def _fill_sigma_claim(ledger: Ledger, runs: dict[str, Any]) -> None:
    sig = runs["sine"]["max_abs_sigma_hat"]
    if sig is None:
        return
    sig = np.asarray(sig, dtype=float)
    active = bool(np.any(sig >= 0.99 * pv.PAPER_SIGMA_MAX))
    ledger.update(
        "sigma_bound",
        model="max |sigma_hat_i| along the sine (0.8 amplitude, no disturbance): ["
        + ", ".join(f"{v:.1f}" for v in sig)
        + "]",
        status="partly reproduced" if not active else "not reproduced",
        note=(
            "The paper's disturbance is not specified, so only the undisturbed sine is checked; "
            + (
                "the projection bound 400 was reached."
                if active
                else "the estimates stay inside 400 without the "
                "projection acting. sigma_hat starts at -G0 (329.6 N on z), 82 % of the bound."
            )
        ),
    )


def _document(
    rep: Reproduction,
    fidelity: PaperFidelityReport,
    sweep: Any,
    runs: dict[str, Any],
    bench_table: str | None,
    fidelity_files: dict[str, Path],
    files: list[str],
    quick: bool,
) -> Document:
    out = rep.out
    doc = Document("stewart-l1: reproduction of the L1 Stewart-Gough flight-simulator paper")
    doc.paragraph(
        f"Shipped paper platform, {'--quick' if quick else 'full'} run, {rep.timings.get('total', 0):.0f} s. "
        "Conventions: pose [x, y, z, theta_x, theta_y, theta_z] of the platform c.o.g. in the base frame "
        "(z up) with R = Rz Ry Rx; twist world-aligned; SI units."
    )
    doc.heading("Claims ledger")
    doc.table(
        ["claim", "paper", "model", "status", "note"],
        [[c.claim, c.paper, c.model, c.status, c.note] for c in rep.ledger],
    )
    doc.heading("Model fidelity at the paper's initial state (Eq. 31)")
    doc.pre(fidelity.summary())
    doc.image(
        fidelity_files["heatmap"], "Model minus printed M0, C0, G0 (agreement within half a unit of the 4th decimal)"
    )
    doc.heading("L1 design condition (Fig. 5)", 2)
    doc.paragraph(
        f"lambda = ||G(s)||_L1 L at k = {sweep.k:g}, L = {sweep.L:g}; at the paper's omega = 0.8: "
        f"lambda = {rep.numbers['lambda_sweep']['lambda_design']:.4g} (the condition needs lambda < 1)."
    )
    doc.image(out / "lambda_sweep.png", "lambda over the filter input gain omega")
    _closed_loop_section(doc, out, runs)
    _claim_section(doc, rep.numbers["peak_claim"])
    doc.heading("Adaptation gain sweep (the paper gives no Gamma)", 3)
    sw = rep.numbers["gamma_sweep"]
    doc.paragraph(
        f"Step scenario, {sw.duration:g} s per run, the same Gamma for both controllers. Default Gamma = 1000: "
        "with the regressor frozen at hold, the sampled adaptation loop is stable for Gamma < 4.0e3 at dt = 1 ms."
    )
    header, body = sw.table()
    doc.table(header, body)
    doc.heading("Playback")
    doc.paragraph("playback_step_l1.html: the L1 step run in a self-contained meshcat page (opens offline).")
    if bench_table is not None:
        doc.heading("Benchmark (quick)")
        doc.pre(bench_table)
    doc.heading("Files")
    doc.pre("\n".join(files))
    return doc


def _closed_loop_section(doc: Document, out: Path, runs: dict[str, Any]) -> None:
    doc.heading("Closed loop: L1 vs MRAC (Figs. 7-8)")
    full = runs["sine_full_amplitude_path"]
    doc.paragraph(
        "Full-amplitude sine of Fig. 8: reference path "
        + ("reachable" if full.get("reachable") else "NOT reachable")
        + f" (cond(J_p) up to {full.get('cond_J_p_max') or float('nan'):.3g}"
        + _first_failure_text(full)
        + "). The run below uses 0.8 of every amplitude."
    )
    for key in [k for k in ("step", "step-pi", "step-payload", "sine") if k in runs]:
        r = runs[key]
        doc.heading(f"{key}: {r['scenario'].get('description', '')}", 3)
        doc.image(out / key / "comparison.png", f"{key}: MRAC (left) and L1 (right)")
        rows = []
        for name in ("mrac", "l1"):
            m = r["metrics"][name]
            rows.append(
                [
                    name,
                    m["final_error"],
                    _vec(m["rmse"], 4),
                    _vec(m["peak_leg_force"], 0),
                    _vec(m["u_hf_fraction"], 3),
                    m["real_time_factor"],
                ]
            )
        doc.table(
            ["controller", "final error", "RMSE per DOF", "peak leg force [N]", "u energy > 10 Hz", "x real time"], rows
        )
        red = r["comparison"]["peak_leg_force"]["reduction_percent"]
        doc.paragraph("Peak leg-force reduction L1 vs MRAC per leg [%]: " + _vec(red, 1))


def _claim_section(doc: Document, claim: PeakClaim) -> None:
    st = claim.settings
    doc.heading("The peak claim as a distribution (Sec. 4.4: leg 2 438 -> 263, 39.95 %)", 3)
    doc.paragraph(
        "Reduction = 100 (MRAC - L1) / MRAC [%]: positive when L1's peak is lower. Two initial states: "
        f"{START_TEXT['moving']} and {START_TEXT['rest']}. Nominal plant, {st['duration']:g} s per run (compiled "
        "virtual-work plant, equal to the Pinocchio runs above to round-off):"
    )
    doc.table(*claim.nominal_table())
    doc.paragraph(
        f"Over {st['n']} plants of the default uncertainty ({st['uncertainty_source']}; every parameter but the "
        f"initial velocity, which the start fixes; the same plants for every row), scenario '{st['scenario']}': "
        "p5 / p50 / p95 of the paired reduction, and how often L1's peak is lower."
    )
    doc.table(*claim.distribution_table())


def _vec(values: Any, digits: int) -> str:
    return "[" + ", ".join("-" if v is None else f"{v:.{digits}f}" for v in values) + "]"
