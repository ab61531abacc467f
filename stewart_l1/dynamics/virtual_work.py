"""Task-space dynamics of the 6-UPS platform by the principle of virtual work.

Stage of the data flow: kinematics -> **task-space dynamics** (the closed-form
path, independent of Pinocchio). The closed-form model of the reference paper
(Eqs. 1-16, after Tsai 2000), for one pose or a batch of ``N`` poses::

    M(X) Xdd + Cxd(X, Xd) + G(X) = J_p(X)^T (tau - F_f(l_dot)) + F_ext

* ``X = [x, y, z, theta_x, theta_y, theta_z]``: pose of the platform frame in
  ``world`` [m] and roll-pitch-yaw angles [rad], ``R = Rz Ry Rx`` (the frame's
  origin is the platform c.o.g. in the shipped sets; a set may place the
  c.o.g. at ``c`` in the frame, ``[platform] cog``).
* ``Xd = [v, omega]``: twist, velocity of the frame origin [m/s] and angular
  velocity [rad/s], both world-aligned; ``Xdd`` is its time derivative.
* ``tau``: the six leg (prismatic actuator) forces [N], positive extending;
  ``F_f`` the legs' friction (``[actuator]``, :func:`stewart_l1.model.bodies.leg_friction`).
* ``F_ext = [f, n]``: external wrench on the platform, force [N] through the
  frame origin and moment [N m] about it, both world-aligned.

**The platform body** (platform and ``[[payload]]`` tables lumped, mass
``m``, c.o.g. ``r = R c``, tensor ``I_w = R I_c R^T``) contributes
``J_c^T [m (a_c - g); I_w alpha + omega x I_w omega]`` with ``a_c = a +
alpha x r + omega x (omega x r)`` and ``J_c^T [f; n] = [f; r x f + n]``: a
point mass at ``r`` in ``M`` plus ``I_w``, the force ``m omega x (omega x r)``
in ``Cxd``, the weight's moment ``r x (-m g)`` in ``G``. **The rotors**
(``[actuator]``): a reflected mass ``m_r`` on each prismatic joint, kinetic
energy ``m_r l_dot^2 / 2``, adds ``J_p^T diag(m_r) J_p`` to ``M`` and
``J_p^T diag(m_r) J_p_dot Xd`` to ``Cxd``.
* ``J_p``: actuator Jacobian, ``l_dot = J_p Xd``; row ``i`` is the Pluecker
  line ``[s_i, b_i x s_i]`` of leg ``i``.

Leg ``i`` runs from the base anchor ``A_i`` (universal joint) to the platform
anchor ``B_i = p + b_i`` (spherical joint), ``b_i = R B_i^platform``, with
length ``l`` and unit direction ``s``. Its cylinder has its c.o.g. at
``A + e1 s`` and its rod at ``B - e2 s``; both parts rotate together with the
angular velocity ``omega_leg`` and are axisymmetric, world inertia
``I = I_t (1 - s s^T) + I_a s s^T`` each. Two leg rotation models:

``"tsai"``
    The paper's (Tsai 2000): ``omega_leg = s x s_dot``, no spin about the leg
    axis, so the axial inertias drop out.
``"exact"``
    The universal joint at the base (first axis ``a1`` base-fixed, as in the
    URDF, see :mod:`stewart_l1.model.geometry`) adds the spin it imposes:
    ``omega_leg = s x s_dot + sigma s`` with
    ``sigma = h (a1 . (s x s_dot)) / (1 - h^2)``, ``h = a1 . s = sin q2``.
    This closed form is the one the compiled kernel uses; it is the same as
    ``omega = q1_dot a1 + q2_dot a2(q1)`` from the joint rates, which the
    readable reference (:mod:`stewart_l1.dynamics.reference`) evaluates
    literally (arcsin/atan2) as an independent check. Singular at ``cos q2 = 0``.

With ``Ia = 0`` the two models have the same kinetic energy, hence the same
dynamics (the spin carries no energy).

Two paths (``compiled=``): ``True`` (default), the compiled single-pose
kernel :func:`stewart_l1.kernels.virtual_work.vw_dynamics` (per leg the anchor
force ``F = alpha a0 + c_s s + c_sd s_dot (+ spin terms)`` and the leg mass
matrix ``alpha I + gamma s s^T (+ beta w w^T)`` on the Pluecker rows, see its
docstring), looped over a batch on one core or, from
:data:`PARALLEL_MIN_BATCH` poses, on all cores; ``False``, the readable
body-by-body NumPy reference :func:`stewart_l1.dynamics.reference.reference_dynamics`
(much slower, measured by ``stewart-l1 bench``; the tests hold the two equal
to 1e-12 relative).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..conventions import as_batch
from ..exceptions import OptionError, PoseError, ShapeError, SingularPoseError
from ..kernels.virtual_work import (
    NONFINITE,
    NONFINITE_TERMS,
    UJOINT_SINGULAR,
    ZERO_LEG,
    vw_batch,
    vw_batch_parallel,
)
from ..model.kernel_constants import constants_record
from ..model.params import PlatformParams
from .reference import LEG_MODELS, LegModel, check_leg_model, leg_friction_forces, reference_dynamics
from .result import TaskSpaceDynamics

__all__ = [
    "LEG_MODELS",
    "PARALLEL_MIN_BATCH",
    "kernel_constants",
    "random_states",
    "spin_effect",
    "virtual_work_dynamics",
    "virtual_work_forward_dynamics",
    "virtual_work_inverse_dynamics",
]

#: Smallest batch evaluated on all cores (below it, the thread launch costs more than it
#: saves): on the 2-core development machine the parallel kernel was ahead from 16
#: poses on; 32 leaves a margin for a slower thread launch (the N = 100 row of
#: ``stewart-l1 bench`` times a batch above it).
PARALLEL_MIN_BATCH = 32


def kernel_constants(params: PlatformParams, leg_model: str = "exact") -> NDArray:
    """The compiled kernels' constant record of ``params`` (built once per
    parameter set and leg model, kept by ``params``; read-only).

    Raises:
        LegModelError: unknown ``leg_model``.
    """
    exact = check_leg_model(leg_model)
    return params.derived(f"kernels.constants.{leg_model}", lambda p: constants_record(p, exact))


def _raise_status(status: NDArray) -> None:
    """Raise for the first row whose status is neither OK nor :data:`NONFINITE_TERMS`
    (the caller checks the terms of those)."""
    failed = (status != 0) & (status != NONFINITE_TERMS)
    if not failed.any():
        return
    bad = int(np.argmax(failed))
    code = int(status[bad])
    if code == ZERO_LEG:
        raise PoseError(f"a leg has zero length (base and platform anchors coincide) at row {bad}")
    if code == NONFINITE:  # (as_batch rejects these first)
        raise ShapeError("pose, twist", "finite values", f"NaN or inf in row {bad}")
    if code == UJOINT_SINGULAR:
        raise SingularPoseError(
            "a universal joint is at its singularity (leg along the joint's first axis), cos(q2) = 0"
            + (f" at row {bad}" if status.size > 1 else "")
        )


def _rows(value: ArrayLike, name: str, n: int | None = None) -> tuple[NDArray[np.float64], bool]:
    """:func:`~stewart_l1.conventions.as_batch` for the compiled batch: an (N, 6)
    batch of floats (of ``n`` rows if given) is taken without the finiteness
    pass (the kernel tests every row and reports it; the caller then runs
    ``as_batch``, which raises as before); any other value goes through ``as_batch``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return as_batch(value, name, n)
    if arr.ndim == 2 and arr.shape[1] == 6 and (n is None or arr.shape[0] == n):
        return arr, False
    return as_batch(arr, name, n)


def virtual_work_dynamics(
    params: PlatformParams,
    pose: ArrayLike,
    twist: ArrayLike,
    leg_model: LegModel = "exact",
    compiled: bool = True,
) -> TaskSpaceDynamics:
    """Task-space dynamics terms ``M, Cxd, G, J_p`` at a pose and twist.

    Args:
        params: Platform parameters.
        pose: ``[x, y, z, theta_x, theta_y, theta_z]`` in [m], [rad], shape
            (6,) or a batch (N, 6).
        twist: World-aligned twist ``[v, omega]`` in [m/s], [rad/s], shape
            (6,), or (N, 6) matching a batch of poses ((6,) is broadcast).
        leg_model: ``"exact"`` (universal-joint spin, default) or ``"tsai"``
            (the paper's no-spin legs), see the module docstring.
        compiled: The compiled kernel (default) or the readable NumPy
            reference (see the module docstring).

    Returns:
        :class:`~stewart_l1.dynamics.result.TaskSpaceDynamics` with leading
        shape () or (N,) (no Coriolis matrix: ``C`` is ``None``).

    Raises:
        ShapeError: bad shape or non-finite entries.
        LegModelError: unknown ``leg_model``.
        OptionError: ``compiled`` is not a bool.
        PoseError: a zero-length leg.
        SingularPoseError: a universal joint at ``cos q2 = 0`` (exact model).
    """
    consts = kernel_constants(params, leg_model)
    if not isinstance(compiled, bool | np.bool_):
        raise OptionError(f"compiled must be True or False, got {compiled!r}", "compiled", compiled)
    if not compiled:
        X, single = as_batch(pose, "pose")
        V, single_t = as_batch(twist, "twist", None if single else X.shape[0])
        if single and not single_t:
            raise ShapeError("twist", "(6,) for a single pose", str(np.shape(twist)))
        return reference_dynamics(params, X[0] if single else X, V[0] if single else V, leg_model)
    X, single = _rows(pose, "pose")
    V, single_t = _rows(twist, "twist", None if single else X.shape[0])
    if single and not single_t:
        raise ShapeError("twist", "(6,) for a single pose", str(np.shape(twist)))
    n = X.shape[0]
    # one allocation for all outputs (large ones get transparent huge pages:
    # far fewer page faults than five separate arrays)
    buf = np.empty(84 * n)
    M = buf[: 36 * n].reshape(n, 6, 6)
    J_p = buf[36 * n : 72 * n].reshape(n, 6, 6)
    Cxd = buf[72 * n : 78 * n].reshape(n, 6)
    G = buf[78 * n :].reshape(n, 6)
    lengths = np.empty((n, 6))
    status = np.zeros(n, dtype=np.int8)
    X, V = np.ascontiguousarray(X), np.ascontiguousarray(V)
    (vw_batch_parallel if n >= PARALLEL_MIN_BATCH else vw_batch)(X, V, consts, M, Cxd, G, J_p, lengths, status)
    suspect = False  # (a pose whose terms' sum is not finite: the full check names the row)
    if status.any():
        as_batch(X, "pose")  # (a NaN or inf input: as_batch's error, first, as it always was)
        as_batch(V, "twist")
        _raise_status(status)
        suspect = True
    fr = leg_friction_forces(params, J_p, V)
    if single:
        fr = None if fr is None else fr[0]
        out = TaskSpaceDynamics(
            M[0], Cxd[0], G[0], J_p[0], lengths[0], X[0], V[0], "twist", "virtual-work", friction=fr
        )
    else:
        out = TaskSpaceDynamics(M, Cxd, G, J_p, lengths, X, V, "twist", "virtual-work", friction=fr)
    return out.checked() if suspect else out


def virtual_work_forward_dynamics(
    params: PlatformParams,
    pose: ArrayLike,
    twist: ArrayLike,
    leg_forces: ArrayLike,
    wrench: ArrayLike | None = None,
    leg_model: LegModel = "exact",
    compiled: bool = True,
) -> NDArray[np.float64]:
    """Task-space acceleration ``Xdd = M^-1 (J_p^T tau + F_ext - Cxd - G)``.

    Args:
        params: Platform parameters.
        pose: Pose(s), (6,) or (N, 6), [m], [rad].
        twist: World-aligned twist(s), (6,) or (N, 6), [m/s], [rad/s].
        leg_forces: Actuator forces ``tau`` [N], (6,) or (N, 6).
        wrench: External wrench ``[f, n]`` on the platform, world-aligned,
            force [N] through the c.o.g. and moment [N m] about it, (6,) or
            (N, 6); ``None`` for none.
        leg_model: ``"exact"`` or ``"tsai"``.
        compiled: The compiled kernel or the readable reference (see :func:`virtual_work_dynamics`).

    Returns:
        ``Xdd = d/dt [v, omega]`` in [m/s^2], [rad/s^2], (6,) or (N, 6).
    """
    dyn = virtual_work_dynamics(params, pose, twist, leg_model, compiled)
    return dyn.forward(*_like_poses(dyn, leg_forces, "leg_forces", wrench))


def virtual_work_inverse_dynamics(
    params: PlatformParams,
    pose: ArrayLike,
    twist: ArrayLike,
    accel: ArrayLike,
    wrench: ArrayLike | None = None,
    leg_model: LegModel = "exact",
    compiled: bool = True,
) -> NDArray[np.float64]:
    """Actuator forces ``tau = J_p^-T (M Xdd + Cxd + G - F_ext)``.

    Args:
        params: Platform parameters.
        pose: Pose(s), (6,) or (N, 6), [m], [rad].
        twist: World-aligned twist(s), (6,) or (N, 6), [m/s], [rad/s].
        accel: Task-space acceleration ``Xdd`` (time derivative of the twist),
            [m/s^2], [rad/s^2], (6,) or (N, 6).
        wrench: External wrench ``[f, n]`` on the platform (see
            :func:`virtual_work_forward_dynamics`), or ``None``.
        leg_model: ``"exact"`` or ``"tsai"``.
        compiled: The compiled kernel or the readable reference (see :func:`virtual_work_dynamics`).

    Returns:
        Leg forces ``tau`` in [N], (6,) or (N, 6).

    Raises:
        SingularPoseError: ``J_p`` is singular.
    """
    dyn = virtual_work_dynamics(params, pose, twist, leg_model, compiled)
    return dyn.inverse(*_like_poses(dyn, accel, "accel", wrench))


def _like_poses(
    dyn: TaskSpaceDynamics, values: ArrayLike, name: str, wrench: ArrayLike | None
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """``values`` and ``wrench`` (6,) or (N, 6) as the poses of ``dyn`` are (one or a batch of N)."""
    n = dyn.M.shape[0] if dyn.M.ndim == 3 else None
    v = as_batch(values, name, n)[0]
    F = None if wrench is None else as_batch(wrench, "wrench", n)[0]
    if n is None:
        return v[0], None if F is None else F[0]
    return v, F


# --------------------------------------------------------------------------- #
# diagnostics


def random_states(
    params: PlatformParams,
    n: int,
    seed: int = 0,
    pos: float = 0.1,
    ang: float = 0.3,
    vel: float = 0.5,
    rate: float = 1.0,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``n`` random poses around home and twists, for checks and benchmarks.

    Positions uniform within ``+-pos`` [m] of home per axis, angles within
    ``+-ang`` [rad], linear velocities within ``+-vel`` [m/s], angular rates
    within ``+-rate`` [rad/s]. Returns ``(poses, twists)``, each (n, 6).
    """
    rng = np.random.default_rng(seed)
    half = np.array([pos] * 3 + [ang] * 3)
    poses = params.home_pose + rng.uniform(-1.0, 1.0, (n, 6)) * half
    twists = rng.uniform(-1.0, 1.0, (n, 6)) * np.array([vel] * 3 + [rate] * 3)
    return poses, twists


def spin_effect(params: PlatformParams, n: int = 1000, seed: int = 0) -> dict[str, float]:
    """Size of the exact-vs-tsai difference over ``n`` random states.

    States from :func:`random_states`; for each, the relative differences
    ``|M_e - M_t| / |M_t|`` (Frobenius), ``|Cxd_e - Cxd_t| / |Cxd_t|`` and
    ``|tau_e - tau_t| / |tau_t|`` of the inverse-dynamics leg forces at a
    random acceleration (within +-2 m/s^2, +-5 rad/s^2). Returns the maxima
    and medians of those ratios (keys ``M_max``, ``M_median``, ``Cxd_max``,
    ``Cxd_median``, ``tau_max``, ``tau_median``) and the largest absolute
    leg-force difference ``tau_abs_max`` [N].
    """
    poses, twists = random_states(params, n, seed)
    rng = np.random.default_rng(seed + 1)
    acc = rng.uniform(-1.0, 1.0, (n, 6)) * np.array([2.0] * 3 + [5.0] * 3)
    de = virtual_work_dynamics(params, poses, twists, "exact")
    dt = virtual_work_dynamics(params, poses, twists, "tsai")
    rM = np.linalg.norm(de.M - dt.M, axis=(1, 2)) / np.linalg.norm(dt.M, axis=(1, 2))
    rC = np.linalg.norm(de.Cxd - dt.Cxd, axis=1) / np.linalg.norm(dt.Cxd, axis=1)
    te = virtual_work_inverse_dynamics(params, poses, twists, acc, leg_model="exact")
    tt = virtual_work_inverse_dynamics(params, poses, twists, acc, leg_model="tsai")
    rt = np.linalg.norm(te - tt, axis=1) / np.linalg.norm(tt, axis=1)
    return {
        "M_max": float(rM.max()),
        "M_median": float(np.median(rM)),
        "Cxd_max": float(rC.max()),
        "Cxd_median": float(np.median(rC)),
        "tau_max": float(rt.max()),
        "tau_median": float(np.median(rt)),
        "tau_abs_max": float(np.abs(te - tt).max()),
    }
