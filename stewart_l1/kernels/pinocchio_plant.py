"""Compiled parts of the Pinocchio plant's RK4: everything around Pinocchio's calls.

Stage of the data flow: task-space dynamics -> **simulation** (the kernels of
:class:`stewart_l1.sim.plant_pinocchio.PinocchioPlant`).

An RK4 stage of the Pinocchio plant needs two Pinocchio calls at the stage's
closed configuration, ``crba(q)`` (the open tree's ``M_f``) and
``nonLinearEffects(q, v)`` (its ``nle``; ``b0 = rnea(q, v, S_dot Xdot) = nle +
M_f S_dot Xdot``, ``S^T b0 = Cxd + G``, the drift's share ``(M_f S)^T S_dot
Xdot`` from the projection's ``M_f S``: one Pinocchio pass cheaper than
``rnea``'s), and everything else is compiled here, so a step is four rounds of
``crba, nonLinearEffects, stage()``:

* :func:`start`: the closed-chain state at ``(pose, rates)`` (the twist
  ``T rates``, :func:`~.chain_state.closed_chain_state_finite`), the workspace screen
  and ``det(J_p)``: the sample, and stage 1 of the step from it;
* :func:`leg_forces_and_records`: at a sample, ``tau = (J_p T)^-T u`` and the
  row of the records;
* :func:`stage`: finishes stage ``s`` -- ``a = M^-1 (J_p^T tau + F - S^T b0)``
  with ``M = S^T M_f S`` (:func:`~.projection.mass_matrix`), the Euler-rate
  acceleration ``T^-1 (a - Tdot Xdot_e)`` -- and prepares the closed-chain
  state of the next stage, or, after the fourth, combines the step and
  starts the next one (:func:`start` at the new state).

The arithmetic is that of the readable path (``PinocchioDynamics.evaluate``
and :func:`~.plant.rates_accel`, the classical RK4 of
:func:`~.plant.advance`), in the same order. Argument ``p``: a (1,)
``PINOCCHIO_PLANT`` record (:func:`~.layout.pinocchio_plant_dtype`); codes:
those of :func:`~.plant.advance`. Argument ``ch``: the plant's own (1,)
``CHAIN`` record (:func:`~.layout.chain_dtype`, the type of the kinematics':
the closed-chain state of the current stage, and the projection's scratch).
"""

from __future__ import annotations

import math

from ._jit import kernel
from .chain_state import closed_chain_state_finite
from .plant import (
    ADV_CONTROL,
    ADV_LEG_FORCES,
    ADV_OK,
    ADV_SAMPLE,
    ADV_STAGE,
    commanded_leg_forces,
    record_row,
    rk4_combine,
    rk4_stage_state,
    screen_and_det,
    step_verdict,
    wrench_at,
)
from .projection import mass_matrix, tree_bias, tree_forward_accel
from .rotation import rates_dot_from_accel, trig, twist_from_rates
from .virtual_work import NONFINITE, SINGULAR_M, subtract_friction

__all__ = ["leg_forces_and_records", "stage", "start"]


@kernel
def start(pose, rates, p, ch):
    """The state ``(pose, rates)`` [m, rad, rad/s] as the start of an RK4
    step: ``state`` (and ``x``), stage 1's rates, the twist ``T rates``, the
    closed-chain state (in ``ch``), the workspace screen verdict ``inside``
    and ``det(J_p)``. False when the state or its closed-chain state is not
    finite (or a leg has zero length)."""
    w, c = p[0], ch[0]
    for i in range(6):
        w.state[0, i] = pose[i]
        w.state[1, i] = rates[i]
        w.x[i] = pose[i]
        w.x[6 + i] = rates[i]
        w.stage_rates[0, i] = rates[i]
    trig(pose, w.cs)
    twist_from_rates(w.cs, rates, w.stage_twist)
    # (array slices, not the records' nested arrays: one compiled chain kernel for every call)
    if not closed_chain_state_finite(w.state[0], w.stage_twist[:], w.cs[:], ch):
        w.inside = False
        return False
    for i in range(6):
        if not c.lengths[i] > 0.0:
            w.inside = False
            return False
    w.inside, w.det = screen_and_det(pose[2], c.lengths, c.J_p, w, w)
    return True


@kernel
def leg_forces_and_records(k, u, period, p, ch, rec):
    """At the sample in ``p`` and ``ch`` (after :func:`start`): the leg forces
    ``tau = (J_p T)^-T u`` held over the period of ``period`` [s] (through the
    actuators when the record has them, :func:`~.plant.actuate`, within the
    actuator limits, :func:`~.plant.limit_leg_forces`, as in
    :func:`~.plant.advance`), and row ``k`` of the records ``rec`` (8, n, 6)
    (pose, rates, twist, -, -, u, tau, leg lengths). A code."""
    w, c = p[0], ch[0]
    for i in range(6):
        if not math.isfinite(u[i]):
            return ADV_CONTROL
    if not commanded_leg_forces(k == 0, period, w, c.J_p, c.twist, u, w, w.tau):
        return ADV_LEG_FORCES
    record_row(rec, k, w.state[0], w.state[1], c.twist, u, w.tau, c.lengths)
    return ADV_OK


@kernel
def _acceleration(s, t, Mf_upper, nle, p, ch):
    """``k[s] = T^-1 (a - Tdot Xdot_e)``, ``a = M^-1 (J_p^T tau + F(t) - S^T
    b0)``, ``S^T b0 = S^T nle + (M_f S)^T S_dot Xdot`` (:func:`~.projection.tree_bias`),
    at the closed-chain state in ``ch``; a dynamics status."""
    w, c = p[0], ch[0]
    mass_matrix(Mf_upper, ch)  # (M, and M_f S in c.W)
    rhs = w.rhs
    tree_bias(nle, ch, rhs)
    for a in range(6):
        rhs[a] = wrench_at(w, t, a) - rhs[a]
    subtract_friction(w, c.J_p, w.stage_twist, rhs)  # less the legs' friction J_p^T F_f(l_dot)
    if not tree_forward_accel(c.J_p, w.tau, c.M, c.L, rhs):
        return SINGULAR_M
    rates_dot_from_accel(w.cs, w.stage_rates[s], rhs)
    for a in range(6):
        if not math.isfinite(rhs[a]):
            return NONFINITE
        w.k[s, a] = rhs[a]
    return 0


@kernel
def stage(s, t, h, Mf_upper, nle, p, ch):
    """Finish RK4 stage ``s`` (0-3) of the step from ``state`` at ``t`` [s]
    over ``h`` [s], with ``M_f`` (upper triangle) and ``nle`` from Pinocchio at
    the stage's closed-chain state in ``ch``; then prepare stage ``s + 1``, or,
    after the last, write the new pose and rates into ``out`` and
    :func:`start` the next step there. A code (``ADV_SAMPLE + status`` when the
    new state's closed-chain state fails: the next sample's failure)."""
    w = p[0]
    hh = 0.5 * h
    ts = t if s == 0 else (t + hh if s < 3 else t + h)
    status = _acceleration(s, ts, Mf_upper, nle, p, ch)
    if status:
        return ADV_STAGE + status
    pose, rates = w.state[0], w.state[1]
    if s < 3:
        rk4_stage_state(pose, rates, w.k[s], w.stage_rates[s], h if s == 2 else hh, w.stage_pose, w.stage_rates[s + 1])
        trig(w.stage_pose, w.cs)
        twist_from_rates(w.cs, w.stage_rates[s + 1], w.stage_twist)
        if not closed_chain_state_finite(w.stage_pose[:], w.stage_twist[:], w.cs[:], ch):
            return ADV_STAGE + NONFINITE
        return ADV_OK
    v, out = w.stage_rates, w.out
    rk4_combine(pose, rates, v[1], v[2], v[3], w.k, h, out)
    verdict = step_verdict(out)
    if verdict != ADV_OK:
        return verdict
    if not start(out[0], out[1], p, ch):
        return ADV_SAMPLE + NONFINITE
    return ADV_OK
