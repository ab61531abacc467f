"""The closed loop in one kernel: controller tick, records and plant period, chunk by chunk.

Stage of the data flow: controllers + plants -> **loop** (the compiled driver
of :func:`stewart_l1.sim.loop.simulate`, used when the controller's step is a
compiled kernel, :meth:`stewart_l1.control.base.Controller.compiled_tick`).

Per controller period ``k`` the Python loop of :func:`~stewart_l1.sim.loop.simulate`
calls the plant's sample, the controller's step, the recorder and the plant's
period. :func:`drive` does exactly that, in the same order, with the same
kernels (no copy of their arithmetic), for a run of periods:

1. the sample ``k`` (already in ``dyn``: the previous period left it there):
   stop and hand back to Python when Python must act on it -- the official
   workspace check (every ``every`` samples, and when the compiled screen
   failed) or a sign change of ``det(J_p)`` (Python raises the divergence);
2. the controller's tick on the sampled state ``x`` and the reference row
   ``ref[k]`` (:func:`controller_tick`: :func:`~.controllers.l1_step_kernel`
   or :func:`~.controllers.mrac_step_kernel` by ``kind``, then the row ``k``
   of the estimates, a slice of the controller's state buffer);
3. the plant's period (:func:`~.plant.advance`: leg forces, the records, the
   RK4 step(s), the next sample into ``dyn`` and ``x``).

It stops at the end of the run, after ``max_ticks`` periods (so that Python
updates the progress bar and sees a Ctrl-C between chunks), at the first
failure (the code of :func:`~.plant.advance`, which Python turns into the
same divergence as its own loop), and before a sample Python must check.

On the Pinocchio plant, whose RK4 stages call Pinocchio from Python, the
period's compiled part is one call, :func:`pinocchio_tick`: the controller's
tick on the sample and the leg forces and records of
:func:`~.pinocchio_plant.leg_forces_and_records`.

Kinds of controller tick: :data:`TICK_L1`, :data:`TICK_MRAC` (the names of
:data:`stewart_l1.control.base.TICK_KINDS`).
"""

from __future__ import annotations

from ._jit import kernel
from .controllers import l1_step_kernel, mrac_step_kernel
from .pinocchio_plant import leg_forces_and_records
from .plant import advance

__all__ = ["STOP_SAMPLE", "STOP_TICK", "TICK_L1", "TICK_MRAC", "controller_tick", "drive", "pinocchio_tick"]

#: Controller-tick kinds (the index of the kernel :func:`controller_tick` runs).
TICK_L1, TICK_MRAC = 0, 1
#: Why :func:`drive` stopped before the end of its chunk without a plant failure:
#: Python must check the sample (``STOP_SAMPLE``), or the controller kernel
#: refused its inputs (``STOP_TICK``: Python runs the tick and raises its error).
STOP_SAMPLE, STOP_TICK = 0, -1


@kernel
def controller_tick(kind, k, x, r, st, c, u, est, est_at):
    """The controller's tick ``k``: ``u`` (6) from the state ``x`` (12) and the
    reference ``r`` (6) by the kernel of ``kind`` on its state ``st`` and
    constants ``c``, then row ``k`` of the estimates ``est`` (rows, m) from
    ``st[est_at : est_at + m]``. False when the kernel refused its inputs
    (nothing changed, nothing recorded)."""
    if kind == TICK_L1:
        ok = l1_step_kernel(x, r, st, c, u)
    else:
        ok = mrac_step_kernel(x, r, st, c, u)
    if not ok:
        return False
    for i in range(est.shape[1]):
        est[k, i] = st[est_at + i]
    return True


@kernel
def drive(k0, n, max_ticks, dt, h, substeps, check, every, det_prev, kind, est_at, st, c, x, u, ref, est, consts,
          dyn, rec, scratch):  # fmt: skip
    """Periods ``k0, k0 + 1, ...`` of a run of ``n + 1`` samples (module
    docstring), sample ``k0`` already checked by Python.

    Args:
        k0, n: First period; last sample (``final`` at ``n``: no RK4 after it).
        max_ticks: Most periods in this call.
        dt, h, substeps: Controller period, RK4 step [s], RK4 steps per period.
        check, every: Workspace checks on; the official check's period (samples).
        det_prev: (1,) ``det(J_p)`` of the last checked sample (updated).
        kind, est_at, st, c: The controller tick (:func:`controller_tick`).
        x: (12) the sampled state (the next one on return).
        u: (6) the last tick's control.
        ref: (n + 1, 6) reference rows; est: (n + 1, m) estimate rows.
        consts, dyn, rec, scratch: :func:`~.plant.advance`'s.

    Returns:
        ``(k, code, substep)``: with ``code`` ``STOP_SAMPLE`` (0), periods
        ``k0 .. k - 1`` are done and sample ``k`` (``n + 1``: the end) waits
        for Python's check; with ``STOP_TICK``, sample ``k`` is checked and its
        tick is Python's; with a code of :func:`~.plant.advance`, period ``k``
        failed in RK4 step ``substep``.
    """
    d = dyn[0]
    last = min(n, k0 + max_ticks - 1)
    for k in range(k0, last + 1):
        if k > k0 and check:
            if not d.inside or k % every == 0:
                return k, STOP_SAMPLE, 0
            det = d.det
            if det * det_prev[0] < 0.0:
                return k, STOP_SAMPLE, 0
            det_prev[0] = det
        if not controller_tick(kind, k, x, ref[k], st, c, u, est, est_at):
            return k, STOP_TICK, 0
        code, s = advance(k, k * dt, u, h, substeps, k == n, consts, dyn, rec, x, scratch)
        if code:
            return k, code, s
    return last + 1, STOP_SAMPLE, 0


@kernel
def pinocchio_tick(k, kind, est_at, st, c, u, ref, est, period, p, ch, rec):
    """The compiled part of period ``k`` on the Pinocchio plant: the
    controller's tick (:func:`controller_tick`) on the sampled state ``x`` of
    the plant record ``p``, then :func:`~.pinocchio_plant.leg_forces_and_records`
    (``period`` [s], the chain record ``ch``, the records ``rec``). ``STOP_TICK``
    when the controller kernel refused its inputs, else that function's code."""
    if not controller_tick(kind, k, p[0].x[:], ref[k], st, c, u, est, est_at):
        return STOP_TICK
    return leg_forces_and_records(k, u, period, p, ch, rec)
