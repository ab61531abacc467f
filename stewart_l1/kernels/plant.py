"""Compiled closed-loop plant: the virtual-work dynamics fused into RK4.

Stage of the data flow: task-space dynamics -> **simulation** (the compiled
plant of :class:`stewart_l1.sim.plant_compiled.CompiledPlant`).

The closed loop integrates ``M(X) a + Cxd(X, V) + G(X) = J_p^T tau + F_ext``,
``a = d/dt V`` (world twist ``V``), in the paper's Euler-rate coordinates
``x = [X; Xdot_e]``, ``V = T(X) Xdot_e``::

    d/dt X = Xdot_e,      d/dt Xdot_e = T^-1 (a - Tdot Xdot_e),

by classical RK4 with the leg forces ``tau`` held over the step.

* :func:`leg_forces`: ``tau = (J_p T)^-T u`` from the controller's
  Euler-coordinate generalized force ``u``;
* :func:`actuate`: the applied leg forces of the period from the commanded
  ones (force gain and first-order lag per leg, :mod:`stewart_l1.sim.actuator`);
* :func:`limit_leg_forces`: the actuator limits on them (force saturation, no
  force that drives a leg beyond its top speed) and their statistics;
* :func:`rates_accel`: ``d/dt Xdot_e`` from the terms at a state (both plants);
* :func:`forward`: the world-twist forward dynamics at one state;
* :func:`sample`: the dynamics, the workspace screen and ``det(J_p)`` at a
  controller tick (a :data:`~.layout.SAMPLE` record);
* :func:`rk4`: one RK4 step; :func:`advance`: one controller period (leg
  forces, the records, the RK4 steps with their checks, the next sample), one
  call per period.

The pieces both plants' periods share are written once here and inlined into
this plant and the Pinocchio plant (:mod:`.pinocchio_plant`):
:func:`commanded_leg_forces` (leg forces through the actuators),
:func:`record_row`, the classical RK4 stage states and combination
(:func:`rk4_stage_state`, :func:`rk4_combine`) and the check of a step
(:func:`step_verdict`: finite, away from the gimbal lock by
:data:`~stewart_l1.conventions.SIMULATION_EULER_COS_MIN`).

Arguments: ``pc`` a :data:`~.layout.CONSTANTS` record, ``w`` a
:data:`~.layout.SCRATCH` record, ``d`` a :data:`~.layout.SAMPLE` record
(each passed as a length-1 array and indexed ``[0]``).
"""

from __future__ import annotations

import math

import numpy as np

from ..conventions import SIMULATION_EULER_COS_MIN
from ._jit import kernel
from .forward import forward_accel
from .limits import above_base, leg_limit_flags, surely_well_conditioned
from .linalg import cond1_6, cond1_det6_into, lu6_into, lu6_solve_into
from .rotation import euler_matrix, rates_dot_from_accel, trig, twist_from_rates
from .virtual_work import NONFINITE, OK, SINGULAR_M, subtract_friction, vw_dynamics, vw_forward

__all__ = [
    "ADVANCE_CODES",
    "LIMIT_STATS",
    "actuate",
    "advance",
    "commanded_leg_forces",
    "forward",
    "leg_forces",
    "leg_forces_into",
    "limit_leg_forces",
    "rates_accel",
    "record_row",
    "rk4",
    "rk4_combine",
    "rk4_stage_state",
    "sample",
    "screen_and_det",
    "step_verdict",
    "workspace_screen",
    "workspace_screen_at",
    "wrench_at",
]

# The stages and the sample call :func:`~.virtual_work.vw_dynamics` itself, not inlined: one
# compilation serves both (and the scratch and SAMPLE records' fields give it the same types).
# Inlined into each, it was compiled twice, 21 s of a first compiled-plant run's 38 s of CPU,
# for no speed: the loop is as fast or faster with the call (docs/performance.md).

# Status codes of advance() (a dynamics status is added to STAGE and SAMPLE).
ADV_OK, ADV_CONTROL, ADV_LEG_FORCES, ADV_NONFINITE, ADV_EULER, ADV_STAGE, ADV_SAMPLE = 0, 1, 2, 3, 4, 10, 20
#: Names of the codes of :func:`advance`.
ADVANCE_CODES = {
    "ok": ADV_OK,
    "control": ADV_CONTROL,
    "leg_forces": ADV_LEG_FORCES,
    "nonfinite": ADV_NONFINITE,
    "euler": ADV_EULER,
    "stage": ADV_STAGE,
    "sample": ADV_SAMPLE,
}


@kernel
def leg_forces_into(J_p, cs, u, tau, At, LU, perm):
    """``tau = (J_p T)^-T u`` into ``tau`` (6) [N] with the scratch ``At``,
    ``LU`` (6, 6) and ``perm`` (6, int); False (``tau`` NaN) when singular.

    ``(J_p T)^T`` has the columns ``[J_p[i, :3]; E^T J_p[i, 3:]]``."""
    e00, e01, e02, e10, e11, e12, e20, e21, e22 = euler_matrix(cs)
    for i in range(6):
        At[0, i] = J_p[i, 0]
        At[1, i] = J_p[i, 1]
        At[2, i] = J_p[i, 2]
        j3, j4, j5 = J_p[i, 3], J_p[i, 4], J_p[i, 5]
        At[3, i] = e00 * j3 + e10 * j4 + e20 * j5
        At[4, i] = e01 * j3 + e11 * j4 + e21 * j5
        At[5, i] = e02 * j3 + e12 * j4 + e22 * j5
    ok = lu6_into(At, LU, perm)
    if ok:
        lu6_solve_into(LU, perm, u, tau)
        for i in range(6):
            if not math.isfinite(tau[i]):
                ok = False
    if not ok:
        for i in range(6):
            tau[i] = math.nan
    return ok


@kernel
def leg_forces(J_p, cs, u, tau):
    """``tau = (J_p T)^-T u`` into ``tau`` (6) [N]; False (``tau`` NaN) when
    singular (:func:`leg_forces_into` with new scratch)."""
    return leg_forces_into(J_p, cs, u, tau, np.empty((6, 6)), np.empty((6, 6)), np.empty(6, dtype=np.int64))


@kernel
def actuate(first, dt, gain, time_constant, command, state, applied):
    """The leg forces ``applied`` (6) [N] held over a period ``dt`` [s] for the
    commanded ``command`` (6): per leg the period average of the response of
    ``gain / (T s + 1)``, with the lag's force ``state`` (6) at the period's
    start, advanced in place to its end (set to the target when ``first``: the
    lag starts settled). ``T = 0``: no lag. See :mod:`stewart_l1.sim.actuator`."""
    for i in range(6):
        target = gain[i] * command[i]
        if first:
            state[i] = target
        T = time_constant[i]
        if T > 0.0:
            x = -dt / T
            offset = state[i] - target
            applied[i] = target + offset * (math.expm1(x) / x)  # beta = (T / dt) (1 - exp(-dt / T))
            state[i] = target + offset * math.exp(x)
        else:
            applied[i] = target
            state[i] = target


#: Rows of an actuator-limit statistics array (5, 6), per leg over the run so far
#: (:func:`limit_leg_forces`; read by :func:`stewart_l1.sim.actuator.limit_report`).
LIMIT_STATS = ("force_limited_periods", "demand_max", "demand_min", "speed_peak", "speed_limited_periods")


@kernel
def limit_leg_forces(first, J_p, twist, force_min, force_max, speed_max, tau, stats):
    """The actuator limits on the leg forces ``tau`` (6) [N] of a period, in place
    (:mod:`stewart_l1.sim.actuator`): per leg ``i``, with the leg's extension rate
    ``s_i = (J_p twist)_i`` [m/s] at the period's start,

    1. saturation: ``tau_i = clip(tau_i, force_min_i, force_max_i)``;
    2. top speed: when ``|s_i| > speed_max`` and ``tau_i s_i > 0`` (the force
       would drive the leg faster still), ``tau_i = 0`` (braking stays).

    ``stats`` (5, 6), rows :data:`LIMIT_STATS` (reset when ``first``): the periods
    saturated, the largest and smallest demand (``tau`` before the limits), the
    peak ``|s_i|``, the periods at the top speed. Infinite limits change nothing."""
    if first:
        for i in range(6):
            stats[0, i] = 0.0
            stats[1, i] = -math.inf
            stats[2, i] = math.inf
            stats[3, i] = 0.0
            stats[4, i] = 0.0
    for i in range(6):
        demand = tau[i]
        speed = 0.0
        for j in range(6):
            speed += J_p[i, j] * twist[j]
        stats[1, i] = max(stats[1, i], demand)
        stats[2, i] = min(stats[2, i], demand)
        stats[3, i] = max(stats[3, i], abs(speed))
        force = min(max(demand, force_min[i]), force_max[i])
        if force != demand:
            stats[0, i] += 1.0
        if abs(speed) > speed_max and force * speed > 0.0:
            force = 0.0
            stats[4, i] += 1.0
        tau[i] = force


@kernel(inline="always")
def commanded_leg_forces(first, period, act, J_p, twist, u, w, tau):
    """The leg forces ``tau`` (6) [N] held over a controller period of ``period``
    [s] for the Euler-coordinate generalized force ``u``: ``(J_p T)^-T u``
    (:func:`leg_forces_into`, ``T`` from the cosines and sines ``w.cs``),
    through the actuators when ``act.actuator_on`` (:func:`actuate`; ``first``:
    the period of sample 0), then their limits at the sample's world ``twist``
    (:func:`limit_leg_forces`, statistics in ``w.limit_stats``). ``act``: a
    record with the actuator fields of :data:`~.layout.CONSTANTS`; ``w``: a
    record with the scratch ``cs``, ``tau_command``, ``actuator_state``,
    ``limit_stats``, ``L``, ``lu``, ``perm``. False (``tau`` NaN) when ``J_p T``
    is singular."""
    if act.actuator_on:  # (L: free until the RK4 stages)
        if not leg_forces_into(J_p, w.cs, u, w.tau_command, w.L, w.lu, w.perm):
            return False
        actuate(first, period, act.actuator_gain, act.actuator_time_constant, w.tau_command, w.actuator_state, tau)
    elif not leg_forces_into(J_p, w.cs, u, tau, w.L, w.lu, w.perm):
        return False
    limit_leg_forces(first, J_p, twist, act.leg_force_min, act.leg_force_max, act.leg_speed_max, tau, w.limit_stats)
    return True


@kernel(inline="always")
def record_row(rec, k, pose, rates, twist, u, tau, lengths):
    """Row ``k`` of the records ``rec`` (8, n, 6): pose, rates, twist, -, -,
    ``u``, ``tau``, leg lengths (the order of ``SimulationResult``'s arrays)."""
    for i in range(6):
        rec[0, k, i] = pose[i]
        rec[1, k, i] = rates[i]
        rec[2, k, i] = twist[i]
        rec[5, k, i] = u[i]
        rec[6, k, i] = tau[i]
        rec[7, k, i] = lengths[i]


@kernel
def _screen_limits(z, lengths, J_p, pc):
    """The criteria of :func:`workspace_screen` but the condition number (:mod:`.limits`)."""
    return above_base(z, pc) and leg_limit_flags(lengths, J_p, pc)[0] == 0


@kernel
def workspace_screen(z, lengths, J_p, pc):
    """Fast, conservative screen of the criteria of
    :meth:`~stewart_l1.model.kinematics.Kinematics.check_workspace`: True when
    every criterion surely holds (c.o.g. above the base, stroke, universal-joint
    tilt, cond(J_p); ``cond_2 <= 6 cond_1`` for a 6x6, so a pose near the
    condition limit fails the screen and goes to the official check)."""
    return _screen_limits(z, lengths, J_p, pc) and surely_well_conditioned(cond1_6(J_p), pc)


@kernel
def workspace_screen_at(pose, lengths, J_p, consts):
    """:func:`workspace_screen` at ``pose`` (6) with the CONSTANTS record
    passed as its (1,) array ``consts`` (from Python an array argument costs a
    fraction of a record's: the screen of the public dynamics calls)."""
    return workspace_screen(pose[2], lengths, J_p, consts[0])


@kernel
def screen_and_det(z, lengths, J_p, pc, w):
    """``(workspace_screen(...), det(J_p))`` from one LU factorization of
    ``J_p`` (in the scratch fields ``lu``, ``perm``, ``x6`` of the record ``w``)."""
    cond, det = cond1_det6_into(J_p, w.lu, w.perm, w.x6)
    return _screen_limits(z, lengths, J_p, pc) and surely_well_conditioned(cond, pc), det


@kernel
def rates_accel(cs, rates, tau, wrench, M, Cxd, G, J_p, L, a):
    """``a = d/dt Xdot_e = T^-1 (M^-1 (J_p^T tau + wrench - Cxd - G) - Tdot Xdot_e)``
    (6) from the world-twist terms at ``(pose, rates)`` (``cs``: the pose's
    cosines and sines; ``L``: (6, 6) scratch). A status code."""
    if not forward_accel(M, Cxd, G, J_p, tau, wrench, L, a):
        return SINGULAR_M
    rates_dot_from_accel(cs, rates, a)
    return OK


@kernel
def wrench_at(pc, t, i):
    """Entry ``i`` of the disturbance wrench at time ``t`` [s] (``pc``: a
    record with the disturbance fields of :data:`~.layout.CONSTANTS`)."""
    return pc.wrench[i] if pc.wrench_on <= t < pc.wrench_off else 0.0


@kernel
def _stage(t, pose, rates, tau, pc, w, a):
    """One RK4 stage: ``a = d/dt Xdot_e`` at ``(pose, rates)``; a status code."""
    cs = w.cs
    trig(pose, cs)
    twist_from_rates(cs, rates, w.twist)
    status = vw_dynamics(pose, w.twist, cs, pc, w.M, w.Cxd, w.G, w.J_p, w.lengths, w.R, w.rows)
    if status != OK:
        return status
    for i in range(6):
        w.stage_pose[i] = wrench_at(pc, t, i)  # (the wrench, borrowing a row)
    subtract_friction(pc, w.J_p, w.twist, w.stage_pose)  # less the legs' friction J_p^T F_f(l_dot)
    return rates_accel(cs, rates, tau, w.stage_pose, w.M, w.Cxd, w.G, w.J_p, w.L, a)


@kernel
def forward(pose, twist, tau, wrench, consts, scratch, out):
    """World-twist acceleration ``out = M^-1 (J_p^T tau + wrench - Cxd - G)``
    (6) at ``pose`` [m, rad] and world ``twist`` [m/s, rad/s] under leg forces
    ``tau`` [N] and the wrench ``[f; n]`` at the c.o.g. in world [N, N m]
    (:func:`~.virtual_work.vw_forward` on the scratch record). A status code:
    ``NONFINITE`` also for a NaN or inf in ``tau`` or ``wrench``."""
    for i in range(6):
        if not (math.isfinite(tau[i]) and math.isfinite(wrench[i])):
            return NONFINITE
    w = scratch[0]
    for i in range(6):  # (the twist in the record, as the stages pass it: vw_dynamics' compilation is theirs)
        w.twist[i] = twist[i]
    trig(pose, w.cs)
    pc = consts[0]
    return vw_forward(pose, w.twist, tau, wrench, w.cs, pc, w.M, w.Cxd, w.G, w.J_p, w.lengths, w.R, w.rows, w.L, out)


@kernel
def sample(pose, rates, consts, dyn, scratch):
    """The dynamics at a controller tick into ``dyn[0]`` (a SAMPLE record: ``M``,
    ``J_p``, ``Cxd``, ``G``, the leg lengths, the twist, the workspace screen
    verdict and ``det(J_p)``). Returns a status code."""
    pc, d, w = consts[0], dyn[0], scratch[0]
    cs = w.cs
    trig(pose, cs)
    twist_from_rates(cs, rates, d.twist)
    status = vw_dynamics(pose, d.twist, cs, pc, d.M, d.Cxd, d.G, d.J_p, d.lengths, w.R, w.rows)
    if status != OK:
        d.inside = False
        return status
    d.inside, d.det = screen_and_det(pose[2], d.lengths, d.J_p, pc, w)
    return OK


@kernel(inline="always")
def rk4_stage_state(pose, rates, k_prev, rates_prev, step, pose_out, rates_out):
    """The state of the next classical RK4 stage (6 each): ``rates_out = rates
    + step k_prev``, ``pose_out = pose + step rates_prev`` (``step``: ``h / 2``
    for stages 2 and 3, ``h`` for stage 4)."""
    for i in range(6):
        rates_out[i] = rates[i] + step * k_prev[i]
        pose_out[i] = pose[i] + step * rates_prev[i]


@kernel(inline="always")
def rk4_combine(pose, rates, v2, v3, v4, k, h, out):
    """The classical RK4 step into ``out`` (2, 6) (new pose, new rates) from the
    state, the rates ``v2``, ``v3``, ``v4`` of stages 2-4 (6 each) and the four
    stage accelerations ``k`` (4, 6)."""
    h6 = h / 6.0
    for i in range(6):
        out[0, i] = pose[i] + h6 * (rates[i] + 2.0 * (v2[i] + v3[i]) + v4[i])
        out[1, i] = rates[i] + h6 * (k[0, i] + 2.0 * (k[1, i] + k[2, i]) + k[3, i])


@kernel(inline="always")
def step_verdict(out):
    """The check of an RK4 result ``out`` (2, 6): ``ADV_NONFINITE`` (a NaN or
    inf entry), ``ADV_EULER`` (``|cos theta_y| < SIMULATION_EULER_COS_MIN``: the
    run has diverged into the gimbal lock) or ``ADV_OK``."""
    for i in range(6):
        if not (math.isfinite(out[0, i]) and math.isfinite(out[1, i])):
            return ADV_NONFINITE
    if abs(math.cos(out[0, 4])) < SIMULATION_EULER_COS_MIN:
        return ADV_EULER
    return ADV_OK


@kernel
def _rk4(t, pose, rates, tau, h, pc, d, use_sample, w, out):
    """One classical RK4 step of ``[X; Xdot_e]`` over ``h`` with ``tau`` held,
    into ``out`` (2, 6); the first stage from the sample ``d`` when
    ``use_sample``. A status code."""
    k, v, ps = w.k, w.v, w.stage_pose
    hh = 0.5 * h
    if use_sample:
        trig(pose, w.cs)
        for i in range(6):
            ps[i] = wrench_at(pc, t, i)
        subtract_friction(pc, d.J_p, d.twist, ps)
        status = rates_accel(w.cs, rates, tau, ps, d.M, d.Cxd, d.G, d.J_p, w.L, k[0])
    else:
        status = _stage(t, pose, rates, tau, pc, w, k[0])
    if status != OK:
        return status
    for s in range(1, 4):  # stages 2-4: the state from the previous stage, then its acceleration
        step = h if s == 3 else hh
        rk4_stage_state(pose, rates, k[s - 1], rates if s == 1 else v[s - 2], step, out[0], v[s - 1])
        status = _stage(t + step, out[0], v[s - 1], tau, pc, w, k[s])
        if status != OK:
            return status
    rk4_combine(pose, rates, v[0], v[1], v[2], k, h, out)
    return OK


@kernel
def rk4(t, pose, rates, tau, h, consts, dyn, use_sample, scratch, out):
    """One classical RK4 step of ``[X; Xdot_e]`` over ``h`` [s] with leg forces
    ``tau`` [N] held, into ``out`` (2, 6) (the new pose and rates); the first
    stage from the sample ``dyn`` when ``use_sample``. A status code."""
    return _rk4(t, pose, rates, tau, h, consts[0], dyn[0], use_sample, scratch[0], out)


@kernel
def advance(k, t, u, h, substeps, final, consts, dyn, rec, x_next, scratch):
    """One controller period, fused: with sample ``k`` in ``dyn`` and the
    scratch's ``state`` (2, 6) = ``[pose; rates]`` at ``t``,

    1. the leg forces ``tau = (J_p T)^-T u`` (``u`` must be finite), through
       the actuators when the constants have them (:func:`actuate`), within
       the actuator limits (:func:`limit_leg_forces`);
    2. row ``k`` of the records ``rec`` (8, n, 6) (pose, rates, twist, -, -, u,
       tau, leg lengths: the order of ``SimulationResult``'s arrays);
    3. unless ``final``: ``substeps`` RK4 steps of ``h`` with ``tau`` held (the
       first stage from the sample), each checked for a finite state away from
       the Euler-angle singularity; the new state into ``state`` and ``x_next``
       (12);
    4. the sample ``k + 1`` into ``dyn``.

    Returns ``(code, substep)``: ``code`` is ``ADV_OK`` or the first failure
    (``ADV_STAGE`` / ``ADV_SAMPLE`` plus the dynamics status); ``substep``
    tells which RK4 step failed (the state is then unchanged and ``out[0]``
    of the scratch holds the failing step's pose)."""
    pc, d, w = consts[0], dyn[0], scratch[0]
    for i in range(6):
        if not math.isfinite(u[i]):
            return ADV_CONTROL, 0
    pose, rates, tau = w.state[0], w.state[1], w.tau
    trig(pose, w.cs)
    if not commanded_leg_forces(k == 0, h * substeps, pc, d.J_p, d.twist, u, w, tau):
        return ADV_LEG_FORCES, 0
    record_row(rec, k, pose, rates, d.twist, u, tau, d.lengths)
    if final:
        return ADV_OK, 0
    out = w.out
    for i in range(6):
        x_next[i] = pose[i]
        x_next[6 + i] = rates[i]
    for s in range(substeps):
        status = _rk4(t + s * h, x_next[:6], x_next[6:], tau, h, pc, d, s == 0, w, out)
        if status != OK:
            return ADV_STAGE + status, s
        verdict = step_verdict(out)
        if verdict != ADV_OK:
            return verdict, s
        for i in range(6):
            x_next[i] = out[0, i]
            x_next[6 + i] = out[1, i]
    for i in range(6):
        pose[i] = x_next[i]
        rates[i] = x_next[6 + i]
    status = sample(pose, rates, consts, dyn, scratch)
    if status != OK:
        return ADV_SAMPLE + status, 0
    return ADV_OK, 0
