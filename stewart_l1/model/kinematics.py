"""Kinematics of the closed chain: inverse, forward, actuator Jacobian,
workspace checks, and the map from the platform twist to the full open-tree
velocity of the Pinocchio model.

Conventions (see :mod:`stewart_l1.conventions`): ``pose = [x, y, z, theta_x,
theta_y, theta_z]`` (c.o.g. in world [m], roll-pitch-yaw [rad]), ``twist =
[v_cog, omega]`` world-aligned. Leg ``i`` runs from the base anchor ``A_i`` to
the platform anchor ``B_i = p + R b_i``; ``l_i = |B_i - A_i|``, ``s_i`` its
unit vector. The actuator Jacobian ``J_p`` gives leg rates from the twist:
``l_dot = J_p @ twist``, rows ``[s_i^T, (b_i x s_i)^T]`` with ``b_i`` in world.

The universal-joint angles of leg ``i`` follow :mod:`stewart_l1.model.geometry`:
``R_U^T s = Rx(q1) Ry(q2) e_z``.

The module functions are the readable NumPy form of each leg expression,
written once (batched over leading axes) for :class:`Kinematics` and the
body-by-body reference :mod:`stewart_l1.dynamics.reference`; their compiled
twins are :mod:`stewart_l1.kernels.legs` and :mod:`stewart_l1.kernels.limits`
(the tests hold the two equal): :func:`leg_geometry`, :func:`leg_rates`,
:func:`centripetal_acceleration`, :func:`leg_accelerations`,
:func:`actuator_jacobian_rows`, :func:`ujoint_angles`,
:func:`ujoint_direction_derivatives`, and the workspace limits and their
messages (:func:`stroke_limits`, :func:`tilt_cosine_limit`,
:func:`limit_message`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike, NDArray

from ..conventions import as_vector6, check_vector, cross, euler_from_rotation, rotation_from_euler
from ..exceptions import ForwardKinematicsError, OptionError, SingularPoseError, UnreachablePoseError
from ..kernels import layout
from .chain import ClosedChainModel
from .geometry import home_leg_directions, ujoint_rotations_world
from .params import Limits, PlatformParams

__all__ = [
    "ChainState",
    "Kinematics",
    "LegState",
    "actuator_jacobian_rows",
    "centripetal_acceleration",
    "condition_number",
    "leg_accelerations",
    "leg_geometry",
    "leg_rates",
    "limit_message",
    "stroke_limits",
    "tilt_cosine_limit",
    "ujoint_angles",
    "ujoint_direction_derivatives",
]

F64 = NDArray[np.float64]


# ---------------------------------------------------------------- leg expressions
def leg_geometry(position: F64, R: F64, platform_anchors: F64, base_anchors: F64) -> tuple[F64, F64, F64]:
    """The legs at the c.o.g. ``position`` (..., 3) [m] and rotation ``R`` (..., 3, 3):
    ``(b, lengths, s)``, the anchor offsets ``b = R B_i`` (..., 6, 3) [m] in
    world, the leg lengths ``l = |p + b - A_i|`` (..., 6) [m] and the unit leg
    directions ``s`` (..., 6, 3); ``platform_anchors`` ``B_i`` (platform frame)
    and ``base_anchors`` ``A_i`` (world) are (6, 3) [m]."""
    b = platform_anchors @ np.swapaxes(R, -1, -2)
    d = np.asarray(position)[..., None, :] + b - base_anchors
    lengths = np.sqrt(np.einsum("...j,...j->...", d, d))
    return b, lengths, d / lengths[..., None]


def leg_rates(b: F64, lengths: F64, s: F64, twist: F64) -> tuple[F64, F64, F64]:
    """``(u, l_dot, s_dot)`` at the world ``twist`` (..., 6): the anchor velocities
    ``u = v + omega x b`` (..., 6, 3) [m/s], the leg rates ``l_dot = s . u``
    (..., 6) [m/s] and the rates of the leg directions ``s_dot = (u - l_dot s) /
    l`` (..., 6, 3) [1/s]."""
    twist = np.asarray(twist)
    u = twist[..., None, :3] + cross(twist[..., None, 3:], b)
    l_dot = np.einsum("...j,...j->...", s, u)
    return u, l_dot, (u - l_dot[..., None] * s) / lengths[..., None]


def centripetal_acceleration(b: F64, omega: F64) -> F64:
    """``omega x (omega x b)`` (..., 6, 3) [m/s^2]: the anchor accelerations of a
    platform turning at ``omega`` (..., 3) [rad/s] with no angular acceleration."""
    w = np.asarray(omega)[..., None, :]
    return cross(w, cross(w, b))


def leg_accelerations(lengths: F64, s: F64, l_dot: F64, s_dot: F64, a_b: F64) -> tuple[F64, F64]:
    """``(l_ddot, s_ddot)`` for the anchor accelerations ``a_b`` (..., 6, 3)
    [m/s^2]: ``l_ddot = s . a_b + l |s_dot|^2`` (..., 6) and ``s_ddot = (a_b -
    l_ddot s - 2 l_dot s_dot) / l`` (..., 6, 3)."""
    l_ddot = np.einsum("...j,...j->...", s, a_b) + lengths * np.einsum("...j,...j->...", s_dot, s_dot)
    s_ddot = (a_b - l_ddot[..., None] * s - 2 * l_dot[..., None] * s_dot) / lengths[..., None]
    return l_ddot, s_ddot


def actuator_jacobian_rows(b: F64, s: F64) -> F64:
    """The actuator Jacobian ``J_p`` (..., 6, 6), rows ``[s_i, b_i x s_i]``
    (``l_dot = J_p twist``)."""
    return np.concatenate([s, cross(b, s)], axis=-1)


def ujoint_angles(R_u: F64, s: F64) -> tuple[F64, F64, F64]:
    """``(q1, q2, s_U)``: the universal-joint angles (..., 6) [rad] of the leg
    directions ``s`` (..., 6, 3), from ``s_U = R_U^T s = Rx(q1) Ry(q2) e_z = [s2,
    -s1 c2, c1 c2]`` (``R_u``: the joint frames in world, (6, 3, 3))."""
    s_u = np.einsum("lji,...lj->...li", R_u, s)
    q2 = np.arcsin(np.clip(s_u[..., 0], -1.0, 1.0))
    q1 = np.arctan2(-s_u[..., 1], s_u[..., 2])
    return q1, q2, s_u


def ujoint_direction_derivatives(q1: F64, q2: F64) -> tuple[F64, ...]:
    """The derivatives of ``s_U(q1, q2) = [s2, -s1 c2, c1 c2]``: ``(c1, s1, c2,
    s2, ds1, ds2, d11, d12, d22)`` with the cosines and sines of the angles
    (..., 6), ``ds_k = d s_U / d q_k`` and ``d_jk = d^2 s_U / d q_j d q_k`` (..., 6, 3)."""
    c1, s1 = np.cos(q1), np.sin(q1)
    c2, s2 = np.cos(q2), np.sin(q2)
    z = np.zeros_like(c1)
    ds1 = np.stack([z, -c1 * c2, -s1 * c2], axis=-1)
    ds2 = np.stack([c2, s1 * s2, -c1 * s2], axis=-1)
    d11 = np.stack([z, s1 * c2, -c1 * c2], axis=-1)
    d12 = np.stack([z, c1 * s2, s1 * s2], axis=-1)
    d22 = np.stack([-s2, s1 * c2, -c1 * c2], axis=-1)
    return c1, s1, c2, s2, ds1, ds2, d11, d12, d22


# ---------------------------------------------------------------- workspace limits
#: The margin [-] on the tilt cosines below which :meth:`Kinematics.check_workspace`
#: computes the tilts (1e-12: a thousand times the rounding of ``cos`` and ``arccos``).
_TILT_SCREEN_MARGIN = 1e-12


def stroke_limits(limits: Limits) -> tuple[float, float]:
    """The leg stroke ``(shortest, longest)`` [m] of the limits (0 and inf where none is given)."""
    lo = 0.0 if limits.leg_length_min is None else limits.leg_length_min
    hi = np.inf if limits.leg_length_max is None else limits.leg_length_max
    return lo, hi


def tilt_cosine_limit(limits: Limits) -> float:
    """``cos(joint_angle_max)``: the smallest accepted ``s . s0`` of a leg
    direction and its home direction (-2, never binding, where none is given)."""
    return -2.0 if limits.joint_angle_max is None else float(np.cos(limits.joint_angle_max))


def limit_message(
    params: PlatformParams,
    name: str,
    pose: ArrayLike,
    lengths: ArrayLike | None = None,
    leg: int = 0,
    value: float = 0.0,
) -> str:
    """What :meth:`Kinematics.check_workspace` says when the limit ``name``
    (``"below_base"``, ``"stroke"``, ``"joint"``, ``"condition"``) rejects
    ``pose``: for ``"stroke"`` the first leg of ``lengths`` (6) [m] outside the
    stroke, for ``"joint"`` the deflection ``value`` [rad] of leg ``leg``
    (0..5), for ``"condition"`` ``cond(J_p) = value``."""
    lim = params.limits
    if name == "below_base":
        z = float(np.asarray(pose)[2])
        return f"platform c.o.g. z = {z:.4g} m is not above the base (z = {params.base_anchor_height})"
    if name == "stroke":
        lo, hi = stroke_limits(lim)
        lengths = np.asarray(lengths)
        i = int(np.flatnonzero((lengths < lo) | (lengths > hi))[0])
        return f"leg {i + 1} length {lengths[i]:.4f} m is outside the stroke [{lo}, {hi}] m"
    if name == "joint":
        assert lim.joint_angle_max is not None
        return (
            f"leg {leg + 1} universal joint deflects {np.rad2deg(value):.1f} deg from home "
            f"(limit {np.rad2deg(lim.joint_angle_max):.1f} deg)"
        )
    if name == "condition":
        return f"pose is singular: cond(J_p) = {value:.3g} exceeds {lim.condition_number_max:.3g}"
    raise OptionError(f"unknown workspace limit {name!r}", "name", name)


@dataclass
class ChainState:
    """Closed-chain state at one pose and twist, from the compiled kernel.

    Buffers are owned by the :class:`Kinematics` that filled them and are
    overwritten by its next :meth:`Kinematics.chain_state` call: copy what
    you keep.

    Attributes:
        q: Closed configuration (nq).
        S: Velocity map (nv, 6), ``v = S @ twist``.
        drift: ``S_dot @ twist`` (nv).
        J_p: Actuator Jacobian (6, 6).
        lengths: Leg lengths (6) [m].
        R: ``R_world_from_platform`` (3, 3).
        v: Full open-tree velocity ``S @ twist`` (nv).
    """

    q: np.ndarray
    S: np.ndarray
    drift: np.ndarray
    J_p: np.ndarray
    lengths: np.ndarray
    R: np.ndarray
    v: np.ndarray


@dataclass
class LegState:
    """Per-leg kinematic quantities at one pose (all in world unless named _U).

    Attributes:
        R: ``R_world_from_platform`` (3, 3).
        b: Platform anchor offsets ``R b_i`` from the c.o.g., in [m], (6, 3).
        lengths: Leg lengths ``l_i`` in [m], (6,).
        s: Unit leg directions, (6, 3).
        q1, q2: Universal-joint angles in [rad], (6,).
        J_p: Actuator Jacobian (6, 6).
    """

    R: np.ndarray | None
    b: np.ndarray | None
    lengths: np.ndarray
    s: np.ndarray
    q1: np.ndarray | None
    q2: np.ndarray | None
    J_p: np.ndarray

    @classmethod
    def from_jacobian(cls, lengths: np.ndarray, J_p: np.ndarray) -> LegState:
        """The part of a leg state that :meth:`Kinematics.check_workspace` reads
        (lengths, leg directions ``s = J_p[:, :3]``, ``J_p``), from the outputs
        of a dynamics evaluation."""
        return cls(None, None, lengths, J_p[:, :3], None, None, J_p)


class Kinematics:
    """Kinematics of one 6-UPS platform; build once, evaluate many times.

    Args:
        params: The platform parameters.
        chain: Its closed-chain Pinocchio model (index maps, closure frames).
    """

    def __init__(self, params: PlatformParams, chain: ClosedChainModel):
        self.params = params
        self.chain = chain
        self.base_anchors = params.base_anchors_world()
        self.platform_anchors = params.platform_anchors_platform()
        self.R_u = ujoint_rotations_world(params)
        self.s_home = home_leg_directions(params)
        self._data = chain.model.createData()
        nv = chain.model.nv
        self._rows_u1 = np.array(chain.idx_v_u1)
        self._rows_u2 = np.array(chain.idx_v_u2)
        self._rows_act = np.array(chain.idx_v_act)
        self._ff = chain.idx_v_ff
        self.nv = nv
        idx_q = np.concatenate([chain.idx_q_u1, chain.idx_q_u2, chain.idx_q_act, [chain.idx_q_ff]])
        idx_v = np.concatenate([chain.idx_v_u1, chain.idx_v_u2, chain.idx_v_act, [chain.idx_v_ff]])
        pairs = chain.mass_matrix_pattern()
        #: The compiled kernels' record of the closed chain (a (1,) ``CHAIN``
        #: record, :func:`stewart_l1.kernels.layout.chain_dtype`): its constants
        #: and the state of the last :meth:`chain_state` call (overwritten by every call).
        self.chain_record = layout.chain(
            chain.model.nq, nv, self.base_anchors, self.platform_anchors, self.R_u, idx_q, idx_v, pairs
        )
        w = self.chain_record[0]
        self._state = ChainState(w["q"], w["S"], w["drift"], w["J_p"], w["lengths"], w["R"], w["v"])

    def chain_state(self, pose: ArrayLike, twist: ArrayLike) -> ChainState:
        """``q``, ``S``, ``v``, ``S_dot @ twist``, ``J_p``, leg lengths and ``R``
        in one compiled call (:mod:`stewart_l1.kernels.chain_state`; the same
        maths as :meth:`configuration`, :meth:`velocity_map`,
        :meth:`drift_acceleration`).

        The result's buffers are reused by the next call: copy what you keep.

        Raises:
            ShapeError: ``pose`` or ``twist`` is not 6 finite numbers.
        """
        pose = as_vector6(pose, "pose")
        twist = as_vector6(twist, "twist")
        if not _chain_state_kernel()(pose, twist, self.chain_record):
            check_vector(pose, 6, "pose")  # non-finite entries: let the full checker name them
            check_vector(twist, 6, "twist")
        return self._state

    # ------------------------------------------------------------------ legs
    def legs(self, pose: ArrayLike) -> LegState:
        """Leg vectors, lengths, universal-joint angles and ``J_p`` at ``pose``."""
        pose = check_vector(pose, 6, "pose")
        R = rotation_from_euler(pose[3:])
        b, lengths, s = leg_geometry(pose[:3], R, self.platform_anchors, self.base_anchors)
        q1, q2, _ = ujoint_angles(self.R_u, s)
        return LegState(R, b, lengths, s, q1, q2, actuator_jacobian_rows(b, s))

    def leg_lengths(self, pose: ArrayLike) -> np.ndarray:
        """Leg lengths ``l_i = |B_i - A_i|`` at ``pose``, in [m], (6,)."""
        return self.legs(pose).lengths

    def actuator_jacobian(self, pose: ArrayLike) -> np.ndarray:
        """``J_p`` (6x6): leg rates [m/s] from the world-aligned twist."""
        return self.legs(pose).J_p

    # ------------------------------------------------------------ workspace
    def check_workspace(self, pose: ArrayLike, legs: LegState | None = None) -> LegState:
        """Raise unless ``pose`` is inside the workspace; return its :class:`LegState`.

        Checks the actuator stroke and universal-joint limits (when the
        parameters give them) and ``cond(J_p) <= limits.condition_number_max``.

        Raises:
            UnreachablePoseError: a leg is out of stroke or a joint beyond its limit.
            SingularPoseError: ``J_p`` is (near) singular.
        """
        pose = check_vector(pose, 6, "pose")
        legs = legs or self.legs(pose)
        params, lim = self.params, self.params.limits
        if pose[2] <= params.base_anchor_height:
            raise UnreachablePoseError(limit_message(params, "below_base", pose), pose, legs.lengths)
        lo, hi = stroke_limits(lim)
        if any(x < lo or x > hi for x in legs.lengths.tolist()):  # (six floats: cheaper than array ops)
            raise UnreachablePoseError(limit_message(params, "stroke", pose, legs.lengths), pose, legs.lengths)
        if lim.joint_angle_max is not None:
            cos_tilt = np.einsum("ij,ij->i", legs.s, self.s_home)
            # every tilt surely within the limit when every cosine exceeds the limit's by a margin
            # far above the rounding of cos/arccos (|d arccos / dx| >= 1); else the tilts themselves
            if not min(cos_tilt.tolist()) > math.cos(lim.joint_angle_max) + _TILT_SCREEN_MARGIN:
                tilt = np.arccos(np.clip(cos_tilt, -1.0, 1.0))
                i = int(np.argmax(tilt))
                if tilt[i] > lim.joint_angle_max:
                    message = limit_message(params, "joint", pose, leg=i, value=float(tilt[i]))
                    raise UnreachablePoseError(message, pose, legs.lengths)
        cond = condition_number(legs.J_p)
        if cond > lim.condition_number_max:
            message = limit_message(params, "condition", pose, value=cond)
            raise SingularPoseError(message, pose, cond, lim.condition_number_max)
        return legs

    # ------------------------------------------------------- configuration
    def configuration(self, pose: ArrayLike, legs: LegState | None = None) -> np.ndarray:
        """Closed configuration ``q`` (nq) of the Pinocchio tree at ``pose``.

        The free flyer gets ``[p, quat_xyzw(R)]``, each leg its universal-joint
        angles and its length (the prismatic joint value).
        """
        pose = check_vector(pose, 6, "pose")
        legs = legs or self.legs(pose)
        c = self.chain
        q = np.zeros(c.model.nq)
        q[c.idx_q_u1] = legs.q1
        q[c.idx_q_u2] = legs.q2
        q[c.idx_q_act] = legs.lengths
        q[c.idx_q_ff : c.idx_q_ff + 3] = pose[:3]
        q[c.idx_q_ff + 3 : c.idx_q_ff + 7] = pin.Quaternion(legs.R).coeffs()
        return q

    def velocity_map(self, pose: ArrayLike, legs: LegState | None = None) -> np.ndarray:
        """``S`` (nv x 6): full open-tree velocity ``v = S @ twist`` on the constraint manifold.

        Rows of the free flyer: ``blockdiag(R^T, R^T)`` (Pinocchio's LOCAL
        free-flyer velocity); rows of leg ``i``: ``l_dot = s^T J_B``,
        ``q1_dot = t1^T J_B / (l cos^2 q2)``, ``q2_dot = t2^T J_B / l`` with
        ``J_B = [I, -[b]x]`` and ``t_k = R_U ds_U/dq_k``.
        """
        legs = legs or self.legs(pose)
        _, _, c2, _, ds1, ds2, _, _, _ = ujoint_direction_derivatives(legs.q1, legs.q2)
        t1 = np.einsum("ijk,ik->ij", self.R_u, ds1) / (legs.lengths * c2**2)[:, None]
        t2 = np.einsum("ijk,ik->ij", self.R_u, ds2) / legs.lengths[:, None]
        S = np.zeros((self.nv, 6))
        R = legs.R
        S[self._ff : self._ff + 3, :3] = R.T
        S[self._ff + 3 : self._ff + 6, 3:] = R.T
        for rows, t in ((self._rows_act, legs.s), (self._rows_u1, t1), (self._rows_u2, t2)):
            S[rows, :3] = t
            S[rows, 3:] = cross(legs.b, t)  # t^T (-[b]x) = (b x t)^T
        return S

    def velocity(self, pose: ArrayLike, twist: ArrayLike, legs: LegState | None = None) -> np.ndarray:
        """Full open-tree velocity ``v`` (nv) for a platform twist."""
        twist = check_vector(twist, 6, "twist")
        return self.velocity_map(pose, legs) @ twist

    def drift_acceleration(self, pose: ArrayLike, twist: ArrayLike, legs: LegState | None = None) -> np.ndarray:
        """Full open-tree acceleration ``S_dot @ twist`` (nv): the joint
        accelerations when the platform twist is constant (``Xddot = 0``).

        Includes the free-flyer term ``-R^T (omega x v)`` (the LOCAL velocity
        of Pinocchio changes even at constant world twist) and, per leg, the
        second-order terms of the leg length and universal-joint angles.
        """
        twist = check_vector(twist, 6, "twist")
        legs = legs or self.legs(pose)
        v, w = twist[:3], twist[3:]
        R, b, s, lengths = legs.R, legs.b, legs.s, legs.lengths
        _, l_dot, s_dot = leg_rates(b, lengths, s, twist)
        a_b = centripetal_acceleration(b, w)  # anchor accelerations at Xddot = 0
        l_ddot, s_ddot = leg_accelerations(lengths, s, l_dot, s_dot, a_b)
        _, _, c2, _, ds1, ds2, d11, d12, d22 = ujoint_direction_derivatives(legs.q1, legs.q2)
        sd_u = np.einsum("ikj,ik->ij", self.R_u, s_dot)
        sdd_u = np.einsum("ikj,ik->ij", self.R_u, s_ddot)
        qd1 = np.einsum("ij,ij->i", ds1, sd_u) / c2**2
        qd2 = np.einsum("ij,ij->i", ds2, sd_u)
        h = d11 * (qd1**2)[:, None] + 2 * d12 * (qd1 * qd2)[:, None] + d22 * (qd2**2)[:, None]
        a = np.zeros(self.nv)
        a[self._rows_act] = l_ddot
        a[self._rows_u1] = np.einsum("ij,ij->i", ds1, sdd_u - h) / c2**2
        a[self._rows_u2] = np.einsum("ij,ij->i", ds2, sdd_u - h)
        a[self._ff : self._ff + 3] = -R.T @ cross(w, v)
        return a

    # ------------------------------------------------------------ closure
    def closure_residual(self, q: np.ndarray) -> float:
        """Largest distance between a leg tip and its platform anchor, in [m]."""
        m, d = self.chain.model, self._data
        pin.framesForwardKinematics(m, d, q)
        return max(
            float(np.linalg.norm(d.oMf[t].translation - d.oMf[a].translation))
            for t, a in zip(self.chain.tip_frames, self.chain.anchor_frames)
        )

    # ------------------------------------------------------------ forward
    def forward(
        self,
        leg_lengths: ArrayLike,
        guess: ArrayLike | None = None,
        tol: float = 1e-12,
        max_iterations: int = 30,
    ) -> np.ndarray:
        """Pose from leg lengths by Newton's method on ``l(X) = leg_lengths``.

        Each step solves ``J_p @ [dp, dphi] = l_target - l(X)`` and updates
        ``p += dp``, ``R = exp([dphi]x) R`` (world-aligned increment), so the
        iteration is independent of the Euler singularity.

        Args:
            leg_lengths: Target leg lengths in [m], (6,).
            guess: Initial pose, default the home pose.
            tol: Convergence tolerance on ``max |l(X) - l_target|`` in [m].
            max_iterations: Newton iterations before giving up.

        Raises:
            ForwardKinematicsError: no convergence, or a singular step.
        """
        target = check_vector(leg_lengths, 6, "leg_lengths")
        if np.any(target <= 0):
            raise ForwardKinematicsError("leg lengths must be positive", target, 0, float("nan"))
        pose = self.params.home_pose.copy() if guess is None else check_vector(guess, 6, "guess").copy()
        p, R = pose[:3].copy(), rotation_from_euler(pose[3:])
        residual = np.inf
        for it in range(1, max_iterations + 1):
            b, lengths, s = leg_geometry(p, R, self.platform_anchors, self.base_anchors)
            err = target - lengths
            residual = float(np.max(np.abs(err)))
            if residual <= tol:
                return np.concatenate([p, euler_from_rotation(R)])
            J = actuator_jacobian_rows(b, s)
            try:
                step = np.linalg.solve(J, err)
            except np.linalg.LinAlgError:
                raise ForwardKinematicsError(
                    f"singular actuator Jacobian at Newton iteration {it}", target, it, residual
                ) from None
            if not np.all(np.isfinite(step)) or np.linalg.norm(step) > 10.0:
                raise ForwardKinematicsError(
                    f"Newton step diverged at iteration {it} (|step| = {np.linalg.norm(step):.3g})",
                    target,
                    it,
                    residual,
                )
            p = p + step[:3]
            R = _exp_so3(step[3:]) @ R
        raise ForwardKinematicsError(
            f"forward kinematics did not converge in {max_iterations} iterations "
            f"(leg-length residual {residual:.3g} m); the lengths may be unreachable",
            target,
            max_iterations,
            residual,
        )


def _exp_so3(phi: np.ndarray) -> np.ndarray:
    return pin.exp3(phi)


def condition_number(J: np.ndarray) -> float:
    """2-norm condition number of ``J`` (inf when singular)."""
    sv = np.linalg.svd(J, compute_uv=False)
    return float(sv[0] / sv[-1]) if sv[-1] > 0 else float("inf")


@cache
def _chain_state_kernel():
    """:func:`stewart_l1.kernels.chain_state.closed_chain_state`, imported on
    first use (the kinematics alone import no compiled kernel, nor numba)."""
    from ..kernels.chain_state import closed_chain_state  # noqa: PLC0415 - on first use

    return closed_chain_state
