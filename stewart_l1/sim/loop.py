"""Closed-loop simulation: the nonlinear closed-chain plant under a sampled-data controller.

Stage of the data flow: plants + controllers -> **loop** -> result, metrics.

**Plant.** The task-space forward dynamics of the closed chain from one of the
back-ends of :mod:`stewart_l1.sim.plant` (``plant=`` chooses the model, both
exact and equal to round-off: ``"pinocchio"``, Pinocchio's dynamics of the
URDF, or ``"virtual-work"``, the closed-form virtual-work model), integrated
by RK4 in the paper's Euler-rate coordinates ``x = [X; Xdot_e]`` with step
``h = dt / substeps``. ``F_ext`` is an optional disturbance wrench at the
platform c.o.g. in world [N, N m]
(:class:`~stewart_l1.sim.scenarios.Disturbance`, evaluated at the RK4 stage
times).

**Controller.** A :class:`~stewart_l1.control.base.Controller` (or anything
with ``reset()`` and ``step(t, x, r) -> u``), called at ``t_k = k dt`` with a
fresh copy of the sampled state ``x = [X; Xdot_e]`` (12) and the reference
pose ``r(t_k)`` (6). ``u`` is a task-space generalized force in Euler-rate
coordinates [N, N m] (the paper's ``M Xddot + C Xdot + G = u``), mapped to leg
forces at the sample, ``tau = (J_p T)^-T u``, and held (zero-order hold) over
``[t_k, t_k + dt)``: the actuators hold a force, so the recorded
``leg_forces`` are the actual actuator forces.

**Divergence.** A non-finite state or control, a failing dynamics evaluation,
a sampled pose outside the workspace
(:meth:`~stewart_l1.model.kinematics.Kinematics.check_workspace`), or a sign
change of ``det(J_p)`` between two samples (the platform crossed a singular
configuration, where the leg forces are unbounded, even if no sample's
cond(J_p) exceeds the limit) raises
:class:`~stewart_l1.exceptions.SimulationDivergenceError` with the time and the
last finite state; the partial record is attached as ``exc.partial_result``.
Nothing is written.

:func:`simulate` is three steps: :func:`plan_run` validates the options into
a :class:`RunPlan`; the stepper of the plant (:meth:`~stewart_l1.sim.plant.Plant.stepper`:
its fused compiled calls, or with ``compiled=False`` the readable stepper
through its methods, the same run to the bit) advances from sample to sample;
the :class:`~stewart_l1.sim.recorder.Recorder` keeps the records. When the
controller's step is a compiled kernel
(:meth:`~stewart_l1.control.base.Controller.compiled_tick`: L1 and MRAC) and
the stepper has a compiled driver (:meth:`~stewart_l1.sim.plant.Stepper.run_ticks`),
the periods after the first run there, chunk by chunk: on the compiled plant
the tick, the estimates' row and the plant's period in one kernel
(:mod:`stewart_l1.kernels.closed_loop`), on the Pinocchio plant the tick joins
the period's compiled call; the same kernels in the same order as the Python
loop (the same run to the bit), back in Python for the official workspace
check, a divergence, the progress bar and Ctrl-C (``fused=False``: the Python
loop; a controller of your own always takes it). The
metadata of every run reports the back-end, the compiled flags, the wall time
split (plant, which includes the leg-force map and the records / controller /
rest) and the real-time factor (``stewart-l1 bench`` measures it).

:func:`run_pair` is the sequence design -> controllers -> :func:`simulate`
for every controller along one scenario (a
:class:`~stewart_l1.sim.paired.PairedRun`: the paper's MRAC vs L1 by default);
:func:`run_scenario` is its one-controller case. Every caller that runs a
designed controller goes through it.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..control.base import TICK_KINDS, CompiledTick, Controller, check_compiled
from ..exceptions import SimulationDivergenceError, SimulationSetupError
from ..kernels._jit import preload
from ..model.params import PlatformParams
from ..platform import Platform
from ._validate import count, positive
from .actuator import Actuator, limit_report
from .design import PAIR, DesignData, controller_default_gamma, design_data, make_controllers
from .paired import PairedRun
from .plant import PLANT_MODELS, PLANTS, Divergence, Plant, Stepper, TickArgs, control_failure
from .plant_compiled import CompiledPlant
from .plant_pinocchio import PinocchioPlant
from .progress import ProgressBar
from .recorder import Recorder
from .result import SimulationResult
from .scenarios import Disturbance, Scenario, make_scenario

__all__ = [
    "MAX_PLANT_STEPS",
    "MAX_TICKS",
    "RunPlan",
    "make_plant",
    "plan_run",
    "run_pair",
    "run_scenario",
    "scenario_duration",
    "simulate",
]

#: The kernel modules the closed loop calls from Python: their cached
#: specialisations are loaded before the timed loop (:func:`~stewart_l1.kernels._jit.preload`).
LOOP_KERNELS = (
    "stewart_l1.kernels.plant",
    "stewart_l1.kernels.pinocchio_plant",
    "stewart_l1.kernels.controllers",
    "stewart_l1.kernels.closed_loop",
)

#: Most controller periods of one call of a compiled driver (~10 ms of wall time:
#: the progress bar moves, and a Ctrl-C is seen, between calls).
DRIVER_CHUNK = 2000

#: The ``loop_driver`` metadata entry: who ran the periods after the first.
LOOP_DRIVERS = {
    True: "compiled: the controller's ticks and the plant's periods in one kernel per chunk "
    "(stewart_l1.kernels.closed_loop; time_plant_s includes the controller's ticks)",
    False: "python: the controller's step and the plant's calls one by one",
}

#: Largest number of controller ticks of one run (every tick is recorded, ~1.2 kB with the L1 estimates).
MAX_TICKS = 2e6
#: Largest number of RK4 plant steps of one run (ticks x substeps): about an hour on the Pinocchio plant.
MAX_PLANT_STEPS = 2e7

_F64 = np.dtype(np.float64)


def make_plant(name: str, platform: Platform, disturbance: Disturbance | None = None, **options: Any) -> Plant:
    """The plant back-end ``name`` (one of :data:`~stewart_l1.sim.plant.PLANTS`) for ``platform``
    (``options``: the back-end's, e.g. ``actuator=``).

    Raises:
        SimulationSetupError: unknown back-end, or an ``actuator`` that is not an
            :class:`~stewart_l1.sim.actuator.Actuator`.
    """
    actuator = options.get("actuator")
    if actuator is not None and not isinstance(actuator, Actuator):
        raise SimulationSetupError(f"actuator must be an Actuator or None, got {actuator!r}", "actuator", actuator)
    if name == "pinocchio":
        return PinocchioPlant(platform, disturbance, **options)
    if name == "virtual-work":
        return CompiledPlant(platform, disturbance, **options)
    raise SimulationSetupError(f"unknown plant back-end {name!r} (choose from {', '.join(PLANTS)})", "plant", name)


@dataclass(frozen=True)
class RunPlan:
    """The validated timing of a run.

    Attributes:
        duration: Simulated time [s] (``n dt``).
        dt: Controller period [s].
        n: Controller periods (the run has ``n + 1`` samples, ``t_k = k dt``).
        substeps: RK4 steps per period.
        h: RK4 step ``dt / substeps`` [s].
        plant: Plant back-end name.
        check_every: Period (in samples) of the official workspace check.
    """

    duration: float
    dt: float
    n: int
    substeps: int
    h: float
    plant: str
    check_every: int


def scenario_duration(scenario: Scenario, dt: Any) -> float:
    """The scenario's suggested run length [s], rounded up to a whole number
    of controller periods ``dt`` [s] (the planner's is one period of its
    slowest sine, 5 pi / 4 s, not a multiple of 1 ms). A ``dt`` that is not a
    positive finite number is left to :func:`plan_run` to reject."""
    duration = scenario.default_duration
    if isinstance(dt, int | float) and not isinstance(dt, bool) and math.isfinite(dt) and dt > 0:
        ticks = duration / dt
        if math.isfinite(ticks) and ticks <= MAX_TICKS:
            return math.ceil(ticks - 1e-9) * float(dt)
    return duration


def plan_run(duration: Any, dt: Any, substeps: Any = 1, plant: str = "pinocchio", check_every: Any = 100) -> RunPlan:
    """Validate the timing options of a run (before anything is allocated).

    Raises:
        SimulationSetupError: a non-positive or non-finite duration or dt, a
            duration that is not a whole number of periods, more than
            :data:`MAX_TICKS` ticks or :data:`MAX_PLANT_STEPS` RK4 steps, an
            unknown plant.
    """
    duration = positive(duration, "duration")
    dt = positive(dt, "dt")
    substeps = count(substeps, "substeps")
    check_every = count(check_every, "workspace_check_every")
    if plant not in PLANTS:
        raise SimulationSetupError(
            f"unknown plant back-end {plant!r} (choose from {', '.join(PLANTS)})", "plant", plant
        )
    ticks = duration / dt  # may overflow to inf: caught below, before any integer conversion
    if not math.isfinite(ticks) or ticks > MAX_TICKS:
        raise SimulationSetupError(
            f"duration / dt = {ticks:.3g} controller ticks exceeds the limit {MAX_TICKS:.0e} "
            "(the run is recorded at every tick)",
            "duration",
            duration,
        )
    if ticks * substeps > MAX_PLANT_STEPS:
        raise SimulationSetupError(
            f"{ticks:.3g} ticks x {substeps} substeps = {ticks * substeps:.3g} RK4 steps exceeds the limit "
            f"{MAX_PLANT_STEPS:.0e}",
            "substeps",
            substeps,
        )
    n = int(round(ticks))
    if n < 1:
        raise SimulationSetupError(f"duration ({duration} s) must be at least one period dt ({dt} s)", "duration")
    if abs(n * dt - duration) > 1e-9 * max(1.0, duration):
        raise SimulationSetupError(
            f"duration ({duration} s) must be a whole number of periods dt ({dt} s)", "duration", duration
        )
    return RunPlan(n * dt, dt, n, substeps, dt / substeps, plant, check_every)


def _drive_metadata(params: PlatformParams) -> dict[str, Any]:
    """The plant's as-built body and drive train (only the entries a set declares)."""
    out: dict[str, Any] = {}
    if params.payloads or np.any(params.platform_cog != 0):
        body = params.platform_body
        out["plant_cog"] = body.cog.tolist()  # platform frame [m]
        out["plant_payloads"] = [pl.to_dict() for pl in params.payloads]
    if params.actuator is not None:
        out["plant_drive"] = {**params.actuator.to_dict(), "reflected_mass": params.reflected_mass.tolist()}
    return out


def _metadata(
    plan: RunPlan,
    scenario: Scenario,
    platform: Platform,
    plant_platform: Platform,
    extra: Mapping[str, Any] | None,
    actuator: Actuator | None,
) -> dict[str, Any]:
    return {
        "scenario": scenario.to_dict(),
        "duration": plan.duration,
        "dt": plan.dt,
        "controller_rate_hz": 1.0 / plan.dt,
        "substeps": plan.substeps,
        "plant_step": plan.h,
        "plant": plan.plant,
        "plant_model": PLANT_MODELS[plan.plant],
        "integrator": "classical RK4 on [X; Xdot_e] (Euler-rate coordinates), leg forces held over each period",
        "n_samples": plan.n + 1,
        "platform": platform.params.name,
        "home_pose": platform.params.home_pose.tolist(),
        "gravity": plant_platform.params.gravity.tolist(),
        "plant_platform": plant_platform.params.name,
        "plant_mass": plant_platform.params.platform_body.mass,
        "plant_inertia": plant_platform.params.platform_inertia.tolist(),
        **_drive_metadata(plant_platform.params),
        "u_coordinates": "task-space generalized force in Euler-rate coordinates [N, N m]",
        "leg_force_map": "tau = (J_p T)^-T u at the sample, held (ZOH) over the period",
        "actuator": None if actuator is None else actuator.to_dict(),
        **dict(extra or {}),
    }


def simulate(
    platform: Platform,
    controller: Controller,
    scenario: Scenario,
    duration: float | None = None,
    dt: float = 1e-3,
    substeps: int = 1,
    *,
    plant: str = "pinocchio",
    plant_platform: Platform | None = None,
    actuator: Actuator | None = None,
    check_workspace: bool = True,
    workspace_check_every: int = 100,
    progress: bool | None = None,
    record_estimates: bool = True,
    metadata: Mapping[str, Any] | None = None,
    compiled: bool = True,
    fused: bool = True,
) -> SimulationResult:
    """Run ``controller`` on the nonlinear plant along ``scenario`` (module docstring).

    Args:
        platform: The nominal platform (the plant's too, unless ``plant_platform``
            is given or the scenario has a payload).
        controller: A :class:`~stewart_l1.control.base.Controller`: ``reset()``
            first, then stepped at ``t_k = k dt``, ``k = 0..N``, ``N = round(duration / dt)``.
        scenario: Reference, initial state, payload and disturbance.
        duration: Simulated time [s] (default :func:`scenario_duration`).
        dt: Controller period [s] (default 1 ms, 1 kHz).
        substeps: RK4 plant steps per controller period (``h = dt / substeps``).
        plant: The plant's model (:data:`~stewart_l1.sim.plant.PLANTS`), both exact and
            equal to round-off: ``"pinocchio"`` (default, Pinocchio's dynamics of the
            URDF) or ``"virtual-work"`` (the closed-form model, several times faster).
        plant_platform: Plant platform override.
        actuator: Per-leg force gain and lag between the commanded and the applied leg
            forces (:class:`~stewart_l1.sim.actuator.Actuator`); ``None``: exact.
        check_workspace: Screen every sample against the workspace (the official
            ``Kinematics.check_workspace`` when the screen fails) and watch
            ``det(J_p)`` for sign changes (singularity crossings).
        workspace_check_every: Also run the official check every this many samples.
        progress: Progress bar on stderr (``None``: when stderr is a TTY).
        record_estimates: Record the controller's estimates per tick.
        metadata: Extra entries for the result metadata.
        compiled: Step the plant by its fused compiled calls (default), or through
            its methods (the readable reference, the same run to the bit). The
            controller keeps its own flag.
        fused: Run the periods after the first in the stepper's compiled driver
            when the controller offers its step as a kernel (default; see
            :func:`compiled_tick`), else one call at a time (the same run).

    Raises:
        SimulationSetupError: invalid duration, dt, substeps or plant.
        ControllerError: ``compiled`` is not a bool.
        SimulationDivergenceError: non-finite state/control, failed dynamics
            evaluation, or a pose outside the workspace (``exc.partial_result``
            holds the run up to the last good sample).
    """
    duration = scenario_duration(scenario, dt) if duration is None else duration
    plan = plan_run(duration, dt, substeps, plant, workspace_check_every)
    compiled = check_compiled(compiled)
    if plant_platform is None:
        plant_platform = platform if scenario.payload is None else Platform(scenario.plant_params(platform.params))
    model = make_plant(plan.plant, plant_platform, scenario.disturbance, actuator=actuator)
    recorder, stepper = _start(plan, scenario, controller, model, record_estimates, check_workspace, compiled)
    preload(*LOOP_KERNELS)  # (loaded before the timed loop: its time is the benchmark's on a first run too)
    meta = _metadata(plan, scenario, platform, plant_platform, {"compiled": compiled, **dict(metadata or {})}, actuator)
    show = sys.stderr.isatty() if progress is None else bool(progress)
    bar = ProgressBar(plan.duration, show, f"{scenario.name} ")
    try:
        wall, t_plant, t_ctrl, driven = _drive(plan, controller, stepper, recorder, bar.update if show else None, fused)
    except Divergence as d:
        bar.close(d.at)
        meta["actuator_limits"] = _limits(model, stepper, recorder, d.n_good, plan.dt)
        raise _divergence_error(d, stepper, recorder, meta) from None
    bar.close(plan.duration)
    meta.update(_timing(plan.duration, wall, t_plant, t_ctrl), plant_evaluations=model.evaluations)
    meta["loop_driver"] = LOOP_DRIVERS[driven]
    meta["actuator_limits"] = _limits(model, stepper, recorder, plan.n + 1, plan.dt)
    return recorder.result(meta)


def _start(
    plan: RunPlan, scenario: Scenario, controller: Controller, model: Plant, estimates: bool, check: bool, fast: bool
) -> tuple[Recorder, Stepper]:
    """Reset the controller; the run's recorder and the plant's stepper at the scenario's initial state."""
    t_arr = np.arange(plan.n + 1) * plan.dt
    controller.reset()
    ref, rate = scenario.reference(t_arr), scenario.reference_rate(t_arr)
    recorder = Recorder(t_arr, ref, rate, controller if estimates else None)
    x0 = (np.array(scenario.initial_pose, dtype=float), np.array(scenario.initial_rates, dtype=float))
    stepper = model.stepper(recorder.block, *x0, plan.h, plan.substeps, check, plan.check_every, fast)
    return recorder, stepper


def _limits(model: Plant, stepper: Stepper, recorder: Recorder, periods: int, dt: float) -> dict[str, Any]:
    """The run's :func:`~stewart_l1.sim.actuator.limit_report` (its first ``periods`` periods)."""
    lengths = recorder.arrays["leg_lengths"][:periods]
    return limit_report(model.params.limits, stepper.limit_stats, periods, dt, lengths)


def _timing(duration: float, wall: float, t_plant: float, t_ctrl: float) -> dict[str, Any]:
    """The wall-clock entries of a run's metadata (:data:`~stewart_l1.sim.result.TIMING_KEYS`)."""
    return {
        "wall_time_s": wall,
        "real_time_factor": duration / wall if wall > 0 else None,
        "time_plant_s": t_plant,
        "time_controller_s": t_ctrl,
        "time_other_s": wall - t_plant - t_ctrl,
    }


def _drive(
    plan: RunPlan,
    controller: Controller,
    stepper: Stepper,
    recorder: Recorder,
    update: Callable[[float], None] | None,
    fused: bool,
) -> tuple[float, float, float, bool]:
    """The loop of :func:`simulate`: every sample, the controller tick and the
    plant's period; after the first tick, when ``fused`` and both offer it,
    the stepper's compiled driver runs them chunk by chunk
    (:meth:`~stewart_l1.sim.plant.Stepper.run_ticks`, the same calls in the same
    order). Returns the wall time, the plant's and the controller's share [s]
    (the driver's chunks count as the plant's) and whether the driver ran.
    Raises :class:`~stewart_l1.sim.plant.Divergence`."""
    clock, t_plant, t_ctrl = time.perf_counter, 0.0, 0.0
    step, sample, advance, record = controller.step, stepper.sample, stepper.advance, recorder.record_estimates
    reference = recorder.arrays["reference"].copy()  # (rows of a private copy: what the controller does to one is lost)
    n, dt = plan.n, plan.dt
    tick: TickArgs | None = None
    driven, k = False, 0
    wall0 = t0 = clock()
    with np.errstate(all="ignore"):
        while k <= n:
            t = k * dt
            x = sample(k, t)  # the sample's dynamics (RK4 stage 1) and workspace checks
            if tick is not None:
                driven = True
                k, own = stepper.run_ticks(k, n, dt, tick, DRIVER_CHUNK)
                t3 = clock()
                t_plant += t3 - t0
                t0 = t3
                if update is not None:
                    update(k * dt)
                if own:  # (the controller kernel refused its inputs: step() raises the error)
                    tick = None
                continue
            t1 = clock()
            u = step(t, x, reference[k])
            t2 = clock()
            if type(u) is not np.ndarray or u.dtype is not _F64:
                u = np.asarray(u, dtype=float)
            if u.shape != (6,):
                raise control_failure(u, t, k)
            record(k)
            advance(k, t, u, k == n)  # leg forces, records, RK4 to the next sample
            t3 = clock()
            t_plant += (t1 - t0) + (t3 - t2)  # (the records and the checks of u count as plant time)
            t_ctrl += t2 - t1
            t0 = t3
            if update is not None:
                update(t + dt)
            if k == 0 and fused:
                tick = compiled_tick(controller, stepper, recorder, reference)
            k += 1
    return clock() - wall0, t_plant, t_ctrl, driven


def compiled_tick(controller: Any, stepper: Stepper, recorder: Recorder, reference: NDArray) -> TickArgs | None:
    """The controller's compiled tick (:meth:`~stewart_l1.control.base.Controller.compiled_tick`,
    after its first step) for the stepper's driver, or ``None`` (the Python
    loop): the stepper has no driver, the controller no compiled tick or a
    ``step()`` of its own (its ``compiled_tick`` says so: it is the controller's
    to know which step its kernel replaces), or the recorder copies its
    estimates attribute by attribute."""
    fn = getattr(controller, "compiled_tick", None)
    if not stepper.runs_ticks or not callable(fn):
        return None
    tick, rows = fn(), recorder.estimate_rows()
    if not isinstance(tick, CompiledTick) or tick.kind not in TICK_KINDS or rows is None:
        return None
    state, consts = tick.state, tick.constants
    for a in (state, consts):
        if not (type(a) is np.ndarray and a.dtype == _F64 and a.ndim == 1 and a.flags.c_contiguous):
            return None
    if not state.flags.writeable:
        return None
    est, src = rows
    at = 0
    if src is not None:  # the recorded buffer: a slice of the state the kernel updates
        at, rem = divmod(src.__array_interface__["data"][0] - state.__array_interface__["data"][0], 8)
        if rem or at < 0 or at + src.size > state.size or not src.flags.c_contiguous:
            return None
    return TickArgs(TICK_KINDS[tick.kind], state, consts, reference, est, at, controller)


def _divergence_error(
    d: Divergence, stepper: Stepper, recorder: Recorder, meta: dict[str, Any]
) -> SimulationDivergenceError:
    """The error of a diverged run, with the record up to the last good sample as ``partial_result``."""
    exc = SimulationDivergenceError(
        f"simulation diverged at t = {d.at:.6g} s ({d.reason}): {d.detail}",
        d.at,
        np.concatenate([stepper.pose, stepper.rates]),
        d.reason,
    )
    info = {"time": d.at, "reason": d.reason, "detail": d.detail}
    exc.partial_result = recorder.result({**meta, "diverged": info}, d.n_good)  # type: ignore[attr-defined]
    return exc


def run_pair(
    platform: Platform,
    scenario: Scenario | str,
    duration: float | None = None,
    dt: float = 1e-3,
    *,
    controllers: Sequence[str] | Mapping[str, Controller] = PAIR,
    design: str | DesignData = "model",
    gamma: float | None = None,
    compiled: bool = True,
    controller_options: Mapping[str, Any] | None = None,
    keep_divergence: bool = False,
    **options: Any,
) -> PairedRun:
    """Design once, build every controller, :func:`simulate` each along the same scenario.

    Args:
        platform: Nominal platform (the design's, and the plant's unless
            ``plant_platform`` is given or the scenario has a payload).
        scenario: A :class:`~stewart_l1.sim.scenarios.Scenario` or a shipped
            scenario name (placed at ``platform``'s home pose).
        duration, dt: See :func:`simulate`.
        controllers: Controller names (default MRAC and L1, the paper's pair),
            or name -> a :class:`~stewart_l1.control.base.Controller` already built.
        design: ``"model"`` or ``"paper"`` (:func:`~stewart_l1.sim.design.design_data`
            at the scenario's initial state), or the :class:`~stewart_l1.sim.design.DesignData`.
        gamma: Adaptation gain of every controller (default each one's).
        compiled: Compiled kernels (default) or the readable reference paths,
            for the controllers built here and for the plant stepping.
        controller_options: Extra constructor arguments of the controllers built here.
        keep_divergence: Keep a diverged run's record (and the error, in
            ``PairedRun.divergences``) and go on; default: raise it.
        **options: Passed to :func:`simulate` (``plant``, ``substeps``,
            ``plant_platform``, ``actuator``, ``progress``, ``record_estimates``, ...).

    Raises:
        SimulationSetupError: an unknown controller, scenario or option.
        SimulationDivergenceError: a run diverged (unless ``keep_divergence``).
    """
    if isinstance(scenario, str):
        scenario = make_scenario(scenario, home=platform.params.home_pose)
    dd = design if isinstance(design, DesignData) else design_data(platform, scenario, source=design)
    extra = dict(controller_options or {})
    if isinstance(controllers, Mapping):
        built = dict(controllers)
    else:
        built = make_controllers(dd, tuple(controllers), gamma, dt, compiled=compiled, **extra)
    results, divergences = {}, {}
    for name, ctrl in built.items():
        meta = {
            "controller": name,
            "gamma": gamma if gamma is not None else controller_default_gamma(name),
            "design": dd.to_dict(),
            "controller_options": {k: repr(v) for k, v in extra.items()},
            "controller_compiled": getattr(ctrl, "compiled", None),
        }
        try:
            results[name] = simulate(
                platform, ctrl, scenario, duration, dt, metadata=meta, compiled=compiled, **options
            )
        except SimulationDivergenceError as exc:
            if not keep_divergence:
                raise
            results[name], divergences[name] = exc.partial_result, exc  # type: ignore[attr-defined]
    return PairedRun(scenario, dd, results, built, divergences)


def run_scenario(
    platform: Platform,
    controller: str,
    scenario: Scenario | str,
    duration: float | None = None,
    dt: float = 1e-3,
    **options: Any,
) -> SimulationResult:
    """One controller's run: :func:`run_pair` with ``controllers=(controller,)``
    (``"l1"`` or ``"mrac"``; the other arguments are :func:`run_pair`'s:
    ``gamma``, ``design``, ``compiled``, ``controller_options``, and
    :func:`simulate`'s ``plant``, ``substeps``, ``progress``, ``check_workspace``, ...)."""
    return run_pair(platform, scenario, duration, dt, controllers=(controller,), **options)[controller]
