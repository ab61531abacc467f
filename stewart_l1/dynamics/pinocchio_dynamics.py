"""Constrained task-space dynamics of the closed chain, from Pinocchio.

Stage of the data flow: kinematics -> **task-space dynamics** (the Pinocchio
path, the reference the other back-ends are checked against).

Equation of motion in the world-aligned twist coordinates of
:mod:`stewart_l1.conventions`::

    M(X) Xddot + C(X, Xdot) Xdot + G(X) = J_p^T tau + F_ext

with ``Xddot`` the time derivative of the twist, ``tau`` the six leg forces
[N] along the legs, ``F_ext = [f; n]`` an external wrench at the platform
c.o.g. in world [N, N m].

How it is computed (Pinocchio's algorithms, no hand-derived dynamics): the
open tree has velocity ``v = S(X) Xdot`` on the constraint manifold and
acceleration ``vdot = S Xddot + Sdot Xdot``. Projecting the tree's equation
``M_f vdot + C_f v + g_f = tau_f + J_c^T lambda`` with ``S^T`` (``J_c S = 0``
removes the loop forces)::

    M   = S^T crba(q) S
    Cxd = S^T rnea(q, v, Sdot Xdot) - G        (= S^T (M_f Sdot Xdot + C_f v))
    G   = S^T computeGeneralizedGravity(q)

(the products are formed by the compiled :mod:`stewart_l1.kernels.projection`,
``rnea(q, v, Sdot Xdot)`` as ``nonLinearEffects(q, v) + M_f Sdot Xdot``: the
second term from the mass matrix's ``M_f S``, one Pinocchio pass fewer).

``S`` and ``Sdot Xdot`` come from :class:`~stewart_l1.model.kinematics.Kinematics`;
:meth:`PinocchioDynamics.constraint_velocity_map` rebuilds ``S`` from
Pinocchio's frame Jacobians as a cross-check.

Coriolis matrix factorization: ``C = S^T (C_f S + M_f Sdot)`` with ``C_f``
from ``computeCoriolisMatrix`` (Christoffel-consistent on the tree) and
``Sdot`` from Pinocchio's Jacobian time variations; then ``C Xdot = Cxd`` and
``Mdot - 2 C`` is skew-symmetric. ``C`` is not unique: ``Cxd`` is the
convention-free quantity.

Euler-rate coordinates: :meth:`~stewart_l1.dynamics.result.TaskSpaceDynamics.to_euler`.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from ..conventions import as_vector6, check_vector, cross, skew, twist_from_pose_rates
from ..exceptions import NumericalError, ParameterError
from ..kernels._jit import CompiledCall
from ..kernels.chain_state import closed_chain_state
from ..kernels.plant import workspace_screen_at
from ..kernels.projection import (
    RESULT_ROWS,
    ROW_CXD,
    ROW_G,
    ROW_J_P,
    ROW_LENGTHS,
    ROW_M,
    ROW_POSE,
    ROW_TWIST,
    block_pattern_holds,
    forward,
    project,
)
from ..model.kernel_constants import constants_record
from ..model.kinematics import Kinematics, LegState
from .reference import leg_friction_forces
from .result import TaskSpaceDynamics

__all__ = ["PinocchioDynamics", "TaskSpaceDynamics"]

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
_ZERO6, _EMPTY = np.zeros(6), np.empty
_NDARRAY, _F64, _SHAPE6 = np.ndarray, np.dtype(np.float64), (6,)
_CRBA, _GRAVITY, _NLE = pin.crba, pin.computeGeneralizedGravity, pin.nonLinearEffects  # (the hot path's calls)
_ROWS_M, _ROWS_J_P = slice(ROW_M, ROW_J_P), slice(ROW_J_P, ROW_CXD)
# the hot path's kernels, called through their compiled entry points after the first call: the
# inputs are exactly float (6,) writable C-contiguous arrays (``flags.carray``, the tests before
# each call; numba specialises on the flag: one compiled kernel for every caller)
_STATE, _PROJECT, _FORWARD = CompiledCall(closed_chain_state), CompiledCall(project), CompiledCall(forward)
_SCREEN = CompiledCall(workspace_screen_at)


def _vector6(value: ArrayLike, name: str) -> np.ndarray:
    """``value`` as a new writable C-contiguous float (6,) array (the slow path of the input tests)."""
    return np.array(as_vector6(value, name), order="C")


class PinocchioDynamics:
    """Task-space M, C, G of the closed chain from Pinocchio.

    Args:
        kinematics: Kinematics of the platform (holds the closed-chain model).
    """

    def __init__(self, kinematics: Kinematics):
        self.kin = kinematics
        self.chain = kinematics.chain
        self.model = self.chain.model
        self.data = self.model.createData()
        self._constraint_datas = self.chain.constraint_datas()
        self._cd_initialized = False
        ff = self.chain.idx_v_ff
        self._ff = slice(ff, ff + 6)
        self._legs = np.setdiff1d(np.arange(self.model.nv), np.arange(ff, ff + 6))
        self._lower = np.tril_indices(self.model.nv, -1)
        # the hot path: the kernels' records and persistent views of Pinocchio's
        # outputs (crba, nonLinearEffects, computeGeneralizedGravity fill data.M, data.nle, data.g)
        self._chain = kinematics.chain_record
        w = self._chain[0]
        if not block_pattern_holds(w["mass_pairs"], w["idx_v"]):  # (what the projection sums over)
            raise ParameterError("the tree's legs must each hang from the base, the platform's free flyer too")
        self._q, self._v = w["q"], w["v"]
        self._Mf, self._nle, self._g = self.data.M, self.data.nle, self.data.g
        self._hot = (self.model, self.data, self._q, self._v, self._Mf, self._g, self._nle, self._chain)
        # the workspace screen of the checked calls: the limits (the kernels' constants record of the
        # set, shared with the virtual-work path) and the chain state's leg lengths and J_p
        self._limits = kinematics.params.derived("kernels.constants.exact", lambda p: constants_record(p, True))
        self._chain_lengths, self._chain_J_p = w["lengths"], w["J_p"]
        self._friction = kinematics.params.has_friction

    def _check_workspace(self, pose: np.ndarray, lengths: np.ndarray, J_p: np.ndarray) -> None:
        """Raise like :meth:`~stewart_l1.model.kinematics.Kinematics.check_workspace`
        (it decides) unless the compiled screen finds every limit surely held."""
        if not _SCREEN.call(pose, lengths, J_p, self._limits):
            self.kin.check_workspace(pose, LegState.from_jacobian(lengths.copy(), J_p.copy()))

    # ------------------------------------------------------------ core
    def evaluate(
        self,
        pose: ArrayLike,
        twist: ArrayLike,
        coriolis_matrix: bool | None = None,
        check_workspace: bool = False,
    ) -> TaskSpaceDynamics:
        """M, Cxd, G, J_p (and the Coriolis matrix C) at ``pose`` [m, rad] and
        ``twist`` (world-aligned) [m/s, rad/s].

        Args:
            pose: (6,) pose.
            twist: (6,) world-aligned twist.
            coriolis_matrix: ``None`` (default): ``C`` is computed on first
                access of ``result.C`` (it costs several times the rest);
                ``True``: now; ``False``: never (``result.C`` is ``None``).
            check_workspace: raise, as ``Kinematics.check_workspace`` (and
                the CLI) does, at a pose outside the workspace (what
                :meth:`stewart_l1.Platform.task_space_dynamics` asks; a compiled
                screen decides the poses surely inside, the check the others).

        Raises:
            ShapeError: ``pose`` or ``twist`` is not 6 finite numbers.
            NumericalError: the terms are not finite (inputs far out of range).
            UnreachablePoseError: (checked) below the base, out of stroke, a joint beyond its limit.
            SingularPoseError: (checked) cond(J_p) above the set's limit.
        """
        if type(pose) is not _NDARRAY or pose.dtype is not _F64 or pose.shape != _SHAPE6 or not pose.flags.carray:
            pose = _vector6(pose, "pose")
        if type(twist) is not _NDARRAY or twist.dtype is not _F64 or twist.shape != _SHAPE6 or not twist.flags.carray:
            twist = _vector6(twist, "twist")
        m, d, q, v, Mf, g, nle, chain = self._hot
        if not _STATE.call(pose, twist, chain):
            check_vector(pose, 6, "pose")  # non-finite entries: let the full checker name them
            check_vector(twist, 6, "twist")
        _CRBA(m, d, q)  # data.M (= Mf), upper triangle only
        _GRAVITY(m, d, q)  # data.g (= g)
        _NLE(m, d, q, v)  # data.nle (= nle)
        out = np.empty((RESULT_ROWS, 6))
        if not _PROJECT.call(Mf, g, nle, chain, out):
            raise NumericalError(
                "task-space dynamics are not finite at this state (twist or pose far out of range): "
                f"twist = {np.asarray(twist).tolist()}",
                "M, Cxd, G",
            )
        pose6, twist6 = out[ROW_POSE], out[ROW_TWIST]
        M, J_p, lengths = out[_ROWS_M], out[_ROWS_J_P], out[ROW_LENGTHS]
        if check_workspace:
            self._check_workspace(pose6, lengths, J_p)
        lazy = None
        if coriolis_matrix is None:
            lazy = lambda: self.coriolis_matrix(pose6, twist6)  # noqa: E731 - computed on first access of .C
        fr = leg_friction_forces(self.kin.params, J_p, twist6) if self._friction else None
        res = TaskSpaceDynamics(
            M, out[ROW_CXD], out[ROW_G], J_p, lengths, pose6, twist6, "twist", "pinocchio", lazy, friction=fr
        )
        if coriolis_matrix:
            return res.with_coriolis_matrix(self.coriolis_matrix(pose6, twist6))
        return res

    def coriolis_matrix(self, pose: ArrayLike, twist: ArrayLike) -> np.ndarray:
        """The Christoffel-consistent ``C = S^T (C_f S + M_f S_dot)`` (6, 6) at
        ``pose`` and ``twist`` (module docstring)."""
        m, d = self.model, self.data
        st = self.kin.chain_state(pose, twist)
        Mf = pin.crba(m, d, st.q)
        Mf[self._lower] = Mf.T[self._lower]
        return self._coriolis_matrix(st.q, st.v.copy(), st.S.copy(), Mf, np.asarray(twist, dtype=float), st.R.copy())

    def _constraint_jacobian(self, q: np.ndarray) -> np.ndarray:
        m, d, c = self.model, self.data, self.chain
        pin.computeJointJacobians(m, d, q)
        pin.updateFramePlacements(m, d)
        rows = [
            pin.getFrameJacobian(m, d, t, LWA)[:3] - pin.getFrameJacobian(m, d, a, LWA)[:3]
            for t, a in zip(c.tip_frames, c.anchor_frames)
        ]
        return np.vstack(rows)

    def constraint_velocity_map(self, pose: ArrayLike) -> np.ndarray:
        """``S`` rebuilt from Pinocchio's loop-closure Jacobian ``J_c`` (18 x nv):
        free-flyer rows ``blockdiag(R^T, R^T)``, leg rows
        ``-J_c,legs^{-1} J_c,ff S_ff``. Equals :meth:`Kinematics.velocity_map`."""
        legs = self.kin.legs(pose)
        q = self.kin.configuration(pose, legs)
        Jc = self._constraint_jacobian(q)
        S = np.zeros((self.model.nv, 6))
        S[self._ff][:3, :3] = legs.R.T
        S[self._ff][3:, 3:] = legs.R.T
        S[self._legs] = -np.linalg.solve(Jc[:, self._legs], Jc[:, self._ff] @ S[self._ff])
        return S

    def _coriolis_matrix(self, q, v, S, Mf, twist, R) -> np.ndarray:
        m, d, c = self.model, self.data, self.chain
        Cf = pin.computeCoriolisMatrix(m, d, q, v)
        Jc = self._constraint_jacobian(q)
        pin.computeJointJacobiansTimeVariation(m, d, q, v)
        Jc_dot = np.vstack(
            [
                pin.getFrameJacobianTimeVariation(m, d, t, LWA)[:3]
                - pin.getFrameJacobianTimeVariation(m, d, a, LWA)[:3]
                for t, a in zip(c.tip_frames, c.anchor_frames)
            ]
        )
        Rt_w = -R.T @ skew(twist[3:])
        S_dot = np.zeros_like(S)
        S_dot[self._ff][:3, :3] = Rt_w
        S_dot[self._ff][3:, 3:] = Rt_w
        rhs = Jc_dot @ S + Jc[:, self._ff] @ S_dot[self._ff]
        S_dot[self._legs] = -np.linalg.solve(Jc[:, self._legs], rhs)
        return S.T @ (Cf @ S + Mf @ S_dot)

    # --------------------------------------------------- forward/inverse
    def forward_dynamics(
        self,
        pose: ArrayLike,
        twist: ArrayLike,
        leg_forces: ArrayLike,
        wrench: ArrayLike | None = None,
        check_workspace: bool = False,
    ) -> np.ndarray:
        """Task-space acceleration ``Xddot`` (time derivative of the world twist).

        Args:
            pose: (6,) pose [m, rad].
            twist: (6,) world-aligned twist.
            leg_forces: (6,) actuator forces along the legs [N] (positive extends).
            wrench: (6,) external ``[f; n]`` at the platform frame origin in world [N, N m].
            check_workspace: raise at a pose outside the workspace (:meth:`evaluate`).
        """
        if type(pose) is not _NDARRAY or pose.dtype is not _F64 or pose.shape != _SHAPE6 or not pose.flags.carray:
            pose = _vector6(pose, "pose")
        if type(twist) is not _NDARRAY or twist.dtype is not _F64 or twist.shape != _SHAPE6 or not twist.flags.carray:
            twist = _vector6(twist, "twist")
        tau = leg_forces
        if type(tau) is not _NDARRAY or tau.dtype is not _F64 or tau.shape != _SHAPE6 or not tau.flags.carray:
            tau = _vector6(leg_forces, "leg_forces")
        F = _ZERO6 if wrench is None else _vector6(wrench, "wrench")
        m, d, q, v, Mf, _, nle, chain = self._hot
        if not _STATE.call(pose, twist, chain):
            check_vector(pose, 6, "pose")  # non-finite entries: let the full checker name them
            check_vector(twist, 6, "twist")
        if self._friction:  # the leg force that moves the platform is tau - F_f(l_dot)
            tau = tau - leg_friction_forces(self.kin.params, self._chain_J_p, twist)
        if check_workspace:
            self._check_workspace(pose, self._chain_lengths, self._chain_J_p)
        _CRBA(m, d, q)  # data.M (= Mf), upper triangle only
        _NLE(m, d, q, v)  # data.nle (= nle), S^T (nle + M_f S_dot Xdot) = Cxd + G
        out = _EMPTY(6)
        status = _FORWARD.call(Mf, nle, tau, F, chain, out)
        if not status:
            return out
        if status == 1:  # non-finite force: let the full checker name it
            check_vector(tau, 6, "leg_forces")
            check_vector(F, 6, "wrench")
        if status == 2:
            raise NumericalError(
                "forward dynamics are not finite at this state (inputs far out of range): "
                f"twist = {np.asarray(twist).tolist()}, leg forces = {tau.tolist()}",
                "Xddot",
            )
        return out

    def inverse_dynamics(
        self,
        pose: ArrayLike,
        twist: ArrayLike,
        accel: ArrayLike,
        wrench: ArrayLike | None = None,
        check_workspace: bool = False,
    ) -> np.ndarray:
        """Leg forces ``tau`` [N] that produce ``accel`` (d/dt of the twist);
        ``check_workspace`` as for :meth:`evaluate`."""
        accel = check_vector(accel, 6, "accel")
        F = np.zeros(6) if wrench is None else check_vector(wrench, 6, "wrench")
        return self.evaluate(pose, twist, False, check_workspace).inverse(accel, F)

    def constraint_dynamics(
        self,
        pose: ArrayLike,
        twist: ArrayLike,
        leg_forces: ArrayLike,
        wrench: ArrayLike | None = None,
    ) -> np.ndarray:
        """``Xddot`` from Pinocchio's full-coordinate ``constraintDynamics``
        (the reference the task-space forward dynamics is tested against)."""
        pose = check_vector(pose, 6, "pose")
        twist = check_vector(twist, 6, "twist")
        tau = check_vector(leg_forces, 6, "leg_forces")
        F = np.zeros(6) if wrench is None else check_vector(wrench, 6, "wrench")
        m, d = self.model, self.data
        legs = self.kin.legs(pose)
        q = self.kin.configuration(pose, legs)
        v = self.kin.velocity(pose, twist, legs)
        tau_f = np.zeros(m.nv)
        tau_f[self.chain.idx_v_act] = tau
        if self._friction:  # friction on the prismatic joints at their own rates (independent of J_p)
            tau_f[self.chain.idx_v_act] -= self.kin.params.actuator.friction(v[self.chain.idx_v_act])
        R = legs.R
        tau_f[self._ff] += np.concatenate([R.T @ F[:3], R.T @ F[3:]])
        if not self._cd_initialized:
            pin.initConstraintDynamics(m, d, self.chain.constraint_models, self._constraint_datas)
            self._cd_initialized = True
        a = pin.constraintDynamics(m, d, q, v, tau_f, self.chain.constraint_models, self._constraint_datas)
        a_ff = a[self._ff]
        return np.concatenate([R @ a_ff[:3] + cross(twist[3:], twist[:3]), R @ a_ff[3:]])

    # --------------------------------------------------------- euler
    def evaluate_euler(
        self,
        pose: ArrayLike,
        pose_rates: ArrayLike,
        coriolis_matrix: bool | None = None,
        check_workspace: bool = False,
    ) -> TaskSpaceDynamics:
        """The dynamics in the paper's coordinates ``X = [x; theta]``,
        ``Xdot = [xdot; theta_dot]``
        (:meth:`~stewart_l1.dynamics.result.TaskSpaceDynamics.to_euler`).

        Raises:
            SingularPoseError: at the Euler-rate gimbal lock ``cos theta_y = 0``.
        """
        pose = check_vector(pose, 6, "pose")
        rates = check_vector(pose_rates, 6, "pose_rates")
        out = self.evaluate(pose, twist_from_pose_rates(pose, rates), coriolis_matrix, check_workspace).to_euler()
        out.velocity = rates.copy()  # exactly the rates given (not T^-1 T rates)
        return out
