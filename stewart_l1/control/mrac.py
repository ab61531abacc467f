"""Direct MRAC baseline (paper Sec. 3.1, Eqs. 17-19).

Control law (Eq. 19), with the reference input ``u_m = r`` (6) [m, rad]:

    u = K_hat r + F_hat x + delta_hat,         K_hat (6x6), F_hat (6x12), delta_hat (6).

Reference model (Eq. 18, the same as the L1 design): ``x_m' = A_m x_m + b k_g r``,
``b = [0; M0^-1]``, ``x_m(0) = x(0)``.

**Matching.** The plant ``M Xddot + C Xdot + G = u`` is
``x' = A_p x + b Lambda u + b d`` with ``Lambda = M0 M^-1`` (the input gain
``omega`` of the L1 design) and ``d`` the gravity/disturbance force. For the
design plant (``M = M0``, ``C = C0``, ``G = G0``: ``Lambda = I``,
``A_p = A_m + b theta0``, ``d = -G0``) the ideal gains are

    K* = k_g = M0 Wn^2,    F* = -theta0 = -[M0 Wn^2, M0 2 Z Wn - C0],    delta* = G0,

so the closed loop equals the reference model (``x = x_m``) from ``t = 0``. These
are the initial gains (the signs mirror the L1 initial estimates:
``F_hat(0) = -theta_hat(0)``, ``delta_hat(0) = -sigma_hat(0)``).

**Adaptive laws** (Lyapunov, ``V = e^T P e + tr(K~^T Lambda K~)/Gamma + ...``,
``e = x - x_m``, ``s = -b^T P e``):

    K_hat' = Gamma_K Proj(K_hat, s r^T),   F_hat' = Gamma_F Proj(F_hat, s x^T),
    delta_hat' = Gamma_delta Proj(delta_hat, s),

the same ``P`` and (by default) the same ``Gamma`` and the same Table 2 box sizes
as the L1 controller, so the comparison is fair: the boxes are ``F_hat``
centred on ``-theta_hat(0)`` and ``K_hat`` centred on ``k_g`` with half-width
3800, ``|delta_hat_j| <= 400``.

**Discretization** at the period ``dt``: at sample ``n`` compute ``e_n`` and
``u_n`` from ``x_n``, ``r_n`` (``u_n`` is held by the plant over
``[t_n, t_n + dt)``), step the reference model, and step the gains by forward
Euler with projection and clipping (:mod:`.projection`).

The reference model is stepped as the sampled-data closed loop it stands for:
the design plant ``x' = A_p x + b (u - G0)``, ``A_p = A_m + b theta0``, under the
matched law held over the period,

    x_m+ = (Phi_p - Gamma_p theta0) x_m + Gamma_p k_g r_n,

with ``(Phi_p, Gamma_p)`` the exact ZOH pair of ``(A_p, b)``. Its poles differ from
those of ``e^{A_m dt}`` by O(dt^2) per step (the held ``F x`` feedback), but with
it an exactly-known linear ZOH plant gives ``e = 0`` to round-off, so the gains
do not drift on a pure discretization artefact (as they would against
``e^{A_m dt}``: about 4e-5 m of spurious error for the paper's step).

**Hot path.** By default (``compiled=True``) :meth:`MRACController.step` is one
compiled kernel (:func:`stewart_l1.kernels.controllers.mrac_step_kernel`) with the
arithmetic of the readable NumPy path, which stays the reference
(``compiled=False``); they agree to round-off. The gain, reference-model and
error attributes are then views of the kernel's state buffer. What every
controller shares is in :class:`~.base.Controller`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import ControllerError
from ..kernels.controllers import (
    MR_CONST,
    MR_DELTA,
    MR_E,
    MR_F,
    MR_K,
    MR_STATE,
    MR_XM,
    mrac_step_kernel,
    mrac_step_packed,
)
from . import paper_values as pv
from ._validate import adaptation_gains, as_array, fast_vector, positive, sigma_box_half_width
from .base import CompiledTick, Controller, fast_path_compiled
from .l1 import DEFAULT_GAMMA
from .predictor import matched_estimates
from .projection import DEFAULT_EPS, Box, check_inside, projected_euler_step
from .reference_model import ReferenceModel, zoh_discretize

_empty = np.empty  # (the hot path's fresh output array, without the module lookup)

__all__ = ["DEFAULT_GAMMA", "MRACBounds", "MRACController", "MRACGains", "matched_gains"]

_GAMMA_KEYS = ("k", "f", "delta")


@dataclass(frozen=True)
class MRACGains:
    """A snapshot of the MRAC adaptive gains (fresh arrays).

    Attributes:
        k: feed-forward gain ``K_hat`` (6, 6) [N/m, N m/rad].
        f: state-feedback gain ``F_hat`` (6, 12) [N/m, N s/m, N m/rad, N m s/rad].
        delta: offset ``delta_hat`` (6) [N, N m].
    """

    k: NDArray[np.float64]
    f: NDArray[np.float64]
    delta: NDArray[np.float64]


@dataclass(frozen=True)
class MRACBounds:
    """Projection boxes of ``K_hat`` (6, 6), ``F_hat`` (6, 12) and ``delta_hat`` (6)."""

    k: Box
    f: Box
    delta: Box

    def __post_init__(self) -> None:
        for name, shape in (("k", (6, 6)), ("f", (6, 12)), ("delta", (6,))):
            box = getattr(self, name)
            if not isinstance(box, Box) or box.shape != shape:
                raise ControllerError(f"bounds.{name} must be a Box of shape {shape}")

    @classmethod
    def around(
        cls,
        initial: MRACGains,
        *,
        gain_max: float = pv.PAPER_THETA_MAX,
        delta_max: float = pv.PAPER_SIGMA_MAX,
        eps: float = DEFAULT_EPS,
    ) -> MRACBounds:
        """Boxes ``|K - K0| <= gain_max``, ``|F - F0| <= gain_max``, ``|delta| <= delta_max``.

        Args:
            initial: the initial gains (box centres for ``K`` and ``F``).
            gain_max: half-width of the ``K`` and ``F`` boxes (Table 2's theta bound).
            delta_max: half-width of the ``delta`` box [N, N m] (Table 2's sigma bound).
            eps: projection layer thickness [-].
        """
        return cls(
            k=Box(initial.k, positive(gain_max, "gain_max"), eps),
            f=Box(initial.f, positive(gain_max, "gain_max"), eps),
            delta=Box(np.zeros(6), positive(delta_max, "delta_max"), eps),
        )


def matched_gains(reference: ReferenceModel, c0: ArrayLike, g0: ArrayLike) -> MRACGains:
    """Ideal MRAC gains for the design plant ``M0 Xddot + C0 Xdot + G0 = u``:
    ``K = k_g``, ``F = -[M0 Wn^2, M0 2 Z Wn - C0]``, ``delta = G0``."""
    est = matched_estimates(reference, c0, g0)
    return MRACGains(k=reference.k_g.copy(), f=-est.theta, delta=-est.sigma)


class _BufferAttr:
    """A gain or reference-model attribute of :class:`MRACController` (an array
    that the compiled step keeps in its buffer): assigning it closes the step's
    fast path, so that the next step, checked, binds the new array (a value
    replaced from outside is picked up; nothing is tested per fast step)."""

    def __set_name__(self, owner: type, name: str) -> None:
        self._slot = "_value" + name

    def __get__(self, obj: object, objtype: type | None = None) -> NDArray[np.float64]:
        return obj.__dict__[self._slot]

    def __set__(self, obj: object, value: NDArray[np.float64]) -> None:
        obj.__dict__[self._slot] = value
        obj.__dict__["_fast"] = False


class MRACController(Controller):
    """Sampled-data direct MRAC ``u = K_hat r + F_hat x + delta_hat`` (Eq. 19).

    Args:
        m0: design mass matrix ``M0`` (6x6).
        c0: design Coriolis matrix ``C0`` (6x6).
        g0: design gravity vector ``G0`` (6) [N, N m].
        dt: controller period in [s], > 0.
        wn: reference-model natural frequency [rad/s], scalar or per axis (6).
        zeta: reference-model damping ratio [-], scalar or per axis (6).
        q: Lyapunov weight ``Q`` (12x12); identity if ``None``.
        gamma: adaptation gain [-], >= 0: scalar, (6,) per channel, or a mapping
            with keys ``"k"``, ``"f"``, ``"delta"``. Default: the L1 default.
        bounds: projection boxes; ``None`` gives :meth:`MRACBounds.around` the
            initial gains.
        compiled: run :meth:`step` as one compiled kernel (default) rather than
            the readable NumPy path (the reference; same results to round-off).

    Raises:
        ShapeError: a design array has the wrong shape or non-finite entries.
        ControllerError: invalid gain, period or bound.
    """

    _K = _BufferAttr()
    _F = _BufferAttr()
    _delta = _BufferAttr()
    _x_m = _BufferAttr()

    estimate_names = ("delta_hat", "k_hat", "f_hat", "x_m")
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
        gamma: float | ArrayLike | Mapping[str, float | ArrayLike] = DEFAULT_GAMMA,
        bounds: MRACBounds | None = None,
        compiled: bool = True,
    ):
        super().__init__(m0, c0, g0, dt=dt, wn=wn, zeta=zeta, q=q, compiled=compiled)
        self.initial_gains = matched_gains(self.reference, self.c0, self.g0)
        self.gamma = adaptation_gains(gamma, _GAMMA_KEYS)
        if bounds is None:  # same sigma rule as the L1 controller: Table 2's 400 unless G0 needs more
            delta_max = sigma_box_half_width(self.initial_gains.delta)
            bounds = MRACBounds.around(self.initial_gains, delta_max=delta_max)
        self.bounds = bounds
        if not isinstance(self.bounds, MRACBounds):
            raise ControllerError("bounds must be an MRACBounds")
        for name in _GAMMA_KEYS:
            check_inside(getattr(self.bounds, name), getattr(self.initial_gains, name), name)
        theta0 = -self.initial_gains.f
        plant = zoh_discretize(self.reference.A_m + self.reference.b @ theta0, self.reference.b, self.dt)
        self._ref_Phi = plant.Phi - plant.Gamma @ theta0
        self._ref_Gamma = plant.Gamma
        self._bTP = self.reference.b.T @ self.reference.P
        self._t_tol = 1e-6 * self.dt  # (the fast path's period test: stricter than check_sample_time's)
        self.reset()

    def reset_state(self) -> None:
        """Back to the initial gains; the next :meth:`step` sets ``x_m = x``."""
        g = self.initial_gains
        self._K = g.k.copy()
        self._F = g.f.copy()
        self._delta = g.delta.copy()
        self._x_m = np.full(12, np.nan)
        self._e = np.zeros(12)
        self._fast = False  # (the fast path of step() is closed until a checked step opens it)
        if self._compiled:
            # one buffer, [state | constants] (gains and bounds as they are now): the
            # step hands the kernel one array for both (numba's call costs per array)
            self._buffer = np.concatenate([np.zeros(MR_STATE), self._kernel_constants()])
            self._state, self._const = self._buffer[:MR_STATE], self._buffer[MR_STATE:]
            self._bind_state()

    def _kernel_constants(self) -> NDArray[np.float64]:
        """The constant buffer of the compiled step (layout:
        :mod:`stewart_l1.kernels.controllers`), from the gains and bounds as they are now."""
        g, b = self.gamma, self.bounds
        c = np.concatenate(
            [
                self._ref_Phi.ravel(),
                self._ref_Gamma.ravel(),
                np.asarray(self.reference.k_g, dtype=float).ravel(),
                self._bTP.ravel(),
                g["k"],
                g["f"],
                g["delta"],
                b.k.kernel_block(),
                b.f.kernel_block(),
                b.delta.kernel_block(),
                [self.dt],
            ]
        ).astype(float)
        if c.size != MR_CONST:
            raise ControllerError("internal: the MRAC constant buffer does not match the kernel layout")
        return c

    def _bind_state(self) -> None:
        """Copy the gains, ``x_m`` and ``e`` into the kernel's state buffer and make
        the attributes views of it."""
        st = self._state
        views = []
        for name, at, shape in (
            ("_K", MR_K, (6, 6)),
            ("_F", MR_F, (6, 12)),
            ("_delta", MR_DELTA, (6,)),
            ("_x_m", MR_XM, (12,)),
            ("_e", MR_E, (12,)),
        ):
            view = st[at : at + math.prod(shape)].reshape(shape)
            view[...] = getattr(self, name)
            setattr(self, name, view)
            views.append(view)
        self._views = views

    @property
    def reference_step(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(Phi, Gamma)`` of the reference-model step ``x_m+ = Phi x_m + Gamma k_g r``
        (12x12, 12x6; module docstring), copies."""
        return self._ref_Phi.copy(), self._ref_Gamma.copy()

    @property
    def x_m(self) -> NDArray[np.float64]:
        """Reference-model state for the next sample (12); NaN before the first step."""
        return self._x_m.copy()

    @property
    def error(self) -> NDArray[np.float64]:
        """Tracking error ``e = x - x_m`` at the last step (12)."""
        return self._e.copy()

    @property
    def k_hat(self) -> NDArray[np.float64]:
        """``K_hat`` (6, 6)."""
        return self._K.copy()

    @property
    def f_hat(self) -> NDArray[np.float64]:
        """``F_hat`` (6, 12)."""
        return self._F.copy()

    @property
    def delta_hat(self) -> NDArray[np.float64]:
        """``delta_hat`` (6) [N, N m]."""
        return self._delta.copy()

    def estimate_buffer(self) -> tuple[NDArray[np.float64], dict[str, tuple[int, tuple[int, ...]]]] | None:
        """The live ``k_hat``, ``f_hat``, ``delta_hat``, ``x_m`` as one flat buffer
        (a view, updated in place by every :meth:`step` until the next
        :meth:`reset`) and each one's ``(offset, shape)`` in it; ``None`` on the
        reference path (``compiled=False``)."""
        if not self._compiled:
            return None
        fields = {
            "k_hat": (MR_K, (6, 6)),
            "f_hat": (MR_F, (6, 12)),
            "delta_hat": (MR_DELTA, (6,)),
            "x_m": (MR_XM, (12,)),
        }
        return self._state[: MR_XM + 12], fields

    def compiled_tick(self) -> CompiledTick | None:
        """The compiled step for the closed loop's driver
        (:meth:`~stewart_l1.control.base.Controller.compiled_tick`):
        :func:`~stewart_l1.kernels.controllers.mrac_step_kernel` on the state and
        constant buffers; ``None`` on the reference path or before the first step."""
        if not self._ticks_as(MRACController):
            return None
        v = self._views
        if self._K is not v[0] or self._F is not v[1] or self._delta is not v[2] or self._x_m is not v[3]:
            self._bind_state()  # (as step() does: attributes replaced from outside)
        return CompiledTick("mrac", self._state, self._const)

    def gains(self) -> MRACGains:
        """Snapshot of the current gains (fresh arrays)."""
        return MRACGains(k=self.k_hat, f=self.f_hat, delta=self.delta_hat)

    def start(self, x: NDArray[np.float64], r: NDArray[np.float64]) -> None:
        """Start the reference model at ``x_m = x``."""
        self._x_m = x.copy()

    def control(self, t: float, x: NDArray[np.float64], r: NDArray[np.float64]) -> NDArray[np.float64]:
        """``u_n`` of Eq. 19, then the reference-model and gain steps (module docstring)."""
        e = x - self._x_m
        u = self._K @ r + self._F @ x + self._delta
        self._x_m = self._ref_Phi @ self._x_m + self._ref_Gamma @ (self.reference.k_g @ r)
        s = -(self._bTP @ e)
        g, b = self.gamma, self.bounds
        self._K = projected_euler_step(self._K, np.outer(s, r), g["k"][:, None], self.dt, b.k)
        self._F = projected_euler_step(self._F, np.outer(s, x), g["f"][:, None], self.dt, b.f)
        self._delta = projected_euler_step(self._delta, s, g["delta"], self.dt, b.delta)
        self._e = e
        return u

    def step(self, t: float, x: ArrayLike, r: ArrayLike) -> NDArray[np.float64]:
        """One controller period (:meth:`.Controller.step`: same arguments, result and errors).

        The compiled hot path, as :meth:`.L1AdaptiveController.step`'s: when ``t``
        is a float one period after the last step and the gains, ``x_m`` and ``e``
        are in the kernel's buffer (known from the last checked step; :meth:`start`,
        :meth:`control` and :meth:`reset` close the path), the kernel is called at
        once on ``x`` and ``r`` as given; it checks their sizes and values and
        changes nothing when they are wrong, and refuses (``TypeError``) another
        dtype or layout. Any other case, and any refusal, takes the checked path
        of :meth:`.Controller.step`, which converts the inputs or raises the error.
        Returns a fresh array."""
        if self._fast and t.__class__ is float:
            try:
                if abs(t - (self._t + self.dt)) <= self._t_tol:
                    u = _empty(6)
                    if mrac_step_packed(x, r, self._buffer, u):
                        self._t = t
                        return u
            except TypeError:
                pass
        return super().step(t, x, r)

    def _control_compiled(self, t: float, x: ArrayLike, r: ArrayLike, first: bool) -> NDArray[np.float64]:
        """:meth:`control` (and :meth:`start`) by the compiled kernel (same arithmetic, same order)."""
        x = fast_vector(x, 12, "x")  # finiteness: checked by the kernel, before any change
        r = fast_vector(r, 6, "r")
        v = self._views
        if self._K is not v[0] or self._F is not v[1] or self._delta is not v[2] or self._x_m is not v[3]:
            self._bind_state()  # attributes replaced from outside
        if first:
            x, r = as_array(x, (12,), "x"), as_array(r, (6,), "r")
            self._views[3][:] = x
        u = np.empty(6)
        try:  # (as L1AdaptiveController's: the tick the closed loop shares; the fast path's entry in step())
            done = mrac_step_kernel(x, r, self._state, self._const, u)
        except TypeError:  # a read-only array: a checked copy
            x, r = as_array(x, (12,), "x"), as_array(r, (6,), "r")
            done = mrac_step_kernel(x, r, self._state, self._const, u)
        if not done:
            as_array(x, (12,), "x")  # raises the ShapeError
            as_array(r, (6,), "r")
        if fast_path_compiled(mrac_step_packed, x, r, self._buffer, first):
            self._fast = True
        return u
