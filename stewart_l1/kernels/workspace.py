"""Compiled workspace classification and dynamic capability of a batch of poses.

Stage of the data flow: kinematics -> **workspace atlas** (the compiled
kernel of :mod:`stewart_l1.workspace.classify`, which is THE code deciding
"inside the workspace" for a batch of poses: grid samples, rays and scenario
paths alike).

Per pose (:func:`classify_pose`), with ``J_p`` and the leg lengths from
:func:`pose_jacobian` (the kinematic half of
:func:`~.virtual_work.vw_dynamics`, on the same helpers), the criteria of
:meth:`stewart_l1.model.kinematics.Kinematics.check_workspace` (written once,
in :mod:`.limits`), each a bit of the returned flags (bit order = the order
in which ``check_workspace`` tests them, so the lowest set bit is the limit
it reports):

* :data:`BELOW_BASE`: c.o.g. height ``z <= pc.z_min``;
* :data:`STROKE`: a leg length outside ``[leg_length_min, leg_length_max]``;
* :data:`JOINT`: a universal joint deflects more than ``joint_angle_max``
  from the home leg direction (``s . s0 < cos joint_angle_max``);
* :data:`CONDITION`: ``cond_2(J_p) > condition_number_max`` (inf when singular).

Besides the flags it returns ``cond_2(J_p)``, the distance to singularity
``sigma_min(J_n)`` of the dimensionally normalized Jacobian ``J_n = J_p
diag(1, 1, 1, L, L, L)^-1`` (``L = sqrt(mean_i |B_i|^2)``, the RMS distance
of the platform anchors from the c.o.g.; ``J_n`` maps ``[v; L omega]`` [m/s]
to leg rates [m/s], so ``sigma_min`` is dimensionless: the 2-norm distance of
``J_n`` to the nearest singular matrix), ``det(J_p)`` (its sign flips across
a parallel singularity) and the largest joint deflection [rad]. Singular
values come from the one-sided Jacobi SVD :func:`~.linalg.singular_values6`.

Dynamic capability at rest (:func:`capability_pose`, poses whose flags are 0
only): ``M a + G = J_p^T tau`` (zero twist, no external wrench). The six legs
of a 6-UPS platform are not redundant (``J_p`` is square and invertible
inside), so ``tau = tau_g + D a`` is unique: ``tau_g = J_p^-T G`` holds
gravity and ``D = J_p^-T M``. Along a direction ``e_k`` the forces are affine
in the magnitude, ``tau = tau_g + alpha D e_k``, and ``tau_min <= tau <=
tau_max`` is an interval of ``alpha`` in closed form (the 1-D linear program
has no freedom left to optimize): the largest ``alpha >= 0`` in ``+e_k`` and
in ``-e_k``. For a symmetric acceleration envelope ``|a_k| <= A_k`` the
extreme leg forces are ``tau_g +- |D| A`` (an affine image of a box), so the
largest feasible scale of the envelope is ``min_i min(tau_max - tau_g,
tau_g - tau_min)_i / (|D| A)_i`` (feasible when >= 1). The bit :data:`HOLD`
is set when ``tau_g`` itself violates a force limit (the legs cannot hold the
platform still there); then both accelerations and the scale are 0.

Accelerations are the time derivative of the world twist ``[v; omega]``, in
[m/s^2] and [rad/s^2]; forces in [N]. Constants: two
:data:`~stewart_l1.kernels.layout.CONSTANTS` records (``geo`` for the
kinematics, with Tsai legs, which never stop at a universal-joint
singularity; ``dyn`` with the leg model of the capability).
"""

from __future__ import annotations

import math

import numpy as np
from numba import prange

from ._jit import kernel, variant
from .legs import jacobian_row, leg_geometry
from .limits import BELOW_BASE, CONDITION, JOINT, KINEMATIC, STROKE, above_base, leg_limit_flags
from .linalg import det6, lu6, lu6_solve_into, singular_values6
from .rotation import rotation_entries, trig
from .virtual_work import OK, vw_dynamics

__all__ = [
    "BELOW_BASE",
    "CONDITION",
    "HOLD",
    "JOINT",
    "KINEMATIC",
    "STROKE",
    "capability_batch",
    "capability_batch_parallel",
    "capability_pose",
    "classify_batch",
    "classify_batch_parallel",
    "classify_pose",
    "pose_jacobian",
]

#: Capability bit: the legs cannot hold gravity within their force limits.
HOLD = 16


@kernel
def pose_jacobian(pose, cs, pc, J_p, lengths):
    """The actuator Jacobian ``J_p`` (6, 6) (rows ``[s_i, b_i x s_i]``) and the
    leg lengths (6) [m] at ``pose`` [m, rad] into the outputs: the kinematic
    half of :func:`~.virtual_work.vw_dynamics` (the same helpers of
    :mod:`.legs`, so the same numbers), without its dynamics, which the
    classification does not need (their compilation is most of a first path
    check's). ``cs``: the pose's cosines and sines (:func:`~.rotation.trig`);
    ``pc``: a CONSTANTS record. False for a non-finite pose or a zero-length
    leg (then the outputs are partly written)."""
    for i in range(6):
        if not math.isfinite(pose[i]):
            return False
    Rt = rotation_entries(cs)
    p = (pose[0], pose[1], pose[2])
    for leg in range(6):
        lg = leg_geometry(Rt, p, pc, leg)
        if not lg.ok:
            return False
        s = lg.s
        J_p[leg, 0], J_p[leg, 1], J_p[leg, 2] = s
        J_p[leg, 3], J_p[leg, 4], J_p[leg, 5] = jacobian_row(lg.b, s)
        lengths[leg] = lg.l
    return True


@kernel
def classify_pose(pose, cs, pc, J_p, lengths, U, sv):
    """Workspace flags of one ``pose`` [m, rad] and its measures.

    ``cs``: the pose's cosines and sines (:func:`~.rotation.trig`); ``pc``: a
    CONSTANTS record; ``J_p`` (6, 6) and ``lengths`` (6) hold the pose's on
    return (:func:`pose_jacobian`); ``U`` (6, 6), ``sv`` (6): scratch. Returns
    ``(flags, cond_2(J_p), sigma_min(J_n), det(J_p), largest joint deflection
    [rad], its leg 0..5)``; a degenerate pose (a zero-length leg) is
    singular: CONDITION, cond inf, sigma 0, det 0.
    """
    flags = 0 if above_base(pose[2], pc) else BELOW_BASE
    if not pose_jacobian(pose, cs, pc, J_p, lengths):
        return flags | CONDITION, math.inf, 0.0, 0.0, 0.0, 0
    leg_flags, cos_min, worst = leg_limit_flags(lengths, J_p, pc)
    flags |= leg_flags
    tilt = math.acos(max(-1.0, min(1.0, cos_min)))
    cond = math.inf
    if singular_values6(J_p, U, sv) and sv[5] > 0.0:
        cond = sv[0] / sv[5]
    if not cond <= pc.condition_max:
        flags |= CONDITION
    # J_n = J_p diag(1, 1, 1, 1/L, 1/L, 1/L), L = RMS |B_i|
    r2 = 0.0
    for i in range(6):
        r2 += pc.anchor_radius_sq[i]
    inv_len = 1.0 / math.sqrt(r2 / 6.0)
    for i in range(6):
        for j in range(3):
            U[i, j] = J_p[i, j]
            U[i, 3 + j] = J_p[i, 3 + j] * inv_len
    sigma = sv[5] if singular_values6(U, U, sv) else 0.0
    det = det6(J_p)
    return flags, cond, sigma, det, tilt, worst


@kernel
def capability_pose(J_p, M, G, tau_lo, tau_hi, envelope, tau_hold, a_pos, a_neg):
    """Gravity-hold leg forces into ``tau_hold`` (6) [N] and the largest
    acceleration magnitudes in ``+e_k`` and ``-e_k`` into ``a_pos``, ``a_neg``
    (6 each) [m/s^2, rad/s^2] at rest, under ``tau_lo <= tau <= tau_hi`` (6
    each) [N], from ``J_p``, ``M``, ``G`` (module docstring). ``envelope``
    (6): half-widths of a symmetric acceleration box (all zero: none).
    Returns ``(hold_ok, envelope scale)``; the scale is 0 without an envelope.
    When ``tau_hold`` violates a limit: False, with ``tau_hold`` the forces
    holding gravity would need and zero accelerations; when ``J_p`` is
    singular: False and zeros."""
    At = np.empty((6, 6))
    for i in range(6):
        for j in range(6):
            At[i, j] = J_p[j, i]
    LU, perm, ok = lu6(At)
    for i in range(6):
        tau_hold[i] = a_pos[i] = a_neg[i] = 0.0
    if not ok:
        return False, 0.0
    lu6_solve_into(LU, perm, G, tau_hold)
    for i in range(6):
        if not (tau_lo[i] <= tau_hold[i] <= tau_hi[i]):
            return False, 0.0
    D = np.empty((6, 6))
    col = np.empty(6)
    d = np.empty(6)
    for k in range(6):
        for i in range(6):
            col[i] = M[i, k]
        lu6_solve_into(LU, perm, col, d)
        up = math.inf  # largest alpha >= 0 along +e_k, and along -e_k
        down = math.inf
        for i in range(6):
            D[i, k] = d[i]
            room_up = tau_hi[i] - tau_hold[i]
            room_down = tau_hold[i] - tau_lo[i]
            if d[i] > 0.0:
                up = min(up, room_up / d[i])
                down = min(down, room_down / d[i])
            elif d[i] < 0.0:
                up = min(up, room_down / -d[i])
                down = min(down, room_up / -d[i])
        a_pos[k] = up
        a_neg[k] = down
    scale = 0.0
    use_env = False
    for k in range(6):
        if envelope[k] > 0.0:
            use_env = True
    if use_env:
        scale = math.inf
        for i in range(6):
            r = 0.0
            for k in range(6):
                r += abs(D[i, k]) * envelope[k]
            if r > 0.0:
                scale = min(scale, min(tau_hi[i] - tau_hold[i], tau_hold[i] - tau_lo[i]) / r)
    return True, scale


def _classify(poses, geo, flags, measures, lengths):
    """:func:`classify_pose` at every row of ``poses`` (N, 6) into ``flags``
    (N) (uint8), ``measures`` (N, 5) (cond, sigma_min(J_n), det, deflection, its leg)
    and ``lengths`` (N, 6). ``geo``: a CONSTANTS record (module docstring)."""
    n = poses.shape[0]
    n_chunks = min(n, 64)
    for chunk in prange(n_chunks):
        pc = geo[0]  # (read inside the parallel loop: numba cannot pass a record into it)
        cs = np.empty(6)
        J_p = np.empty((6, 6))
        U = np.empty((6, 6))
        sv = np.empty(6)
        for k in range(chunk * n // n_chunks, (chunk + 1) * n // n_chunks):
            pose = poses[k]
            trig(pose, cs)
            f, cond, sigma, det, tilt, worst = classify_pose(pose, cs, pc, J_p, lengths[k], U, sv)
            measures[k, 0], measures[k, 1], measures[k, 2], measures[k, 3] = cond, sigma, det, tilt
            measures[k, 4] = worst
            flags[k] = f


def _capability(poses, dyn, tau_lo, tau_hi, envelope, flags, tau_hold, accel):
    """:func:`capability_pose` at every row of ``poses`` (N, 6) whose ``flags``
    (N) (of :func:`_classify`) are 0, into ``tau_hold`` (N, 6) and ``accel``
    (N, 13) (``+e_k`` maxima, ``-e_k`` maxima, envelope scale), zeros
    elsewhere, and the HOLD bit into ``flags``. ``dyn``: a CONSTANTS record
    with the capability's leg model (module docstring). A kernel of its own:
    the path check, which asks no capability, does not compile the dynamics."""
    n = poses.shape[0]
    n_chunks = min(n, 64)
    for chunk in prange(n_chunks):
        pd = dyn[0]  # (read inside the parallel loop: numba cannot pass a record into it)
        cs = np.empty(6)
        zero = np.zeros(6)
        M = np.empty((6, 6))
        J_p = np.empty((6, 6))
        Cxd = np.empty(6)
        G = np.empty(6)
        R = np.empty((3, 3))
        rows = np.empty((2, 6))
        scratch_lengths = np.empty(6)
        for k in range(chunk * n // n_chunks, (chunk + 1) * n // n_chunks):
            for i in range(13):
                accel[k, i] = 0.0
            for i in range(6):
                tau_hold[k, i] = 0.0
            if flags[k] != 0:
                continue
            pose = poses[k]
            trig(pose, cs)
            status = vw_dynamics(pose, zero, cs, pd, M, Cxd, G, J_p, scratch_lengths, R, rows)
            if status == OK:
                ok, scale = capability_pose(
                    J_p, M, G, tau_lo, tau_hi, envelope, tau_hold[k], accel[k, :6], accel[k, 6:12]
                )
                accel[k, 12] = scale
                if not ok:
                    flags[k] |= HOLD
            else:
                flags[k] |= HOLD


#: The batches on one core, and on all cores: one implementation each, two
#: compiled variants (the parallel ones are compiled only by large batches).
classify_batch = kernel(_classify)
classify_batch_parallel = kernel(variant(_classify, "_parallel"), parallel=True)
capability_batch = kernel(_capability)
capability_batch_parallel = kernel(variant(_capability, "_parallel"), parallel=True)
