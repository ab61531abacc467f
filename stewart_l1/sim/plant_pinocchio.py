"""The Pinocchio plant: the closed-chain task-space dynamics of Pinocchio, integrated by RK4.

Stage of the data flow: task-space dynamics -> **simulation** (the trusted
plant back-end, ``plant="pinocchio"``; the interface is
:class:`stewart_l1.sim.plant.Plant`).

Per RK4 stage: Pinocchio's ``crba`` and ``nonLinearEffects`` at the stage's closed
configuration, and one compiled call (:mod:`stewart_l1.kernels.pinocchio_plant`)
for the rest -- the projection ``S^T M_f S``, the 6x6 solve, the Euler-rate
map, the RK4 bookkeeping and the closed-chain state of the next stage; at a
sample, one more for the leg-force map and the records. The same equations as
:meth:`~stewart_l1.dynamics.pinocchio_dynamics.PinocchioDynamics.forward_dynamics`
(:meth:`PinocchioPlant.evaluate` and :meth:`PinocchioPlant.acceleration` go
through :class:`~stewart_l1.dynamics.pinocchio_dynamics.PinocchioDynamics`;
the tests hold the two equal).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..conventions import check_vector
from ..dynamics.result import TaskSpaceDynamics
from ..exceptions import NumericalError
from ..kernels import layout
from ..kernels._jit import entry_point
from ..kernels.closed_loop import STOP_TICK, pinocchio_tick
from ..kernels.pinocchio_plant import leg_forces_and_records, stage, start
from ..kernels.plant import ADV_SAMPLE, ADV_STAGE
from ..kernels.virtual_work import NONFINITE
from .plant import FusedStepper, Plant, TickArgs, advance_failure, status_error

if TYPE_CHECKING:
    from ..platform import Platform
    from .actuator import Actuator
    from .scenarios import Disturbance

__all__ = ["PinocchioPlant", "PinocchioStepper"]

#: The RK4 stages of :meth:`PinocchioPlant.steps` (a tuple: cheaper to iterate than a range).
_STAGES = (0, 1, 2, 3)


def _f64(a: ArrayLike) -> NDArray[np.float64]:
    return np.ascontiguousarray(a, dtype=float)


class PinocchioStepper(FusedStepper):
    """The fused loop body of a run on a :class:`PinocchioPlant`: per period
    one compiled call for the leg forces (through the actuators, if any) and
    the records, and :meth:`PinocchioPlant.steps` (the next sample's
    closed-chain state, screen and ``det(J_p)`` come with the last stage).
    Same arithmetic as :meth:`PinocchioPlant.rk4_step`. With a controller's
    compiled tick (:meth:`run_ticks`), the tick joins the first call."""

    runs_ticks = True

    def __init__(self, plant: PinocchioPlant, rec, pose, rates, h, substeps, check_workspace, every):
        self.p, self.ch = plant.record, plant.chain
        views = plant.views
        self._x = views["x"]
        self._start = (np.array(pose, dtype=float), np.array(rates, dtype=float))
        screen = (self.p["inside"], self.p["det"], views["lengths"], views["J_p"])  # ((1,) views, then plain views)
        super().__init__(plant, rec, h, substeps, check_workspace, every, views["state"], views["out"], screen)
        self.x = np.concatenate(self._start)
        self.limit_stats = self.p[0]["limit_stats"]
        self._tick_call: Callable[..., int] | None = None

    def first_sample(self) -> int:
        return 0 if start(self._start[0], self._start[1], self.p, self.ch) else ADV_SAMPLE + NONFINITE

    def advance(self, k: int, t: float, u: NDArray[np.float64], final: bool) -> None:
        code = leg_forces_and_records(k, u, self.h * self.substeps, self.p, self.ch, self.rec)
        if code:
            raise advance_failure(code, None, u, t, k, self.h, 0, 0.0)
        if final:
            return
        code, s = self.plant.steps(t, self.h, self.substeps)
        if code:
            self.failed_period(code, s, u, t, k)
        self.next_code = code
        self.x = self._x.copy()

    def run_ticks(self, k: int, n: int, dt: float, tick: TickArgs, max_ticks: int) -> tuple[int, bool]:
        """:meth:`~stewart_l1.sim.plant.Stepper.run_ticks`: per period the
        checks of :meth:`sample`, one compiled call for the controller's tick,
        its estimates' row, the leg forces and the records
        (:func:`~stewart_l1.kernels.closed_loop.pinocchio_tick`), then
        :meth:`PinocchioPlant.steps` (the same calls as :meth:`advance`)."""
        inside, det_view, every, check = self._inside, self._det, self.every, self.check
        steps, h, substeps, ctrl = self.plant.steps, self.h, self.substeps, tick.controller
        u = np.empty(6)
        kind, est_at, st, c, ref, est, period, p, ch, rec = (
            tick.kind,
            tick.est_at,
            tick.state,
            tick.constants,
            tick.ref,
            tick.est,
            h * substeps,
            self.p,
            self.ch,
            self.rec,
        )
        if self._tick_call is None:  # (once per run: the types of a record are slow to find)
            self._tick_call = entry_point(pinocchio_tick, k, kind, est_at, st, c, u, ref, est, period, p, ch, rec)
        call, det_prev = self._tick_call, self.det_prev
        last, ticked = min(n, k + max_ticks - 1), k - 1
        try:
            for j in range(k, last + 1):  # (locals only, the tick's arguments spelled out: no tuple per call)
                if j > k and check:
                    det = float(det_view[0])
                    if not inside[0] or j % every == 0 or det * det_prev < 0.0:
                        return j, False  # (sample() checks it, or raises the crossing)
                    det_prev = det
                code = call(j, kind, est_at, st, c, u, ref, est, period, p, ch, rec)
                if code == STOP_TICK:
                    return j, True
                ticked = j
                if code:
                    raise advance_failure(code, None, u, j * dt, j, h, 0, 0.0)
                if j == n:
                    return n + 1, False
                code, s = steps(j * dt, h, substeps)
                if code:
                    self.failed_period(code, s, u, j * dt, j)  # (raises, but for a failed next sample)
                    self.next_code = code
                    return j + 1, False
            return last + 1, False
        finally:
            self.x = self._x.copy()
            self.det_prev = det_prev
            if ticked >= k:
                ctrl.ticked_to(ticked * dt)


class PinocchioPlant(Plant):
    """Task-space forward dynamics of a platform from Pinocchio, in Euler-rate
    coordinates, and its RK4 step (a :class:`~stewart_l1.sim.plant.Plant`).

    Args:
        platform: The plant's platform (with any payload already applied).
        disturbance: External wrench schedule, or ``None``.
        actuator: Leg actuator model (:class:`~stewart_l1.sim.actuator.Actuator`),
            or ``None``: the commanded leg forces are applied exactly.
    """

    #: Back-end name (the ``plant`` option of :func:`stewart_l1.sim.loop.simulate`).
    backend = "pinocchio"
    #: Its fused stepper: the compiled calls of :meth:`steps` per period.
    stepper_class = PinocchioStepper

    def __init__(self, platform: Platform, disturbance: Disturbance | None = None, actuator: Actuator | None = None):
        super().__init__(platform.params, disturbance, actuator)
        self._platform = platform
        self.kinematics = platform.kinematics
        self.dynamics = platform.dynamics
        self._energy_data: pin.Data | None = None  # (energy()'s, made on first use: a run's setup is timed)
        # the fused RK4 stages: their record, Pinocchio data, and plain views
        self.model = platform.chain.model
        self.data = self.model.createData()
        self.record = layout.pinocchio_plant(self.constants)
        self.chain = platform.kinematics.chain_record.copy()  # (its own, of the kinematics' record type)
        r, c = self.record[0], self.chain[0]
        self.views = {name: r[name] for name in ("tau", "out", "state", "x")}
        self.views.update({name: c[name] for name in ("q", "v", "drift", "lengths", "J_p")})
        self._stage: Callable[..., int] | None = None  # (stage()'s entry point, on first use)
        # (what steps() passes: views of the record and of Pinocchio's data.M and data.nle, made once)
        views = self.views
        self._steps_args = (self.model, self.data, self.record, self.chain, views["q"], views["v"])
        self._steps_args += (self.data.M, self.data.nle)

    @property
    def platform(self) -> Platform:
        """The plant's platform."""
        return self._platform

    # -- dynamics ------------------------------------------------------------
    def evaluate(self, pose: NDArray[np.float64], rates: NDArray[np.float64]) -> TaskSpaceDynamics:
        """World-twist terms (no Coriolis matrix) at ``(pose, T rates)``."""
        self.evaluations += 1
        return self.dynamics.evaluate(pose, self.twist(pose, rates), False)

    def rk4_step(
        self,
        t: float,
        pose: NDArray[np.float64],
        rates: NDArray[np.float64],
        tau: NDArray[np.float64],
        h: float,
        dyn: TaskSpaceDynamics | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """One classical RK4 step of ``[X; Xdot_e]`` over ``h`` [s] with ``tau`` held
        (:meth:`steps`; the result is returned as it is, finite or not: the
        caller checks it).

        Args:
            dyn: Ignored (the stages need Pinocchio's tree terms, which an
                evaluation does not keep; the first stage recomputes them).

        Raises:
            NumericalError: ``(pose, rates)``, a stage state or a stage
                acceleration is not finite.
            numpy.linalg.LinAlgError: a stage's mass matrix is not positive definite.
        """
        if not start(_f64(pose), _f64(rates), self.record, self.chain):
            raise NumericalError("the state or its closed-chain state is not finite", "pose, rates")
        self.views["tau"][:] = tau
        code, _ = self.steps(float(t), float(h), 1)
        if ADV_STAGE <= code < ADV_SAMPLE:
            raise status_error(code - ADV_STAGE)
        out = self.views["out"]
        return out[0].copy(), out[1].copy()

    def steps(self, t: float, h: float, n: int) -> tuple[int, int]:
        """``n`` RK4 steps of ``h`` [s] from the state ``start``-ed in
        :attr:`record` at ``t`` [s] with its leg forces held; four rounds of
        Pinocchio's ``crba`` and ``nonLinearEffects`` and a compiled
        :func:`~stewart_l1.kernels.pinocchio_plant.stage` each. Returns the
        code of the first failure (0: none; then ``record``'s ``out`` holds
        the last step's pose and rates) and the step it happened in, and
        counts the evaluations."""
        m, d, p, ch, q, v, Mf, nle = self._steps_args
        crba, nonlinear, call = pin.crba, pin.nonLinearEffects, self._stage
        if call is None:
            call = self._stage = entry_point(stage, 0, 0.0, 0.0, Mf, nle, p, ch)
        for j in range(n):
            tj = t + j * h
            for s in _STAGES:  # (locals only: this loop is the plant's share of a period in Python)
                crba(m, d, q)  # data.M: upper triangle
                nonlinear(m, d, q, v)  # data.nle
                code = call(s, tj, h, Mf, nle, p, ch)
                if code:
                    self.evaluations += 4 * j + s + 1
                    if code >= ADV_SAMPLE and j < n - 1:  # the next step's first stage failed
                        return ADV_STAGE + (code - ADV_SAMPLE), j + 1
                    return code, j
        self.evaluations += 4 * n
        return 0, n - 1

    def energy(self, pose: ArrayLike, rates: ArrayLike) -> tuple[float, float]:
        """``(kinetic, potential)`` energy [J] of the whole closed chain (all
        bodies, Pinocchio's ``computeKineticEnergy``/``computePotentialEnergy``
        on the open tree at the closed configuration)."""
        pose = check_vector(pose, 6, "pose")
        rates = check_vector(rates, 6, "rates")
        legs = self.kinematics.legs(pose)
        q = self.kinematics.configuration(pose, legs)
        v = self.kinematics.velocity(pose, self.twist(pose, rates), legs)
        m = self.platform.chain.model
        if self._energy_data is None:
            self._energy_data = m.createData()
        d = self._energy_data
        return float(pin.computeKineticEnergy(m, d, q, v)), float(pin.computePotentialEnergy(m, d, q))
