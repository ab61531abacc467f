"""Compiled (numba) closed-chain kinematics for the hot path of the dynamics.

One call computes, at a pose and world-aligned twist, everything the
Pinocchio task-space projection needs: the closed configuration ``q``, the
velocity map ``S`` (``v = S @ twist``), the drift acceleration ``S_dot @
twist``, ``J_p``, the leg lengths and ``R``. It is the same mathematics as the
readable NumPy methods of :class:`stewart_l1.model.kinematics.Kinematics` (which the
tests hold it equal to, to 1e-13), fused into one loop over the legs (the NumPy
version is made of many small array operations, each with its call overhead;
``stewart-l1 bench`` measures both).
"""

from __future__ import annotations

import math

import numpy as np

from ._jit import kernel
from .legs import centripetal, jacobian_row, leg_geometry, leg_rates, point_velocity
from .linalg import vcross, vdot, vmat, vmat_t
from .rotation import quat_xyzw, rotation, rotation_entries, trig

__all__ = ["closed_chain_state", "closed_chain_state_finite"]


@kernel
def closed_chain_state(pose, twist, chain):
    """The closed-chain state at ``pose`` [m, rad] and world ``twist`` [m/s,
    rad/s] into the ``CHAIN`` record ``chain`` (a (1,) array,
    :func:`~.layout.chain_dtype`; fields ``pose``, ``twist``, ``q``, ``S``,
    ``drift``, ``v``, ``J_p``, ``lengths``, ``R``, ``cs``).

    Returns False when ``pose`` or ``twist`` has a NaN or inf entry (the
    outputs are then undefined). Every row of ``S`` and ``drift`` is written;
    an overflow leaves inf or NaN entries, and a leg of (numerically) zero
    length NaN rows (:func:`~.legs.leg_geometry`'s ``ok``).
    """
    w = chain[0]
    if not _store_inputs(pose, twist, w):
        return False
    trig(pose, w.cs)
    _rows(pose, twist, w)
    return True


@kernel
def closed_chain_state_finite(pose, twist, cs, chain):
    """:func:`closed_chain_state` at ``pose`` and ``twist`` whose angles'
    cosines and sines ``cs`` (6, :func:`~.rotation.trig`) the caller already
    has (copied, not recomputed). True when ``pose`` and ``twist`` are finite
    and so is every entry of ``q``, ``v``, ``drift`` and ``S``: each value is
    probed as it is written (``x * 0`` is 0 for a finite ``x``, NaN for an
    infinite or NaN one), not scanned again afterwards."""
    w = chain[0]
    if not _store_inputs(pose, twist, w):
        return False
    for k in range(6):
        w.cs[k] = cs[k]
    return _rows(pose, twist, w) == 0.0


@kernel(inline="always")
def _store_inputs(pose, twist, w):
    """``pose`` and ``twist`` into the record ``w``; False at the first NaN or inf entry."""
    for k in range(6):
        if not (np.isfinite(pose[k]) and np.isfinite(twist[k])):
            return False
        w.pose[k] = pose[k]
        w.twist[k] = twist[k]
    return True


@kernel(inline="always")
def _rows(pose, twist, w):
    """``R`` from the cosines and sines ``w.cs``, then every row of the state
    (:func:`_legs`, :func:`_free_flyer`); their finiteness probe (0.0: finite)."""
    rotation(w.cs, w.R)
    probe = _legs(pose, twist, rotation_entries(w.cs), w)
    return probe + _free_flyer(pose, twist, w.R, w.idx_q[18], w.idx_v[18], w.q, w.S, w.drift, w.v)


@kernel(inline="always")
def _set_row(S, row, t, b):
    """Row ``row`` of the velocity map: ``[t; b x t]`` (the joint rate is ``t^T
    J_B twist``, ``J_B = [I, -[b]x]``); its finiteness probe (0.0 when every
    entry is finite, NaN otherwise)."""
    bt = vcross(b, t)
    for k in range(3):
        S[row, k] = t[k]
        S[row, 3 + k] = bt[k]
    return (t[0] + t[1] + t[2]) * 0.0 + (bt[0] + bt[1] + bt[2]) * 0.0


@kernel
def _legs(pose, twist, R, w):
    """The leg rows of :func:`closed_chain_state` (``q``, ``S``, ``drift`` of the
    universal joints and actuators, ``J_p``, the lengths) from :mod:`.legs`
    (``R``: the 9-tuple of :func:`~.rotation.rotation_entries`). The joint
    angles ``R_U^T s = Rx(q1) Ry(q2) e_z = [s2, -s1 c2, c1 c2]`` give ``q2 =
    arcsin``, ``q1 = atan2``, their cosines and sines read off the same vector
    (``c2 = |(su1, su2)| >= 0``). Returns the rows' finiteness probe (0.0 when
    every entry written is finite, else NaN: :func:`closed_chain_state_finite`)."""
    q, S, a0, J_p, lengths, vel = w.q, w.S, w.drift, w.J_p, w.lengths, w.v
    idx_q, idx_v = w.idx_q, w.idx_v
    v = (twist[0], twist[1], twist[2])
    om = (twist[3], twist[4], twist[5])
    ww = vdot(om, om)
    probe = 0.0
    for i in range(6):
        lg = leg_geometry(R, pose, w, i)
        b, l, il, s = lg.b, lg.l, lg.il, lg.s
        lengths[i] = l
        R_u = w.ujoint_rotations[i]
        # s in the universal-joint frame, joint angles
        su = vmat_t(R_u, s)
        su1, su2 = su[1], su[2]
        s2 = min(1.0, max(-1.0, su[0]))
        q2 = np.arcsin(s2)
        q1 = np.arctan2(-su1, su2)
        c2 = np.sqrt(su1 * su1 + su2 * su2)
        if c2 > 0.0:
            ic2 = 1.0 / c2
            c1, s1 = su2 * ic2, -su1 * ic2
        else:  # (the leg along the first joint axis: q1 = atan2(0, 0) = 0)
            c1, s1 = 1.0, 0.0
        q[idx_q[i]] = q1
        q[idx_q[6 + i]] = q2
        q[idx_q[12 + i]] = l
        # J_p row
        bxs = jacobian_row(b, s)
        for k in range(3):
            J_p[i, k] = s[k]
            J_p[i, 3 + k] = bxs[k]
        # ds/dq in U frame, then in world: the rows of the actuator and the joint angles
        ds1 = (0.0, -c1 * c2, -s1 * c2)
        ds2 = (c2, s1 * s2, -c1 * s2)
        t1 = vmat(R_u, ds1)
        t2 = vmat(R_u, ds2)
        den1 = l * c2 * c2
        inv1 = 1.0 / den1 if den1 != 0.0 else math.nan  # (cos q2 = 0: the joint's singularity, NaN rows)
        rows = _set_row(S, idx_v[12 + i], s, b)
        rows += _set_row(S, idx_v[i], (t1[0] * inv1, t1[1] * inv1, t1[2] * inv1), b)
        rows += _set_row(S, idx_v[6 + i], (t2[0] * il, t2[1] * il, t2[2] * il), b)
        # drift: anchor velocity and acceleration at Xddot = 0
        u = point_velocity(b, v, om)
        ab = centripetal(b, om, ww)
        lr = leg_rates(s, il, u)
        l_dot, sd = lr.l_dot, lr.s_dot
        l_ddot = vdot(s, ab) + l * vdot(sd, sd)
        sdd = (  # (times il = 1 / l: NaN for a zero-length leg, NaN rows, not a division by zero)
            (ab[0] - l_ddot * s[0] - 2.0 * l_dot * sd[0]) * il,
            (ab[1] - l_ddot * s[1] - 2.0 * l_dot * sd[1]) * il,
            (ab[2] - l_ddot * s[2] - 2.0 * l_dot * sd[2]) * il,
        )
        sd_u = vmat_t(R_u, sd)
        sdd_u = vmat_t(R_u, sdd)
        ic22 = 1.0 / (c2 * c2) if c2 > 0.0 else math.nan
        qd1 = vdot(ds1, sd_u) * ic22
        qd2 = vdot(ds2, sd_u)
        h0 = -s2 * qd2 * qd2
        h1 = s1 * c2 * qd1 * qd1 + 2.0 * c1 * s2 * qd1 * qd2 + s1 * c2 * qd2 * qd2
        h2 = -c1 * c2 * qd1 * qd1 + 2.0 * s1 * s2 * qd1 * qd2 - c1 * c2 * qd2 * qd2
        e = (sdd_u[0] - h0, sdd_u[1] - h1, sdd_u[2] - h2)
        a0[idx_v[12 + i]] = l_ddot
        a0[idx_v[i]] = vdot(ds1, e) * ic22
        a0[idx_v[6 + i]] = vdot(ds2, e)
        # the joint rates, v = S twist on these rows (t1, t2 are orthogonal to s)
        vel[idx_v[12 + i]] = l_dot
        vel[idx_v[i]] = qd1
        vel[idx_v[6 + i]] = qd2
        d0, d1, d2 = a0[idx_v[12 + i]], a0[idx_v[i]], a0[idx_v[6 + i]]
        probe += rows + (q1 + q2 + l + l_dot + qd1 + qd2 + d0 + d1 + d2) * 0.0
    return probe


@kernel
def _free_flyer(pose, twist, R, ff_q, ff_v, q, S, a0, v_out):
    """The free-flyer rows of :func:`closed_chain_state`: ``q``, ``S`` and the
    velocity ``v = S twist`` (Pinocchio's LOCAL velocity ``[R^T v, R^T
    omega]``), the drift ``-R^T (omega x v)``; their finiteness probe (as
    :func:`_legs`)."""
    vx, vy, vz, wx, wy, wz = twist[0], twist[1], twist[2], twist[3], twist[4], twist[5]
    for k in range(3):
        q[ff_q + k] = pose[k]
    quat_xyzw(R, q[ff_q + 3 : ff_q + 7])
    for r in range(3):
        for k in range(3):
            S[ff_v + r, k] = R[k, r]
            S[ff_v + 3 + r, 3 + k] = R[k, r]
    cx, cy, cz = wy * vz - wz * vy, wz * vx - wx * vz, wx * vy - wy * vx  # omega x v
    probe = 0.0
    for r in range(3):
        a0[ff_v + r] = -(R[0, r] * cx + R[1, r] * cy + R[2, r] * cz)
        a0[ff_v + 3 + r] = 0.0
        v_out[ff_v + r] = R[0, r] * vx + R[1, r] * vy + R[2, r] * vz
        v_out[ff_v + 3 + r] = R[0, r] * wx + R[1, r] * wy + R[2, r] * wz
        probe += (a0[ff_v + r] + v_out[ff_v + r] + v_out[ff_v + 3 + r]) * 0.0
    for k in range(7):  # (S's free-flyer rows hold entries of R, as q's quaternion)
        probe += q[ff_q + k] * 0.0
    return probe + (R[0, 0] + R[0, 1] + R[0, 2] + R[1, 0] + R[1, 1] + R[1, 2] + R[2, 0] + R[2, 1] + R[2, 2]) * 0.0
