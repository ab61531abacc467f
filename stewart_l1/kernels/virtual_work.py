"""The compiled virtual-work model: task-space ``M, Cxd, G, J_p`` of one pose.

Stage of the data flow: kinematics -> **task-space dynamics** (the compiled
path). :func:`vw_dynamics` is the unit: one pose and world twist, explicit
loops over the six legs with scalar accumulators (no allocation, no ``@``);
:func:`vw_batch` runs it over a batch of poses (serially or on all cores, a
flag of the same implementation). The mathematics is documented in
:mod:`stewart_l1.dynamics.virtual_work`: per leg the generalized inertia
force on the platform anchor is ``F = alpha a0 + c_s s + c_sd s_dot (+ c_w w
+ c_o omega_t)`` with ``a0 = omega x (omega x b)`` (the actuator's reflected
mass ``m_r`` in ``gamma`` and ``c_s``), and the leg mass matrix
``M_B = alpha I + gamma s s^T (+ beta w w^T)`` on the Pluecker rows ``[s, b x
s]`` and ``[w, b x w]`` (``w = (a1 x s) / l``). It equals Pinocchio's
task-space dynamics to round-off (tested) and the readable body-by-body
reference of :mod:`stewart_l1.dynamics.reference` (tested to 1e-12).

Constants: a :data:`~stewart_l1.kernels.layout.CONSTANTS` record (``pc``).

Per leg (``b = R B_i``, ``s`` the unit leg direction, ``u = v + omega x b``
the anchor velocity, ``a0 = omega x (omega x b)``): ``alpha = (k_alpha / l -
2 m2 e2) / l + m2``, ``gamma = m2 - alpha``; the anchor force ``F = alpha a0
+ (gamma s.a0 + m2 e2 |s_dot|^2) s + 2 (l_dot / l) (m2 e2 - k_alpha / l)
s_dot`` plus, with exact legs, the spin terms of ``beta = Ia k^2``, ``k = h /
(1 - h^2)``, ``h = a1 . s``. ``Cxd = sum [F; b x F] + [0; omega x I_w
omega]``, ``G = -(m_p + 6 m2) g - sum (mu / l) (g - (s.g) s)`` with its
moment, ``M = blockdiag(m_p I, I_w) + sum alpha J_B^T J_B + gamma [s; b x s]
[s; b x s]^T (+ beta [w; b x w] [w; b x w]^T)``; ``gamma = m2 - alpha + m_r``
and ``c_s`` gains ``m_r l |s_dot|^2`` (the rotors, :func:`anchor_force`).
The platform body's c.o.g. at ``r = R c`` off the frame origin enters the
platform terms as a point mass ``m_p`` at ``r`` (the alpha sums, ``m_p omega
x (omega x r)`` in ``Cxd``, ``r x (-m_p g)`` in ``G``) plus the full tensor
``I_w = R I_p R^T`` (:func:`world_inertia`). Friction is not in ``M``,
``Cxd``, ``G``: the forward solve subtracts ``J_p^T F_f(J_p V)``
(:func:`subtract_friction`).

Each term is written once, as an inlined helper that the tangent kernel
(:mod:`.virtual_work_tangent`) evaluates too: :func:`anchor_force`,
:func:`spin_terms`, :func:`leg_gravity`, :func:`world_inertia`; the leg
kinematics are those of :mod:`.legs`, the forward solve that of :mod:`.forward`.
"""

from __future__ import annotations

import ctypes
import math
from collections import namedtuple

import numpy as np
from llvmlite import ir
from numba import prange, set_parallel_chunksize, types
from numba.core import cgutils
from numba.extending import intrinsic

from ..conventions import UJOINT_COS2_MIN
from ._jit import kernel, variant
from .forward import forward_accel
from .legs import centripetal, jacobian_row, leg_geometry, leg_rates, point_velocity
from .linalg import vadd, vcross, vdot
from .rotation import rotation_entries, trig

__all__ = [
    "NONFINITE",
    "NONFINITE_TERMS",
    "OK",
    "SINGULAR_M",
    "UJOINT_SINGULAR",
    "ZERO_LEG",
    "AnchorForce",
    "LegGravity",
    "Spin",
    "anchor_force",
    "leg_friction",
    "leg_gravity",
    "platform_cog_world",
    "spin_terms",
    "subtract_friction",
    "vw_batch",
    "vw_batch_parallel",
    "vw_dynamics",
    "vw_forward",
    "world_inertia",
]

#: Status codes of the kernels (:data:`NONFINITE_TERMS`: the batch's only, a pose whose
#: terms may not all be finite: their sum is not).
OK, ZERO_LEG, UJOINT_SINGULAR, SINGULAR_M, NONFINITE, NONFINITE_TERMS = 0, 1, 2, 3, 4, 5

#: A leg's anchor force without the spin terms (:func:`anchor_force`).
AnchorForce = namedtuple("AnchorForce", ["alpha", "gamma", "sa", "c_s", "c_sd", "F"])
#: A leg's gravity force on its anchor (:func:`leg_gravity`).
LegGravity = namedtuple("LegGravity", ["H", "mul", "sg"])
#: The universal-joint spin terms of one leg (:func:`spin_terms`): ``ok`` (the
#: joint is away from its singularity), the joint quantities ``h = a1 . s``
#: (``sin q2``), ``cos2 = 1 - h^2``, ``kk = h / cos2``, ``c = a1 x s``, ``w = c /
#: l``, ``tau = w . u``, ``a1u = a1 . u``, ``hd``, ``sigma``, ``rho``, ``beta``,
#: ``wa = w . a``, ``z = rho - 2 (l_dot / l) sigma``, the coefficients ``c_w``,
#: ``c_o``, ``n = s x s_dot`` and the force ``F = c_w w + c_o n`` on the anchor
#: (the tangent kernel differentiates them). Named tuples for the reason of
#: :mod:`.legs`.
Spin = namedtuple(
    "Spin",
    ["ok", "h", "cos2", "kk", "c", "w", "tau", "a1u", "hd", "sigma", "rho", "beta", "wa", "z", "c_w", "c_o", "n", "F"],
)


def _libm_has_sincos() -> bool:
    """Whether the C library loaded in this process has ``sincos`` (glibc, musl,
    the BSDs; not macOS's or Windows' C library): the symbol the JIT links."""
    try:
        return hasattr(ctypes.CDLL(None), "sincos")
    except (OSError, TypeError, AttributeError):  # (no process handle: Windows)
        return False


@intrinsic
def _libm_sincos(typingctx, x):
    """``(sin x, cos x)`` by one call of the C library's ``sincos`` (one argument
    reduction for both; glibc's gives the bits of its ``sin`` and ``cos``)."""
    sig = types.UniTuple(types.float64, 2)(types.float64)

    def codegen(context, builder, signature, args):
        d = ir.DoubleType()
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(ir.VoidType(), [d, d.as_pointer(), d.as_pointer()]), "sincos"
        )
        s, c = cgutils.alloca_once(builder, d), cgutils.alloca_once(builder, d)
        builder.call(fn, [args[0], s, c])
        return context.make_tuple(builder, signature.return_type, [builder.load(s), builder.load(c)])

    return sig, codegen


def _trig_sincos(pose, cs):
    """:func:`~.rotation.trig` (``cs = [cos, sin]`` of ``pose[3:6]``) by three
    ``sincos`` calls instead of six: 9 % of the batch's time was ``sin`` and ``cos``."""
    s0, c0 = _libm_sincos(pose[3])
    s1, c1 = _libm_sincos(pose[4])
    s2, c2 = _libm_sincos(pose[5])
    cs[0], cs[1], cs[2], cs[3], cs[4], cs[5] = c0, c1, c2, s0, s1, s2


#: The batch's cosines and sines: :func:`_trig_sincos` where the C library has
#: ``sincos``, else :func:`~.rotation.trig` itself (the same values either way
#: with glibc: tests/kernels/test_virtual_work.py compares them bit for bit).
_batch_trig = kernel(_trig_sincos, inline="always") if _libm_has_sincos() else trig


@kernel(inline="always")
def _rir(I, a, b):
    """``a^T I b`` for rows ``a``, ``b`` of ``R`` (3-tuples) and the tensor ``I`` (3, 3):
    the diagonal first (exactly the principal-axes sum when ``I`` is diagonal)."""
    d = I[0, 0] * a[0] * b[0] + I[1, 1] * a[1] * b[1] + I[2, 2] * a[2] * b[2]
    if I[0, 1] != 0.0 or I[0, 2] != 0.0 or I[1, 2] != 0.0:
        d += I[0, 1] * (a[0] * b[1] + a[1] * b[0]) + I[0, 2] * (a[0] * b[2] + a[2] * b[0])
        d += I[1, 2] * (a[1] * b[2] + a[2] * b[1])
    return d


@kernel(inline="always")
def world_inertia(pc, R):
    """The platform body's inertia about its c.o.g. in world, ``I_w = R I_p
    R^T`` (``I_p``: the tensor of ``pc.platform_inertia``, platform axes), as
    the 6-tuple ``(P00, P01, P02, P11, P12, P22)`` of its upper triangle
    (``R``: the 9-tuple of :func:`~.rotation.rotation_entries`)."""
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = R
    I = pc.platform_inertia
    r0, r1, r2 = (R00, R01, R02), (R10, R11, R12), (R20, R21, R22)
    return (_rir(I, r0, r0), _rir(I, r0, r1), _rir(I, r0, r2), _rir(I, r1, r1), _rir(I, r1, r2), _rir(I, r2, r2))


@kernel(inline="always")
def platform_cog_world(pc, R):
    """``r = R c``: the platform body's c.o.g. offset from the platform frame
    origin in world [m] (3-tuple; ``c = pc.platform_cog``)."""
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = R
    c0, c1, c2 = pc.platform_cog[0], pc.platform_cog[1], pc.platform_cog[2]
    return (R00 * c0 + R01 * c1 + R02 * c2, R10 * c0 + R11 * c1 + R12 * c2, R20 * c0 + R21 * c1 + R22 * c2)


@kernel(inline="always")
def leg_friction(pc, leg, l_dot):
    """Leg ``leg``'s friction force ``F_f = viscous l_dot + coulomb tanh(l_dot /
    v_s)`` [N] and its slope ``dF_f / dl_dot`` [N s/m] at the leg rate ``l_dot``
    [m/s] (:func:`stewart_l1.model.bodies.leg_friction`'s law)."""
    cv, cc, vs = pc.friction_viscous[leg], pc.friction_coulomb[leg], pc.friction_velocity[leg]
    th = math.tanh(l_dot / vs)
    return cv * l_dot + cc * th, cv + cc * (1.0 - th * th) / vs


@kernel(inline="always")
def subtract_friction(pc, J_p, twist, rhs):
    """``rhs -= J_p^T F_f(J_p V)`` (6) in place: the legs' friction as a
    generalized force on the platform (the leg force that moves it is ``tau -
    F_f(l_dot)``, ``l_dot = J_p V``); nothing when ``pc.friction_on`` is False."""
    if not pc.friction_on:
        return
    for j in range(6):
        ld = 0.0
        for k in range(6):
            ld += J_p[j, k] * twist[k]
        f = leg_friction(pc, j, ld)[0]
        for i in range(6):
            rhs[i] -= J_p[j, i] * f


@kernel(inline="always")
def anchor_force(pc, il, s, ld, sd, a, mr):
    """A leg's generalized inertia force on its platform anchor without the
    spin terms, for the anchor acceleration ``a`` (3-tuple; ``a0 = omega x
    (omega x b)`` for ``Cxd``): :data:`AnchorForce` ``(alpha, gamma, s.a, c_s, c_sd, F)`` with
    ``alpha = (k_alpha / l - 2 m2 e2) / l + m2``, ``gamma = m2 - alpha + m_r``, ``c_s
    = gamma s.a + (m2 e2 + m_r l) |s_dot|^2``, ``c_sd = 2 (l_dot / l) (m2 e2 - k_alpha /
    l)`` and ``F = alpha a + c_s s + c_sd s_dot`` (``il = 1 / l``). ``mr``: the
    leg's reflected actuator mass ``m_r`` [kg], whose force ``m_r l_ddot s`` has
    ``l_ddot = s.a + l |s_dot|^2`` beyond the ``J_p A`` part (so ``m_r`` adds
    ``J_p^T diag(m_r) J_p`` to ``M`` and ``J_p^T diag(m_r) J_p_dot V`` to ``Cxd``)."""
    m2, ka = pc.rod_mass, pc.k_alpha
    m2e2 = m2 * pc.rod_cog_offset
    sd2 = vdot(sd, sd)
    sa = vdot(s, a)
    alpha = (ka * il - 2.0 * m2e2) * il + m2
    gamma = m2 - alpha + mr
    c_s = gamma * sa + m2e2 * sd2
    if mr != 0.0:  # (no rotor: the terms as they always were; an infinite leg: no finite force)
        c_s += mr * sd2 / il if il > 0.0 else math.inf
    c_sd = 2.0 * ld * il * (m2e2 - ka * il)
    F = (
        alpha * a[0] + c_s * s[0] + c_sd * sd[0],
        alpha * a[1] + c_s * s[1] + c_sd * sd[1],
        alpha * a[2] + c_s * s[2] + c_sd * sd[2],
    )
    return AnchorForce(alpha, gamma, sa, c_s, c_sd, F)


@kernel(inline="always")
def spin_terms(a1, s, il, u, ld, sd, a, Ia):
    """The universal-joint spin terms of a leg (exact leg model) with the first
    joint axis ``a1``, the anchor velocity ``u`` and acceleration ``a``
    (3-tuples) and the axial inertia ``Ia``: a :data:`Spin`; ``ok`` is False at
    the joint singularity (``cos^2 q2 <= UJOINT_COS2_MIN``; the terms are then
    zero). ``beta = Ia kk^2`` weighs the row ``[w, b x w]`` of the mass matrix."""
    h = vdot(a1, s)
    cos2 = 1.0 - h * h
    if not cos2 > UJOINT_COS2_MIN:
        z3 = (0.0, 0.0, 0.0)
        return Spin(False, h, cos2, 0.0, z3, z3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, z3, z3)
    kk = h / cos2
    c = vcross(a1, s)
    w = (c[0] * il, c[1] * il, c[2] * il)
    tau = vdot(w, u)
    a1u = vdot(a1, u)
    hd = (a1u - ld * h) * il
    sigma = kk * tau
    rho = hd * tau * (1.0 + h * h) / (cos2 * cos2)
    beta = Ia * kk * kk
    wa = vdot(w, a)
    z = rho - 2.0 * ld * il * sigma
    c_w = beta * wa + Ia * kk * z
    c_o = -Ia * sigma * il
    n = vcross(s, sd)
    F = (c_w * w[0] + c_o * n[0], c_w * w[1] + c_o * n[1], c_w * w[2] + c_o * n[2])
    return Spin(True, h, cos2, kk, c, w, tau, a1u, hd, sigma, rho, beta, wa, z, c_w, c_o, n, F)


@kernel(inline="always")
def leg_gravity(pc, il, s):
    """A leg's gravity force on its platform anchor, ``H = -m2 g - (mu / l) (g
    - (s.g) s)`` (3-tuple) [N], with ``mu / l`` and ``s.g``: :data:`LegGravity` ``(H, mul, sg)``."""
    gx, gy, gz = pc.gravity[0], pc.gravity[1], pc.gravity[2]
    m2 = pc.rod_mass
    mul = pc.mu * il
    sg = s[0] * gx + s[1] * gy + s[2] * gz
    H = (-m2 * gx - mul * (gx - sg * s[0]), -m2 * gy - mul * (gy - sg * s[1]), -m2 * gz - mul * (gz - sg * s[2]))
    return LegGravity(H, mul, sg)


@kernel(inline="always")
def _sym_rank1(a, g, r):
    """``a + g r r^T`` on the upper triangle: ``a`` the 21 entries ``(0, 0), (0, 1),
    ..., (5, 5)`` row by row (a tuple, values a kernel keeps in registers), ``r`` a
    6-tuple; entry ``(i, j)`` gains ``(g r_i) r_j``."""
    r0, r1, r2, r3, r4, r5 = r
    g0, g1, g2, g3, g4, g5 = g * r0, g * r1, g * r2, g * r3, g * r4, g * r5
    return (
        a[0] + g0 * r0,
        a[1] + g0 * r1,
        a[2] + g0 * r2,
        a[3] + g0 * r3,
        a[4] + g0 * r4,
        a[5] + g0 * r5,
        a[6] + g1 * r1,
        a[7] + g1 * r2,
        a[8] + g1 * r3,
        a[9] + g1 * r4,
        a[10] + g1 * r5,
        a[11] + g2 * r2,
        a[12] + g2 * r3,
        a[13] + g2 * r4,
        a[14] + g2 * r5,
        a[15] + g3 * r3,
        a[16] + g3 * r4,
        a[17] + g3 * r5,
        a[18] + g4 * r4,
        a[19] + g4 * r5,
        a[20] + g5 * r5,
    )


@kernel(inline="always")
def _store_upper(a, M):
    """The 21 upper-triangle entries ``a`` (row by row, :func:`_sym_rank1`) into ``M`` (6, 6)."""
    k = 0
    for i in range(6):
        for j in range(i, 6):
            M[i, j] = a[k]
            k += 1


@kernel(inline="always")
def _assemble(pc, R, w, leg_force_sums, alpha_sums, M, Cxd, G):
    """The platform's terms and the final sums of :func:`vw_dynamics`: ``Cxd``,
    ``G`` and ``M`` (symmetric) from the leg sums (tuples of scalars: ``R`` row
    by row, ``omega``, the sums of ``[F; b x F; H; b x H]`` and of ``alpha [1,
    b, |b|^2, b b^T]``)."""
    wx, wy, wz = w
    cl0, cl1, cl2, ca0, ca1, ca2, gl0, gl1, gl2, ga0, ga1, ga2 = leg_force_sums
    sa, sab0, sab1, sab2, sabsq, s00, s01, s02, s11, s12, s22 = alpha_sums
    mp = pc.platform_mass
    gx, gy, gz = pc.gravity[0], pc.gravity[1], pc.gravity[2]
    # the platform body's mass at its c.o.g. r = R c: a point mass in the sums of the legs'
    # alpha (M), its force m omega x (omega x r) (Cxd) and its weight -m g (G), with their moments
    r = platform_cog_world(pc, R)
    if r[0] != 0.0 or r[1] != 0.0 or r[2] != 0.0:
        rx, ry, rz = r
        Fp = centripetal(r, w, vdot(w, w))
        Fp = (mp * Fp[0], mp * Fp[1], mp * Fp[2])
        rF, rg = vcross(r, Fp), vcross(r, (-mp * gx, -mp * gy, -mp * gz))
        cl0, cl1, cl2, ca0, ca1, ca2 = cl0 + Fp[0], cl1 + Fp[1], cl2 + Fp[2], ca0 + rF[0], ca1 + rF[1], ca2 + rF[2]
        ga0, ga1, ga2 = ga0 + rg[0], ga1 + rg[1], ga2 + rg[2]
        sab0, sab1, sab2, sabsq = sab0 + mp * rx, sab1 + mp * ry, sab2 + mp * rz, sabsq + mp * vdot(r, r)
        s00, s01, s02 = s00 + mp * rx * rx, s01 + mp * rx * ry, s02 + mp * rx * rz
        s11, s12, s22 = s11 + mp * ry * ry, s12 + mp * ry * rz, s22 + mp * rz * rz
    # platform inertia in world, R I_p R^T, and omega x (I omega)
    P00, P01, P02, P11, P12, P22 = world_inertia(pc, R)
    Iw0 = P00 * wx + P01 * wy + P02 * wz
    Iw1 = P01 * wx + P11 * wy + P12 * wz
    Iw2 = P02 * wx + P12 * wy + P22 * wz
    Cxd[0], Cxd[1], Cxd[2] = cl0, cl1, cl2
    Cxd[3] = ca0 + wy * Iw2 - wz * Iw1
    Cxd[4] = ca1 + wz * Iw0 - wx * Iw2
    Cxd[5] = ca2 + wx * Iw1 - wy * Iw0
    G[0], G[1], G[2] = gl0 - mp * gx, gl1 - mp * gy, gl2 - mp * gz
    G[3], G[4], G[5] = ga0, ga1, ga2
    diag = sa + mp
    M[0, 0] += diag
    M[1, 1] += diag
    M[2, 2] += diag
    M[0, 4] += sab2
    M[0, 5] -= sab1
    M[1, 3] -= sab2
    M[1, 5] += sab0
    M[2, 3] += sab1
    M[2, 4] -= sab0
    M[3, 3] += P00 - s00 + sabsq
    M[3, 4] += P01 - s01
    M[3, 5] += P02 - s02
    M[4, 4] += P11 - s11 + sabsq
    M[4, 5] += P12 - s12
    M[5, 5] += P22 - s22 + sabsq
    for i in range(6):
        for j in range(i + 1, 6):
            M[j, i] = M[i, j]


@kernel
def vw_dynamics(pose, twist, cs, pc, M, Cxd, G, J_p, lengths, R, rows):
    """``M`` (6, 6), ``Cxd`` (6), ``G`` (6), ``J_p`` (6, 6) and the leg lengths
    (6) at ``pose`` [m, rad] and world ``twist`` [m/s, rad/s], into the outputs
    (the formulas: module docstring). ``cs``: the pose's cosines and sines
    (:func:`~.rotation.trig`); ``pc``: the constants record; ``R`` (3, 3),
    ``rows`` (2, 6): scratch. Returns :data:`OK`, :data:`NONFINITE` (NaN or inf
    in ``pose`` or ``twist``), :data:`ZERO_LEG` or :data:`UJOINT_SINGULAR`."""
    for i in range(6):
        if not (math.isfinite(pose[i]) and math.isfinite(twist[i])):
            return NONFINITE
    Ia = pc.axial_inertia
    exact = pc.exact_legs
    Rt = rotation_entries(cs)
    p = (pose[0], pose[1], pose[2])
    v = (twist[0], twist[1], twist[2])
    w = (twist[3], twist[4], twist[5])
    ww = vdot(w, w)
    # the legs' gamma s s^T (+ beta w w^T) sums of M: 21 upper entries in registers
    m21 = (0.0,) * 21
    cl0 = cl1 = cl2 = ca0 = ca1 = ca2 = 0.0
    gl0 = gl1 = gl2 = ga0 = ga1 = ga2 = 0.0
    sa = sab0 = sab1 = sab2 = sabsq = 0.0
    s00 = s01 = s02 = s11 = s12 = s22 = 0.0
    for leg in range(6):
        lg = leg_geometry(Rt, p, pc, leg)
        if not lg.ok:
            return ZERO_LEG
        b, s, il = lg.b, lg.s, lg.il
        bx, by, bz = b
        bs = jacobian_row(b, s)
        J_p[leg, 0], J_p[leg, 1], J_p[leg, 2] = s
        J_p[leg, 3], J_p[leg, 4], J_p[leg, 5] = bs
        lengths[leg] = lg.l
        u = point_velocity(b, v, w)
        lr = leg_rates(s, il, u)
        a0 = centripetal(b, w, ww)
        af = anchor_force(pc, il, s, lr.l_dot, lr.s_dot, a0, pc.reflected_mass[leg])
        alpha, F = af.alpha, af.F
        m21 = _sym_rank1(m21, af.gamma, (s[0], s[1], s[2], bs[0], bs[1], bs[2]))
        if exact:
            a1 = (pc.ujoint_axes[leg, 0], pc.ujoint_axes[leg, 1], pc.ujoint_axes[leg, 2])
            sp = spin_terms(a1, s, il, u, lr.l_dot, lr.s_dot, a0, Ia)
            if not sp.ok:
                return UJOINT_SINGULAR
            F = vadd(F, sp.F)
            bw = vcross(b, sp.w)
            m21 = _sym_rank1(m21, sp.beta, (sp.w[0], sp.w[1], sp.w[2], bw[0], bw[1], bw[2]))
        bF = vcross(b, F)
        cl0, cl1, cl2 = cl0 + F[0], cl1 + F[1], cl2 + F[2]
        ca0, ca1, ca2 = ca0 + bF[0], ca1 + bF[1], ca2 + bF[2]
        H = leg_gravity(pc, il, s).H
        bH = vcross(b, H)
        gl0, gl1, gl2 = gl0 + H[0], gl1 + H[1], gl2 + H[2]
        ga0, ga1, ga2 = ga0 + bH[0], ga1 + bH[1], ga2 + bH[2]
        sa, sab0, sab1, sab2 = sa + alpha, sab0 + alpha * bx, sab1 + alpha * by, sab2 + alpha * bz
        sabsq += alpha * vdot(b, b)
        s00, s01, s02 = s00 + alpha * bx * bx, s01 + alpha * bx * by, s02 + alpha * bx * bz
        s11, s12, s22 = s11 + alpha * by * by, s12 + alpha * by * bz, s22 + alpha * bz * bz
    _store_upper(m21, M)
    _assemble(
        pc,
        Rt,
        w,
        (cl0, cl1, cl2, ca0, ca1, ca2, gl0, gl1, gl2, ga0, ga1, ga2),
        (sa, sab0, sab1, sab2, sabsq, s00, s01, s02, s11, s12, s22),
        M,
        Cxd,
        G,
    )
    return OK


@kernel
def vw_forward(pose, twist, tau, wrench, cs, pc, M, Cxd, G, J_p, lengths, R, rows, L, out):
    """World-twist acceleration ``out = M^-1 (J_p^T (tau - F_f) + wrench - Cxd - G)`` at one
    state (``tau``: leg forces [N], ``F_f`` the legs' friction at ``l_dot = J_p V``,
    :func:`subtract_friction`; ``wrench``: ``[f; n]`` at the platform frame origin in world
    [N, N m]; the rest as :func:`vw_dynamics`, ``L``: (6, 6) scratch). Returns a
    status code (:data:`SINGULAR_M` when ``M`` is not positive definite)."""
    status = vw_dynamics(pose, twist, cs, pc, M, Cxd, G, J_p, lengths, R, rows)
    if status != OK:
        return status
    rhs = rows[0]  # (free after vw_dynamics) the wrench less the legs' friction
    for i in range(6):
        rhs[i] = wrench[i]
    subtract_friction(pc, J_p, twist, rhs)
    return OK if forward_accel(M, Cxd, G, J_p, tau, rhs, L, out) else SINGULAR_M


#: :func:`vw_dynamics` compiled again to be inlined into the batch loop (one
#: implementation; inlined, the per-pose call and its row views fold away:
#: the batch rows of ``stewart-l1 bench`` measure the gain).
_vw_dynamics_inline = kernel(variant(vw_dynamics.py_func, "_inline"), inline="always")


@kernel
def _batch_rows(poses, twists, consts, M, Cxd, G, J_p, lengths, status, lo, hi):
    """:func:`vw_dynamics` at rows ``lo`` to ``hi - 1`` of the batch (the arguments of
    :func:`vw_batch`; scratch of its own). One compiled loop for the serial and the
    parallel batch: compiled in place in each, the inlined body made the two compile
    for 25 s and 53 s, now 18 s and 4.5 s (``record_compilations``, a loaded 2-core machine)."""
    pc = consts[0]
    cs = np.empty(6)
    R = np.empty((3, 3))
    rows = np.empty((2, 6))
    for k in range(lo, hi):
        _batch_trig(poses[k], cs)
        code = _vw_dynamics_inline(poses[k], twists[k], cs, pc, M[k], Cxd[k], G[k], J_p[k], lengths[k], R, rows)
        if code == OK and not _finite_sum(M[k], Cxd[k], G[k], J_p[k]):
            code = NONFINITE_TERMS
        status[k] = code


@kernel(inline="always")
def _finite_sum(M, Cxd, G, J_p):
    """The sum of every entry of one pose's terms is finite (then each entry is; a NaN
    or inf entry makes the sum one, and so may, rarely, an overflow of finite ones).
    Four independent partial sums: a single chain of 84 additions would wait on each."""
    t0 = t1 = t2 = t3 = 0.0
    for i in range(6):
        t0 += M[i, 0] + M[i, 1] + M[i, 2]
        t1 += M[i, 3] + M[i, 4] + M[i, 5]
        t2 += J_p[i, 0] + J_p[i, 1] + J_p[i, 2]
        t3 += J_p[i, 3] + J_p[i, 4] + J_p[i, 5] + Cxd[i] + G[i]
    return math.isfinite((t0 + t1) + (t2 + t3))


def _batch(poses, twists, consts, M, Cxd, G, J_p, lengths, status):
    """:func:`vw_dynamics` at every row of ``poses`` and ``twists`` (N, 6) into
    ``M`` (N, 6, 6), ``Cxd``, ``G`` (N, 6), ``J_p`` (N, 6, 6), ``lengths`` (N, 6)
    and the status codes ``status`` (N) (int8; :data:`NONFINITE_TERMS` where the
    terms' sum is not finite), by :func:`_batch_rows`."""
    _batch_rows(poses, twists, consts, M, Cxd, G, J_p, lengths, status, np.int64(0), np.int64(poses.shape[0]))


def _batch_parallel(poses, twists, consts, M, Cxd, G, J_p, lengths, status):
    """:func:`_batch` on all cores: 64 chunks of rows dealt out one at a time to the
    threads as they come free (a thread that a busy machine deschedules does not hold
    the others up at the end, as an equal split would)."""
    n = poses.shape[0]
    n_chunks = min(n, 64)
    previous = set_parallel_chunksize(1)
    for chunk in prange(n_chunks):
        lo, hi = np.int64(chunk * n // n_chunks), np.int64((chunk + 1) * n // n_chunks)
        _batch_rows(poses, twists, consts, M, Cxd, G, J_p, lengths, status, lo, hi)  # (int64: one compilation)
    set_parallel_chunksize(previous)


#: The batch on one core, and on all cores: one row loop (:func:`_batch_rows`), two
#: drivers (the parallel one pays a thread launch per call).
vw_batch = kernel(_batch)
vw_batch_parallel = kernel(_batch_parallel, parallel=True)
