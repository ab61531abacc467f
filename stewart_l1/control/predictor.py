"""State predictor and adaptive laws of the L1 controller (paper Eqs. 21-24,
35-36): the estimation half, separate from the control law.

Plant, in the paper's task-space coordinates (Eq. 12):
``M(X) Xddot + C Xdot + G = u`` with state ``x = [X; Xdot]`` (12): pose [m, rad]
and pose rates [m/s, rad/s]; ``u`` (6) is the task-space generalized force
[N, N m]. It is written against the reference model (Eq. 21)

    xdot = A_m x + b (omega u + theta x + sigma),    b = [0; M0^-1],

with unknown input gain ``omega`` (6, diagonal), state gain ``theta`` (6x12) and
disturbance ``sigma`` (6). Because ``b`` carries ``M0^-1`` all three live in
force units: ``omega`` [-], ``theta`` [N/m, N s/m, N m/rad, N m s/rad],
``sigma`` [N, N m].

**Exact matching (Eq. 35).** For the plant ``M0 Xddot + C0 Xdot + G0 = u`` the
lower block of ``b (omega u + theta x + sigma)`` must equal
``M0^-1 (u - C0 Xdot - G0) + Wn^2 X + 2 Z Wn Xdot``, hence

    omega = 1,   theta = [M0 Wn^2,  M0 (2 Z Wn) - C0],   sigma = -G0

(``Wn = diag(wn)``, ``Z = diag(zeta)``; for the paper's equal per-axis values
``M0 Wn^2 = M0 wn^2``). These are the paper's initial estimates with the paper's
signs: ``sigma_hat(0) = -G0`` is exactly what matching needs when ``G`` is the
gravity term on the left of ``M Xddot + C Xdot + G = u`` (``G0_z = +329.6 N``
with z up), so there is no sign discrepancy. See :func:`matched_estimates`.

**State predictor (Eq. 22).** ``xhat' = A_m xhat + b eta_hat`` with
``eta_hat = omega_hat u + theta_hat x + sigma_hat``, ``xhat(0) = x(0)``.

**Adaptive laws (Eqs. 24, 36).** With ``e = xhat - x`` and ``s = -b^T P e`` (6):

    omega_hat_j' = Gamma_omega Proj(omega_hat_j, s_j u_j)      (diagonal of s u^T)
    theta_hat'   = Gamma_theta Proj(theta_hat,  s x^T)          (6x12)
    sigma_hat'   = Gamma_sigma Proj(sigma_hat,  s)

with the entrywise box projection of :mod:`.projection` (Table 2 bounds).

**Discretization** (:meth:`L1Estimator.step`, one period ``dt`` with the
control ``u_n`` held, as the plant holds it):

1. ``e_n = xhat_n - x_n``;
2. predictor: the measured ``x`` enters Eq. 22 through ``theta_hat x``; it is
   written as ``theta_hat (xhat - e)``, so that

       xhat' = (A_m + b theta_hat_n) xhat + b (omega_hat_n u_n + sigma_hat_n - theta_hat_n e_n),

   and this linear ODE is stepped exactly with ``e_n`` held (matrix
   exponential of the augmented 18x18 matrix applied to ``[xhat; v]``,
   :func:`.reference_model.expm_action`). Holding the prediction error rather
   than ``x`` makes the step consistent with a ZOH plant: if the plant is
   ``x' = A_m x + b (omega u + theta x + sigma)`` with constant parameters equal
   to the estimates, ``xhat`` stays equal to ``x`` to round-off. (Holding ``x``,
   i.e. ``xhat+ = e^{A_m dt} xhat + int e^{A_m s} ds b eta_hat``, leaves an
   O(dt^2) error per step that the adaptive laws read as a parameter error:
   with the paper's step and Gamma = 1000, omega_hat drifted by 7 % in 3 s on a
   perfectly known plant.);
3. estimates: forward Euler with projection from ``e_n``, ``x_n``, ``u_n``,
   then clipped onto their boxes (:func:`.projection.projected_euler_step`),
   which keeps every estimate inside its bound after every step.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import ControllerError
from . import paper_values as pv
from ._validate import adaptation_gains, as_array, positive
from .projection import DEFAULT_EPS, Box, check_inside, projected_euler_step
from .reference_model import ReferenceModel, expm_action

__all__ = ["GAMMA_KEYS", "L1Bounds", "L1Estimates", "L1Estimator", "matched_estimates"]

#: Keys of a per-estimate adaptation-gain mapping.
GAMMA_KEYS = ("omega", "theta", "sigma")


@dataclass(frozen=True)
class L1Estimates:
    """A snapshot of the L1 parameter estimates (fresh arrays).

    Attributes:
        omega: input-gain estimate, the diagonal of ``omega_hat`` (6) [-].
        theta: state-gain estimate (6, 12) [N/m, N s/m, N m/rad, N m s/rad].
        sigma: disturbance estimate (6) [N, N m].
    """

    omega: NDArray[np.float64]
    theta: NDArray[np.float64]
    sigma: NDArray[np.float64]


def matched_estimates(reference: ReferenceModel, c0: ArrayLike, g0: ArrayLike) -> L1Estimates:
    """Parameters for which ``xdot = A_m x + b (omega u + theta x + sigma)`` equals
    the plant ``M0 Xddot + C0 Xdot + G0 = u`` exactly (Eq. 35).

    Args:
        reference: reference model built on ``M0``.
        c0: Coriolis/centrifugal matrix ``C0`` (6x6) [N s/m, N m s/rad].
        g0: gravity vector ``G0`` (6) [N, N m], on the left-hand side of the
            dynamics.

    Returns:
        ``omega = 1``, ``theta = [M0 Wn^2, M0 2 Z Wn - C0]``, ``sigma = -G0``.
    """
    c0 = as_array(c0, (6, 6), "c0")
    g0 = as_array(g0, (6,), "g0")
    m0 = reference.m0
    theta = np.hstack([m0 @ np.diag(reference.wn**2), m0 @ np.diag(2.0 * reference.zeta * reference.wn) - c0])
    return L1Estimates(omega=np.ones(6), theta=theta, sigma=-g0)


@dataclass(frozen=True)
class L1Bounds:
    """Projection boxes of the three L1 estimates.

    Attributes:
        omega: box of the ``omega_hat`` diagonal, shape (6,) [-].
        theta: box of ``theta_hat``, shape (6, 12).
        sigma: box of ``sigma_hat``, shape (6,) [N, N m].
    """

    omega: Box
    theta: Box
    sigma: Box

    def __post_init__(self) -> None:
        for name, shape in (("omega", (6,)), ("theta", (6, 12)), ("sigma", (6,))):
            box = getattr(self, name)
            if not isinstance(box, Box) or box.shape != shape:
                raise ControllerError(f"bounds.{name} must be a Box of shape {shape}")

    @classmethod
    def paper(
        cls,
        theta_center: ArrayLike = 0.0,
        *,
        omega_limits: tuple[float, float] = pv.PAPER_OMEGA_BOUNDS,
        theta_max: float = pv.PAPER_THETA_MAX,
        sigma_max: float = pv.PAPER_SIGMA_MAX,
        eps: float = DEFAULT_EPS,
    ) -> L1Bounds:
        """Table 2 bounds: ``omega_j in [0.8, 1.2]``, ``|theta_ij - c_ij| <= 3800``,
        ``|sigma_j| <= 400``.

        Args:
            theta_center: centre ``c`` of the theta box, scalar or (6, 12). The
                paper's literal ``|theta_ij| <= 3800`` is ``0``; note that it does
                not contain the paper's own ``theta_hat(0)`` (``M0 wn^2`` has
                entries 3919.78), which is why the controller default centres the
                box on ``theta_hat(0)``.
            omega_limits: ``(lower, upper)`` of every ``omega_j`` [-].
            theta_max: half-width of the theta box, units of theta.
            sigma_max: half-width of the sigma box [N, N m].
            eps: projection layer thickness [-].
        """
        lo, hi = (float(v) for v in omega_limits)
        if not lo < hi:
            raise ControllerError(f"empty omega bound {omega_limits}")
        center = np.broadcast_to(np.asarray(theta_center, dtype=float), (6, 12))
        return cls(
            omega=Box.from_limits(np.full(6, lo), np.full(6, hi), eps),
            theta=Box(center, positive(theta_max, "theta_max"), eps),
            sigma=Box(np.zeros(6), positive(sigma_max, "sigma_max"), eps),
        )


class L1Estimator:
    """State predictor (Eq. 22) and projected adaptive laws (Eq. 24/36).

    Args:
        reference: the reference model (``A_m``, ``b``, ``P``).
        dt: period in [s], > 0.
        initial: initial estimates (e.g. :func:`matched_estimates`).
        bounds: projection boxes; the initial estimates must lie inside.
        gamma: adaptation gain [-], >= 0: scalar, (6,) per channel, or a mapping
            with keys ``"omega"``, ``"theta"``, ``"sigma"`` (scalar or (6,) each).

    Raises:
        ControllerError: an initial estimate outside its bound, a negative gain.
    """

    def __init__(
        self,
        reference: ReferenceModel,
        dt: float,
        initial: L1Estimates,
        bounds: L1Bounds,
        gamma: float | ArrayLike | Mapping[str, float | ArrayLike],
    ):
        if not isinstance(bounds, L1Bounds):
            raise ControllerError("bounds must be an L1Bounds")
        self.reference = reference
        self.dt = positive(dt, "dt")
        self.initial = L1Estimates(
            omega=as_array(initial.omega, (6,), "initial.omega"),
            theta=as_array(initial.theta, (6, 12), "initial.theta"),
            sigma=as_array(initial.sigma, (6,), "initial.sigma"),
        )
        self.bounds = bounds
        for name in GAMMA_KEYS:
            check_inside(getattr(bounds, name), getattr(self.initial, name), name)
        self.gamma = adaptation_gains(gamma, GAMMA_KEYS)
        self._bTP = reference.b.T @ reference.P
        self._aug = np.zeros((18, 18))  # [[A_m + b theta_hat, b], [0, 0]] dt
        self._aug[:12, 12:] = reference.b * self.dt
        self._Am_dt = reference.A_m * self.dt
        self._b_dt = reference.b * self.dt
        self._on_detach: Callable[[], None] | None = None
        self.reset()

    def reset(self, x0: ArrayLike | None = None) -> None:
        """Back to the initial estimates; ``xhat = x0`` (12), or unset (NaN) until
        :meth:`start`."""
        self._omega = self.initial.omega.copy()
        self._theta = self.initial.theta.copy()
        self._sigma = self.initial.sigma.copy()
        self._x_hat = np.full(12, np.nan) if x0 is None else as_array(x0, (12,), "x0")
        self._e = np.zeros(12)
        self._detach()

    def start(self, x0: ArrayLike) -> None:
        """Set the predictor state to the first measurement ``x0`` (12) (copied)."""
        self._x_hat = as_array(x0, (12,), "x0")
        self._detach()

    # -- storage shared with a compiled step --------------------------------
    _STATE = ("x_hat", "omega", "theta", "sigma", "e")

    def attach(self, views: Mapping[str, NDArray[np.float64]], on_detach: Callable[[], None] | None = None) -> None:
        """Keep the state in ``views`` (keys ``x_hat``, ``omega``, ``theta``,
        ``sigma``, ``e``; arrays of the right shapes, e.g. views of one
        buffer that a compiled step updates in place): the current values are
        copied in, and the accessors read them from there. :meth:`reset`,
        :meth:`start` and :meth:`advance` detach (they replace the arrays) and
        then call ``on_detach`` once (the owner of the buffer learns that the
        state left it without testing :meth:`attached_to` at every step)."""
        for name in self._STATE:
            view = views[name]
            view[...] = getattr(self, f"_{name}")
            setattr(self, f"_{name}", view)
        self._on_detach = on_detach

    def _detach(self) -> None:
        hook, self._on_detach = self._on_detach, None
        if hook is not None:
            hook()

    def attached_to(self, views: Mapping[str, NDArray[np.float64]]) -> bool:
        """Whether the state lives in ``views`` (see :meth:`attach`)."""
        return (  # (spelled out: the controller asks at every step)
            self._x_hat is views["x_hat"]
            and self._omega is views["omega"]
            and self._theta is views["theta"]
            and self._sigma is views["sigma"]
            and self._e is views["e"]
        )

    def kernel_constants(self) -> NDArray[np.float64]:
        """``[A_m dt, b dt, b^T P]`` flattened: the predictor and adaptive-law
        constants of the compiled step (:func:`stewart_l1.kernels.controllers.l1_step_kernel`).

        Raises:
            ControllerError: ``A_m`` or ``b`` without the reference model's block
                structure (top rows ``[0, D]`` with ``D`` diagonal, ``[0]``),
                which the kernel relies on.
        """
        top = self._Am_dt[:6]
        if np.any(top[:, :6]) or np.any(top[:, 6:] - np.diag(np.diag(top[:, 6:]))) or np.any(self._b_dt[:6]):
            raise ControllerError("internal: A_m and b lack the reference model's block structure")
        return np.concatenate([self._Am_dt.ravel(), self._b_dt.ravel(), self._bTP.ravel()])

    def current(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(omega_hat, theta_hat, sigma_hat)`` as they are now, without copies
        (read-only: :meth:`advance` replaces them, never mutates them)."""
        return self._omega, self._theta, self._sigma

    @property
    def x_hat(self) -> NDArray[np.float64]:
        """Predictor state ``xhat`` at the next sample (12), a copy; NaN before :meth:`start`."""
        return self._x_hat.copy()

    @property
    def error(self) -> NDArray[np.float64]:
        """Prediction error ``e = xhat - x`` of the last step (12), a copy."""
        return self._e.copy()

    @property
    def omega_hat(self) -> NDArray[np.float64]:
        """Diagonal of ``omega_hat`` (6) [-], a copy."""
        return self._omega.copy()

    @property
    def theta_hat(self) -> NDArray[np.float64]:
        """``theta_hat`` (6, 12), a copy."""
        return self._theta.copy()

    @property
    def sigma_hat(self) -> NDArray[np.float64]:
        """``sigma_hat`` (6) [N, N m], a copy."""
        return self._sigma.copy()

    def eta_hat(self, u: ArrayLike, x: ArrayLike) -> NDArray[np.float64]:
        """``omega_hat u + theta_hat x + sigma_hat`` (6) [N, N m] for ``u`` (6), ``x`` (12)."""
        return self._omega * as_array(u, (6,), "u") + self._theta @ as_array(x, (12,), "x") + self._sigma

    def estimates(self) -> L1Estimates:
        """Snapshot of the current estimates (fresh arrays)."""
        return L1Estimates(omega=self.omega_hat, theta=self.theta_hat, sigma=self.sigma_hat)

    def step(self, x: ArrayLike, u: ArrayLike) -> NDArray[np.float64]:
        """One period: prediction error, predictor step and adaptive-law step.

        Args:
            x: measured state ``x_n`` (12) [m, rad, m/s, rad/s].
            u: control ``u_n`` (6) [N, N m] held over ``[t_n, t_n + dt)``.

        Returns:
            The prediction error ``e_n = xhat_n - x_n`` (12), a copy.

        Raises:
            ControllerError: called before :meth:`start`.
        """
        x = as_array(x, (12,), "x")
        u = as_array(u, (6,), "u")
        if not np.all(np.isfinite(self._x_hat)):
            raise ControllerError("L1Estimator.step() before start(x0)")
        return self.advance(x, u).copy()

    def advance(self, x: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
        """:meth:`step` without the argument checks (for the controller's hot
        path): ``x`` (12) and ``u`` (6) must be float arrays; returns ``e``."""
        e = self._x_hat - x
        # Predictor: exact step of xhat' = (A_m + b theta) xhat + b (omega u + sigma - theta e), e held.
        self._aug[:12, :12] = self._Am_dt + self._b_dt @ self._theta
        v = self._omega * u + self._sigma - self._theta @ e
        self._x_hat = expm_action(self._aug, np.concatenate([self._x_hat, v]))[:12]
        # Adaptive laws: forward Euler with projection, kept in the boxes.
        s = -(self._bTP @ e)
        g, b = self.gamma, self.bounds
        self._omega = projected_euler_step(self._omega, s * u, g["omega"], self.dt, b.omega)
        self._theta = projected_euler_step(self._theta, np.outer(s, x), g["theta"][:, None], self.dt, b.theta)
        self._sigma = projected_euler_step(self._sigma, s, g["sigma"], self.dt, b.sigma)
        self._e = e
        if self._on_detach is not None:
            self._detach()
        return e
