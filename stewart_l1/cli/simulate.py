"""``stewart-l1 simulate``: closed-loop runs of the L1 and MRAC controllers on
the nonlinear closed-chain plant (Pinocchio or the compiled virtual-work
back-end, ``--plant``) along the paper's scenarios (Sec. 4.4), placed at the
platform's own home pose (``--params``), scaled with ``--scale``."""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import Any

from ..conventions import conventions_dict
from ..exceptions import SimulationSetupError
from ..model.params import PlatformParams
from ..paper.values import paper_peak_comparison
from ..platform import Platform, load_platform
from ..sim import (
    CONTROLLERS,
    PAIR,
    PLANTS,
    SCENARIOS,
    Disturbance,
    Payload,
    plan_run,
    run_pair,
    scenario_duration,
)
from ._common import (
    add_json_argument,
    add_params_argument,
    add_scenario_arguments,
    checked_scenario,
    platform_scenario_from_args,
    print_json,
    run_output,
)

NAME = "simulate"
RUN_DIRECTORY = "out"  # the option naming the run directory (checked before the work)
HELP = "closed-loop simulation of the L1 / MRAC controllers along the paper's scenarios"
DESCRIPTION = (
    "Simulate the L1 adaptive controller and/or the MRAC baseline on the nonlinear closed-chain "
    "plant (RK4, zero-order hold at the controller rate) and write, per controller, "
    "<out>/<controller>/run.npz, metrics.json and a figure of all six DOF laid out like the paper's Figs. 7/8 "
    "(the same layout for one controller or both); with --controller both, also the side-by-side "
    "figure and the per-leg peak comparison (comparison.json). The run directory holds the parameter file "
    "it ran with (params.toml: `stewart-l1 play` uses it). Actuator limits of the parameter set act "
    "(force saturation, top speed) and are reported per leg. The shipped scenarios are offsets "
    "from the platform's home pose (the paper's numbers about its x0 = [0, 0, 0.48]), started as the "
    "parameter file's [scenario] table says (the paper's sets: Table 2's x0_dot = [0, 1, 0] m/s; "
    "others at rest at home); --scale shrinks them to fit, and a path that leaves the workspace is "
    "refused before the run with the first failing time and the largest scale that fits."
)
ORDER = 50
#: The background compilation of a first run (:mod:`stewart_l1.cli._background`): job -> the
#: kernels whose cache index says it is not needed; the jobs are :func:`compile_ahead`'s. The
#: loop's in a child process; the controllers' steps (which the loop's compiled driver calls
#: last) in this one, first, while the child compiles the plant; then the path check and the
#: design (which load the chain-state kernels the child compiled first).
COMPILE_AHEAD = {"loop": ("closed_loop.pinocchio_tick", "closed_loop.drive")}
COMPILE_FIRST = {"controllers": ("controllers.l1_step_kernel", "controllers.mrac_step_kernel")}
#: The parameter sets of the reference paper (their runs are printed beside the paper's leg-2 figures).
PAPER_SETS = ("paper", "paper-literal")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    _add_run_arguments(parser)
    _add_scenario_arguments(parser)
    parser.add_argument("--out", default=None, metavar="DIR", help="output directory (default runs/<scenario>)")
    parser.add_argument("--no-plot", action="store_true", help="do not write figures")
    parser.add_argument(
        "--progress", action=argparse.BooleanOptionalAction, default=None, help="progress bar (default: if a TTY)"
    )
    parser.add_argument("--force", action="store_true", help="run even if the reference path leaves the workspace")
    add_params_argument(parser)
    add_json_argument(parser)


def _add_run_arguments(parser: argparse.ArgumentParser) -> None:
    """The controllers, the timing, the plant and the design."""
    parser.add_argument(
        "--controller", choices=(*CONTROLLERS, "both"), default="both", help="controller to run (default both)"
    )
    parser.add_argument("--scenario", choices=SCENARIOS, default="step", help="reference scenario (default step)")
    parser.add_argument("--duration", type=float, default=None, metavar="S", help="simulated time [s]")
    parser.add_argument("--dt", type=float, default=1e-3, metavar="S", help="controller period [s] (default 1e-3)")
    parser.add_argument("--substeps", type=int, default=1, metavar="N", help="RK4 plant steps per period (default 1)")
    parser.add_argument(
        "--plant",
        choices=PLANTS,
        default=PLANTS[0],
        help="the plant's model, both exact and equal to round-off: Pinocchio's task-space dynamics of the URDF "
        "(default) or the closed-form virtual-work model (faster: `stewart-l1 bench` times both)",
    )
    parser.add_argument(
        "--compiled",
        action=argparse.BooleanOptionalAction,
        default=True,
        help="compiled controller steps and plant stepping (default); --no-compiled runs the readable "
        "reference paths (the same run to round-off, slower)",
    )
    parser.add_argument("--gamma", type=float, default=None, metavar="G", help="adaptation gain (controller default)")
    parser.add_argument(
        "--actuator",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="the drive train of the set's [actuator] table (reflected rotor mass, leg friction) in the plant and "
        "the design model (default: on when the set declares one); --no-actuator simulates ideal legs",
    )
    parser.add_argument(
        "--design",
        choices=("model", "paper"),
        default="model",
        help="design M0, C0, G0: evaluated by the model at x0 (default) or the paper's Eq. 31",
    )


def _add_scenario_arguments(parser: argparse.ArgumentParser) -> None:
    """The scenario's placement, initial state (every command's, :func:`._common.add_scenario_arguments`),
    payload and disturbance."""
    add_scenario_arguments(parser, scenario=None)
    parser.add_argument(
        "--orientation-unit",
        choices=("deg", "rad"),
        default="deg",
        help="planner scenarios: unit of Table 2's A_o = [0.25, 0.5, 1.0] (default deg, as printed)",
    )
    parser.add_argument(
        "--amplitude-scale",
        type=float,
        default=1.0,
        metavar="F",
        help="sinusoidal scenarios: scale every amplitude (the full Fig. 8 sine crosses a singularity; 0.8 does not)",
    )
    parser.add_argument("--payload-mass", type=float, default=0.0, metavar="KG", help="extra plant mass [kg]")
    parser.add_argument(
        "--payload-inertia",
        type=float,
        nargs=3,
        default=None,
        metavar=("IXX", "IYY", "IZZ"),
        help="extra plant inertia about the c.o.g. [kg m^2]",
    )
    parser.add_argument(
        "--disturbance",
        type=float,
        nargs=6,
        default=None,
        metavar=("FX", "FY", "FZ", "NX", "NY", "NZ"),
        help="external wrench at the c.o.g. in world [N, N m]",
    )
    parser.add_argument("--disturbance-start", type=float, default=0.0, metavar="S", help="wrench on at [s]")
    parser.add_argument("--disturbance-stop", type=float, default=math.inf, metavar="S", help="wrench off at [s]")


def _check_args(args: argparse.Namespace) -> None:
    def positive(name: str, value: float | None) -> None:
        if value is not None and not (math.isfinite(value) and value > 0):
            raise SimulationSetupError(f"--{name} must be finite and > 0, got {value}", name, value)

    positive("duration", args.duration)
    positive("dt", args.dt)
    positive("gamma", args.gamma)
    if args.substeps < 1:
        raise SimulationSetupError(f"--substeps must be >= 1, got {args.substeps}", "substeps", args.substeps)
    if args.duration is not None and args.dt > args.duration:
        raise SimulationSetupError(f"--dt ({args.dt}) exceeds --duration ({args.duration})", "dt", args.dt)
    if args.disturbance is None and (args.disturbance_start != 0.0 or args.disturbance_stop != math.inf):
        raise SimulationSetupError(
            "--disturbance-start/--disturbance-stop schedule a wrench: give it with --disturbance FX FY FZ NX NY NZ",
            "disturbance",
        )


def _summary(metrics: dict[str, Any]) -> dict[str, Any]:
    keys = ("controller", "scenario", "final_error", "rmse", "max_abs_error", "peak_leg_force", "peak_u", "timing")
    out = {k: metrics[k] for k in keys if k in metrics}
    if "step" in metrics:
        out["step"] = {k: metrics["step"][k] for k in ("overshoot_percent", "settling_time")}
    out["u_hf_fraction"] = metrics["smoothness"]["u_hf_fraction"]
    out["actuator_limits"] = metrics.get("metadata", {}).get("actuator_limits")
    return out


def _fmt(values: list[float | None], spec: str = "8.1f") -> str:
    return " ".join(f"{v:{spec}}" if v is not None else f"{'-':>8}" for v in values)


def _scenario_options(args: argparse.Namespace) -> dict[str, Any]:
    payload = None
    if args.payload_mass or args.payload_inertia is not None:
        payload = Payload(args.payload_mass, args.payload_inertia if args.payload_inertia is not None else [0, 0, 0])
    disturbance = None
    if args.disturbance is not None:
        disturbance = Disturbance(args.disturbance, args.disturbance_start, args.disturbance_stop)
    return {
        "payload": payload,
        "disturbance": disturbance,
        "orientation_unit": args.orientation_unit,
        "amplitude_scale": args.amplitude_scale,
    }


def _with_drive(platform: Platform, flag: bool | None) -> Platform:
    """The platform with its ``[actuator]`` drive train (``flag`` None or True) or without it (False).

    Raises:
        SimulationSetupError: ``--actuator`` on a set that declares no ``[actuator]``.
    """
    if flag and platform.params.actuator is None:
        raise SimulationSetupError(
            f"--actuator: the parameter set '{platform.params.name}' declares no [actuator] table", "actuator"
        )
    if flag is False and platform.params.actuator is not None:
        return load_platform(platform.params.replace(actuator=None))
    return platform


def _drive(params: PlatformParams) -> dict[str, Any] | None:
    """The simulated drive train: the ``[actuator]`` table and the reflected masses [kg], or None."""
    if params.actuator is None:
        return None
    return {**params.actuator.to_dict(), "reflected_mass": params.reflected_mass.tolist()}


def _setup(args: argparse.Namespace) -> tuple[Platform, dict[str, Any], Any, float]:
    """The run's platform, scenario options, scenario (before the path check) and duration [s]."""
    _check_args(args)
    plan_run(1.0 if args.duration is None else args.duration, args.dt, args.substeps, args.plant)  # before any work
    platform = _with_drive(load_platform(args.params), args.actuator)
    options = _scenario_options(args)
    scenario = platform_scenario_from_args(args, platform.params, **options)
    duration = scenario_duration(scenario, args.dt) if args.duration is None else args.duration
    return platform, options, scenario, duration


def compile_ahead(args: argparse.Namespace, job: str) -> None:
    """The background compilation of a first run (:data:`COMPILE_AHEAD`): the
    kernels of the loop :func:`run` will run with these arguments
    (:mod:`stewart_l1.sim.compile_ahead`; the path check and the design are
    the command's own). Writes nothing but the kernel cache."""
    from ..sim.compile_ahead import compile_controllers, compile_loop  # noqa: PLC0415 - the background job only

    platform, _, scenario, _ = _setup(args)
    names = PAIR if args.controller == "both" else (args.controller,)
    if job == "controllers":
        compile_controllers(platform, scenario, args.dt, names, gamma=args.gamma)
    elif job == "loop":
        compile_loop(platform, scenario, args.dt, names, gamma=args.gamma, substeps=args.substeps, plant=args.plant)


def run(args: argparse.Namespace) -> int:
    platform, options, scenario, duration = _setup(args)
    plan = plan_run(duration, args.dt, args.substeps, args.plant)
    hint = ("or --scenario planner-home; " if args.scenario == "planner" else "") + "use --force to run anyway"
    scenario, path = checked_scenario(
        args, platform, duration, max(2, min(2001, plan.n + 1)), force=args.force, hint=hint, **options
    )
    names = PAIR if args.controller == "both" else (args.controller,)
    pair = run_pair(  # every run first: an interrupt or a divergence writes nothing
        platform,
        scenario,
        duration,
        args.dt,
        controllers=names,
        design=args.design,
        gamma=args.gamma,
        compiled=args.compiled,
        substeps=args.substeps,
        plant=args.plant,
        progress=args.progress,
    )
    metrics = pair.metrics()
    for name, m in metrics.items():
        m["path_check"] = path.to_dict()
        m["metadata"] = pair[name].metadata
    report: dict[str, Any] = {
        "conventions": conventions_dict(platform.params.gravity),
        "scenario": scenario.to_dict(),
        "path_check": path.to_dict(),
        "plant": args.plant,
        "actuator": _drive(platform.params),
    }
    with run_output(args, Path(args.out) if args.out else Path("runs") / args.scenario, platform.params) as out:
        report.update(_write(pair, metrics, out, not args.no_plot))
    files = report.pop("files")
    if "comparison" in report and platform.params.name in PAPER_SETS:
        report["comparison"] = paper_peak_comparison(report["comparison"])
    report["runs"] = {n: {**_summary(metrics[n]), "files": files[n]} for n in names}
    if args.json:
        print_json(report)
        return 0
    _print_text(report, sys.stdout)
    return 0


def _write(pair, metrics: dict[str, Any], out, figures: bool) -> dict[str, Any]:
    """Write the runs into ``out``'s stage, one directory per controller whatever
    their number (``<controller>/run.npz, metrics.json, timing.json, figure.png``),
    and, for an MRAC | L1 pair, the comparison; the report's entries for them."""
    saved = pair.save(out.stage, metrics, figures=figures)
    entries: dict[str, Any] = {
        "files": {n: {k: str(out.final_path(v)) for k, v in paths.items()} for n, paths in saved["runs"].items()},
    }
    if "comparison" in saved:
        entries["comparison"] = pair.comparison(metrics)
        entries["comparison_file"] = str(out.final_path(saved["comparison"]))
    if "comparison_figure" in saved:
        entries["comparison_figure"] = str(out.final_path(saved["comparison_figure"]))
    return entries


def _print_text(report: dict[str, Any], fh) -> None:
    pc = report["path_check"]
    fh.write(
        f"scenario {report['scenario']['name']}: {report['scenario']['description']}\n"
        f"  reference path: {'reachable' if pc['reachable'] else 'NOT reachable'}, "
        f"cond(J_p) in [{pc['cond_J_p_min'] or 0:.3g}, {pc['cond_J_p_max'] or 0:.3g}]\n"
    )
    for name, r in report["runs"].items():
        t = r.get("timing", {})
        drive = "" if report["actuator"] is None else ", with the [actuator] drive train"
        fh.write(
            f"{name}: final error {r['final_error']:.3g}, {t.get('real_time_factor', 0):.2f}x real time "
            f"({report['plant']} plant{drive})\n"
        )
        fh.write(f"  peak leg force [N]  {_fmt(r['peak_leg_force'])}\n")
        fh.write(f"  peak |u| [N, N m]   {_fmt(r['peak_u'])}\n")
        fh.write(f"  rmse [m, rad]       {_fmt(r['rmse'], '8.4f')}\n")
        if "step" in r:
            fh.write(f"  overshoot [%]       {_fmt(r['step']['overshoot_percent'], '8.2f')}\n")
            fh.write(f"  settling (2%) [s]   {_fmt(r['step']['settling_time'], '8.3f')}\n")
        for flag in (r.get("actuator_limits") or {}).get("flags", []):
            fh.write(f"  ACTUATOR LIMIT      {flag}\n")
        fh.write(f"  files: {', '.join(r['files'].values())}\n")
    if "comparison" in report:
        c = report["comparison"]["peak_leg_force"]
        fh.write(f"peak leg-force reduction L1 vs MRAC [%] {_fmt(c['reduction_percent'], '8.2f')}\n")
        if "paper" in report["comparison"]:  # the paper's sets only: its leg-2 figures beside the run's
            paper = report["comparison"]["paper"]
            leg2 = report["comparison"]["leg2_reduction_percent"]
            fh.write(
                f"  leg 2: {'-' if leg2 is None else f'{leg2:.2f}'} % "
                f"(paper: {paper['mrac_peak']:g} -> {paper['l1_peak']:g}, {paper['reduction_percent']} %)\n"
            )
        fh.write(f"  {report['comparison_file']}\n")
