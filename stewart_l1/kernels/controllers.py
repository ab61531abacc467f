"""Compiled hot paths of the controllers' ``step`` (private).

One numba kernel per controller tick, the same arithmetic as the readable
NumPy path it replaces (:meth:`.predictor.L1Estimator.advance`,
:meth:`.filter.L1ControlLaw.step`, :func:`.projection.projected_euler_step`,
the MRAC law of :mod:`.mrac`), in the same order, so the two paths agree to
round-off (only the summation order of the small matrix-vector products
differs from BLAS). The NumPy path pays the per-call overhead of many
small-array operations per tick; one kernel call replaces them (``stewart-l1
bench`` times the compiled step).

Every kernel works on two flat float64 buffers: a state buffer (the
controller's estimates, filter state and scratch; the controllers keep NumPy
views of it as their estimate attributes, so the readable accessors see the
kernel's updates) and a constant buffer (design matrices, gains, projection
boxes), with the fixed layouts below (all sizes are fixed by the 6-dof task
space). Few arguments keep numba's call overhead (it grows with the argument count) small.

**L1 predictor step.** The exact step of
``xhat' = (A_m + b theta_hat) xhat + b v`` with ``v`` held is
``expm([[A, b], [0, 0]] dt) [xhat; v]``, computed as
:func:`.reference_model.expm_action` does: ``s = ceil(||M||_1 / 0.5)`` equal
sub-steps, each a Taylor series in Horner form to the degree ``K`` of
:func:`.reference_model.taylor_degree` (truncation bound
``||M/s||_1^(K+1) / (K+1)! <= 1e-17``; for the paper's design
``||M||_1 ~ 0.003``: ``s = 1``, ``K = 5``), on the vector. The reference
model's structure (``A_m = [[0, I], [A21, A22]]``, ``b = [0; B]``) makes the
top half of every product ``dt`` times the velocity half of the vector, exactly
as the zeros of the full product give it, so only the 6x12 bottom rows
``A21 dt + (B dt) theta`` are formed and multiplied (the zero bottom rows of
the augmented matrix keep ``v`` fixed).
"""

from __future__ import annotations

import math

from numba import types

from ._jit import kernel


def _offsets(*sizes: int) -> tuple[int, ...]:
    """Start of every block of sizes ``sizes``, then the total size."""
    out, at = [], 0
    for n in sizes:
        out.append(at)
        at += n
    return (*out, at)


def box_size(n: int) -> int:
    """Length of the flat block of a box of ``n`` entries
    (:meth:`stewart_l1.control.projection.Box.kernel_block`: centre, k1, lower, upper, 1/eps)."""
    return 4 * n + 1


# ----------------------------------------------------------------- L1
# State: xhat (12), omega (6), theta (6x12), sigma (6), e (12), u (6), eta (6);
# scratch: v (6), the Horner vector (12), the bottom rows of the augmented
# matrix W (6x12, by row), the diagonal D of its top-right block (6), g = the
# bottom of (b dt) v (6).
(L1_XHAT, L1_OMEGA, L1_THETA, L1_SIGMA, L1_E, L1_U, L1_ETA, _L1_V, _L1_H, _L1_W, _L1_D, _L1_G, L1_STATE) = _offsets(
    12, 6, 72, 6, 12, 6, 6, 6, 12, 72, 6, 6
)
# Constants: A_m dt, b dt, b^T P, k_g, Gamma_omega, Gamma_theta (per row),
# Gamma_sigma, the filter gain k, the three boxes, dt. A_m dt and b dt have the
# reference model's block structure (checked where the buffer is built,
# :meth:`stewart_l1.control.predictor.L1Estimator.kernel_constants`): the top
# rows of A_m dt are [0, D] with D diagonal, the top rows of b dt are zero.
(_L1_AM, _L1_BDT, _L1_BTP, _L1_KG, _L1_GOM, _L1_GTH, _L1_GSI, _L1_K, _L1_BOM, _L1_BTH, _L1_BSI, _L1_DT, L1_CONST) = (
    _offsets(144, 72, 72, 36, 6, 6, 6, 6, box_size(6), box_size(72), box_size(6), 1)
)

# ---------------------------------------------------------------- MRAC
# State: K_hat (6x6), F_hat (6x12), delta_hat (6), x_m (12), e (12); scratch: s (6),
# k_g r (6), the new x_m (12), a regressor (up to 6x12).
(MR_K, MR_F, MR_DELTA, MR_XM, MR_E, _MR_S, _MR_KGR, _MR_XMN, _MR_Y, MR_STATE) = _offsets(
    36, 72, 6, 12, 12, 6, 6, 12, 72
)
# Constants: Phi, Gamma of the reference model (12x12, 12x6), k_g, b^T P, the
# three gains (per row), the three boxes, dt.
(_MR_PHI, _MR_GAM, _MR_KG, _MR_BTP, _MR_GK, _MR_GF, _MR_GD, _MR_BK, _MR_BF, _MR_BD, _MR_DT, MR_CONST) = _offsets(
    144, 72, 36, 72, 6, 6, 6, box_size(36), box_size(72), box_size(6), 1
)


@kernel
def _finite(a):
    for v in a:
        if not math.isfinite(v):
            return False
    return True


_VEC = types.float64[::1]
_RO = types.Array(types.float64, 1, "C", readonly=True)
_I = types.int64
#: One compilation for its nine call sites (each with other constant offsets).
_PROJECTED_EULER = types.void(_VEC, _I, _RO, _I, _RO, _I, _I, types.float64, _RO, _I, _I)


@kernel(inline="always")
def _box_step(t, p, rate, c, off_box, n, k, ieps):
    """Entry ``k`` of a projected Euler step on the box at ``c[off_box:]`` (``n``
    entries): ``clip(t + rate Proj(t, p))`` (:func:`.projection.projected_euler_step`
    with a :class:`.projection.Box`; ``ieps = 1/eps``)."""
    d = t - c[off_box + k]
    f = c[off_box + n + k] * d * d - ieps
    if f > 0.0 and p * d > 0.0:
        p = p * (1.0 - f)
    v = t + rate * p
    lo = c[off_box + 2 * n + k]
    hi = c[off_box + 3 * n + k]
    if v < lo:  # np.minimum(np.maximum(v, lo), hi), NaN kept
        v = lo
    if v > hi:
        v = hi
    return v


@kernel(signature=_PROJECTED_EULER)
def _projected_euler(th, off_th, y, off_y, gam, off_g, ncols, dt, c, off_box, n):
    """In place: ``theta+ = clip(theta + (dt Gamma) Proj(theta, y))`` entrywise on
    the box at ``c[off_box:]`` (:func:`_box_step`); entry ``k`` has the gain
    ``gam[off_g + k // ncols]``."""
    ieps = c[off_box + 4 * n]
    for row in range(n // ncols):  # (by row of the gain: no integer division per entry)
        rate = dt * gam[off_g + row]
        for k in range(row * ncols, (row + 1) * ncols):
            th[off_th + k] = _box_step(th[off_th + k], y[off_y + k], rate, c, off_box, n, k, ieps)


@kernel(inline="always")
def _mv6(m, mo, n, v, vo, vs):
    """The six sums ``sum_j m[mo + n i + j] v[vo + vs j]`` (i = 0..5, j = 0..n-1,
    each in the order of j): a (6, n) block stored by row times a vector, in
    registers (no scratch written: the compiler need not reload anything)."""
    a0 = a1 = a2 = a3 = a4 = a5 = 0.0
    for j in range(n):
        vj = v[vo + vs * j]
        a0 += m[mo + j] * vj
        a1 += m[mo + n + j] * vj
        a2 += m[mo + 2 * n + j] * vj
        a3 += m[mo + 3 * n + j] * vj
        a4 += m[mo + 4 * n + j] * vj
        a5 += m[mo + 5 * n + j] * vj
    return (a0, a1, a2, a3, a4, a5)


@kernel(inline="always")
def _exprel(z, em):
    """``(e^z - 1) / z`` as :func:`scipy.special.exprel`, from ``em = expm1(z)``."""
    if abs(z) < 1e-16:
        return 1.0
    if z > 717.0:
        return math.inf
    return em / z


#: Bound on the Taylor remainder of the predictor's sub-step (relative to the
#: vector): :func:`stewart_l1.control.reference_model.taylor_degree`'s.
TAYLOR_TOL = 1e-17


@kernel(inline="always")
def _taylor_degree(norm):
    """:func:`stewart_l1.control.reference_model.taylor_degree` (the same loop)."""
    term, k = norm, 0
    while term > TAYLOR_TOL and k < 60:
        k += 1
        term *= norm / (k + 1)
    return k


@kernel(compile_once=True, error_model="numpy")
def l1_step_kernel(x, r, st, c, u_out):
    """One L1 tick (see :meth:`.l1.L1AdaptiveController.step`): ``u_out = u_n``;
    then, with the current estimates, ``eta``, the filter step, the exact
    predictor step and the projected adaptive laws, all into ``st``.
    Returns False (nothing changed) when ``x`` or ``r`` is not finite or not
    of sizes 12 and 6. Compiled for float64 contiguous vectors only
    (``compile_once``: other types raise ``TypeError``). (No fused multiply-adds:
    they would change the rounding of ``omega u + sigma`` and of the prediction
    error, which the adaptive laws amplify; the readable path is held equal to
    1e-10 over closed-loop runs. ``error_model="numpy"``: no zero-division test
    before each of its divisions, none of which can divide by zero: by ``j >= 1``,
    ``substeps >= 1``, ``k + 1`` and ``z`` with ``|z| >= 1e-16``.)"""
    if x.shape[0] != 12 or r.shape[0] != 6 or not (_finite(x) and _finite(r)):
        return False
    dt = c[_L1_DT]
    # 1. e_n = xhat - x; theta x, theta e, k_g r; u_n; eta = omega u + theta x + sigma;
    #    the predictor input v = omega u + sigma - theta e; the filter step with
    #    rest_n = theta x + sigma - k_g r held: u+ = e^z u - k dt exprel(z) rest,
    #    z = -k omega dt, e^z as 1 + expm1(z) (:meth:`.filter.L1ControlLaw.step`)
    for j in range(12):
        st[L1_E + j] = st[L1_XHAT + j] - x[j]
    tx = _mv6(st, L1_THETA, 12, x, 0, 1)
    te = _mv6(st, L1_THETA, 12, st, L1_E, 1)
    kgr = _mv6(c, _L1_KG, 6, r, 0, 1)
    for i in range(6):
        u = st[L1_U + i]
        u_out[i] = u
        om, si = st[L1_OMEGA + i], st[L1_SIGMA + i]
        st[L1_ETA + i] = om * u + tx[i] + si
        st[_L1_V + i] = om * u + si - te[i]
        rest = tx[i] + si - kgr[i]
        k = c[_L1_K + i]
        z = -k * om * dt
        em = math.expm1(z)
        st[L1_U + i] = (1.0 + em) * u - k * dt * _exprel(z, em) * rest
    # 2. M = [[A_m dt + b dt theta, b dt], [0, 0]]: with the block structure of
    #    A_m dt and b dt (top rows [0, D, 0]) only its bottom rows W = A21 + B theta
    #    are formed, by row; ||M||_1 (the column sums in the order of the rows, as
    #    NumPy sums them); g = (b dt) v
    for col in range(12):
        bt = _mv6(c, _L1_BDT + 36, 6, st, L1_THETA + col, 12)
        for i in range(6):
            st[_L1_W + 12 * i + col] = c[_L1_AM + 12 * (6 + i) + col] + bt[i]
    norm = 0.0
    for col in range(12):
        acc = abs(c[_L1_AM + 12 * (col - 6) + col]) if col >= 6 else 0.0
        for i in range(6):
            acc += abs(st[_L1_W + 12 * i + col])
        norm = max(norm, acc)
    for k in range(6):
        acc = 0.0
        for i in range(6):
            acc += abs(c[_L1_BDT + 6 * (6 + i) + k])
        norm = max(norm, acc)
    g = _mv6(c, _L1_BDT + 36, 6, st, _L1_V, 1)
    substeps = max(1, int(math.ceil(norm / 0.5)))
    if substeps == 1:  # (the usual case: x / 1 is x, without twelve divisions)
        for i in range(6):
            st[_L1_D + i] = c[_L1_AM + 13 * i + 6]
            st[_L1_G + i] = g[i]
    else:
        for i in range(6):
            st[_L1_D + i] = c[_L1_AM + 13 * i + 6] / substeps
            st[_L1_G + i] = g[i] / substeps
        for q in range(72):
            st[_L1_W + q] = st[_L1_W + q] / substeps
    K = _taylor_degree(norm / substeps)
    # 3. expm(M) [xhat; v] by Horner, sub-step by sub-step (the bottom of the
    #    augmented vector stays v): h <- w + (M h) / j, top (D h_vel) / j,
    #    bottom (g + W h) / j; the new h is formed in registers, then stored
    for _ in range(substeps):
        for q in range(12):
            st[_L1_H + q] = st[L1_XHAT + q]
        for j in range(K, 0, -1):
            inv = 1.0 / j
            wh = _mv6(st, _L1_W, 12, st, _L1_H, 1)
            for i in range(6):
                st[_L1_H + i] = st[L1_XHAT + i] + (st[_L1_D + i] * st[_L1_H + 6 + i]) * inv
            for i in range(6):
                st[_L1_H + 6 + i] = st[L1_XHAT + 6 + i] + (st[_L1_G + i] + wh[i]) * inv
        for q in range(12):
            st[L1_XHAT + q] = st[_L1_H + q]
    # 4. adaptive laws: s = -b^T P e, forward Euler with projection, clipped
    #    (omega: regressor s u, theta: s x^T, sigma: s)
    btpe = _mv6(c, _L1_BTP, 12, st, L1_E, 1)
    ie_om, ie_th, ie_si = c[_L1_BOM + 24], c[_L1_BTH + 288], c[_L1_BSI + 24]
    for i in range(6):
        s = -btpe[i]
        st[L1_OMEGA + i] = _box_step(st[L1_OMEGA + i], s * u_out[i], dt * c[_L1_GOM + i], c, _L1_BOM, 6, i, ie_om)
        rate = dt * c[_L1_GTH + i]
        for j in range(12):
            q = 12 * i + j
            st[L1_THETA + q] = _box_step(st[L1_THETA + q], s * x[j], rate, c, _L1_BTH, 72, q, ie_th)
        st[L1_SIGMA + i] = _box_step(st[L1_SIGMA + i], s, dt * c[_L1_GSI + i], c, _L1_BSI, 6, i, ie_si)
    return True


@kernel(compile_once=True, nogil=False)
def l1_step_packed(x, r, buf, u_out):
    """:func:`l1_step_kernel` on one buffer ``[state (L1_STATE) | constants
    (L1_CONST)]``: the entry of the Python step's fast path (numba's call from
    Python costs per array argument; four instead of five). It keeps the GIL:
    releasing and taking it back cost ~60 ns a call, 3 % of the step, for a call
    of ~1 us in which no other thread could do anything. It calls the tick the
    closed loop's driver shares, not a copy inlined into it: inlined, the step
    was 0.006 floor faster (0.300-0.301 against 0.306-0.309, best of 9, idle)
    for about 6 s more of every first run's compilation (docs/performance.md)."""
    return l1_step_kernel(x, r, buf[:L1_STATE], buf[L1_STATE : L1_STATE + L1_CONST], u_out)


@kernel
def mrac_step_kernel(x, r, st, c, u_out):
    """One MRAC tick (see :meth:`.mrac.MRACController.step`): ``e = x - x_m``,
    ``u_out = K r + F x + delta``, the reference-model step and the projected
    adaptive laws, into ``st``. Returns False (nothing changed) when ``x`` or
    ``r`` is not finite."""
    if not (_finite(x) and _finite(r)):
        return False
    dt = c[_MR_DT]
    for j in range(12):
        st[MR_E + j] = x[j] - st[MR_XM + j]
    # u = K r + F x + delta, and k_g r
    for i in range(6):
        kr = 0.0
        for j in range(6):
            kr += st[MR_K + 6 * i + j] * r[j]
        fx = 0.0
        for j in range(12):
            fx += st[MR_F + 12 * i + j] * x[j]
        u_out[i] = kr + fx + st[MR_DELTA + i]
        kgr = 0.0
        for j in range(6):
            kgr += c[_MR_KG + 6 * i + j] * r[j]
        st[_MR_KGR + i] = kgr
    # reference model: x_m+ = Phi x_m + Gamma (k_g r)
    for i in range(12):
        acc = 0.0
        for j in range(12):
            acc += c[_MR_PHI + 12 * i + j] * st[MR_XM + j]
        acc2 = 0.0
        for j in range(6):
            acc2 += c[_MR_GAM + 6 * i + j] * st[_MR_KGR + j]
        st[_MR_XMN + i] = acc + acc2
    for i in range(12):
        st[MR_XM + i] = st[_MR_XMN + i]
    # adaptive laws: s = -b^T P e, forward Euler with projection, clipped
    for i in range(6):
        acc = 0.0
        for j in range(12):
            acc += c[_MR_BTP + 12 * i + j] * st[MR_E + j]
        st[_MR_S + i] = -acc
    for i in range(6):
        si = st[_MR_S + i]
        for j in range(6):
            st[_MR_Y + 6 * i + j] = si * r[j]
    _projected_euler(st, MR_K, st, _MR_Y, c, _MR_GK, 6, dt, c, _MR_BK, 36)
    for i in range(6):
        si = st[_MR_S + i]
        for j in range(12):
            st[_MR_Y + 12 * i + j] = si * x[j]
    _projected_euler(st, MR_F, st, _MR_Y, c, _MR_GF, 12, dt, c, _MR_BF, 72)
    _projected_euler(st, MR_DELTA, st, _MR_S, c, _MR_GD, 1, dt, c, _MR_BD, 6)
    return True


@kernel(compile_once=True, nogil=False)
def mrac_step_packed(x, r, buf, u_out):
    """:func:`mrac_step_kernel` on one buffer ``[state (MR_STATE) | constants
    (MR_CONST)]`` (the Python step's entry, as :func:`l1_step_packed`, the GIL kept); False
    (nothing changed) also when ``x`` or ``r`` is not of size 12 or 6."""
    if x.shape[0] != 12 or r.shape[0] != 6:
        return False
    return mrac_step_kernel(x, r, buf[:MR_STATE], buf[MR_STATE : MR_STATE + MR_CONST], u_out)
