"""The plant family of the closed-loop simulation: its base, and the steppers that drive it.

Stage of the data flow: task-space dynamics -> **simulation** (plants) -> loop.

A plant integrates the task-space forward dynamics of the closed chain
(world-twist coordinates ``V``)::

    M(X) a + Cxd(X, V) + G(X) = J_p^T tau + F_ext,      a = d/dt V,

in the paper's Euler-rate coordinates ``x = [X; Xdot_e]`` (``V = T(X)
Xdot_e``): ``d/dt X = Xdot_e``, ``d/dt Xdot_e = T^-1 (a - Tdot Xdot_e)``, by
classical RK4 with the leg forces ``tau`` held over each step. Two back-ends
(:data:`PLANTS`), two models of the same closed chain, both exact (they agree
to round-off, tested), one file each:

* ``"pinocchio"``: :class:`~stewart_l1.sim.plant_pinocchio.PinocchioPlant`,
  Pinocchio's closed-chain task-space dynamics of the URDF;
* ``"virtual-work"``: :class:`~stewart_l1.sim.plant_compiled.CompiledPlant`,
  the closed-form virtual-work model, one compiled call per controller period
  (``stewart-l1 bench`` gives the speed of each).

Both derive from :class:`Plant`, which holds what they share (the maps, the
acceleration from an evaluation, the workspace check, the choice of stepper);
each supplies its evaluation, its RK4 step, its energy and its
:class:`FusedStepper`. :func:`stewart_l1.sim.loop.make_plant` builds one by
name and :func:`stewart_l1.sim.loop.simulate` drives it only through
:meth:`Plant.stepper`: the fused compiled calls (``compiled=True``) or the
readable :class:`MethodStepper` through the plant's methods.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..conventions import SIMULATION_EULER_COS_MIN, check_vector
from ..dynamics.reference import leg_friction_forces
from ..dynamics.result import TaskSpaceDynamics
from ..exceptions import NumericalError, PoseError, SingularPoseError, StewartL1Error
from ..kernels.linalg import all_finite, det6
from ..kernels.plant import (
    ADV_CONTROL,
    ADV_EULER,
    ADV_LEG_FORCES,
    ADV_NONFINITE,
    ADV_SAMPLE,
    ADV_STAGE,
    actuate,
    limit_leg_forces,
    rates_accel,
    workspace_screen,
)
from ..kernels.plant import leg_forces as kernel_leg_forces
from ..kernels.rotation import trig, twist_from_rates
from ..kernels.virtual_work import NONFINITE, UJOINT_SINGULAR, ZERO_LEG
from ..model.kernel_constants import constants_record
from ..model.kinematics import LegState

if TYPE_CHECKING:
    from ..model.params import PlatformParams
    from ..platform import Platform
    from .actuator import Actuator
    from .scenarios import Disturbance

__all__ = [
    "PLANTS",
    "PLANT_MODELS",
    "Divergence",
    "FusedStepper",
    "MethodStepper",
    "Plant",
    "Stepper",
    "TickArgs",
    "advance_failure",
    "check_sample_workspace",
    "control_failure",
    "singularity_crossing",
    "status_error",
    "vec6",
]

_ZERO6 = np.zeros(6)
_F64 = np.dtype(np.float64)

#: Plant back-ends (the first is the default of :func:`stewart_l1.sim.loop.simulate`).
PLANTS = ("pinocchio", "virtual-work")

#: What each back-end computes (for the run metadata).
PLANT_MODELS = {
    "pinocchio": "Pinocchio closed-chain task-space dynamics (S^T crba S; rnea, in the RK4 stages nonLinearEffects), "
    "stewart_l1.dynamics.pinocchio_dynamics; RK4 stages in stewart_l1.kernels.pinocchio_plant",
    "virtual-work": "compiled virtual-work model, exact legs (universal-joint spin), stewart_l1.kernels.virtual_work",
}


class Divergence(Exception):
    """Raised by a :class:`Stepper` when the plant leaves the finite, physical
    state space (the loop turns it into a
    :class:`~stewart_l1.exceptions.SimulationDivergenceError`).

    Attributes:
        reason: Short reason (``"left workspace"``, ...).
        detail: One line of detail.
        at: Simulation time [s].
        n_good: Number of good samples before the failure.
    """

    def __init__(self, reason: str, detail: str, at: float, n_good: int):
        super().__init__(reason)
        self.reason, self.detail, self.at, self.n_good = reason, detail, at, n_good


class Stepper(ABC):
    """Steps one run of a plant from sample to sample (made by :meth:`Plant.stepper`).

    :meth:`sample` evaluates and checks sample ``k`` at time ``t`` and returns
    the sampled state ``x = [X; Xdot_e]`` (12); :meth:`advance` maps the
    controller output ``u`` to leg forces, writes row ``k`` of the records and
    (unless ``final``) integrates to sample ``k + 1``. Both raise
    :class:`Divergence`. :attr:`pose` and :attr:`rates` are the current state;
    :attr:`limit_stats` (5, 6) the actuator-limit statistics of the periods so far
    (rows :data:`~stewart_l1.kernels.plant.LIMIT_STATS`). Two kinds:
    :class:`MethodStepper` (the readable one, through the plant's methods) and
    :class:`FusedStepper` (each back-end's compiled calls).
    """

    @property
    @abstractmethod
    def pose(self) -> NDArray[np.float64]:
        """The current pose (6) [m, rad] (a copy)."""

    @property
    @abstractmethod
    def rates(self) -> NDArray[np.float64]:
        """The current Euler pose rates (6) [m/s, rad/s] (a copy)."""

    #: Actuator-limit statistics of the periods so far (5, 6) (a view the stepper's kernels fill).
    limit_stats: NDArray[np.float64]

    @abstractmethod
    def sample(self, k: int, t: float) -> NDArray[np.float64]:
        """Evaluate and check sample ``k`` at ``t`` [s]; the sampled state (12)."""

    @abstractmethod
    def advance(self, k: int, t: float, u: NDArray[np.float64], final: bool) -> None:
        """Leg forces from ``u``, row ``k`` of the records, and (unless ``final``) the step to ``k + 1``."""

    #: Whether :meth:`run_ticks` runs the controller's compiled ticks and the
    #: plant's periods in one compiled driver (:mod:`stewart_l1.kernels.closed_loop`).
    runs_ticks: ClassVar[bool] = False

    def run_ticks(self, k: int, n: int, dt: float, tick: TickArgs, max_ticks: int) -> tuple[int, bool]:
        """Periods ``k, k + 1, ...`` (sample ``k`` checked by :meth:`sample`) of
        a run of ``n + 1`` samples at the period ``dt`` [s], each the
        controller's compiled tick (:class:`TickArgs`), its estimates' row and
        :meth:`advance`, at most ``max_ticks`` of them. Returns the next sample
        for :meth:`sample` (``n + 1``: the end) and whether its tick is the
        caller's (the controller kernel refused its inputs: ``step()`` raises
        the error). Raises :class:`Divergence` (a failed period)."""
        raise NotImplementedError(f"{type(self).__name__} has no compiled driver")


@dataclass(frozen=True)
class TickArgs:
    """A controller's compiled tick as :meth:`Stepper.run_ticks` passes it on
    (:class:`~stewart_l1.control.base.CompiledTick` resolved for the driver kernel).

    Attributes:
        kind: Index of the kernel (:data:`~stewart_l1.control.base.TICK_KINDS`).
        state, constants: The controller's buffers (the state updated in place).
        ref: (n + 1, 6) reference rows.
        est: (n + 1, m) the estimates' record (m may be 0).
        est_at: Offset of the recorded estimates in ``state``.
        controller: The controller (its clock is set after every chunk).
    """

    kind: int
    state: NDArray[np.float64]
    constants: NDArray[np.float64]
    ref: NDArray[np.float64]
    est: NDArray[np.float64]
    est_at: int
    controller: Any


def status_error(status: int) -> Exception:
    """The exception of a failed evaluation with kernel status ``status``
    (a code of :mod:`stewart_l1.kernels.virtual_work`, or a non-positive-definite ``M``)."""
    if status == ZERO_LEG:
        return PoseError("a leg has zero length (base and platform anchors coincide)")
    if status == UJOINT_SINGULAR:
        return SingularPoseError(
            "a universal joint is at its singularity (leg along the joint's first axis), cos(q2) = 0"
        )
    if status == NONFINITE:
        return NumericalError("the state has a NaN or inf entry", "state")
    return np.linalg.LinAlgError("the task-space mass matrix is not positive definite")


def vec6(value: ArrayLike, name: str) -> NDArray[np.float64]:
    """A float (6,) array: the input itself when it already is one (the hot
    path: the kernels check finiteness; a read-only one copied, as numba
    specialises a kernel on the flag), else the checked copy of
    :func:`~stewart_l1.conventions.check_vector`."""
    if type(value) is np.ndarray and value.dtype is _F64 and value.shape == (6,):
        return value if value.flags.writeable else value.copy()
    return check_vector(value, 6, name)


class Plant(ABC):
    """A plant back-end (module docstring): what every back-end shares.

    The base holds the plant's compiled constants (the workspace-screen
    limits, the disturbance, the actuators: :func:`stewart_l1.model.kernel_constants.constants_record`)
    and does, on any back-end's evaluation, the maps (:meth:`twist`,
    :meth:`leg_forces`), the acceleration (:meth:`accel_from`,
    :meth:`acceleration`), the workspace check (:meth:`check_workspace`) and
    the choice of stepper (:meth:`stepper`). A back-end supplies its
    evaluation (:meth:`evaluate`), its RK4 step (:meth:`rk4_step`), its energy
    (:meth:`energy`) and its fused stepper (:attr:`stepper_class`).

    Args:
        params: The plant's parameters (with any payload already applied).
        disturbance: External wrench schedule, or ``None``.
        actuator: Leg actuator model between commanded and applied leg forces
            (:class:`~stewart_l1.sim.actuator.Actuator`), or ``None`` (exact).
        exact_legs: Whether the constants carry the exact leg model
            (universal-joint spin) or Tsai's.

    Attributes:
        backend: The back-end name (one of :data:`PLANTS`).
        params: The plant's parameters.
        disturbance, actuator: As given.
        constants: The compiled constant record.
        evaluations: Dynamics evaluations so far.
    """

    #: The back-end name (one of :data:`PLANTS`).
    backend: ClassVar[str]
    #: The back-end's :class:`FusedStepper`, made by :meth:`stepper` with the plant first and the same arguments.
    stepper_class: ClassVar[type[FusedStepper]]

    def __init__(
        self,
        params: PlatformParams,
        disturbance: Disturbance | None,
        actuator: Actuator | None,
        exact_legs: bool = True,
    ):
        self.params = params
        self.disturbance = disturbance
        self.actuator = actuator
        self.evaluations = 0
        options: dict[str, Any] = {}
        if disturbance is not None:
            options.update(wrench=disturbance.wrench, wrench_on=disturbance.start, wrench_off=disturbance.stop)
        if actuator is not None:
            options.update(actuator_gain=actuator.gain, actuator_time_constant=actuator.time_constant)
        self.constants = constants_record(params, exact_legs, **options)
        self._cs = np.empty(6)  # (scratch of the maps: the pose's cosines and sines)
        self._L = np.empty((6, 6))

    @property
    @abstractmethod
    def platform(self) -> Platform:
        """The plant's platform (for the official workspace check)."""

    # -- what a back-end supplies ----------------------------------------------

    @abstractmethod
    def evaluate(self, pose: NDArray[np.float64], rates: NDArray[np.float64]) -> TaskSpaceDynamics:
        """World-twist terms (no Coriolis matrix) at ``(pose, T rates)``."""

    @abstractmethod
    def rk4_step(
        self,
        t: float,
        pose: NDArray[np.float64],
        rates: NDArray[np.float64],
        tau: NDArray[np.float64],
        h: float,
        dyn: TaskSpaceDynamics | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """One classical RK4 step of ``[X; Xdot_e]`` over ``h`` [s] with ``tau``
        held (``dyn``: an evaluation at ``(pose, rates)`` the back-end may reuse)."""

    @abstractmethod
    def energy(self, pose: ArrayLike, rates: ArrayLike) -> tuple[float, float]:
        """``(kinetic, potential)`` energy [J] of the closed chain."""

    # -- shared ------------------------------------------------------------------

    def twist(self, pose: ArrayLike, rates: ArrayLike) -> NDArray[np.float64]:
        """World twist ``T(X) Xdot_e`` [m/s, rad/s]."""
        out = np.empty(6)
        trig(vec6(pose, "pose"), self._cs)
        twist_from_rates(self._cs, vec6(rates, "rates"), out)
        return out

    def leg_forces(self, pose: ArrayLike, u: ArrayLike, J_p: ArrayLike) -> NDArray[np.float64]:
        """``tau = (J_p T)^-T u``: leg forces [N] from the Euler-coordinate generalized force ``u``.

        Raises:
            numpy.linalg.LinAlgError: ``J_p T`` is singular.
        """
        tau = np.empty(6)
        trig(vec6(pose, "pose"), self._cs)
        if not kernel_leg_forces(np.ascontiguousarray(J_p, dtype=float), self._cs, vec6(u, "u"), tau):
            raise np.linalg.LinAlgError("J_p T is singular")
        return tau

    def wrench(self, t: float) -> NDArray[np.float64]:
        """The disturbance wrench at ``t`` [s] (zero when off) [N, N m]."""
        w = None if self.disturbance is None else self.disturbance.at(t)
        return _ZERO6 if w is None else np.ascontiguousarray(w, dtype=float)

    def accel_from(
        self,
        dyn: TaskSpaceDynamics,
        t: float,
        pose: NDArray[np.float64],
        rates: NDArray[np.float64],
        tau: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        """``d/dt Xdot_e`` from an evaluation ``dyn`` at ``(pose, rates)`` under
        leg forces ``tau`` [N] and the disturbance at ``t`` [s].

        Raises:
            numpy.linalg.LinAlgError: the mass matrix is not positive definite.
        """
        a = np.empty(6)
        trig(vec6(pose, "pose"), self._cs)
        wrench = self.wrench(t)
        if self.params.has_friction:  # the legs' friction J_p^T F_f(l_dot), as the fused kernels
            wrench = wrench - dyn.J_p.T @ leg_friction_forces(self.params, dyn.J_p, dyn.twist)
        status = rates_accel(
            self._cs, vec6(rates, "rates"), vec6(tau, "tau"), wrench, dyn.M, dyn.Cxd, dyn.G,
            dyn.J_p, self._L, a,
        )  # fmt: skip
        if status:
            raise status_error(status)
        return a

    def acceleration(
        self, t: float, pose: NDArray[np.float64], rates: NDArray[np.float64], tau: NDArray[np.float64]
    ) -> NDArray[np.float64]:
        """``d/dt Xdot_e`` at ``(pose, rates)`` under leg forces ``tau`` [N] and the disturbance at ``t``."""
        return self.accel_from(self.evaluate(pose, rates), t, pose, rates, tau)

    def screen(self, pose: NDArray[np.float64], dyn: TaskSpaceDynamics) -> tuple[bool, float]:
        """The compiled workspace screen at ``pose`` from an evaluation there, and ``det(J_p)``."""
        J_p = np.ascontiguousarray(dyn.J_p)
        inside = workspace_screen(float(pose[2]), np.ascontiguousarray(dyn.leg_lengths), J_p, self.constants[0])
        return bool(inside), float(det6(J_p))

    def check_workspace(self, pose: NDArray[np.float64], dyn: TaskSpaceDynamics, full: bool = True) -> float:
        """Workspace check at ``pose``, reusing the leg data of an evaluation there.

        The compiled screen of the criteria of
        :meth:`~stewart_l1.model.kinematics.Kinematics.check_workspace` runs
        first (:meth:`screen`); the official check runs when the screen fails
        (it then decides, and raises its own error) or when ``full`` is set
        (the backstop).

        Returns:
            ``det(J_p)`` (its sign tells on which side of the singular surface
            the pose lies; the loop watches it for crossings).

        Raises:
            PoseError: the pose is outside the workspace.
        """
        inside, det = self.screen(pose, dyn)
        if full or not inside:
            self.platform.kinematics.check_workspace(pose, LegState.from_jacobian(dyn.leg_lengths, dyn.J_p))
        return det

    def stepper(
        self,
        records: NDArray[np.float64],
        pose: NDArray[np.float64],
        rates: NDArray[np.float64],
        h: float,
        substeps: int,
        check_workspace: bool,
        check_every: int,
        compiled: bool = True,
    ) -> Stepper:
        """A :class:`Stepper` for one run writing into ``records`` (8, n, 6):
        the back-end's fused compiled calls (default) or, with ``compiled=False``,
        the readable :class:`MethodStepper` through this interface (the same
        arithmetic: the tests hold the two runs equal to the bit)."""
        cls = self.stepper_class if compiled else MethodStepper
        return cls(self, records, pose, rates, h, substeps, check_workspace, check_every)


def control_failure(u: object, t: float, k: int) -> Divergence:
    """The divergence of a controller that returned a non-finite ``u``."""
    return Divergence("non-finite control", f"controller returned {u!r}", t, k)


def singularity_crossing(det_prev: float, det: float, t: float, k: int) -> Divergence:
    """The divergence of a sign change of ``det(J_p)`` between two samples."""
    return Divergence(
        "crossed a singularity",
        f"det(J_p) changed sign since the previous sample ({det_prev:.3g} -> {det:.3g}): "
        "the platform passed through a singular configuration",
        t,
        k,
    )


def check_sample_workspace(platform: Platform, pose: NDArray, lengths: NDArray, J_p: NDArray, t: float, k: int) -> None:
    """The official workspace check of sample ``k`` at ``t`` [s] from the leg
    lengths [m] and ``J_p`` of its evaluation (the fused steppers call it when
    their compiled screen fails, and every ``check_every`` samples).

    Raises:
        Divergence: the pose is outside the workspace.
    """
    try:
        platform.kinematics.check_workspace(pose, LegState.from_jacobian(lengths, J_p))
    except PoseError as exc:
        raise Divergence("left workspace", str(exc), t, k) from None


def advance_failure(
    code: int, stage_error: Exception | None, u: object, t: float, k: int, h: float, s: int, theta_y: float
) -> Divergence:
    """The divergence of a failed fused period (a code of
    :data:`~stewart_l1.kernels.plant.ADVANCE_CODES` other than ok, at sample
    ``k``, time ``t`` [s], in RK4 step ``s`` of length ``h`` [s]; ``stage_error``:
    the exception of a failed dynamics evaluation, ``theta_y``: the pitch [rad]
    of the failing step)."""
    ts = t + s * h
    if code == ADV_CONTROL:
        return control_failure(u, t, k)
    if code == ADV_LEG_FORCES:
        return Divergence("singular leg-force map", "J_p T is singular", t, k)
    if code == ADV_NONFINITE:
        return Divergence("non-finite state", "RK4 step produced NaN/inf", ts + h, k + 1)
    if code == ADV_EULER:
        return Divergence("Euler-angle singularity", f"theta_y = {theta_y:.6g} rad", ts + h, k + 1)
    detail = f"{type(stage_error).__name__}: {stage_error}"
    if code < ADV_SAMPLE:  # an RK4 stage
        return Divergence("dynamics evaluation failed", detail, ts, k + 1)
    return Divergence("dynamics evaluation failed", detail, t, k)


class MethodStepper(Stepper):
    """The readable loop body of a run on any :class:`Plant`, through its
    methods: evaluate and check a sample, then map ``u`` to leg forces
    (through the plant's actuators, if any), record, and take the RK4 steps
    (``simulate(..., compiled=False)``)."""

    def __init__(
        self,
        plant: Plant,
        rec: NDArray[np.float64],
        pose: NDArray[np.float64],
        rates: NDArray[np.float64],
        h: float,
        substeps: int,
        check_workspace: bool,
        every: int,
    ):
        self.plant, self.rec, self.h, self.substeps = plant, rec, h, substeps
        self.check, self.every = check_workspace, every
        self._pose, self._rates = pose.copy(), rates.copy()
        self.det_prev = 0.0
        self.dyn: TaskSpaceDynamics | None = None
        self.actuator = plant.actuator
        self.actuator_state = np.zeros(6)
        self.limit_stats = np.zeros((5, 6))
        c = plant.constants[0]
        self._limits = (c["leg_force_min"].copy(), c["leg_force_max"].copy(), float(c["leg_speed_max"]))

    @property
    def pose(self) -> NDArray[np.float64]:
        return self._pose.copy()

    @property
    def rates(self) -> NDArray[np.float64]:
        return self._rates.copy()

    def sample(self, k: int, t: float) -> NDArray[np.float64]:
        pose, rates, plant = self._pose, self._rates, self.plant
        try:
            self.dyn = plant.evaluate(pose, rates)  # the sample's kinematics and RK4 stage 1
        except (StewartL1Error, np.linalg.LinAlgError) as exc:
            raise Divergence("dynamics evaluation failed", f"{type(exc).__name__}: {exc}", t, k) from None
        if self.check:
            try:
                det = plant.check_workspace(pose, self.dyn, k % self.every == 0)
            except PoseError as exc:
                raise Divergence("left workspace", str(exc), t, k) from None
            if det * self.det_prev < 0.0:
                raise singularity_crossing(self.det_prev, det, t, k)
            self.det_prev = det
        return np.concatenate((pose, rates))

    def advance(self, k: int, t: float, u: NDArray[np.float64], final: bool) -> None:
        if not all_finite(u, u):
            raise control_failure(u, t, k)
        pose, rates, dyn, rec, h = self._pose, self._rates, self.dyn, self.rec, self.h
        try:
            tau = self.plant.leg_forces(pose, u, dyn.J_p)
        except np.linalg.LinAlgError as exc:
            raise Divergence("singular leg-force map", str(exc), t, k) from None
        act = self.actuator
        if act is not None:
            command, tau = tau, np.empty(6)
            actuate(k == 0, h * self.substeps, act.gain, act.time_constant, command, self.actuator_state, tau)
        limit_leg_forces(k == 0, dyn.J_p, dyn.velocity, *self._limits, tau, self.limit_stats)
        rec[0, k] = pose
        rec[1, k] = rates
        rec[2, k] = dyn.velocity
        rec[5, k] = u
        rec[6, k] = tau
        rec[7, k] = dyn.leg_lengths
        if not final:
            self._pose, self._rates = self._rk4_steps(k, t, pose, rates, tau, dyn)

    def _rk4_steps(self, k: int, t: float, pose: NDArray, rates: NDArray, tau: NDArray, dyn: TaskSpaceDynamics):
        """The ``substeps`` RK4 steps of a period from sample ``k`` at ``t`` [s], checked."""
        h = self.h
        for s in range(self.substeps):
            ts = t + s * h
            try:
                pose, rates = self.plant.rk4_step(ts, pose, rates, tau, h, dyn if s == 0 else None)
            except (StewartL1Error, np.linalg.LinAlgError) as exc:
                raise Divergence("dynamics evaluation failed", f"{type(exc).__name__}: {exc}", ts, k + 1) from None
            if not all_finite(pose, rates):
                raise Divergence("non-finite state", "RK4 step produced NaN/inf", ts + h, k + 1)
            if abs(math.cos(pose[4])) < SIMULATION_EULER_COS_MIN:
                raise Divergence("Euler-angle singularity", f"theta_y = {pose[4]:.6g} rad", ts + h, k + 1)
        return pose, rates


class FusedStepper(Stepper):
    """The loop body of a run by a back-end's compiled calls (the back-end's
    :attr:`Plant.stepper_class`, made by :meth:`Plant.stepper`): per period the leg forces, the records and
    the RK4 step(s) in as few compiled calls as the back-end allows, with the
    next sample's workspace screen verdict and ``det(J_p)`` left in views that
    :meth:`sample` reads (the Python work per period is a handful of
    operations on plain views made once: reading a record field from Python
    is slow). The same arithmetic as :class:`MethodStepper` on the same plant.

    A back-end supplies :meth:`first_sample` (the kernel call that evaluates
    sample 0) and :meth:`advance`; it keeps :attr:`x`, the sampled state
    that :meth:`sample` returns, a fresh (12,) array per period.

    Args:
        plant: The plant.
        rec: The run's records (8, n, 6).
        h: RK4 step [s]; substeps: RK4 steps per period.
        check_workspace, every: As for :meth:`Plant.stepper`.
        state: (2, 6) view of the current pose and rates.
        out: (2, 6) view of the last RK4 step's pose and rates (for the failure messages).
        screen: Views of the next sample's verdict ``inside`` (1,), ``det`` (1,),
            leg lengths (6) and ``J_p`` (6, 6).
    """

    def __init__(
        self,
        plant: Plant,
        rec: NDArray[np.float64],
        h: float,
        substeps: int,
        check_workspace: bool,
        every: int,
        state: NDArray[np.float64],
        out: NDArray[np.float64],
        screen: tuple[NDArray, NDArray, NDArray[np.float64], NDArray[np.float64]],
    ):
        self.plant, self.rec, self.h, self.substeps = plant, rec, h, substeps
        self.check, self.every = check_workspace, every
        self.state, self.out = state, out
        self._inside, self._det, self._lengths, self._J_p = screen
        self._pose = state[0]
        self.det_prev = 0.0
        self.x = state.reshape(12).copy()
        self.next_code = -1  # (-1: the first sample is still to be evaluated)

    @property
    def pose(self) -> NDArray[np.float64]:
        return self.state[0].copy()

    @property
    def rates(self) -> NDArray[np.float64]:
        return self.state[1].copy()

    @abstractmethod
    def first_sample(self) -> int:
        """Evaluate sample 0 from :attr:`state`: 0, or ``ADV_SAMPLE + status`` on a failure."""

    def sample(self, k: int, t: float) -> NDArray[np.float64]:
        code = self.next_code
        if code:
            if code < 0:  # the first sample (later ones come with advance())
                code = self.first_sample()
            if code:
                raise advance_failure(code, status_error(code - ADV_SAMPLE), None, t, k, self.h, 0, 0.0)
        if self.check:
            if not self._inside[0] or k % self.every == 0:
                check_sample_workspace(self.plant.platform, self._pose, self._lengths, self._J_p, t, k)
            det = float(self._det[0])
            if det * self.det_prev < 0.0:
                raise singularity_crossing(self.det_prev, det, t, k)
            self.det_prev = det
        return self.x

    def failed_period(self, code: int, s: int, u: NDArray[np.float64], t: float, k: int) -> None:
        """Raise the divergence of a period that failed with ``code`` in RK4 step
        ``s`` (nothing for 0 or a failed next sample: the next :meth:`sample` raises that)."""
        if code and code < ADV_SAMPLE:
            stage_error = status_error(code - ADV_STAGE) if code >= ADV_STAGE else None
            raise advance_failure(code, stage_error, u, t, k, self.h, s, float(self.out[0, 4]))
