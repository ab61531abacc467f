"""The base of every controller: what the closed loop, the linear test plant
and the closed-loop linearization drive.

Stage of the data flow: design matrices ``M0, C0, G0`` -> **controller**
(:class:`Controller`: this base, the L1 adaptive controller, the MRAC
baseline, a controller of your own) -> the closed loop of :mod:`stewart_l1.sim`.

A controller is a sampled-data object: :meth:`Controller.step` is called
every period ``dt`` at ``t_k = k dt`` [s] with the measured state
``x = [X; Xdot_e]`` (12; pose [m, rad] and its Euler rates [m/s, rad/s]) and
the reference pose ``r`` (6); it returns ``u`` (6), the task-space generalized
force in Euler-rate coordinates [N, N m] of ``M Xddot + C Xdot + G = u``,
which the plant holds over ``[t_k, t_k + dt)``.

The base does what every controller shares: it validates the design
matrices, the period and the flag; builds the reference model
(:class:`~.reference_model.ReferenceModel`, ``A_m``, ``b``, ``k_g``, ``P`` from
``M0``, ``wn``, ``zeta``, ``Q``); checks that :meth:`~Controller.step` comes every
``dt`` and that ``x`` and ``r`` are finite vectors of the right size; and tells
the recorder which estimates to keep per tick (:attr:`~Controller.estimate_names`).
A subclass supplies its law, :meth:`~Controller.control` (the only abstract
method), and, when it keeps state, :meth:`~Controller.reset_state` and
:meth:`~Controller.start`. A controller with a compiled kernel sets
:attr:`~Controller.has_kernel` and implements
:meth:`~Controller._control_compiled`; ``compiled=False`` runs the readable
:meth:`~Controller.control` instead (the reference: the tests hold the two
equal to round-off). A controller whose step is one compiled kernel on flat
buffers can also offer that kernel to the closed loop
(:meth:`~Controller.compiled_tick`, a :class:`CompiledTick`): the loop then runs
its ticks and the plant's periods in one compiled driver
(:mod:`stewart_l1.kernels.closed_loop`), the same run to round-off; a
controller without one (``None``, the default: any controller of your own)
keeps the Python loop.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import ControllerError
from ._validate import as_array, check_sample_time, positive
from .reference_model import ReferenceModel

__all__ = ["TICK_KINDS", "CompiledTick", "Controller", "check_compiled", "fast_path_compiled"]

#: The compiled controller ticks the closed loop's driver knows (name -> its
#: index in :func:`stewart_l1.kernels.closed_loop.controller_tick`).
TICK_KINDS = {"l1": 0, "mrac": 1}


@dataclass(frozen=True)
class CompiledTick:
    """A controller's step as a compiled kernel, for the closed loop's driver
    (:meth:`Controller.compiled_tick`).

    The kernel ``kind`` (a key of :data:`TICK_KINDS`: ``"l1"``,
    :func:`~stewart_l1.kernels.controllers.l1_step_kernel`; ``"mrac"``,
    :func:`~stewart_l1.kernels.controllers.mrac_step_kernel`) is called as
    ``kernel(x, r, state, constants, u_out)`` once per tick, exactly as the
    controller's own :meth:`Controller.step` calls it after its first tick;
    the controller's estimates are the views of ``state`` that
    :meth:`Controller.estimate_buffer` gives.

    Attributes:
        kind: The kernel's name.
        state: The controller's live state buffer (flat float64; updated in place).
        constants: Its constant buffer (flat float64).
    """

    kind: str
    state: NDArray[np.float64]
    constants: NDArray[np.float64]


def check_compiled(compiled: object) -> bool:
    """The readable-or-compiled flag as a bool.

    Raises:
        ControllerError: not ``True`` or ``False``.
    """
    if not isinstance(compiled, bool | np.bool_):
        raise ControllerError(f"compiled must be True or False, got {compiled!r}")
    return bool(compiled)


def fast_path_compiled(
    entry: Any, x: NDArray[np.float64], r: NDArray[np.float64], buffer: NDArray[np.float64], first: bool
) -> bool:
    """Whether a controller's Python fast path may open after a checked step:
    once its packed ``entry`` (a kernel compiled for the types of its first
    call only) is compiled for writable float64 vectors, by a step on copies of
    ``x`` (12), ``r`` (6) and the ``[state | constants]`` ``buffer`` at the
    second checked step (``first``: the first one, after which it waits; a
    closed loop, which steps once from Python, never compiles it)."""
    if not entry.signatures:
        if first:
            return False
        entry(np.array(x, dtype=float), np.array(r, dtype=float), buffer.copy(), np.empty(6))
    return True


class Controller(ABC):
    """A sampled-data controller of the platform (module docstring).

    Args:
        m0: Design mass matrix ``M0`` (6, 6) [kg, kg m, kg m^2].
        c0: Design Coriolis matrix ``C0`` (6, 6) [N s/m, N m s/rad].
        g0: Design gravity vector ``G0`` (6) [N, N m] (left-hand side: ``u = G0``
            holds the design plant still).
        dt: Controller period [s], > 0.
        wn: Reference-model natural frequency [rad/s], scalar or per axis (6).
        zeta: Reference-model damping ratio [-], scalar or per axis (6).
        q: Lyapunov weight ``Q`` (12, 12) of the reference model; identity if ``None``.
        compiled: Run :meth:`step` through the compiled kernel when the
            controller has one (default), else through the readable :meth:`control`.

    Attributes:
        dt: The period [s].
        reference: The reference model built on ``M0``.
        c0, g0: The validated design ``C0`` and ``G0`` (copies).

    Raises:
        ShapeError: a design array of the wrong shape or with non-finite entries.
        ControllerError: a bad period, reference model or flag.
    """

    #: Names of the attributes (small arrays) the recorder keeps per tick.
    estimate_names: ClassVar[tuple[str, ...]] = ()
    #: Whether the subclass implements :meth:`_control_compiled`.
    has_kernel: ClassVar[bool] = False

    def __init__(
        self,
        m0: ArrayLike,
        c0: ArrayLike,
        g0: ArrayLike,
        *,
        dt: float,
        wn: ArrayLike,
        zeta: ArrayLike,
        q: ArrayLike | None = None,
        compiled: bool = True,
    ):
        self._compiled = check_compiled(compiled) and self.has_kernel
        self.dt = positive(dt, "dt")
        self.reference = ReferenceModel(m0, wn=wn, zeta=zeta, q=q)
        self.c0 = as_array(c0, (6, 6), "c0")
        self.g0 = as_array(g0, (6,), "g0")
        self._t: float | None = None

    @property
    def m0(self) -> NDArray[np.float64]:
        """The design mass matrix ``M0`` (6, 6)."""
        return self.reference.m0

    @property
    def compiled(self) -> bool:
        """Whether :meth:`step` runs the compiled kernel (else the readable :meth:`control`)."""
        return self._compiled

    @property
    def t(self) -> float | None:
        """Time of the last :meth:`step` [s] (``None`` before the first)."""
        return self._t

    # -- what a subclass supplies -------------------------------------------

    @abstractmethod
    def control(self, t: float, x: NDArray[np.float64], r: NDArray[np.float64]) -> NDArray[np.float64]:
        """The law: ``u`` (6) [N, N m] from the checked ``x`` (12) and ``r`` (6)
        (fresh arrays, the controller's own) at ``t`` [s]."""

    def reset_state(self) -> None:  # noqa: B027 - a hook, empty for a controller without state
        """Put the controller's own state (estimates, filters) back to its initial value."""

    def start(self, x: NDArray[np.float64], r: NDArray[np.float64]) -> None:  # noqa: B027 - a hook
        """Initialise what depends on the first sample (called before the first
        :meth:`control` after a reset, with the checked ``x`` and ``r``)."""

    def _control_compiled(self, t: float, x: ArrayLike, r: ArrayLike, first: bool) -> NDArray[np.float64]:
        """The law by the compiled kernel (``x``, ``r`` as given: the kernel
        checks them before any change; ``first`` on the first step after a reset)."""
        raise NotImplementedError(f"{type(self).__name__} has no compiled kernel")

    # -- what the loop calls -------------------------------------------------

    def reset(self) -> None:
        """Back to the initial state; the next :meth:`step` is a first sample."""
        self._t = None
        self.reset_state()

    def step(self, t: float, x: ArrayLike, r: ArrayLike) -> NDArray[np.float64]:
        """One controller period.

        Args:
            t: Sample time [s]; successive calls must be ``dt`` apart.
            x: Measured state ``[X; Xdot_e]`` (12) [m, rad, m/s, rad/s] (not kept).
            r: Reference pose (6) [m, rad] (not kept).

        Returns:
            ``u`` (6) [N, N m], to be held by the plant over ``[t, t + dt)``.

        Raises:
            ControllerError: ``t`` is not one period after the previous call.
            ShapeError: ``x`` or ``r`` of the wrong size or not finite.
        """
        t_prev, dt = self._t, self.dt
        if t_prev is None or type(t) is not float or not abs(t - (t_prev + dt)) <= 1e-6 * dt:
            t = check_sample_time(t, t_prev, dt)  # (the test above is stricter than its: it only skips the call)
        if self._compiled:
            u = self._control_compiled(t, x, r, t_prev is None)
        else:
            x, r = as_array(x, (12,), "x"), as_array(r, (6,), "r")
            if t_prev is None:
                self.start(x, r)
            u = self.control(t, x, r)
        self._t = t
        return u

    def compiled_tick(self) -> CompiledTick | None:
        """The step as a compiled kernel on the controller's buffers
        (:class:`CompiledTick`), valid after a first :meth:`step` since the last
        :meth:`reset` and until the next; whoever runs it tells the controller
        the time of its last tick (:meth:`ticked_to`). ``None`` (the default,
        and on the readable path): the loop calls :meth:`step`."""
        return None

    def _ticks_as(self, owner: type) -> bool:
        """Whether ``owner``'s compiled kernel is this controller's step now (for
        :meth:`compiled_tick`): compiled, stepped since the last reset, and
        neither :meth:`_control_compiled` nor :meth:`step` overridden below
        ``owner`` (a subclass with a law or a step of its own keeps its step)."""
        cls = type(self)
        own = cls._control_compiled is not owner._control_compiled or cls.step is not owner.step
        return self._compiled and self.t is not None and not own

    def ticked_to(self, t: float) -> None:
        """The ticks up to ``t`` [s] were run by :meth:`compiled_tick`'s kernel
        (the next :meth:`step` is then expected at ``t + dt``)."""
        self._t = float(t)

    def estimate_buffer(self) -> tuple[NDArray[np.float64], dict[str, tuple[int, tuple[int, ...]]]] | None:
        """The live estimates of :attr:`estimate_names` as one flat buffer (a
        view, updated in place by every :meth:`step` until the next
        :meth:`reset`) and each one's ``(offset, shape)`` in it, so that a
        recorder copies them in one operation; ``None`` (the default): the
        recorder copies each attribute."""
        return None
