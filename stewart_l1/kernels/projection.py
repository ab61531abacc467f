"""Compiled (numba) projection of the open-tree dynamics onto the task space.

Stage of the data flow: kinematics -> **task-space dynamics** (the compiled
half of :mod:`stewart_l1.dynamics.pinocchio_dynamics`).

Given Pinocchio's tree terms at the closed configuration -- the upper
triangle of ``M_f = crba(q)`` (crba fills only that), ``g =
computeGeneralizedGravity(q)`` and ``b0 = rnea(q, v, S_dot Xdot)`` -- and the
closed-chain state of :func:`~.chain_state.closed_chain_state` (the velocity
map ``S`` in the ``CHAIN`` record, :func:`~.layout.chain_dtype`), these kernels form ``M = S^T M_f S``,
``G = S^T g`` and ``Cxd = S^T b0 - G`` in one pass, or solve the forward
dynamics with a 6x6 Cholesky factorization.

``M_f S`` runs over the structurally nonzero entries of ``M_f`` only (the
``mass_pairs`` of the ``CHAIN`` record: the tree's legs couple neither to each
other nor to the platform, so 57 of the 300 upper-triangle entries of the
6-UPS tree), the same sums as the dense product without the zero terms.

Results go into one caller-owned ``(RESULT_ROWS, 6)`` array (rows
:data:`ROW_M`, :data:`ROW_J_P`: the 6x6 blocks; :data:`ROW_CXD`,
:data:`ROW_G`, :data:`ROW_LENGTHS`, :data:`ROW_POSE`, :data:`ROW_TWIST`: one
row each), so a result costs one allocation.
"""

from __future__ import annotations

import numpy as np

from ._jit import kernel
from .forward import actuator_force, solve_mass

__all__ = [
    "RESULT_ROWS",
    "ROW_CXD",
    "ROW_G",
    "ROW_J_P",
    "ROW_LENGTHS",
    "ROW_M",
    "ROW_POSE",
    "ROW_TWIST",
    "forward",
    "mass_matrix",
    "project",
    "tree_forward_accel",
]

#: Rows of the result array of :func:`project`.
ROW_M, ROW_J_P, ROW_CXD, ROW_G, ROW_LENGTHS, ROW_POSE, ROW_TWIST = 0, 6, 12, 13, 14, 15, 16
#: Row count of the result array.
RESULT_ROWS = 17


@kernel
def _mass_times_S(Mf_upper, pairs, S, W):
    """``W = M_f S`` (nv, 6) with ``M_f`` given by its upper triangle at the
    entries ``pairs`` (``i <= j``), ``S`` (nv, 6)."""
    for i in range(W.shape[0]):
        for c in range(6):
            W[i, c] = 0.0
    for p in range(pairs.shape[0]):
        i, j = pairs[p, 0], pairs[p, 1]
        m = Mf_upper[i, j]
        for c in range(6):
            W[i, c] += m * S[j, c]
        if i != j:
            for c in range(6):
                W[j, c] += m * S[i, c]


@kernel
def mass_matrix(Mf_upper, chain):
    """``M = S^T M_f S`` (6, 6) into ``chain[0].M`` (symmetric by construction).

    Each of the 21 upper entries is one dot product ``sum_i S[i, a] W[i, b]``
    (``W = M_f S``) summed in the order of ``i`` in a register (the sums of a
    row-by-row accumulation, without a store per term)."""
    w = chain[0]
    S, W, M = w.S, w.W, w.M
    _mass_times_S(Mf_upper, w.mass_pairs, S, W)
    nv = S.shape[0]
    for a in range(6):
        for b in range(a, 6):
            acc = 0.0
            for i in range(nv):
                acc += S[i, a] * W[i, b]
            M[a, b] = acc
            M[b, a] = acc


@kernel
def project(Mf_upper, g, b0, chain, out):
    """``M``, ``Cxd``, ``G`` from the tree terms into ``out`` (RESULT_ROWS, 6),
    with ``J_p``, the leg lengths, the pose and the twist of the state in
    ``chain``; True when every entry of ``M``, ``Cxd``, ``G`` is finite."""
    mass_matrix(Mf_upper, chain)
    w = chain[0]
    S = w.S
    nv = S.shape[0]
    total = 0.0  # (a NaN or inf entry makes the sum one)
    for a in range(6):
        ga = 0.0
        ba = 0.0
        for i in range(nv):
            ga += S[i, a] * g[i]
            ba += S[i, a] * b0[i]
        out[ROW_G, a] = ga
        out[ROW_CXD, a] = ba - ga
        total += ba + ga
        for b in range(6):
            m = w.M[a, b]
            out[ROW_M + a, b] = m
            out[ROW_J_P + a, b] = w.J_p[a, b]
            total += m
        out[ROW_LENGTHS, a] = w.lengths[a]
        out[ROW_POSE, a] = w.pose[a]
        out[ROW_TWIST, a] = w.twist[a]
    return np.isfinite(total)


@kernel(inline="always")
def tree_forward_accel(S, b0, J_p, tau, M, L, a):
    """In place: ``a`` (6), holding the wrench ``F`` on entry, becomes the
    world-twist acceleration ``M^-1 (F + J_p^T tau - S^T b0)`` (``S^T b0 = Cxd
    + G`` of the open tree; :mod:`.forward`). False when ``M`` is not positive
    definite."""
    nv = S.shape[0]
    for c in range(6):
        acc = actuator_force(J_p, tau, c, a[c])
        for i in range(nv):
            acc -= S[i, c] * b0[i]
        a[c] = acc
    return solve_mass(M, L, a)


@kernel
def forward(Mf_upper, b0, tau, wrench, chain, out):
    """``out = (S^T M_f S)^-1 (J_p^T tau + wrench - S^T b0)`` (6), the
    world-twist acceleration, with ``S`` and ``J_p`` of the state in ``chain``.

    Returns 0 on success, 1 when ``tau`` or ``wrench`` has a NaN or inf
    entry, 2 when the mass matrix is not positive definite or the result
    is not finite."""
    for k in range(6):
        if not (np.isfinite(tau[k]) and np.isfinite(wrench[k])):
            return 1
    mass_matrix(Mf_upper, chain)
    w = chain[0]
    for a in range(6):
        out[a] = wrench[a]
    if not tree_forward_accel(w.S, b0, w.J_p, tau, w.M, w.L, out):
        return 2
    for a in range(6):
        if not np.isfinite(out[a]):
            return 2
    return 0
