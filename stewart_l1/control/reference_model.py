"""Reference model of the L1 and MRAC designs (paper Eqs. 18, 32-34).

Per axis the desired closed loop is the second-order system (Eq. 32)

    Xddot + 2 zeta wn Xdot + wn^2 X = wn^2 u_m,

written in the state ``x = [X; Xdot]`` (12) as (Eqs. 33-34)

    xdot = A_m x + b k_g u_m,        y = c x,

    A_m = [[0,     I        ],       b = [[0     ],       c = [I  0]  (6x12)
           [-Wn^2, -2 Z Wn  ]]  (12x12)   [M0^-1 ]]  (12x6)

    k_g = -(c A_m^-1 b)^-1 = M0 Wn^2   (6x6),

with ``Wn = diag(wn)``, ``Z = diag(zeta)``. ``k_g`` gives the map ``u_m -> y``
unit DC gain: ``c (-A_m)^-1 b k_g = I``. Note that ``b`` carries ``M0^-1``, so
the "input" of ``b`` is a task-space force [N, N m] and ``k_g`` has units of
stiffness ([N/m], [N m/rad]).

``P = P^T > 0`` solves ``A_m^T P + P A_m = -Q`` (Q = I by default); it weighs
the prediction error in the adaptive laws (Eq. 24).

The sampled-data form (zero-order hold of the input over one period ``dt``)
is exact: ``x[n+1] = Phi x[n] + Gamma v[n]`` with ``Phi = e^{A dt}`` and
``Gamma = int_0^dt e^{A s} ds B``, both read off ``expm([[A, B], [0, 0]] dt)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from ..exceptions import ControllerError, ShapeError
from ._validate import as_array, as_square, invertible, positive, positive_per_axis

__all__ = ["TAYLOR_TOL", "ReferenceModel", "ZOHModel", "expm_action", "lyapunov_p", "taylor_degree", "zoh_discretize"]


@dataclass(frozen=True)
class ZOHModel:
    """Exact zero-order-hold discretization ``x[n+1] = Phi x[n] + Gamma v[n]``.

    Attributes:
        Phi: state transition ``e^{A dt}``, (n, n).
        Gamma: input matrix ``int_0^dt e^{A s} ds B``, (n, m).
        dt: sampling period in [s].
    """

    Phi: NDArray[np.float64]
    Gamma: NDArray[np.float64]
    dt: float

    def step(self, x: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
        """One period: ``Phi @ x + Gamma @ v`` (inputs held over the period)."""
        return self.Phi @ x + self.Gamma @ v


def zoh_discretize(A: ArrayLike, B: ArrayLike, dt: float) -> ZOHModel:
    """Exact ZOH discretization of ``xdot = A x + B v`` at period ``dt``.

    Args:
        A: state matrix, (n, n).
        B: input matrix, (n, m).
        dt: sampling period in [s], > 0.

    Returns:
        :class:`ZOHModel` with ``Phi = e^{A dt}``, ``Gamma = int_0^dt e^{As} ds B``,
        computed as blocks of ``expm([[A, B], [0, 0]] dt)`` (valid for singular A).
    """
    A = as_square(A, "A")
    n = A.shape[0]
    B = np.asarray(B, dtype=float)
    if B.ndim != 2 or B.shape[0] != n:
        raise ShapeError("B", f"({n}, m)", str(B.shape))
    B = as_array(B, B.shape, "B")
    dt = positive(dt, "dt")
    m = B.shape[1]
    aug = np.zeros((n + m, n + m))
    aug[:n, :n] = A
    aug[:n, n:] = B
    E = scipy.linalg.expm(aug * dt)
    return ZOHModel(Phi=E[:n, :n].copy(), Gamma=E[:n, n:].copy(), dt=dt)


#: Bound on the Taylor remainder of one :func:`expm_action` sub-step, relative
#: to the vector (``||R_K w|| <= TAYLOR_TOL ||w||`` up to a factor <= 4/3, see
#: :func:`taylor_degree`); the compiled predictor uses the same
#: (:data:`stewart_l1.kernels.controllers.TAYLOR_TOL`).
TAYLOR_TOL = 1e-17


def taylor_degree(norm: float, tol: float = TAYLOR_TOL) -> int:
    """Smallest degree ``K >= 0`` whose truncation bound ``norm^(K+1) / (K+1)!``
    is ``<= tol`` (at most 60).

    The remainder of the degree-``K`` Taylor series of ``expm(M) w`` is
    ``sum_{j>K} M^j w / j!``, of norm at most ``norm^(K+1)/(K+1)! ||w|| / (1 -
    norm/(K+2))`` (``norm = ||M||_1``), i.e. at most ``4/3 tol ||w||`` for the
    sub-steps of :func:`expm_action` (``norm <= 0.5``). With ``tol = 1e-17``
    that is below a tenth of the unit round-off (``2^-53 = 1.1e-16``), which
    the Horner sums themselves commit: the truncation is invisible next to the
    rounding. (The paper's design: ``||M||_1 ~ 0.003``, ``K = 5``.)
    """
    term, k = norm, 0
    while term > tol and k < 60:
        k += 1
        term *= norm / (k + 1)
    return k


def expm_action(M: NDArray[np.float64], w: NDArray[np.float64]) -> NDArray[np.float64]:
    """``expm(M) @ w`` by a truncated Taylor series on the vector (matrix-vector
    products only, Horner form).

    ``M`` is split into ``s = ceil(||M||_1 / 0.5)`` equal sub-steps; each
    sub-step sums the series to the degree ``K`` of :func:`taylor_degree`
    (truncation below a tenth of the unit round-off). Meant for the small,
    well-scaled matrices stepped every controller period (the L1 predictor's
    augmented matrix: ``||M||_1 ~ 0.003`` for the paper's design, ``K = 5``),
    where it is much cheaper than :func:`scipy.linalg.expm`.

    Args:
        M: square matrix (n, n), e.g. an augmented ``[[A, B], [0, 0]] dt``.
        w: vector (n,).
    """
    norm = float(np.abs(M).sum(axis=0).max()) if M.size else 0.0
    substeps = max(1, int(np.ceil(norm / 0.5)))
    Ms = M / substeps if substeps > 1 else M
    K = taylor_degree(norm / substeps)
    w = np.array(w, dtype=float, copy=True)
    for _ in range(substeps):
        acc = w
        for j in range(K, 0, -1):
            acc = w + (Ms @ acc) * (1.0 / j)
        w = acc
    return w


def lyapunov_p(A: ArrayLike, Q: ArrayLike | None = None) -> NDArray[np.float64]:
    """Solution ``P = P^T > 0`` of ``A^T P + P A = -Q``.

    Args:
        A: Hurwitz state matrix, (n, n).
        Q: symmetric positive-definite weight, (n, n); identity if ``None``.

    Raises:
        ControllerError: ``A`` not Hurwitz, or ``Q`` not symmetric positive definite.
    """
    A = as_square(A, "A")
    n = A.shape[0]
    Q = np.eye(n) if Q is None else as_array(Q, (n, n), "Q")
    if not np.allclose(Q, Q.T, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(Q).max())):
        raise ControllerError("Q must be symmetric")
    Q = 0.5 * (Q + Q.T)
    if np.linalg.eigvalsh(Q).min() <= 0.0:
        raise ControllerError("Q must be positive definite")
    max_re = float(np.linalg.eigvals(A).real.max())
    if max_re >= 0.0:
        raise ControllerError(f"A is not Hurwitz (max Re(eig) = {max_re:.3g})")
    P = scipy.linalg.solve_continuous_lyapunov(A.T, -Q)
    return 0.5 * (P + P.T)


def _read_only(arr: NDArray[np.float64]) -> NDArray[np.float64]:
    arr = np.array(arr, dtype=float, copy=True)
    arr.setflags(write=False)
    return arr


class ReferenceModel:
    """The reference model ``xdot = A_m x + b k_g u_m`` of Eqs. 32-34.

    Args:
        m0: design mass matrix ``M0`` (6x6) [kg, kg m, kg m^2], invertible.
        wn: natural frequency in [rad/s], scalar or one per axis (6,), > 0.
        zeta: damping ratio [-], scalar or one per axis (6,), > 0.
        q: Lyapunov weight ``Q`` (12x12, symmetric positive definite); I if ``None``.

    Attributes (read-only arrays):
        A_m: (12, 12) state matrix.
        b: (12, 6) input matrix ``[0; M0^-1]``.
        c: (6, 12) output matrix ``[I 0]``.
        k_g: (6, 6) feed-forward gain ``-(c A_m^-1 b)^-1`` (= ``M0 Wn^2``).
        P: (12, 12) Lyapunov solution of ``A_m^T P + P A_m = -Q``.
        Q: (12, 12) Lyapunov weight.
        m0: (6, 6) the design mass matrix.
        wn, zeta: (6,) per-axis natural frequency [rad/s] and damping [-].

    Raises:
        ShapeError: wrong shapes or non-finite entries.
        ControllerError: singular ``M0``, non-positive ``wn`` or ``zeta``, bad ``Q``.
    """

    n_state = 12
    n_input = 6

    def __init__(self, m0: ArrayLike, wn: ArrayLike = 10.0, zeta: ArrayLike = 0.7, q: ArrayLike | None = None):
        m0 = invertible(as_array(m0, (6, 6), "m0"), "m0")
        wn = positive_per_axis(wn, 6, "wn")
        zeta = positive_per_axis(zeta, 6, "zeta")  # zeta <= 0: A_m not Hurwitz
        I6, Z6 = np.eye(6), np.zeros((6, 6))
        A_m = np.block([[Z6, I6], [-np.diag(wn**2), -np.diag(2.0 * zeta * wn)]])
        b = np.vstack([Z6, np.linalg.inv(m0)])
        c = np.hstack([I6, Z6])
        k_g = -np.linalg.inv(c @ np.linalg.solve(A_m, b))
        Q = np.eye(12) if q is None else as_array(q, (12, 12), "q")
        P = lyapunov_p(A_m, Q)
        self.m0 = _read_only(m0)
        self.wn = _read_only(wn)
        self.zeta = _read_only(zeta)
        self.A_m = _read_only(A_m)
        self.b = _read_only(b)
        self.c = _read_only(c)
        self.k_g = _read_only(k_g)
        self.Q = _read_only(Q)
        self.P = _read_only(P)

    def derivative(self, x: ArrayLike, u_m: ArrayLike) -> NDArray[np.float64]:
        """``A_m x + b k_g u_m``: state derivative for state ``x`` (12) [m, rad, m/s,
        rad/s] and reference ``u_m`` (6) [m, rad]."""
        x = as_array(x, (12,), "x")
        u_m = as_array(u_m, (6,), "u_m")
        return self.A_m @ x + self.b @ (self.k_g @ u_m)

    def dc_gain(self) -> NDArray[np.float64]:
        """DC gain ``c (-A_m)^-1 b k_g`` of ``u_m -> y`` (6x6); the identity by design."""
        return self.c @ np.linalg.solve(-self.A_m, self.b @ self.k_g)

    def discretize(self, dt: float) -> ZOHModel:
        """Exact ZOH discretization of ``xdot = A_m x + b v`` at period ``dt`` [s].

        The input is the force-like ``v`` (6) of ``b``; for the reference model
        proper use ``v = k_g u_m``.
        """
        return zoh_discretize(self.A_m, self.b, dt)

    def __repr__(self) -> str:
        return f"ReferenceModel(wn={self.wn.tolist()}, zeta={self.zeta.tolist()})"
