"""L1 adaptive controller (paper Sec. 3.2 and 4.3, Eqs. 21-27, 35-37).

The controller is the composition of

* the state predictor and projected adaptive laws, :class:`.predictor.L1Estimator`
  (Eqs. 22, 24, 36; initial estimates Eq. 35, see :mod:`.predictor` for the
  exact values and signs), and
* the control law ``u(s) = -k D(s) (eta_hat(s) - k_g r(s))``, ``D(s) = 1/s``
  (Eqs. 25, 37), i.e. ``u' = -k (omega_hat u + theta_hat x + sigma_hat - k_g r)``,
  :class:`.filter.L1ControlLaw`, whose closed loop through the input gain is
  the low pass ``C(s) = omega k / (s + omega k)`` (Eq. 26).

**Discretization** at the fixed controller period ``dt``. At sample ``n`` the
controller receives ``x_n`` and ``r_n`` and returns ``u_n``, which the plant
must hold over ``[t_n, t_n + dt)`` (zero-order hold). :meth:`L1AdaptiveController.step`:

1. ``u_n`` is the filter state (strictly proper: it depends on data up to
   ``t_{n-1}``); on the first call it is initialised per ``u0``;
2. ``rest_n = theta_hat_n x_n + sigma_hat_n - k_g r_n`` with the current estimates;
3. estimator step with ``(x_n, u_n)``: prediction error, exact predictor step,
   forward-Euler projected adaptive laws (:mod:`.predictor`);
4. filter step, exact for ``omega_hat_n`` and ``rest_n`` held (:mod:`.filter`).

**Hot path.** By default (``compiled=True``) :meth:`L1AdaptiveController.step`
runs steps 1-4 as one compiled kernel (:func:`stewart_l1.kernels.controllers.l1_step_kernel`,
one call instead of many small-array NumPy operations), with the same arithmetic in
the same order as the readable parts above, which stay the reference
(``compiled=False`` runs them); the two agree to round-off (tests hold them equal
to 1e-10 relative over closed-loop runs). The estimator's and the filter's
arrays are then views of the kernel's state buffer. What every controller shares
(the period, the design matrices, the reference model, the checks of ``t``,
``x``, ``r``) is in :class:`~.base.Controller`.

**Adaptation gain.** ``Gamma`` is a scalar (the paper's single gain), a (6,)
per-channel vector, or one value per estimate. Forward Euler bounds it:
linearising, the error/estimate loop of channel ``j`` has the gain
``Gamma |phi_j|^2 (b^T P b)_jj`` with regressor ``phi_j = [u_j, x, 1]``; with
``u_z`` of several hundred N the ``omega`` regressor dominates. See
:data:`DEFAULT_GAMMA` and :mod:`.adaptation`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import ControllerError
from ..kernels.controllers import (
    L1_CONST,
    L1_E,
    L1_ETA,
    L1_OMEGA,
    L1_SIGMA,
    L1_STATE,
    L1_THETA,
    L1_U,
    L1_XHAT,
    l1_step_kernel,
    l1_step_packed,
)
from . import paper_values as pv
from ._validate import as_array, fast_vector, sigma_box_half_width
from .base import CompiledTick, Controller, fast_path_compiled
from .filter import L1ControlLaw
from .predictor import L1Bounds, L1Estimates, L1Estimator, matched_estimates

__all__ = ["DEFAULT_GAMMA", "L1AdaptiveController"]

_empty = np.empty  # (the hot path's fresh output array, without the module lookup)

#: Default adaptation gain [-], one value for omega, theta and sigma as in the
#: paper (which does not print its value). Forward Euler at dt = 1e-3 s bounds
#: it: for the paper's design (wn = 10, zeta = 0.7, Q = I, PAPER_M0) the
#: frozen-regressor adaptation loop at hold (u_z = G0_z = 329.6 N) is stable for
#: Gamma < 4.0e3 (:func:`.adaptation.adaptation_gain_limit`), set by the z channel
#: whose omega regressor is the gravity force; 1000 keeps a factor 4 margin.
#: Above the limit omega_hat drifts even with exact knowledge (seen at 1e4).
DEFAULT_GAMMA = 1000.0


class L1AdaptiveController(Controller):
    """Sampled-data L1 adaptive controller of the Stewart-Gough platform.

    Args:
        m0: design mass matrix ``M0`` (6x6), from the model at the initial state.
        c0: design Coriolis matrix ``C0`` (6x6).
        g0: design gravity vector ``G0`` (6) [N, N m] (left-hand side of the
            dynamics, so ``u = G0`` holds the platform still).
        dt: controller period in [s], > 0.
        wn: reference-model natural frequency [rad/s], scalar or per axis (6).
        zeta: reference-model damping ratio [-], scalar or per axis (6).
        q: Lyapunov weight ``Q`` (12x12); identity if ``None``.
        k: control-law gain ``k`` [1/s], scalar or per axis (6).
        gamma: adaptation gain ``Gamma`` [-], >= 0: a scalar for all three
            estimates (the paper's form), a (6,) vector (one gain per channel,
            i.e. per row of every estimate), or a mapping with keys ``"omega"``,
            ``"theta"``, ``"sigma"``, each a scalar or a (6,) vector.
        bounds: projection boxes; ``None`` gives :meth:`.L1Bounds.paper` with the
            theta box centred on ``theta_hat(0)`` (the literal ``|theta_ij| <= 3800``
            excludes ``theta_hat(0)``, see :class:`.L1Bounds`) and the sigma box
            of :func:`._validate.sigma_box_half_width` (Table 2's 400 for the
            paper's platform; 1.25 max|G0| for a platform heavier than that).
        u0: initial control: ``"hold"`` (default: the filter's equilibrium at the
            first state for ``r = X(0)``, i.e. gravity and damping compensation,
            so only the change of reference is filtered), ``"steady"`` (the
            equilibrium for the first ``r``), ``"zero"``, or an array (6) [N, N m].
        compiled: run :meth:`step` as one compiled kernel (default) rather than
            through the readable NumPy parts (the reference; same results to
            round-off).

    Raises:
        ShapeError: a design array has the wrong shape or non-finite entries.
        ControllerError: invalid gain, period, bound, or initial estimate outside
            its bound.
    """

    estimate_names = ("omega_hat", "sigma_hat", "theta_hat", "x_hat")
    has_kernel = True

    def __init__(
        self,
        m0: ArrayLike,
        c0: ArrayLike,
        g0: ArrayLike,
        *,
        dt: float = 1e-3,
        wn: ArrayLike = pv.PAPER_WN,
        zeta: ArrayLike = pv.PAPER_ZETA,
        q: ArrayLike | None = None,
        k: ArrayLike = pv.PAPER_K,
        gamma: float | ArrayLike | Mapping[str, float | ArrayLike] = DEFAULT_GAMMA,
        bounds: L1Bounds | None = None,
        u0: str | ArrayLike = "hold",
        compiled: bool = True,
    ):
        super().__init__(m0, c0, g0, dt=dt, wn=wn, zeta=zeta, q=q, compiled=compiled)
        initial = matched_estimates(self.reference, self.c0, self.g0)
        if bounds is None:
            sigma_max = sigma_box_half_width(initial.sigma)
            bounds = L1Bounds.paper(theta_center=initial.theta, sigma_max=sigma_max)
        self.estimator = L1Estimator(self.reference, self.dt, initial, bounds, gamma)
        if isinstance(u0, str):
            if u0 not in ("hold", "steady", "zero"):
                raise ControllerError(f"u0 must be 'hold', 'steady', 'zero' or an array, got {u0!r}")
            self._u0: str | NDArray[np.float64] = u0
        else:
            self._u0 = as_array(u0, (6,), "u0")
        self.law = L1ControlLaw(k, self.dt)
        self._k_g = np.array(self.reference.k_g)
        self._t_tol = 1e-6 * self.dt  # (the fast path's period test: stricter than check_sample_time's)
        self._const_parts: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None
        self.reset()

    # -- configuration (read-only views) --------------------------------------

    @property
    def initial_estimates(self) -> L1Estimates:
        """The initial estimates (Eq. 35, :func:`.matched_estimates`)."""
        return self.estimator.initial

    @property
    def bounds(self) -> L1Bounds:
        """The projection boxes."""
        return self.estimator.bounds

    @property
    def gamma(self) -> dict[str, NDArray[np.float64]]:
        """Adaptation gains per estimate, each per channel (6)."""
        return {key: value.copy() for key, value in self.estimator.gamma.items()}

    @property
    def k(self) -> NDArray[np.float64]:
        """Control-law gain per channel (6) [1/s]."""
        return self.law.k.copy()

    # -- state ---------------------------------------------------------------

    def reset_state(self) -> None:
        """Back to the initial estimates; the next :meth:`step` re-initialises the
        predictor (``xhat = x``) and the filter state (per ``u0``)."""
        self._fast = False  # (the fast path of step() is closed until a checked step opens it)
        self.estimator.reset()
        self.law.reset(None)
        self._eta = np.zeros(6)
        if self._compiled:
            # one buffer, [state | constants] (the gains as they are now): the step
            # hands the kernel one array for both (numba's call costs per array)
            self._buffer = np.concatenate([np.zeros(L1_STATE), self._kernel_constants()])
            self._state, self._const = self._buffer[:L1_STATE], self._buffer[L1_STATE:]
            st = self._state

            def view(at: int, shape: tuple[int, ...]) -> NDArray[np.float64]:
                return st[at : at + math.prod(shape)].reshape(shape)

            self._views = {
                "x_hat": view(L1_XHAT, (12,)),
                "omega": view(L1_OMEGA, (6,)),
                "theta": view(L1_THETA, (6, 12)),
                "sigma": view(L1_SIGMA, (6,)),
                "e": view(L1_E, (12,)),
            }
            self._u_view = view(L1_U, (6,))
            self._bind_state()

    def _kernel_constants(self) -> NDArray[np.float64]:
        """The constant buffer of the compiled step (layout:
        :mod:`stewart_l1.kernels.controllers`), from the gains as they are now
        (the design matrices, ``k_g`` and the boxes, immutable, are flattened once)."""
        est, g = self.estimator, self.estimator.gamma
        if self._const_parts is None:
            b = est.bounds
            self._const_parts = (
                np.concatenate([est.kernel_constants(), self._k_g.ravel()]),
                np.concatenate([b.omega.kernel_block(), b.theta.kernel_block(), b.sigma.kernel_block(), [est.dt]]),
            )
        design, boxes = self._const_parts
        c = np.concatenate([design, g["omega"], g["theta"], g["sigma"], self.law.k, boxes]).astype(float)
        if c.size != L1_CONST or self.law.dt != est.dt:
            raise ControllerError("internal: the L1 constant buffer does not match the kernel layout")
        return c

    def _bind_state(self) -> None:
        """Keep the estimates, predictor, error, filter state and ``eta`` in the
        kernel's state buffer (the parts' accessors then read it)."""
        self.estimator.attach(self._views, self._parts_detached)
        self.law.attach(self._u_view, self._parts_detached)
        eta = self._state[L1_ETA : L1_ETA + 6]
        eta[...] = self._eta
        self._eta = eta

    @property
    def x_hat(self) -> NDArray[np.float64]:
        """Predictor state ``xhat`` for the next sample (12); NaN before the first step."""
        return self.estimator.x_hat

    @property
    def omega_hat(self) -> NDArray[np.float64]:
        """Diagonal of ``omega_hat`` (6) [-]."""
        return self.estimator.omega_hat

    @property
    def theta_hat(self) -> NDArray[np.float64]:
        """``theta_hat`` (6, 12)."""
        return self.estimator.theta_hat

    @property
    def sigma_hat(self) -> NDArray[np.float64]:
        """``sigma_hat`` (6) [N, N m]."""
        return self.estimator.sigma_hat

    @property
    def u(self) -> NDArray[np.float64]:
        """Filter state: the control the next :meth:`step` will return (6) [N, N m]."""
        return self.law.u

    @property
    def error(self) -> NDArray[np.float64]:
        """Prediction error ``e = xhat - x`` at the last step (12)."""
        return self.estimator.error

    @property
    def eta_hat(self) -> NDArray[np.float64]:
        """``eta_hat = omega_hat u + theta_hat x + sigma_hat`` at the last step (6) [N, N m]."""
        return self._eta.copy()

    def estimate_buffer(self) -> tuple[NDArray[np.float64], dict[str, tuple[int, tuple[int, ...]]]] | None:
        """The live ``x_hat``, ``omega_hat``, ``theta_hat``, ``sigma_hat`` as one
        flat buffer (a view, updated in place by every :meth:`step` until the next
        :meth:`reset`) and each one's ``(offset, shape)`` in it, so a recorder can
        copy them in one operation; ``None`` on the reference path (``compiled=False``)."""
        if not self._compiled:
            return None
        fields = {
            "x_hat": (L1_XHAT, (12,)),
            "omega_hat": (L1_OMEGA, (6,)),
            "theta_hat": (L1_THETA, (6, 12)),
            "sigma_hat": (L1_SIGMA, (6,)),
        }
        return self._state[: L1_SIGMA + 6], fields

    def compiled_tick(self) -> CompiledTick | None:
        """The compiled step for the closed loop's driver
        (:meth:`~stewart_l1.control.base.Controller.compiled_tick`):
        :func:`~stewart_l1.kernels.controllers.l1_step_kernel` on the state and
        constant buffers; ``None`` on the reference path or before the first step."""
        if not self._ticks_as(L1AdaptiveController):
            return None
        if not (self.estimator.attached_to(self._views) and self.law.attached_to(self._u_view)):
            self._bind_state()  # (as step() does: the parts were stepped or reset on their own)
        return CompiledTick("l1", self._state, self._const)

    def estimates(self) -> L1Estimates:
        """Snapshot of the current estimates (fresh arrays)."""
        return self.estimator.estimates()

    # -- step ----------------------------------------------------------------

    def _initial_control(self, x: NDArray[np.float64], r: NDArray[np.float64]) -> NDArray[np.float64]:
        if not isinstance(self._u0, str):
            return self._u0.copy()
        if self._u0 == "zero":
            return np.zeros(6)
        r0 = x[:6] if self._u0 == "hold" else r
        omega, theta, sigma = self.estimator.current()
        return self.law.equilibrium(omega, theta @ x + sigma - self._k_g @ r0)  # (x, r0 checked)

    def start(self, x: NDArray[np.float64], r: NDArray[np.float64]) -> None:
        """Start the predictor at ``x`` and the filter per ``u0``."""
        self.estimator.start(x)
        self.law.reset(self._initial_control(x, r))

    def control(self, t: float, x: NDArray[np.float64], r: NDArray[np.float64]) -> NDArray[np.float64]:
        """Steps 2-4 of the module docstring on the readable parts; returns ``u_n``, the filter state."""
        est = self.estimator
        u = self.law.u
        # The estimator replaces (never mutates) its arrays, so these stay the n-th values.
        omega, theta, sigma = est.current()
        theta_x = theta @ x
        self._eta = omega * u + theta_x + sigma
        est.advance(x, u)
        self.law.step(omega, theta_x + sigma - self._k_g @ r)
        return u

    def _parts_detached(self) -> None:
        """The estimator or the filter left the kernel's buffer (stepped or reset
        on its own): the next :meth:`step` takes the checked path, which binds them again."""
        self._fast = False

    def step(self, t: float, x: ArrayLike, r: ArrayLike) -> NDArray[np.float64]:
        """One controller period (:meth:`.Controller.step`: same arguments, result and errors).

        The compiled hot path: when ``t`` is a float one period after the last
        step and the estimator and the filter are in the kernel's buffer (both
        known from the last checked step: nothing is tested per call but ``t``),
        the kernel is called at once on ``x`` and ``r`` as given; it checks their
        sizes and values and changes nothing when they are wrong, and refuses
        (``TypeError``) another dtype or layout. Any other case, and any
        refusal, takes the checked path of :meth:`.Controller.step`, which
        converts the inputs or raises the error."""
        if self._fast and t.__class__ is float:
            try:
                if abs(t - (self._t + self.dt)) <= self._t_tol:
                    u = _empty(6)
                    if l1_step_packed(x, r, self._buffer, u):
                        self._t = t
                        return u
            except TypeError:
                pass
        return super().step(t, x, r)

    def _control_compiled(self, t: float, x: ArrayLike, r: ArrayLike, first: bool) -> NDArray[np.float64]:
        """:meth:`control` (and :meth:`start`) by the compiled kernel (same arithmetic, same order)."""
        est, law = self.estimator, self.law
        if not (est.attached_to(self._views) and law.attached_to(self._u_view)):
            self._bind_state()  # the parts were stepped or reset on their own
        if first:  # start(): xhat = x, the filter per u0, written into the bound state
            x, r = fast_vector(x, 12, "x"), fast_vector(r, 6, "r")  # (a float64 vector as it is)
            if not (x.flags.writeable and r.flags.writeable and np.isfinite(x).all() and np.isfinite(r).all()):
                # (a checked copy, or the ShapeError; writable: the tick compiles once, for writable vectors)
                x, r = as_array(x, (12,), "x"), as_array(r, (6,), "r")
            u0 = self._initial_control(x, r)
            self._views["x_hat"][...] = x
            self._u_view[...] = u0
        u = np.empty(6)
        # (the kernel takes float64 contiguous vectors only and checks their sizes and
        # values; the closed loop's driver shares its compilation, the fast path of
        # step() calls l1_step_packed)
        try:
            done = l1_step_kernel(x, r, self._state, self._const, u)
        except TypeError:  # another type, layout or a read-only array: a checked copy
            x, r = as_array(x, (12,), "x"), as_array(r, (6,), "r")
            done = l1_step_kernel(x, r, self._state, self._const, u)
        if not done:
            as_array(x, (12,), "x")  # raises the ShapeError
            as_array(r, (6,), "r")
        if fast_path_compiled(l1_step_packed, x, r, self._buffer, first):
            self._fast = True
        return u
