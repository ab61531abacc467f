"""Exact first derivatives of the task-space forward and inverse dynamics.

Stage of the data flow: task-space dynamics -> **derivatives** -> linearization
(:mod:`.linearization`), closed-loop analysis (:mod:`stewart_l1.control.linearization`),
design-model fidelity (:mod:`stewart_l1.fidelity.design_model`).

Notation. ``X = [p; theta]`` (c.o.g. in world [m]; ``R = Rz Ry Rx`` [rad]),
``V = [v; omega]`` the world-aligned twist, ``A = dV/dt``,
``T(theta) = blockdiag(I3, E(theta))``, ``omega = E theta_dot``; ``tau`` the
six leg forces [N]; ``F = [f; n]`` a wrench at the c.o.g. in world [N, N m].

Everything is derived from the task-space inverse dynamics

    h(X, V, A) = M(X) A + Cxd(X, V) + G(X) + J_p^T F_f(J_p V),      equation of motion  h(X, V, a) = J_p(X)^T tau + F,

and its partials ``H = dh/d[X, V]`` (6 x 12, at fixed ``A``) and ``dh/dA = M``,
plus ``K = d(J_p^T tau)/dX`` (6 x 6, at fixed ``tau``). ``H`` and ``K`` come from
the hand-written forward-mode tangent of the compiled virtual-work kernel
(:mod:`stewart_l1.kernels.virtual_work_tangent`): exact to round-off, no
finite differences; the tests hold them to central differences with Richardson
extrapolation of the Pinocchio dynamics.

**Forward dynamics** ``a = M^-1 (J_p^T tau + F - Cxd - G)``. The implicit
function theorem on ``h(X, V, a) = J_p^T tau + F``::

    da/dX = M^-1 (K - H_X(a)),   da/dV = -M^-1 H_V,   da/dtau = M^-1 J_p^T,   da/dF = M^-1.

State space ``x = [p; theta; v; omega]`` (12), ``xdot = f(x, tau, F) = [v; E^-1 omega; a]``::

        | 0   0                  I      0     |        | 0          |          | 0    |
    A = | 0   d(E^-1 omega)/dth  0      E^-1  |,  B =  | 0          |,  B_F =  | 0    |
        | da/dp  da/dtheta       da/dv  da/domega |    | M^-1 J_p^T |          | M^-1 |

with ``theta_dot = E^-1 omega``: ``thd_x = (cz w_x + sz w_y) / cy``,
``thd_y = -sz w_x + cz w_y``, ``thd_z = w_z + sy thd_x`` (singular at
``cos theta_y = 0``, where a :class:`~stewart_l1.exceptions.SingularPoseError` is raised).

**Inverse dynamics** ``tau = J_p^-T (h(X, V, A) - F)``::

    dtau/dX = J_p^-T (H_X(A) - K(tau)),   dtau/dV = J_p^-T H_V,   dtau/dA = J_p^-T M,   dtau/dF = -J_p^-T.

**Euler-rate coordinates** (the paper's ``Xdot_e = [pdot; theta_dot]``),
``V = T Xdot_e``, ``A = T Xddot_e + Tdot Xdot_e``. With ``r = theta_dot``,
``c(theta, r) = Edot r = sum_j r_j (dE/dtheta_j) r``::

    dc/dr_k = (dE/dtheta_k) r + Edot e_k,     dc/dtheta_k = sum_j r_j (d2E/dtheta_k dtheta_j) r,
    d(E r)/dtheta_k = (dE/dtheta_k) r,       d(E^-1 y)/dtheta_k = -E^-1 (dE/dtheta_k) E^-1 y.

Forward, state ``x_e = [X; Xdot_e]``, ``xdot_e = [Xdot_e; Xddot_e]``,
``Xddot_e = [a_lin; E^-1 (a_ang - c)]``, ``a = a(X, T Xdot_e, tau, F)``:
``da/dX|_e = da/dX + da/dV d(T Xdot_e)/dX``, ``da/dXdot_e = da/dV T``, then the
chain rule through ``E^-1 (a_ang - c)``; the inputs stay the leg forces and the
world wrench: ``B_e = [0; T^-1 M^-1 J_p^T]``, ``B_F,e = [0; T^-1 M^-1]``.
Inverse, ``tau_e(X, Xdot_e, Xddot_e) = tau(X, V, A)``::

    dtau_e/dXddot_e = dtau/dA T,     dtau_e/dXdot_e = dtau/dV T + dtau/dA d(Tdot Xdot_e)/dXdot_e,
    dtau_e/dX = dtau/dX + dtau/dV d(T Xdot_e)/dX + dtau/dA d(T Xddot_e + Tdot Xdot_e)/dX.

Back-end: the compiled virtual-work model, leg model ``"exact"`` (the URDF's
universal-joint spin, equal to Pinocchio's dynamics to round-off) or ``"tsai"``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..conventions import (
    EULER_RATE_COS_MIN,
    angular_velocity_from_euler_rates_matrix_dot,
    as_vector6,
    check_vector,
    twist_from_euler_rates_matrix,
)
from ..exceptions import NumericalError, PoseError, ShapeError, SingularPoseError
from ..kernels.virtual_work import NONFINITE, SINGULAR_M, UJOINT_SINGULAR, ZERO_LEG
from ..kernels.virtual_work_tangent import (
    EULER_SINGULAR,
    SINGULAR_J,
    vw_forward_derivatives,
    vw_inverse_derivatives,
)
from ..model.params import PlatformParams
from .reference import LegModel
from .virtual_work import kernel_constants

__all__ = [
    "STATE_NAMES",
    "STATE_NAMES_EULER",
    "ForwardDerivatives",
    "InverseDerivatives",
    "euler_matrix_partials",
    "forward_derivatives",
    "forward_derivatives_euler",
    "inverse_derivatives",
    "inverse_derivatives_euler",
]

Coordinates = Literal["twist", "euler"]

#: State ordering of the world-twist state space ``x = [p; theta; v; omega]`` (units in brackets).
STATE_NAMES = (
    "x [m]", "y [m]", "z [m]", "theta_x [rad]", "theta_y [rad]", "theta_z [rad]",
    "vx [m/s]", "vy [m/s]", "vz [m/s]", "wx [rad/s]", "wy [rad/s]", "wz [rad/s]",
)  # fmt: skip
#: State ordering of the Euler-rate state space ``x_e = [X; Xdot_e]``.
STATE_NAMES_EULER = STATE_NAMES[:6] + (
    "xdot [m/s]", "ydot [m/s]", "zdot [m/s]", "theta_x_dot [rad/s]", "theta_y_dot [rad/s]", "theta_z_dot [rad/s]",
)  # fmt: skip


@dataclass(eq=False)
class ForwardDerivatives:
    """``xdot = f(x, tau, F)`` at one state and its exact Jacobians.

    Attributes:
        coordinates: ``"twist"``: ``x = [p; theta; v; omega]`` (world twist);
            ``"euler"``: ``x = [X; Xdot_e]`` (the paper's Euler pose rates).
        pose: The pose ``X`` (6) [m, rad].
        velocity: The velocity coordinates (6): ``V`` (twist) or ``Xdot_e`` (euler).
        leg_forces: ``tau`` (6) [N].
        wrench: ``F = [f; n]`` at the c.o.g. in world (6) [N, N m].
        xdot: ``f(x, tau, F)`` (12): the state derivative at this point.
        A: ``df/dx`` (12, 12).
        B: ``df/dtau`` (12, 6) [per N].
        B_wrench: ``df/dF`` (12, 6) (``F`` stays the world wrench in both coordinates).
        actuation_jacobian: ``K = d(J_p^T tau)/dX`` (6, 6) at fixed ``tau``
            (the pose dependence of the generalized actuator force, world-twist coordinates).
    """

    coordinates: Coordinates
    pose: NDArray[np.float64]
    velocity: NDArray[np.float64]
    leg_forces: NDArray[np.float64]
    wrench: NDArray[np.float64]
    xdot: NDArray[np.float64]
    A: NDArray[np.float64]
    B: NDArray[np.float64]
    B_wrench: NDArray[np.float64]
    actuation_jacobian: NDArray[np.float64]

    @property
    def state(self) -> NDArray[np.float64]:
        """The state ``x = [X; velocity]`` (12)."""
        return np.concatenate([self.pose, self.velocity])

    @property
    def accel(self) -> NDArray[np.float64]:
        """The velocity-coordinate derivative (6): ``dV/dt`` (twist) or ``Xddot_e`` (euler)."""
        return self.xdot[6:]


@dataclass(eq=False)
class InverseDerivatives:
    """Leg forces ``tau = ID(X, Xdot, Xddot, F)`` [N] and their exact partials (6, 6 each).

    Attributes:
        coordinates: ``"twist"`` (``Xdot = V`` the world twist, ``Xddot = dV/dt``)
            or ``"euler"`` (``Xdot_e``, ``Xddot_e`` the Euler pose rates and their derivative).
        pose: ``X`` (6) [m, rad].
        velocity: ``Xdot`` (6) in :attr:`coordinates`.
        accel: ``Xddot`` (6) in :attr:`coordinates`.
        wrench: ``F`` (6), world [N, N m].
        leg_forces: ``tau`` (6) [N].
        d_pose: ``dtau/dX`` [N/m, N/rad].
        d_velocity: ``dtau/dXdot``.
        d_accel: ``dtau/dXddot``.
        d_wrench: ``dtau/dF`` [-, 1/m].
    """

    coordinates: Coordinates
    pose: NDArray[np.float64]
    velocity: NDArray[np.float64]
    accel: NDArray[np.float64]
    wrench: NDArray[np.float64]
    leg_forces: NDArray[np.float64]
    d_pose: NDArray[np.float64]
    d_velocity: NDArray[np.float64]
    d_accel: NDArray[np.float64]
    d_wrench: NDArray[np.float64]


_ZERO6 = np.zeros(6)
_ZERO6.setflags(write=False)


def _raise_for_status(status: int, pose: NDArray[np.float64]) -> None:
    """The typed error of a kernel status code (nothing for OK)."""
    if status == 0:
        return
    if status == ZERO_LEG:
        raise PoseError("a leg has zero length (base and platform anchors coincide)", pose)
    if status == UJOINT_SINGULAR:
        raise SingularPoseError(
            "a universal joint is at its singularity (leg along the joint's first axis), cos(q2) = 0", pose
        )
    if status == EULER_SINGULAR:
        raise SingularPoseError(
            "the state x = [p; theta; v; omega] is singular at theta_y = +-pi/2 (Euler-rate gimbal lock): "
            f"theta_y = {pose[4]:.6g} rad",
            pose,
        )
    if status == SINGULAR_J:
        raise SingularPoseError(
            "the actuator Jacobian J_p is singular (cond beyond the parameter set's limit): no finite leg forces", pose
        )
    if status == SINGULAR_M:
        raise NumericalError("the task-space mass matrix is not positive definite", "M")
    if status == NONFINITE:
        raise ShapeError("inputs", "finite values", "NaN or inf", "NaN or inf entry")
    raise NumericalError(f"derivative kernel failed with status {status}")  # pragma: no cover


def _inputs(*pairs: tuple[ArrayLike | None, str]) -> list[NDArray[np.float64]]:
    """Each ``(value, name)`` as a float (6,) array (``None``: zeros); the
    kernels check finiteness (then :func:`_name_nonfinite` names the culprit)."""
    return [np.zeros(6) if value is None else as_vector6(value, name) for value, name in pairs]


def _name_nonfinite(status: int, named: dict[str, NDArray[np.float64]]) -> None:
    """Raise the :class:`ShapeError` of the first non-finite input after a
    :data:`NONFINITE` status."""
    if status == NONFINITE:
        for name, value in named.items():
            check_vector(value, 6, name)


def _checked(*pairs: tuple[ArrayLike | None, str]) -> list[NDArray[np.float64]]:
    """Each ``(value, name)`` as a finite float (6,) array (``None``: zeros)."""
    return [np.zeros(6) if value is None else check_vector(value, 6, name) for value, name in pairs]


def _check_gimbal(pose: NDArray[np.float64]) -> None:
    if not abs(np.cos(pose[4])) > EULER_RATE_COS_MIN:
        _raise_for_status(EULER_SINGULAR, pose)


def forward_derivatives(
    params: PlatformParams,
    pose: ArrayLike,
    twist: ArrayLike,
    leg_forces: ArrayLike,
    wrench: ArrayLike | None = None,
    leg_model: LegModel = "exact",
) -> ForwardDerivatives:
    """Forward dynamics and its Jacobians in the world-twist state space.

    Args:
        params: Platform parameters.
        pose: ``[x, y, z, theta_x, theta_y, theta_z]`` (6) [m, rad].
        twist: World-aligned twist ``[v; omega]`` (6) [m/s, rad/s].
        leg_forces: ``tau`` (6) [N], positive extending.
        wrench: ``[f; n]`` at the c.o.g. in world (6) [N, N m], or ``None``.
        leg_model: ``"exact"`` (default, equal to Pinocchio) or ``"tsai"``.

    Returns:
        :class:`ForwardDerivatives` with ``coordinates = "twist"``, ``x = [p; theta; v; omega]``.

    Raises:
        ShapeError: an input is not 6 finite numbers.
        SingularPoseError: ``cos theta_y = 0`` (the state's Euler angles are
            singular) or a universal joint at its singularity.
        PoseError: a zero-length leg.
    """
    pose, twist, tau, F = _inputs((pose, "pose"), (twist, "twist"), (leg_forces, "leg_forces"), (wrench, "wrench"))
    pc = kernel_constants(params, leg_model)[0]
    xdot, A, B, BF, K = np.empty(12), np.empty((12, 12)), np.empty((12, 6)), np.empty((12, 6)), np.empty((6, 6))
    status = vw_forward_derivatives(pose, twist, tau, F, pc, xdot, A, B, BF, K)
    if status:
        _name_nonfinite(status, {"pose": pose, "twist": twist, "leg_forces": tau, "wrench": F})
        _raise_for_status(status, pose)
    return ForwardDerivatives("twist", pose.copy(), twist.copy(), tau.copy(), F.copy(), xdot, A, B, BF, K)


def inverse_derivatives(
    params: PlatformParams,
    pose: ArrayLike,
    twist: ArrayLike,
    accel: ArrayLike,
    wrench: ArrayLike | None = None,
    leg_model: LegModel = "exact",
) -> InverseDerivatives:
    """Inverse dynamics (leg forces) and its Jacobians in world-twist coordinates.

    Args:
        params: Platform parameters.
        pose: (6) [m, rad].
        twist: World twist ``V`` (6) [m/s, rad/s].
        accel: ``A = dV/dt`` (6) [m/s^2, rad/s^2].
        wrench: ``[f; n]`` at the c.o.g. in world (6) [N, N m], or ``None``.
        leg_model: ``"exact"`` (default) or ``"tsai"``.

    Returns:
        :class:`InverseDerivatives` with ``coordinates = "twist"``.

    Raises:
        ShapeError: an input is not 6 finite numbers.
        SingularPoseError: ``J_p`` singular, or a universal joint at its singularity.
        PoseError: a zero-length leg.
    """
    pose, twist, acc, F = _inputs((pose, "pose"), (twist, "twist"), (accel, "accel"), (wrench, "wrench"))
    pc = kernel_constants(params, leg_model)[0]
    tau, DX, DV, DA, DF, K = (np.empty(6),) + tuple(np.empty((6, 6)) for _ in range(5))
    status = vw_inverse_derivatives(pose, twist, acc, F, pc, tau, DX, DV, DA, DF, K)
    if status:
        _name_nonfinite(status, {"pose": pose, "twist": twist, "accel": acc, "wrench": F})
        _raise_for_status(status, pose)
    return InverseDerivatives("twist", pose.copy(), twist.copy(), acc.copy(), F.copy(), tau, DX, DV, DA, DF)


# ------------------------------------------------------------- Euler-rate maps
def euler_matrix_partials(angles: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``dE/dtheta_j`` (3, 3, 3), index ``[j]``, and ``d2E/dtheta_j dtheta_k``
    (3, 3, 3, 3), index ``[j, k]``, of ``E(theta) = [Rz Ry e_x, Rz e_y, e_z]``
    (:func:`~stewart_l1.conventions.angular_velocity_from_euler_rates_matrix`;
    ``E`` does not depend on ``theta_x``).

    Args:
        angles: ``[theta_x, theta_y, theta_z]`` (3) [rad].
    """
    a = np.asarray(angles, dtype=float)
    cy, sy, cz, sz = np.cos(a[1]), np.sin(a[1]), np.cos(a[2]), np.sin(a[2])
    d = np.zeros((3, 3, 3))
    d[1, :, 0] = [-sy * cz, -sy * sz, -cy]  # dE/dtheta_y
    d[2, :, 0] = [-cy * sz, cy * cz, 0.0]  # dE/dtheta_z
    d[2, :, 1] = [-cz, -sz, 0.0]
    d2 = np.zeros((3, 3, 3, 3))
    d2[1, 1, :, 0] = [-cy * cz, -cy * sz, sy]
    d2[1, 2, :, 0] = d2[2, 1, :, 0] = [sy * sz, -sy * cz, 0.0]
    d2[2, 2, :, 0] = [-cy * cz, -cy * sz, 0.0]
    d2[2, 2, :, 1] = [sz, -cz, 0.0]
    return d, d2


@dataclass(frozen=True)
class _EulerMaps:
    """The Euler-rate maps at ``(theta, r = theta_dot, rdot)``: ``T``, ``E^-1``,
    and the partials of ``V = T Xdot_e`` and ``A = T Xddot_e + Tdot Xdot_e``
    (6, 6 each, only the angular rows are non-zero in the ``d*_dX`` ones)."""

    T: NDArray[np.float64]
    E_inv: NDArray[np.float64]
    dE: NDArray[np.float64]
    c: NDArray[np.float64]  # Edot r (3)
    dV_dX: NDArray[np.float64]  # d(T Xdot_e)/dX
    dc_dX: NDArray[np.float64]  # d(Tdot Xdot_e)/dX
    dc_dXdot: NDArray[np.float64]  # d(Tdot Xdot_e)/dXdot_e
    dTrdd_dX: NDArray[np.float64]  # d(T Xddot_e)/dX (zero unless rates_dot given)


def _euler_maps(pose: NDArray[np.float64], rates: NDArray[np.float64], rates_dot: NDArray[np.float64]) -> _EulerMaps:
    _check_gimbal(pose)
    th, r, rd = pose[3:], rates[3:], rates_dot[3:]
    T = twist_from_euler_rates_matrix(pose)
    E = T[3:, 3:]
    Edot = angular_velocity_from_euler_rates_matrix_dot(th, r)
    dE, d2E = euler_matrix_partials(th)
    dV, dc, dcr, dTr = (np.zeros((6, 6)) for _ in range(4))
    for k in range(3):
        dV[3:, 3 + k] = dE[k] @ r
        dTr[3:, 3 + k] = dE[k] @ rd
        dc[3:, 3 + k] = np.einsum("j,jab,b->a", r, d2E[k], r)
        dcr[3:, 3 + k] = dE[k] @ r + Edot[:, k]
    return _EulerMaps(T, np.linalg.inv(E), dE, Edot @ r, dV, dc, dcr, dTr)


def forward_derivatives_euler(
    params: PlatformParams,
    pose: ArrayLike,
    pose_rates: ArrayLike,
    leg_forces: ArrayLike,
    wrench: ArrayLike | None = None,
    leg_model: LegModel = "exact",
) -> ForwardDerivatives:
    """Forward dynamics and its Jacobians in the paper's state ``x_e = [X; Xdot_e]``
    (``xdot_e = [Xdot_e; Xddot_e]``; module docstring for the chain rule).

    Args:
        params: Platform parameters.
        pose: (6) [m, rad].
        pose_rates: ``Xdot_e = [pdot; theta_dot]`` (6) [m/s, rad/s].
        leg_forces: ``tau`` (6) [N].
        wrench: world wrench at the c.o.g. (6) [N, N m], or ``None``.
        leg_model: ``"exact"`` (default) or ``"tsai"``.

    Returns:
        :class:`ForwardDerivatives` with ``coordinates = "euler"``.

    Raises:
        SingularPoseError: at the Euler-rate gimbal lock ``cos theta_y = 0``.
        ShapeError, PoseError: as :func:`forward_derivatives`.
    """
    pose, rates, tau, F = _checked(
        (pose, "pose"), (pose_rates, "pose_rates"), (leg_forces, "leg_forces"), (wrench, "wrench")
    )
    em = _euler_maps(pose, rates, _ZERO6)
    fd = forward_derivatives(params, pose, em.T @ rates, tau, F, leg_model)
    a_X = fd.A[6:, :6] + fd.A[6:, 6:] @ em.dV_dX  # da/dX at fixed Xdot_e
    a_R = fd.A[6:, 6:] @ em.T  # da/dXdot_e
    w = fd.accel[3:] - em.c  # E Xddot_e,ang
    rdd = np.concatenate([fd.accel[:3], em.E_inv @ w])
    lower = np.vstack([np.hstack([a_X[:3], a_R[:3]]), np.zeros((3, 12))])
    ang = np.hstack([a_X[3:] - em.dc_dX[3:], a_R[3:] - em.dc_dXdot[3:]])
    lower[3:] = em.E_inv @ ang
    for k in range(3):  # d(E^-1)/dtheta_k w = -E^-1 dE_k E^-1 w
        lower[3:, 3 + k] -= em.E_inv @ (em.dE[k] @ (em.E_inv @ w))
    A = np.block([[np.zeros((6, 6)), np.eye(6)], [lower]])
    Tinv = np.eye(6)
    Tinv[3:, 3:] = em.E_inv
    B = np.vstack([np.zeros((6, 6)), Tinv @ fd.B[6:]])
    BF = np.vstack([np.zeros((6, 6)), Tinv @ fd.B_wrench[6:]])
    xdot = np.concatenate([rates, rdd])
    return ForwardDerivatives("euler", pose, rates, tau, F, xdot, A, B, BF, fd.actuation_jacobian)


def inverse_derivatives_euler(
    params: PlatformParams,
    pose: ArrayLike,
    pose_rates: ArrayLike,
    pose_accel: ArrayLike,
    wrench: ArrayLike | None = None,
    leg_model: LegModel = "exact",
) -> InverseDerivatives:
    """Leg forces ``tau_e(X, Xdot_e, Xddot_e)`` and their Jacobians in the paper's coordinates.

    Args:
        params: Platform parameters.
        pose: (6) [m, rad].
        pose_rates: ``Xdot_e`` (6) [m/s, rad/s].
        pose_accel: ``Xddot_e`` (6) [m/s^2, rad/s^2].
        wrench: world wrench at the c.o.g. (6) [N, N m], or ``None``.
        leg_model: ``"exact"`` (default) or ``"tsai"``.

    Raises:
        SingularPoseError: at the gimbal lock, or ``J_p`` singular.
    """
    pose, rates, rdd, F = _checked(
        (pose, "pose"), (pose_rates, "pose_rates"), (pose_accel, "pose_accel"), (wrench, "wrench")
    )
    em = _euler_maps(pose, rates, rdd)
    V = em.T @ rates
    A = em.T @ rdd + np.concatenate([np.zeros(3), em.c])
    tw = inverse_derivatives(params, pose, V, A, F, leg_model)
    d_pose = tw.d_pose + tw.d_velocity @ em.dV_dX + tw.d_accel @ (em.dTrdd_dX + em.dc_dX)
    d_vel = tw.d_velocity @ em.T + tw.d_accel @ em.dc_dXdot
    d_acc = tw.d_accel @ em.T
    return InverseDerivatives("euler", pose, rates, rdd, F, tw.leg_forces, d_pose, d_vel, d_acc, tw.d_wrench)
