"""Low-pass filter of the L1 control law (paper Eqs. 25, 26, 37).

The L1 control law is (Eq. 25, with D(s) = 1/s and K = k I, Eq. 37)

    u(s) = -k D(s) (eta_hat(s) - k_g r(s)),   eta_hat = omega_hat u + theta_hat x + sigma_hat,

i.e. the integrator ODE, per channel ``j``,

    u_j' = -k (omega_hat_j u_j + rest_j),     rest = theta_hat x + sigma_hat - k_g r.

Because ``eta_hat`` contains ``omega u``, closing the loop through the plant's
input gain ``omega`` gives the effective filter (Eq. 26; the paper calls it
``D(s)`` again, it is ``C(s)`` of Eq. 27)

    C(s) = omega k D(s) / (1 + omega k D(s)) = omega k / (s + omega k),

a first-order low pass of bandwidth ``omega k`` [rad/s] from the desired force
``-rest`` to the applied effective force ``omega u``. The paper designs for the
smallest input gain ``omega = 0.8`` (Table 2 bound), so ``k = 80`` gives a worst
case bandwidth of 64 rad/s.

Discretization: with ``omega_hat`` and ``rest`` held over one period ``dt`` the
ODE is linear with constant coefficients and is stepped exactly,

    u+ = e^{-a dt} u - k dt exprel(-a dt) rest,     a = k omega_hat,

(``exprel(z) = (e^z - 1)/z``, so ``dt exprel(-a dt) = (1 - e^{-a dt})/a``, which
stays exact as ``a -> 0``, the pure integrator).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import scipy.special
from numpy.typing import ArrayLike, NDArray

from ._validate import as_array, positive, positive_per_axis

__all__ = ["L1ControlLaw", "lowpass_state_space"]


def lowpass_state_space(
    omega: float, k: ArrayLike, n: int = 6
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """State space ``(A, B, C, D)`` of ``C(s) = omega k / (s + omega k)`` per channel.

    Args:
        omega: plant input gain the filter is designed for [-], > 0 (paper: 0.8).
        k: feedback gain ``k`` [1/s], > 0, scalar or one per channel (n,).
        n: number of channels.

    Returns:
        ``A = -omega K``, ``B = omega K``, ``C = I``, ``D = 0`` (each n x n).
    """
    omega = positive(omega, "omega")
    kv = positive_per_axis(k, n, "k")
    a = omega * kv
    return -np.diag(a), np.diag(a), np.eye(n), np.zeros((n, n))


class L1ControlLaw:
    """Integrator state of the L1 control law ``u' = -k (omega_hat u + rest)``.

    Args:
        k: feedback gain ``k`` [1/s], > 0, scalar or per channel (6,) (paper: 80).
        dt: controller period in [s], > 0.
        u0: initial control ``u(0)`` (6) [N, N m]; zeros if ``None``.

    Attributes:
        u: current control (6) [N, N m], the filter state (a copy on read).
    """

    def __init__(self, k: ArrayLike, dt: float, u0: ArrayLike | None = None):
        self.k = positive_per_axis(k, 6, "k")
        self.dt = positive(dt, "dt")
        self._u = np.zeros(6)
        self._on_detach: Callable[[], None] | None = None
        self.reset(u0)

    @property
    def u(self) -> NDArray[np.float64]:
        """Current control (filter state) in [N, N m], a copy."""
        return self._u.copy()

    def reset(self, u0: ArrayLike | None = None) -> None:
        """Set the filter state to ``u0`` (6) [N, N m], or zeros."""
        self._u = np.zeros(6) if u0 is None else as_array(u0, (6,), "u0")
        self._detach()

    def attach(self, view: NDArray[np.float64], on_detach: Callable[[], None] | None = None) -> None:
        """Keep the filter state in ``view`` (6) (e.g. a view of a buffer a
        compiled step updates in place); :meth:`reset` and :meth:`step` detach,
        then call ``on_detach`` once (see :meth:`.predictor.L1Estimator.attach`)."""
        view[...] = self._u
        self._u = view
        self._on_detach = on_detach

    def _detach(self) -> None:
        hook, self._on_detach = self._on_detach, None
        if hook is not None:
            hook()

    def attached_to(self, view: NDArray[np.float64]) -> bool:
        """Whether the filter state lives in ``view`` (see :meth:`attach`)."""
        return self._u is view

    def steady_state(self, omega_hat: ArrayLike, rest: ArrayLike) -> NDArray[np.float64]:
        """Equilibrium ``u = -rest / omega_hat`` of the held ODE (6) [N, N m]."""
        return self.equilibrium(as_array(omega_hat, (6,), "omega_hat"), as_array(rest, (6,), "rest"))

    @staticmethod
    def equilibrium(omega_hat: NDArray[np.float64], rest: NDArray[np.float64]) -> NDArray[np.float64]:
        """:meth:`steady_state` without the checks, for float (6,) arrays the
        caller knows finite (the controller's first step: its own estimates and
        checked state), a new array."""
        return -rest / omega_hat

    def step(self, omega_hat: ArrayLike, rest: ArrayLike) -> NDArray[np.float64]:
        """Advance one period with ``omega_hat`` (6) [-] and ``rest`` (6) [N, N m] held.

        ``rest = theta_hat x + sigma_hat - k_g r``. Returns the new state ``u(t + dt)``
        (a copy).
        """
        omega_hat = as_array(omega_hat, (6,), "omega_hat")
        rest = as_array(rest, (6,), "rest")
        z = -self.k * omega_hat * self.dt
        # (e^z as 1 + expm1(z), as the compiled step forms it from the one expm1 it needs)
        self._u = (1.0 + np.expm1(z)) * self._u - self.k * self.dt * scipy.special.exprel(z) * rest
        self._detach()
        return self._u.copy()
