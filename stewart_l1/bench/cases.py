"""The cases of the benchmark suite: zero-argument callables and what they time.

Stage of the data flow: every stage -> **benchmarks** (timed by
:mod:`stewart_l1.bench.harness`). A :class:`Case` is a callable ``fn`` that
does ``divisor`` units of ``per`` (a call, a pose, a simulated second), with
a stable ``key`` the targets of the harness refer to. Every case is built for
one platform (any parameter set); context rows that cannot be built on this
machine (MuJoCo or the MJCF exporter absent, a robot of example-robot-data
missing) are returned as skipped, with the reason.
"""

from __future__ import annotations

import tracemalloc
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pinocchio as pin

from ..dynamics.virtual_work import virtual_work_dynamics
from ..identification import MultiSine, RigidBody, identify, regressor, synthesize
from ..kernels.plant import forward as plant_forward_kernel
from ..model.params import PlatformParams
from ..platform import Platform, load_platform
from ..sim import CompiledPlant, SimulationResult, design_data, make_controllers, plan_run, platform_scenario, run_pair
from ..workspace.benchmark import atlas_case, classification_case
from .derivatives_case import derivative_benchmark_case

__all__ = ["Case", "build_cases", "closed_loop_case", "controller_step_case", "mujoco_forward_case"]


@dataclass
class Case:
    """One timed case.

    Attributes:
        key: Stable identifier (the targets of :func:`stewart_l1.bench.harness.check_targets` use it).
        name: Row label.
        group: Family (``"floor"``, ``"pinocchio"``, ``"virtual-work"``, ``"control"``, ``"context"``, ...).
        fn: The zero-argument callable timed.
        per: What one unit is (``"call"``, ``"pose"``, ``"simulated s"``).
        divisor: Units per call of ``fn``.
        extra: Case-specific numbers (batch size, memory, run options).
        max_rounds: Time it in at most this many rounds (a case of seconds), or every round.
    """

    key: str
    name: str
    group: str
    fn: Callable[[], Any]
    per: str = "call"
    divisor: float = 1.0
    extra: dict[str, Any] = field(default_factory=dict)
    max_rounds: int | None = None


def build_cases(
    params: PlatformParams | None = None, quick: bool = False, tiny: bool = False
) -> tuple[list[Case], list[dict[str, str]]]:
    """The suite for the platform of ``params`` (default the shipped one):
    ``(cases, skipped)``, ``skipped`` a list of ``{"name", "reason"}``.

    Args:
        params: The platform's parameters.
        quick: Shorter closed-loop runs, no N = 1e5 batch.
        tiny: The target cases only (for ``stewart-l1 reproduce``).
    """
    plat = load_platform(params)
    cases, skipped = _pinocchio_cases(plat, tiny)
    mj, reason = mujoco_forward_case(plat.params)
    if mj is None:
        skipped.append({"name": "context: mujoco.mj_forward on the MJCF export", "reason": reason})
    else:
        cases.append(Case("mj_forward", "context: mujoco.mj_forward on the MJCF export", "context", mj))
    cases += _kinematics_cases(plat, tiny)
    cases += _virtual_work_cases(plat, quick, tiny)
    cases += _control_cases(plat)
    if not tiny:
        from .cueing_cases import cueing_cases  # (imports stewart_l1.cueing: JSBSim, OSQP, control)

        cases += [Case(*row) for row in cueing_cases(plat, quick)]
        cases += _derivative_cases(plat)
        cases += _identification_cases(plat.params)
        cases += _workspace_cases(quick)
        for name in ("panda", "ur5", "talos"):
            rows, why = _erd_cases(name)
            cases += rows
            if why:
                skipped.append({"name": f"context: example-robot-data {name}", "reason": why})
    return cases, skipped


def _state(plat: Platform) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A pose near home, a twist and leg forces (seeded)."""
    rng = np.random.default_rng(7)
    pose = plat.params.home_pose + rng.uniform(-1, 1, 6) * [0.05, 0.05, 0.05, 0.1, 0.1, 0.1]
    return pose, rng.normal(size=6) * 0.3, rng.normal(size=6) * 100 + 300


def _pinocchio_cases(plat: Platform, tiny: bool) -> tuple[list[Case], list[dict[str, str]]]:
    pose, twist, tau = _state(plat)
    kin, dyn, model = plat.kinematics, plat.dynamics, plat.chain.model
    q, v = kin.configuration(pose), kin.velocity(pose, twist)
    data = model.createData()
    cases = [
        Case(
            "floor",
            f"floor: crba + nonLinearEffects ({model.nv}-dof tree)",
            "floor",
            lambda: (pin.crba(model, data, q), pin.nonLinearEffects(model, data, q, v)),
        ),
        Case(
            "tsd_documented",
            "Platform.task_space_dynamics(pose, twist), as documented (C lazy)",
            "pinocchio",
            lambda: plat.task_space_dynamics(pose, twist),
        ),
        Case("tsd", "task-space M, Cxd, G (Pinocchio)", "pinocchio", lambda: dyn.evaluate(pose, twist, False)),
        Case(
            "fd", "task-space forward dynamics (Pinocchio)", "pinocchio", lambda: dyn.forward_dynamics(pose, twist, tau)
        ),
    ]
    if tiny:
        return cases, []
    cases.append(
        Case(
            "tsd_C",
            "task-space M, C, Cxd, G (Pinocchio, with C matrix)",
            "pinocchio",
            lambda: dyn.evaluate(pose, twist, True),
        )
    )
    tau_full = np.zeros(model.nv)
    tau_full[plat.chain.idx_v_act] = tau
    cms, cdata, cds = plat.chain.constraint_models, model.createData(), plat.chain.constraint_datas()
    pin.initConstraintDynamics(model, cdata, cms, cds)
    prox = pin.ProximalSettings(1e-12, 1e-12, 10)
    ldata, lcds = model.createData(), plat.chain.constraint_datas()
    pin.computeJointMinimalOrdering(model, ldata, cms)
    cases += [
        Case(
            "constraint_dynamics",
            "pin.constraintDynamics (given q, v)",
            "pinocchio",
            lambda: pin.constraintDynamics(model, cdata, q, v, tau_full, cms, cds, prox),
        ),
        Case(
            "constraint_dynamics_pose",
            "pin.constraintDynamics incl. closed-chain q, v from the pose",
            "pinocchio",
            lambda: dyn.constraint_dynamics(pose, twist, tau),
        ),
        Case(
            "lcaba",
            "pin.lcaba (given q, v)",
            "pinocchio",
            lambda: pin.lcaba(model, ldata, q, v, tau_full, cms, lcds, prox),
        ),
    ]
    return cases, []


def mujoco_forward_case(params: PlatformParams) -> tuple[Callable[[], Any] | None, str]:
    """One ``mujoco.mj_forward`` on the MJCF export of ``params`` (the context
    row of the forward-dynamics target), from
    ``stewart_l1.bench.mjcf_case.mjcf_forward_case``: ``(callable, "")``, or
    ``(None, reason)`` when MuJoCo or the exporter is absent."""
    try:
        import mujoco  # noqa: F401 - only whether it imports
    except ImportError:
        return None, "mujoco is not installed"
    try:
        from . import mjcf_case as mjcf  # the MJCF exporter's case (a test dependency of MuJoCo)
    except ImportError:
        return None, "this stewart-l1 has no MJCF exporter (stewart_l1.model.mjcf)"
    make = getattr(mjcf, "mjcf_forward_case", None)
    if make is None:
        return None, "stewart_l1.model.mjcf has no mjcf_forward_case"
    try:
        return make(params), ""
    except ImportError as exc:
        return None, f"mujoco: {exc}"


def _kinematics_cases(plat: Platform, tiny: bool) -> list[Case]:
    pose, twist, _ = _state(plat)
    kin = plat.kinematics
    cases = [
        Case(
            "chain_state",
            "closed-chain state q, S, drift (compiled kernel)",
            "kinematics",
            lambda: kin.chain_state(pose, twist),
        )
    ]
    if tiny:
        return cases
    lengths = kin.leg_lengths(pose)
    return cases + [
        Case(
            "ik_numpy", "inverse kinematics: closed q from pose (NumPy)", "kinematics", lambda: kin.configuration(pose)
        ),
        Case("fk_newton", "forward kinematics: Newton to 1e-12", "kinematics", lambda: kin.forward(lengths)),
    ]


def _virtual_work_cases(plat: Platform, quick: bool, tiny: bool) -> list[Case]:
    params = plat.params
    pose, twist, tau = _state(plat)
    plant = CompiledPlant(plat)
    consts, scratch, out, zero = plant.constants, plant.scratch, np.empty(6), np.zeros(6)
    cases = [
        Case(
            "plant_fd",
            "compiled plant forward dynamics (CompiledPlant.forward_dynamics)",
            "virtual-work",
            lambda: plant.forward_dynamics(pose, twist, tau),
        ),
        Case(
            "plant_fd_kernel",
            "compiled plant forward dynamics: the kernel alone (arguments ready)",
            "virtual-work",
            lambda: plant_forward_kernel(pose, twist, tau, zero, consts, scratch, out),
        ),
    ]
    if not tiny:
        cases.append(
            Case(
                "vw_single",
                "virtual work M, Cxd, G (one pose)",
                "virtual-work",
                lambda: virtual_work_dynamics(params, pose, twist),
                "pose",
            )
        )
    rng = np.random.default_rng(11)
    sizes = (10_000,) if tiny else (1, 100, 10_000) if quick else (1, 100, 10_000, 100_000)
    for n in sizes:
        poses = params.home_pose + rng.uniform(-1, 1, (n, 6)) * [0.1, 0.1, 0.1, 0.2, 0.2, 0.2]
        twists = rng.normal(size=(n, 6)) * 0.3
        extra: dict[str, Any] = {"N": n}
        if n >= 100_000:
            tracemalloc.start()
            virtual_work_dynamics(params, poses, twists)
            extra["peak_memory_MB"] = tracemalloc.get_traced_memory()[1] / 1e6
            tracemalloc.stop()
        cases.append(
            Case(
                f"vw_batch_{n}",
                f"virtual work M, Cxd, G batched, N = {n}",
                "virtual-work",
                (lambda p=poses, t=twists: virtual_work_dynamics(params, p, t)),
                "pose",
                float(n),
                extra,
            )
        )
        if n == 100 and not tiny:  # (the body-by-body reference: per pose the same at any N)
            cases.append(
                Case(
                    "vw_batch_numpy_100",
                    f"virtual work M, Cxd, G batched, N = {n} (NumPy reference back-end)",
                    "virtual-work",
                    (lambda p=poses, t=twists: virtual_work_dynamics(params, p, t, compiled=False)),
                    "pose",
                    float(n),
                    {"N": n},
                )
            )
    return cases


def _derivative_cases(plat: Platform) -> list[Case]:
    """The exact derivatives against one forward dynamics at the same state
    (:func:`stewart_l1.bench.derivatives_case.derivative_benchmark_case`)."""
    c = derivative_benchmark_case(plat)
    return [
        Case(
            "deriv_fd",
            "derivatives: the reference, one forward dynamics (Pinocchio)",
            "derivatives",
            c["forward_dynamics"],
        ),
        Case(
            "deriv_forward", "derivatives: forward A, B, B_F (exact tangent)", "derivatives", c["forward_derivatives"]
        ),
        Case(
            "deriv_inverse",
            "derivatives: inverse d tau/d(X, V, A, F) (exact tangent)",
            "derivatives",
            c["inverse_derivatives"],
        ),
    ]


def _identification_cases(params: PlatformParams) -> list[Case]:
    """The regressor at 4000 samples and a whole identification of a 20 s log at 200 Hz."""
    freq = 0.19 + 0.07 * np.arange(18).reshape(6, 3)
    amp = np.array([0.04, 0.04, 0.03, 0.08, 0.08, 0.1])[:, None] / 3 * np.ones((6, 3))
    traj = MultiSine(params.home_pose, freq, amp, 0 * amp, 20.0).sample(200.0)
    payload = RigidBody(40.0, [0.04, -0.02, 0.15], [1.8, 1.5, 1.0, 0.05, -0.08, 0.03])
    log = synthesize(params, traj, payload, seed=1)
    X, V, A = MultiSine(params.home_pose, freq, amp, 0 * amp, 20.0).motion(traj.t)
    n = float(len(traj.t))
    return [
        Case(
            "id_regressor",
            "identification regressor (15 parameters)",
            "identification",
            lambda: regressor(params, X, V, A),
            "sample",
            n,
            {"N": int(n)},
        ),
        Case(
            "identify",
            "identify: 20 s log at 200 Hz (filter, fit, validation)",
            "identification",
            lambda: identify(log, params),
            "call",
            1.0,
            {"N": int(n)},
        ),
    ]


def _control_cases(plat: Platform) -> list[Case]:
    cases = [Case("l1_step", "L1 controller step", "control", controller_step_case(plat))]
    duration = 1.0  # (in every mode: a run's setup is part of the time, so a shorter run reads slower per second)
    for plant, key, label in (
        ("virtual-work", "loop_compiled", "compiled virtual-work plant"),
        ("pinocchio", "loop_pinocchio", "Pinocchio plant"),
    ):
        fn, extra = closed_loop_case(plat, duration, plant=plant)
        cases.append(Case(key, f"closed loop L1, 1 kHz, RK4 ({label})", "control", fn, "simulated s", duration, extra))
    return cases


def _workspace_cases(quick: bool) -> list[Case]:
    """The workspace atlas's cases (:mod:`stewart_l1.workspace.benchmark`, on
    the paper's platform): 1e6 poses per call (1e5 with ``quick``; the target
    is per pose), in three rounds only (a call takes seconds)."""
    n = 100_000 if quick else 1_000_000
    out = []
    for key, make in (
        ("ws_classify", lambda: classification_case(n)),
        ("ws_classify_capability", lambda: classification_case(n, capability=True)),
        ("ws_atlas", lambda: atlas_case(48 if quick else 64)),
    ):
        name, group, per, fn, divisor, extra = make()
        out.append(Case(key, name, group, fn, per, divisor, extra, max_rounds=3))
    return out


def _erd_cases(name: str) -> tuple[list[Case], str]:
    try:
        import example_robot_data as erd

        robot = erd.load(name)
    except Exception as exc:  # noqa: BLE001 - a robot that does not load is reported as skipped
        return [], f"{type(exc).__name__}: {exc}"
    model = robot.model
    data = model.createData()
    q = pin.neutral(model)
    v = np.zeros(model.nv)
    tau = np.zeros(model.nv)
    return [
        Case(f"crba_{name}", f"context: crba on {name} (nv = {model.nv})", "context", lambda: pin.crba(model, data, q)),
        Case(
            f"aba_{name}",
            f"context: aba on {name} (nv = {model.nv})",
            "context",
            lambda: pin.aba(model, data, q, v, tau),
        ),
    ], ""


def controller_step_case(platform: Platform, controller: str = "l1", ticks: int = 500) -> Callable[[], Any]:
    """One controller step at a realistic state, as a zero-argument callable.

    A closed-loop run of the ``"step"`` scenario on the virtual-work plant
    (``ticks`` periods at 1 kHz) records the sampled states and references;
    each call steps the (identical, deterministic) controller once along that
    record, so every call is a genuine closed-loop step with the estimates and
    the filter where they were in the run (stepping at a frozen state instead
    would drive the estimates to unrealistic values). After ``ticks`` calls the
    controller is reset and the record replayed (the reset and the first-step
    initialisation, once per ``ticks`` calls, are part of the time). The
    record's ``(t, x, r)`` are made once, as arrays of their own (a closed
    loop's plant hands the controller a fresh state): a call costs the step and
    one list lookup, not the slicing of the record.
    """
    dt = 1e-3
    scenario = platform_scenario(platform.params, "step")  # the platform's own step, as simulate runs it
    pair = run_pair(
        platform, scenario, ticks * dt, dt, controllers=(controller,), plant="virtual-work",
        progress=False, record_estimates=False,
    )  # fmt: skip
    run, ctrl = pair[controller], pair.controllers[controller]
    rows = [(i * dt, run.state[i].copy(), run.reference[i].copy()) for i in range(ticks)]
    step = ctrl.step
    ctrl.reset()
    k = [0]

    def call() -> Any:
        i = k[0]
        if i == ticks:
            ctrl.reset()
            i = 0
        k[0] = i + 1
        t, x, r = rows[i]
        return step(t, x, r)

    return call


def closed_loop_case(
    platform: Platform,
    duration: float,
    *,
    plant: str = "virtual-work",
    controller: str = "l1",
    dt: float = 1e-3,
) -> tuple[Callable[[], Any], dict[str, Any]]:
    """A callable that runs ``duration`` simulated seconds of the closed loop
    (the ``"step"`` scenario, RK4 with one step per period, workspace checks
    on, estimates recorded: a normal :func:`simulate` run), and its
    description.

    The design and the controller are built once; every call resets the
    controller and simulates (the time of one call is the wall time of
    ``duration`` simulated seconds, the run's setup included).
    """
    plan_run(duration, dt, 1, plant)  # bad options fail here, not at the first call
    scenario = platform_scenario(platform.params, "step")  # the platform's own step, as simulate runs it
    design = design_data(platform, scenario)
    built = make_controllers(design, (controller,), dt=dt)  # once: a call times the run, not the design

    def call() -> SimulationResult:
        return run_pair(
            platform, scenario, duration, dt, controllers=built, design=design, plant=plant, progress=False
        )[controller]

    extra = {
        "controller": controller,
        "rate_hz": 1.0 / dt,
        "integrator": "rk4",
        "substeps": 1,
        "plant": plant,
        "scenario": scenario.name,
        "duration_s": duration,
    }
    return call, extra
