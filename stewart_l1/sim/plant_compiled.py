"""The compiled plant: the exact virtual-work dynamics fused into RK4, one call per period.

Stage of the data flow: task-space dynamics -> **simulation** (the fast plant
back-end, ``plant="virtual-work"``; the interface is
:class:`stewart_l1.sim.plant.Plant`).

The same equations as :class:`~stewart_l1.sim.plant_pinocchio.PinocchioPlant`
on the closed-form virtual-work model of :mod:`stewart_l1.dynamics.virtual_work`
(exact legs by default: the URDF's universal-joint spin, equal to Pinocchio to
round-off, ~1e-13 relative on ``Cxd`` and ~1e-15 on ``M``, ``G``, ``J_p``;
tested). In a run, one kernel call per controller period
(:func:`stewart_l1.kernels.plant.advance`, :class:`CompiledStepper`) does the
leg-force map, the records, the RK4 step(s) with their checks, and the next
sample's dynamics, workspace screen and ``det(J_p)``; the methods of the
:class:`~stewart_l1.sim.plant.Plant` base call the same kernels one at a time.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..conventions import check_vector, rotation_from_euler
from ..dynamics.reference import check_leg_model
from ..dynamics.result import TaskSpaceDynamics
from ..kernels import layout
from ..kernels._jit import entry_point
from ..kernels.closed_loop import STOP_TICK, drive
from ..kernels.plant import ADV_SAMPLE, advance, forward, rk4, sample
from ..kernels.rotation import trig
from ..kernels.virtual_work import NONFINITE, OK, vw_dynamics
from ..model.params import PlatformParams
from ..platform import Platform
from .plant import FusedStepper, Plant, TickArgs, status_error, vec6

if TYPE_CHECKING:
    from .actuator import Actuator
    from .scenarios import Disturbance

__all__ = ["CompiledPlant", "CompiledStepper", "SampleDynamics"]

_ZERO6 = np.zeros(6)


class SampleDynamics(TaskSpaceDynamics):
    """A :class:`~stewart_l1.dynamics.result.TaskSpaceDynamics` (world twist,
    no Coriolis matrix) backed by a :data:`~stewart_l1.kernels.layout.SAMPLE`
    record, with the workspace-screen verdict ``inside`` and ``det``
    (``det(J_p)``); the arrays are views of the record."""

    def __init__(self, record: NDArray, pose: NDArray[np.float64]):
        r = record[0]
        super().__init__(r["M"], r["Cxd"], r["G"], r["J_p"], r["lengths"], pose, r["twist"], "twist", "virtual-work")
        self.record = record
        self.inside = bool(r["inside"])
        self.det = float(r["det"])


class CompiledStepper(FusedStepper):
    """The fused loop body of a run on a :class:`CompiledPlant`: one
    :func:`~stewart_l1.kernels.plant.advance` call per period (leg forces,
    records, RK4 steps, the next sample's dynamics and screen)."""

    def __init__(self, plant: CompiledPlant, rec, pose, rates, h, substeps, check_workspace, every):
        self.consts, self.scratch = plant.constants, plant.scratch
        w = self.scratch[0]
        state = w["state"]
        state[0], state[1] = pose, rates
        self.dyn = layout.sample()
        d = self.dyn[0]
        screen = (self.dyn["inside"], self.dyn["det"], d["lengths"], d["J_p"])  # ((1,) views, then plain views)
        super().__init__(plant, rec, h, substeps, check_workspace, every, state, w["out"], screen)
        self.evals_per_period = 4 * substeps
        self.limit_stats = w["limit_stats"]
        self._drive: Callable[..., tuple[int, int, int]] | None = None

    def first_sample(self) -> int:
        status = sample(self.state[0], self.state[1], self.consts, self.dyn, self.scratch)
        self.plant.evaluations += 1
        return ADV_SAMPLE + status if status else 0

    runs_ticks = True

    def run_ticks(self, k: int, n: int, dt: float, tick: TickArgs, max_ticks: int) -> tuple[int, bool]:
        """:meth:`~stewart_l1.sim.plant.Stepper.run_ticks` by
        :func:`~stewart_l1.kernels.closed_loop.drive` (one call per chunk;
        :meth:`advance`'s bookkeeping for its periods)."""
        x, u = self.x.copy(), np.empty(6)
        det = np.array([self.det_prev])
        args = (  # (Python scalars of the entry point's types)
            int(k), int(n), int(max_ticks), float(dt), float(self.h), int(self.substeps), bool(self.check),
            int(self.every), det, int(tick.kind), int(tick.est_at),
            tick.state, tick.constants, x, u, tick.ref, tick.est, self.consts, self.dyn, self.rec, self.scratch,
        )  # fmt: skip
        if self._drive is None:  # (once per run: no type dispatch per chunk)
            self._drive = entry_point(drive, *args)
        k1, code, s = self._drive(*args)
        done = k1 + 1 if code >= ADV_SAMPLE else k1  # (a failed next sample: its period is done)
        self.plant.evaluations += self.evals_per_period * (min(done, n) - k)  # (the final period has no RK4)
        self.det_prev = float(det[0])
        self.x = x
        self.next_code = max(code, 0)
        if code != STOP_TICK or k1 > k:  # (a refused first tick: the controller was not stepped)
            tick.controller.ticked_to((k1 if code > 0 else k1 - 1) * dt)
        if code > 0:
            self.failed_period(code, s, u, k1 * dt, k1)  # (raises, but for a failed next sample)
            return k1 + 1, False
        return k1, code == STOP_TICK

    def advance(self, k: int, t: float, u: NDArray[np.float64], final: bool) -> None:
        x_next = np.empty(12)
        code, s = advance(k, t, u, self.h, self.substeps, final, self.consts, self.dyn, self.rec, x_next, self.scratch)
        if code:
            self.failed_period(code, s, u, t, k)
        if not final:
            self.plant.evaluations += self.evals_per_period  # 3 RK4 stages per step, 1 sample
        self.next_code = code
        self.x = x_next


class CompiledPlant(Plant):
    """The compiled virtual-work plant (a :class:`~stewart_l1.sim.plant.Plant`).

    Args:
        platform: The plant's platform (with any payload already applied), or
            its parameters (a platform, for the official workspace check, is
            then built on first use).
        disturbance: External wrench schedule, or ``None``.
        leg_model: ``"exact"`` (universal-joint spin, default: the URDF's legs,
            equal to Pinocchio) or ``"tsai"`` (the paper's no-spin legs).
        actuator: Leg actuator model (:class:`~stewart_l1.sim.actuator.Actuator`),
            or ``None``: the commanded leg forces are applied exactly.

    Raises:
        LegModelError: unknown ``leg_model``.
    """

    #: Back-end name (the ``plant`` option of :func:`stewart_l1.sim.loop.simulate`).
    backend = "virtual-work"
    #: Its fused stepper: one kernel call per period.
    stepper_class = CompiledStepper

    def __init__(
        self,
        platform: Platform | PlatformParams,
        disturbance: Disturbance | None = None,
        leg_model: str = "exact",
        actuator: Actuator | None = None,
    ):
        if isinstance(platform, PlatformParams):
            self._platform: Platform | None = None
            params = platform
        else:
            self._platform, params = platform, platform.params
        self.leg_model = leg_model
        super().__init__(params, disturbance, actuator, check_leg_model(leg_model))
        self.scratch = layout.scratch()  # one plant: one thread
        # plain views of the scratch fields the methods use (reading a record
        # field from Python is slow; these are made once)
        w = self.scratch[0]
        self._cs, self._R, self._rows, self._L = w["cs"], w["R"], w["rows"], w["L"]

    @property
    def platform(self) -> Platform:
        """The plant's platform (built on first use when the plant was made from parameters)."""
        if self._platform is None:
            self._platform = Platform(self.params)
        return self._platform

    # -- dynamics ------------------------------------------------------------
    def evaluate(self, pose: NDArray[np.float64], rates: NDArray[np.float64]) -> SampleDynamics:
        """World-twist terms (no Coriolis matrix) at ``(pose, T rates)``, with
        the workspace screen and ``det(J_p)`` of the pose.

        Raises:
            PoseError: a zero-length leg.
            SingularPoseError: a universal joint at its singularity.
        """
        pose, rates = vec6(pose, "pose"), vec6(rates, "rates")
        rec = layout.sample()
        status = sample(pose, rates, self.constants, rec, self.scratch)
        self.evaluations += 1
        if status:
            raise status_error(status)
        return SampleDynamics(rec, pose.copy())

    def dynamics(self, pose: ArrayLike, twist: ArrayLike) -> TaskSpaceDynamics:
        """``M, Cxd, G, J_p`` and the leg lengths at ``pose`` and world ``twist``."""
        pose, twist = check_vector(pose, 6, "pose"), check_vector(twist, 6, "twist")
        M, J_p = np.empty((6, 6)), np.empty((6, 6))
        Cxd, G, lengths = np.empty(6), np.empty(6), np.empty(6)
        trig(pose, self._cs)
        status = vw_dynamics(pose, twist, self._cs, self.constants[0], M, Cxd, G, J_p, lengths, self._R, self._rows)
        if status:
            raise status_error(status)
        return TaskSpaceDynamics(M, Cxd, G, J_p, lengths, pose, twist, "twist", "virtual-work")

    def forward_dynamics(
        self, pose: ArrayLike, twist: ArrayLike, leg_forces: ArrayLike, wrench: ArrayLike | None = None
    ) -> NDArray[np.float64]:
        """``Xddot = M^-1 (J_p^T tau + F_ext - Cxd - G)``, the time derivative of the
        world twist (as :meth:`stewart_l1.platform.Platform.forward_dynamics`)."""
        pose, twist = vec6(pose, "pose"), vec6(twist, "twist")
        tau = vec6(leg_forces, "leg_forces")
        F = _ZERO6 if wrench is None else vec6(wrench, "wrench")
        out = np.empty(6)
        status = forward(pose, twist, tau, F, self.constants, self.scratch, out)
        if status != OK:
            if status == NONFINITE:  # let the full checker name the non-finite input
                for value, name in ((pose, "pose"), (twist, "twist"), (tau, "leg_forces"), (F, "wrench")):
                    check_vector(value, 6, name)
            raise status_error(status)
        return out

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
        held (one compiled call for the four stages).

        Args:
            dyn: Evaluation at ``(pose, rates)`` to reuse for the first stage.

        Raises:
            PoseError, SingularPoseError: a stage pose where the model is undefined.
        """
        pose, rates, tau = vec6(pose, "pose"), vec6(rates, "rates"), vec6(tau, "tau")
        if isinstance(dyn, SampleDynamics):
            rec, use = dyn.record, True
        elif dyn is None:
            rec, use = layout.sample(), False
        else:
            rec, use = layout.sample(), True
            r = rec[0]
            r["M"], r["J_p"], r["Cxd"], r["G"] = dyn.M, dyn.J_p, dyn.Cxd, dyn.G
        out = np.empty((2, 6))
        status = rk4(float(t), pose, rates, tau, float(h), self.constants, rec, use, self.scratch, out)
        self.evaluations += 3 if use else 4
        if status:
            raise status_error(status)
        return out[0], out[1]

    def screen(self, pose: NDArray[np.float64], dyn: TaskSpaceDynamics) -> tuple[bool, float]:
        """The workspace screen and ``det(J_p)``: those of the sample record when
        ``dyn`` is a :class:`SampleDynamics` (computed with it), else the base's."""
        if isinstance(dyn, SampleDynamics):
            return dyn.inside, dyn.det
        return super().screen(pose, dyn)

    def energy(self, pose: ArrayLike, rates: ArrayLike) -> tuple[float, float]:
        """``(kinetic, potential)`` energy [J] of the closed chain on the
        virtual-work model: ``V^T M V / 2`` (the rotors' ``m_r l_dot^2 / 2``
        included) and ``-g . sum_b m_b c_b`` over the platform body and the 12
        leg parts (c.o.g. ``c_b``; zero at the base origin,
        the reference of Pinocchio's ``computePotentialEnergy``)."""
        pose = check_vector(pose, 6, "pose")
        twist = self.twist(pose, check_vector(rates, 6, "rates"))
        dyn = self.dynamics(pose, twist)
        p = self.params
        cyl, rod = p.cylinder, p.rod
        R = rotation_from_euler(pose[3:])
        B = pose[:3] + p.platform_anchors_platform() @ R.T
        A = p.base_anchors_world()
        s = (B - A) / dyn.leg_lengths[:, None]
        body = p.platform_body  # (its c.o.g. at R c from the platform frame origin)
        com = body.mass * (pose[:3] + R @ body.cog)
        com = (
            com + cyl.mass * np.sum(A + cyl.cog_offset * s, axis=0) + rod.mass * np.sum(B - rod.cog_offset * s, axis=0)
        )
        return float(0.5 * twist @ dyn.M @ twist), float(-p.gravity @ com)
