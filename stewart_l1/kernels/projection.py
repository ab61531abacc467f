"""Compiled (numba) projection of the open-tree dynamics onto the task space.

Stage of the data flow: kinematics -> **task-space dynamics** (the compiled
half of :mod:`stewart_l1.dynamics.pinocchio_dynamics`).

Given Pinocchio's tree terms at the closed configuration -- the upper
triangle of ``M_f = crba(q)`` (crba fills only that), ``g =
computeGeneralizedGravity(q)`` and ``nle = nonLinearEffects(q, v)`` -- and
the closed-chain state of :func:`~.chain_state.closed_chain_state` (the
velocity map ``S`` and the drift ``S_dot Xdot`` in the ``CHAIN`` record,
:func:`~.layout.chain_dtype`), these kernels form ``M = S^T M_f S``, ``G =
S^T g`` and ``Cxd = S^T b0 - G`` with ``b0 = rnea(q, v, S_dot Xdot) = nle +
M_f S_dot Xdot`` (its drift share ``(M_f S)^T S_dot Xdot`` from the mass
matrix's ``M_f S``: one Pinocchio pass cheaper than ``rnea``), or solve the
forward dynamics with a 6x6 Cholesky factorization.

``M_f S`` and ``S^T (M_f S)`` run block by block over the tree's structure:
each leg is its own chain from the base and the platform's free flyer
another, so ``M_f`` is block diagonal (six 3x3 leg blocks and the 6x6
platform block: the ``mass_pairs`` of the ``CHAIN`` record,
:func:`block_pattern_holds`), and the free flyer's rows of ``S`` are
``blockdiag(R^T, R^T)``: the dense products' nonzero terms only, in their
order (the same sums).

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
    "block_pattern_holds",
    "forward",
    "mass_matrix",
    "project",
    "tree_bias",
    "tree_forward_accel",
]

#: Rows of the result array of :func:`project`.
ROW_M, ROW_J_P, ROW_CXD, ROW_G, ROW_LENGTHS, ROW_POSE, ROW_TWIST = 0, 6, 12, 13, 14, 15, 16
#: Row count of the result array.
RESULT_ROWS = 17


@kernel(inline="always")
def _upper(Mf_upper, i, j):
    """``M_f[i, j]`` of the symmetric ``M_f`` given by its upper triangle."""
    return Mf_upper[i, j] if i <= j else Mf_upper[j, i]


@kernel(inline="always")
def _leg_block(Mf_upper, S, W, M, r0, r1, r2):
    """One leg's share of ``M = S^T M_f S``: its rows ``r0, r1, r2`` of ``W = M_f
    S`` (its 3x3 block of ``M_f`` times its 3x6 block of ``S``, summed in
    column order) and ``M += S_leg^T W_leg`` on the 21 upper entries (row by
    row). The leg couples to no other joint of the tree (module docstring)."""
    m00, m01, m02 = Mf_upper[r0, r0], _upper(Mf_upper, r0, r1), _upper(Mf_upper, r0, r2)
    m11, m12, m22 = Mf_upper[r1, r1], _upper(Mf_upper, r1, r2), Mf_upper[r2, r2]
    for c in range(6):
        s0, s1, s2 = S[r0, c], S[r1, c], S[r2, c]
        W[r0, c] = m00 * s0 + m01 * s1 + m02 * s2
        W[r1, c] = m01 * s0 + m11 * s1 + m12 * s2
        W[r2, c] = m02 * s0 + m12 * s1 + m22 * s2
    for a in range(6):
        sa0, sa1, sa2 = S[r0, a], S[r1, a], S[r2, a]
        for b in range(a, 6):
            M[a, b] = ((M[a, b] + sa0 * W[r0, b]) + sa1 * W[r1, b]) + sa2 * W[r2, b]


@kernel(inline="always")
def _free_flyer_block(Mf_upper, S, W, M, f):
    """The platform's share of ``M = S^T M_f S`` (rows ``f .. f+5``): ``S``'s
    free-flyer rows are ``blockdiag(R^T, R^T)`` (:mod:`.chain_state`), so each
    entry of ``W = M_f S`` and of ``S^T W`` is a sum of 3 products (the dense
    sums' nonzero terms, in their order)."""
    for i in range(6):
        for c in range(6):
            o = 0 if c < 3 else 3
            acc = 0.0
            for j in range(3):
                acc += _upper(Mf_upper, f + i, f + o + j) * S[f + o + j, c]
            W[f + i, c] = acc
    for a in range(6):
        o = 0 if a < 3 else 3
        for b in range(a, 6):
            acc = M[a, b]
            for i in range(3):
                acc += S[f + o + i, a] * W[f + o + i, b]
            M[a, b] = acc


@kernel
def mass_matrix(Mf_upper, chain):
    """``M = S^T M_f S`` (6, 6) into ``chain[0].M`` (symmetric by construction)
    and ``W = M_f S`` into ``chain[0].W``.

    Block by block of the tree (:func:`_leg_block` for each leg in leg order,
    then :func:`_free_flyer_block`): ``M_f`` is block diagonal (the
    ``mass_pairs`` of the ``CHAIN`` record, :func:`block_pattern_holds`) and
    the free-flyer rows of ``S`` are block diagonal, so only the nonzero
    terms are summed; each entry in the order of the dense row-by-row sums."""
    w = chain[0]
    S, W, M, idx = w.S, w.W, w.M, w.idx_v
    for a in range(6):
        for b in range(a, 6):
            M[a, b] = 0.0
    for leg in range(6):
        _leg_block(Mf_upper, S, W, M, idx[leg], idx[6 + leg], idx[12 + leg])
    _free_flyer_block(Mf_upper, S, W, M, idx[18])
    for a in range(6):
        for b in range(a + 1, 6):
            M[b, a] = M[a, b]


@kernel(inline="always")
def tree_bias(nle, chain, out):
    """``out = S^T b0`` (6) with ``b0 = nle + M_f S_dot Xdot`` (what ``rnea(q, v,
    S_dot Xdot)`` returns), from Pinocchio's ``nonLinearEffects(q, v)`` and
    ``W = M_f S`` of :func:`mass_matrix` (called before): ``S^T M_f S_dot Xdot
    = W^T drift``."""
    w = chain[0]
    S, W, drift = w.S, w.W, w.drift
    for c in range(6):
        acc = 0.0
        for i in range(S.shape[0]):
            acc += S[i, c] * nle[i] + W[i, c] * drift[i]
        out[c] = acc


def block_pattern_holds(pairs: np.ndarray, idx_v: np.ndarray) -> bool:
    """Whether every entry ``(i, j)`` of ``pairs`` (the structurally nonzero
    entries of ``M_f``, ``i <= j``) lies in one leg's 3x3 block (rows
    ``idx_v[leg], idx_v[6 + leg], idx_v[12 + leg]``) or in the free flyer's
    6x6 block (from ``idx_v[18]``): the structure :func:`mass_matrix` sums over."""
    block = {}
    for leg in range(6):
        for k in (leg, 6 + leg, 12 + leg):
            block[int(idx_v[k])] = leg
    for k in range(6):
        block[int(idx_v[18]) + k] = 6
    return all(int(i) in block and block.get(int(i)) == block.get(int(j)) for i, j in np.asarray(pairs))


@kernel
def project(Mf_upper, g, nle, chain, out):
    """``M``, ``Cxd = S^T b0 - G``, ``G = S^T g`` from the tree terms (``g`` of
    ``computeGeneralizedGravity``, ``nle`` of ``nonLinearEffects``,
    :func:`tree_bias`) into ``out`` (RESULT_ROWS, 6), with ``J_p``, the leg
    lengths, the pose and the twist of the state in ``chain``; True when every
    entry of ``M``, ``Cxd``, ``G`` is finite."""
    mass_matrix(Mf_upper, chain)
    w = chain[0]
    S = w.S
    nv = S.shape[0]
    tree_bias(nle, chain, out[ROW_CXD])
    total = 0.0  # (a NaN or inf entry makes the sum one)
    for a in range(6):
        ga = 0.0
        for i in range(nv):
            ga += S[i, a] * g[i]
        ba = out[ROW_CXD, a]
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
def tree_forward_accel(J_p, tau, M, L, a):
    """In place: ``a`` (6), holding ``F - S^T b0`` on entry (the wrench less
    the open tree's ``Cxd + G``, :func:`tree_bias`), becomes the world-twist
    acceleration ``M^-1 (F + J_p^T tau - S^T b0)`` (:mod:`.forward`). False
    when ``M`` is not positive definite."""
    for c in range(6):
        a[c] = actuator_force(J_p, tau, c, a[c])
    return solve_mass(M, L, a)


@kernel
def forward(Mf_upper, nle, tau, wrench, chain, out):
    """``out = (S^T M_f S)^-1 (J_p^T tau + wrench - S^T b0)`` (6), the
    world-twist acceleration, with ``S`` and ``J_p`` of the state in ``chain``
    and ``b0 = nle + M_f S_dot Xdot`` (:func:`tree_bias`).

    Returns 0 on success, 1 when ``tau`` or ``wrench`` has a NaN or inf
    entry, 2 when the mass matrix is not positive definite or the result
    is not finite."""
    for k in range(6):
        if not (np.isfinite(tau[k]) and np.isfinite(wrench[k])):
            return 1
    mass_matrix(Mf_upper, chain)
    tree_bias(nle, chain, out)
    w = chain[0]
    for a in range(6):
        out[a] = wrench[a] - out[a]
    if not tree_forward_accel(w.J_p, tau, w.M, w.L, out):
        return 2
    for a in range(6):
        if not np.isfinite(out[a]):
            return 2
    return 0
