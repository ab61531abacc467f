"""Least-squares fit of inertial parameters to the paper's printed M0, G0, C0.

Stage of the data flow: parameters + the printed matrices (:mod:`.matrices`)
-> **fit** -> the paper's comparison (:mod:`.comparison`) and findings.

(Not to be confused with :mod:`stewart_l1.identification`, which identifies a
platform from a measured log; this module fits to four-decimal printed matrices.)

The paper (Sec. 4.3, Eq. 31) prints the task-space matrices ``M0``, ``C0``,
``G0`` at the initial state ``x0 = [0, 0, 0.48]``, ``x0_dot = [0, 1.0, 0]``
to four decimals. Table 1's leg c.o.g. distances ``c_i1 = 0.5456``,
``c_i2 = 0.305`` read literally do not reproduce them; this module finds the
inertial parameters that do.

Data and weighting. Every printed number carries a rounding error uniform in
``+-0.5e-4``, standard deviation ``SIGMA_PRINTED = 1e-4 / sqrt(12)``; each
residual is ``(model - printed) / SIGMA_PRINTED`` so that the cost ``chi2 =
sum r^2`` is in units of that noise (about one per datum when the model
reproduces the paper). Data blocks:

``"M0"``
    The 21 upper-triangular entries of ``M0`` (``M`` is symmetric; the lower
    triangle carries no new information).
``"G0"``
    The six entries of ``G0`` (the 6-entry reading of the 7 printed ones, see
    :mod:`.values`).
``"C0z"``
    ``(C0 x0_dot)_z = C0[2, 1]``: the vertical force of ``C Xdot``. ``C Xdot``
    is the convention-free part of ``C`` (every factorization gives the same
    product) and its z-component is also invariant under rotations of the
    frame about z, so it is the one entry of ``C0`` that neither the
    factorization nor the paper's frame (see :mod:`.frame`) can
    change.

Optional priors (``priors=True``): each parameter with a Table-1 value gets a
residual ``(value - table) / sigma_table``, ``sigma_table`` being the same
uniform-rounding deviation at the precision Table 1 prints it with (``28.7 kg``:
``0.1 / sqrt(12)``). That is the statement "Table 1 is right to the digits it
prints"; it makes the fit of many parameters well-posed.

What the data can determine (the leg kinetic energy is
``1/2 [m1 e1^2 + m2 (l - e2)^2 + I_t] |s_dot|^2 + 1/2 m2 l_dot^2`` and its
potential ``-g . (m1 e1 + m2 (l - e2)) s``, with ``e1``, ``e2`` the c.o.g.
offsets, ``l`` the leg length and ``I_t`` the summed transverse inertia): at
the home pose all six legs have the same length ``l0``, so

* ``M0`` sees the leg inertia only through ``K = m1 e1^2 + m2 (l0 - e2)^2 + I_t``
  (and ``m2``, through the axial ``s s^T`` term);
* ``G0`` through ``H = m1 e1 + m2 (l0 - e2)``;
* ``C0`` (velocity terms: ``K`` changes as the legs extend) also through
  ``dK/dl = 2 m2 (l0 - e2)``, which brings in ``e2`` by itself.

``(K, H)`` is an ellipse cut by a line in ``(e1, l0 - e2)``: two solutions,
one on each side of the fold ``e1 + e2 = l0`` where
``det d(K, H)/d(e1, e2) = 2 m1 m2 (l0 - e1 - e2)`` vanishes. ``M0`` and ``G0``
cannot tell them apart (identical residuals); ``C0z`` can. The SVD of the
weighted residual Jacobian (:class:`Identifiability`) shows this numerically.

Evaluation. Inside the optimizer the model is evaluated by
:mod:`stewart_l1.dynamics.virtual_work` (exact universal-joint legs, the
compiled batch); :func:`verify_backend` first checks it equals the Pinocchio model at the
paper state, and every final solution is re-evaluated with Pinocchio
(:func:`model_matrices` with ``backend="pinocchio"``, platforms cached by
parameter content) and carries the largest difference found.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import least_squares

from ..exceptions import IdentificationError, ParameterError, StewartL1Error
from ..io import finite_or_undefined
from ..model import PlatformParams, load_params
from .cog_offsets import cog_combinations, home_leg_length
from .matrices import (
    DATA_BLOCKS,
    ROTATION_INVARIANT_C_ENTRIES,
    PaperMatrices,
    model_block,
    model_matrices,
    verify_backend,
)
from .parameters import COG_PARAMETERS, PARAMETERS, TABLE1_PRINTED, apply_parameters, check_names, printed_unit

_INFEASIBLE = 1e12
#: Parameter sets a fit keeps by point (:meth:`_Problem.build`).
_BUILT = 64


class _Problem:
    """Weighted residuals of one identification request."""

    def __init__(
        self,
        params: PlatformParams,
        names: list[str],
        data: list[str],
        targets: PaperMatrices,
        priors: bool,
        backend: str,
    ):
        self.params = params
        self.names = names
        self.data = data
        self.targets = targets
        self.backend = backend
        self.sigma = targets.sigma
        self.labels: list[str] = []
        values = []
        self.block_slices: dict[str, slice] = {}
        for name in data:
            lab, val = targets.block(name)
            self.block_slices[name] = slice(len(self.labels), len(self.labels) + len(lab))
            self.labels += lab
            values.append(val)
        self.values = np.concatenate(values)
        self.n_data = len(self.labels)
        self.nominal = np.array([PARAMETERS[n].get(params) for n in names])
        self.prior_idx: list[int] = []
        self.prior_sigma: list[float] = []
        if priors:
            for k, n in enumerate(names):
                if n in TABLE1_PRINTED:
                    self.prior_idx.append(k)
                    self.prior_sigma.append(printed_unit(TABLE1_PRINTED[n]) / math.sqrt(12.0))
        self.lower = np.array([PARAMETERS[n].bounds[0] for n in names])
        self.upper = np.array([PARAMETERS[n].bounds[1] for n in names])
        self._built: dict[tuple[float, ...], PlatformParams | ParameterError] = {}

    def build(self, x: ArrayLike) -> PlatformParams:
        """The parameter set at ``x`` (validated; raises its ``ParameterError``).

        Kept for the last :data:`_BUILT` points: the Jacobian asks for each of
        its points twice (feasible, then evaluated) and the optimizer returns to
        points it has seen; the set is immutable, so a kept one never goes stale."""
        key = tuple(map(float, x))
        hit = self._built.get(key)
        if hit is None:
            try:
                hit = apply_parameters(self.params, dict(zip(self.names, key)))
            except ParameterError as exc:
                hit = exc
            if len(self._built) >= _BUILT:
                self._built.pop(next(iter(self._built)))
            self._built[key] = hit
        if isinstance(hit, ParameterError):
            raise hit
        return hit

    def feasible(self, x: ArrayLike) -> bool:
        """Whether ``x`` gives a physical parameter set (``check_params``)."""
        try:
            self.build(x)
        except ParameterError:
            return False
        return True

    def model_data(self, x: ArrayLike, backend: str | None = None) -> NDArray[np.float64]:
        mm = model_matrices(
            self.build(x),
            self.targets.pose,
            self.targets.pose_rates,
            backend or self.backend,
            coriolis_matrix=False,
        )
        return np.concatenate([model_block(mm, name) for name in self.data])

    def residuals(self, x: ArrayLike) -> NDArray[np.float64]:
        x = np.asarray(x, dtype=float)
        try:
            model = self.model_data(x)
        except ParameterError:
            # a trial point outside the physical set (e.g. the platform inertia
            # triangle inequality): a large finite residual makes the trust
            # region reject the step
            return np.full(self.n_data + len(self.prior_idx), _INFEASIBLE)
        r = (model - self.values) / self.sigma
        if self.prior_idx:
            rp = (x[self.prior_idx] - self.nominal[self.prior_idx]) / np.array(self.prior_sigma)
            r = np.concatenate([r, rp])
        return r

    def data_jacobian(self, x: ArrayLike, rows: slice | None = None) -> NDArray[np.float64]:
        """Central-difference Jacobian of the weighted data residuals."""
        x = np.asarray(x, dtype=float)
        J = np.empty((self.n_data, len(x)))
        f0 = None
        for k in range(len(x)):
            h = 1e-6 * max(abs(x[k]), 1e-2)
            xp, xm = x.copy(), x.copy()
            xp[k] += h
            xm[k] -= h
            ok_p, ok_m = self.feasible(xp), self.feasible(xm)
            if ok_p and ok_m:
                J[:, k] = (self.model_data(xp) - self.model_data(xm)) / (2.0 * h)
            else:  # on the edge of the physical set: one-sided
                f0 = self.model_data(x) if f0 is None else f0
                J[:, k] = (self.model_data(xp) - f0) / h if ok_p else (f0 - self.model_data(xm)) / h
        J /= self.sigma
        return J if rows is None else J[rows]


@dataclass
class Identifiability:
    """SVD of the weighted residual Jacobian (data rows only) at a solution.

    Attributes:
        data: Data blocks used.
        parameters: Parameter names (columns).
        singular_values: Descending.
        directions: Right singular vectors (rows), unit parameter
            combinations, same order as ``singular_values``: in the
            parameters' own unit when they all share one (the c.o.g. offsets,
            metres), else in relative changes ``dp / p``.
        relative: Whether ``directions`` (and ``singular_values``) refer to
            relative changes.
        rank: Numerical rank (``s > 1e-7 s_max``).
        condition: ``s_max / s_min`` (inf when rank deficient).
        std: First-order standard deviation of each parameter from the
            printed-precision noise (``inf`` if unidentifiable).
        worst_case: First-order bound on each parameter's error when every
            datum is off by half a printed unit (``sum_j |J^+_kj| 0.5 unit``).
    """

    data: list[str]
    parameters: list[str]
    singular_values: NDArray[np.float64]
    directions: NDArray[np.float64]
    rank: int
    condition: float
    std: NDArray[np.float64]
    worst_case: NDArray[np.float64]
    relative: bool = False

    @classmethod
    def from_jacobian(
        cls, J: NDArray[np.float64], data: list[str], names: list[str], nominal: ArrayLike | None = None
    ) -> Identifiability:
        """From the noise-weighted Jacobian ``J`` (rows data, columns ``names``);
        ``nominal`` values scale the columns when the units differ."""
        relative = len({PARAMETERS[n].unit for n in names}) > 1 and nominal is not None
        Js = J * np.abs(np.asarray(nominal, dtype=float)) if relative else J
        U, s, Vt = np.linalg.svd(Js, full_matrices=False)
        rank = int(np.sum(s > 1e-7 * s[0])) if s.size and s[0] > 0 else 0
        cond = float(s[0] / s[-1]) if rank == len(names) else math.inf
        if rank == len(names):
            pinv = np.linalg.pinv(J)
            std = np.sqrt(np.sum(pinv**2, axis=1))  # J is already noise-weighted
            worst = np.sum(np.abs(pinv), axis=1) * math.sqrt(3.0)  # 0.5 unit = sqrt(3) sigma
        else:
            std = np.full(len(names), math.inf)
            worst = np.full(len(names), math.inf)
        # fix the sign of each direction: largest component positive
        for k in range(Vt.shape[0]):
            if Vt[k, np.argmax(np.abs(Vt[k]))] < 0:
                Vt[k] = -Vt[k]
        return cls(list(data), list(names), s, Vt, rank, cond, std, worst, relative)

    def describe(self, digits: int = 3) -> list[str]:
        """One line per singular value: ``s = ..: 0.96 e1 - 0.27 e2 (determined)``."""
        lines = []
        for k, sv in enumerate(self.singular_values):
            terms = " ".join(
                f"{'+' if c >= 0 else '-'} {abs(c):.{digits}f} {n}"
                for c, n in zip(self.directions[k], self.parameters)
                if abs(c) >= 10.0**-digits
            )
            state = "determined" if k < self.rank else "NOT determined"
            unit = " [relative changes]" if self.relative else ""
            lines.append(f"s = {sv:.4g}: {terms.lstrip('+ ')}{unit} ({state})")
        return lines

    def to_dict(self) -> dict:
        why = f"not determined: the data fix {self.rank} of {len(self.parameters)} parameter combinations"

        def fin(a):
            return [finite_or_undefined(v, why) for v in a]

        return {
            "data": self.data,
            "parameters": self.parameters,
            "singular_values": self.singular_values,
            "directions": self.directions,
            "rank": self.rank,
            "relative": self.relative,
            "condition": finite_or_undefined(self.condition, f"singular: rank {self.rank} < {len(self.parameters)}"),
            "std": fin(self.std),
            "worst_case": fin(self.worst_case),
            "description": self.describe(),
        }


@dataclass
class Solution:
    """One local minimum of the identification.

    Attributes:
        values: Parameter name -> value (SI).
        residual: ``chi2 = sum r^2`` (data and priors) with the Pinocchio model.
        chi2_data: Data part of ``chi2``.
        chi2_prior: Prior part of ``chi2``.
        errors: Datum label -> ``model - printed`` (Pinocchio model).
        max_abs_error: Per data block, the largest ``|model - printed|``.
        n_agree: Per data block, ``(entries within half a printed unit, entries)``.
        starts: How many starts converged here.
        at_bound: Parameters that ended on a search bound.
        identifiability: SVD of the data Jacobian at this solution.
        combinations: ``K``, ``H``, ``dK/dl``, ``fold`` (:func:`cog_combinations`).
        c0: C0 check (filled by :func:`fit_to_paper`): ``Cxd_z`` of the model,
            its error, the model ``Cxd``, the number of C entries within precision.
        pinocchio_vs_virtual_work: Largest difference between the two backends here.
        prior_z: Parameter -> ``(value - table) / sigma_table`` (priors only).
    """

    values: dict[str, float]
    residual: float
    chi2_data: float
    chi2_prior: float
    errors: dict[str, float]
    max_abs_error: dict[str, float]
    n_agree: dict[str, tuple[int, int]]
    starts: int
    at_bound: list[str]
    identifiability: Identifiability
    combinations: dict[str, float]
    c0: dict[str, Any] = field(default_factory=dict)
    pinocchio_vs_virtual_work: dict[str, float] = field(default_factory=dict)
    prior_z: dict[str, float] = field(default_factory=dict)

    def to_dict(self) -> dict:
        return {
            "values": dict(self.values),
            "residual": self.residual,
            "chi2_data": self.chi2_data,
            "chi2_prior": self.chi2_prior,
            "max_abs_error": self.max_abs_error,
            "n_agree": {k: list(v) for k, v in self.n_agree.items()},
            "starts": self.starts,
            "at_bound": self.at_bound,
            "combinations": self.combinations,
            "c0": self.c0,
            "pinocchio_vs_virtual_work": self.pinocchio_vs_virtual_work,
            "prior_z": self.prior_z,
            "identifiability": self.identifiability.to_dict(),
            "errors": self.errors,
        }


@dataclass
class PaperFit:
    """All solutions of one identification request, best first.

    Attributes:
        parameters: Names identified.
        data: Data blocks fitted.
        priors: Whether Table-1 priors were used.
        solutions: Distinct local minima, ascending ``residual``.
        selected: Index of the solution C0 selects (smallest ``|Cxd_z|`` error).
        subsets: Identifiability at the selected solution for each data subset
            (``"M0"``, ``"G0"``, ``"C0z"``, ``"M0+G0"``, ``"M0+G0+C0z"``).
        n_starts: Number of starts.
        backend_check: :func:`verify_backend` at the starting parameters.
        residual_definition: Text.
    """

    parameters: list[str]
    data: list[str]
    priors: bool
    solutions: list[Solution]
    selected: int
    subsets: dict[str, Identifiability]
    n_starts: int
    backend_check: dict[str, float]
    residual_definition: str = (
        "chi2 = sum ((model - printed) / sigma)^2, sigma = 1e-4/sqrt(12) (uniform rounding of 4 decimals), "
        "plus ((value - Table 1) / (unit/sqrt(12)))^2 per parameter when priors are used"
    )

    @property
    def best(self) -> Solution:
        return self.solutions[0]

    @property
    def chosen(self) -> Solution:
        return self.solutions[self.selected]

    def to_dict(self) -> dict:
        return {
            "parameters": self.parameters,
            "data": self.data,
            "priors": self.priors,
            "n_starts": self.n_starts,
            "residual_definition": self.residual_definition,
            "selected": self.selected,
            "backend_check": self.backend_check,
            "solutions": [s.to_dict() for s in self.solutions],
            "subsets": {k: v.to_dict() for k, v in self.subsets.items()},
        }


def _starts(problem: _Problem, n_starts: int, seed: int, extra: Sequence[Mapping[str, float]]) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    l0 = home_leg_length(problem.params)
    starts = [problem.nominal.copy()]
    for e in extra:
        x = problem.nominal.copy()
        for k, n in enumerate(problem.names):
            if n in e:
                x[k] = e[n]
        starts.append(x)
    tries = 0
    while len(starts) < max(n_starts, 1) and tries < 100 * max(n_starts, 1):
        tries += 1
        x = problem.nominal.copy()
        for k, n in enumerate(problem.names):
            if n in COG_PARAMETERS:
                x[k] = rng.uniform(0.02, l0)
            else:
                x[k] = problem.nominal[k] * rng.uniform(0.95, 1.05)
        x = np.clip(x, problem.lower, problem.upper)
        if problem.feasible(x):  # e.g. the platform inertia triangle inequality
            starts.append(x)
    return [np.clip(x, problem.lower, problem.upper) for x in starts[: max(n_starts, 1)]]


def _same(a: np.ndarray, b: np.ndarray, scale: np.ndarray) -> bool:
    return bool(np.all(np.abs(a - b) <= 1e-5 * scale))


def _c0_check(params: PlatformParams, targets: PaperMatrices) -> dict[str, Any]:
    mm = model_matrices(params, targets.pose, targets.pose_rates, "pinocchio")
    tol = 0.5 * 10.0**-targets.decimals
    err_c = mm.C - targets.C0
    return {
        "Cxd_model": mm.Cxd,
        "Cxd_paper": targets.Cxd,
        "Cxd_z_model": float(mm.Cxd[2]),
        "Cxd_z_paper": float(targets.Cxd[2]),
        "Cxd_z_error": float(mm.Cxd[2] - targets.Cxd[2]),
        "horizontal_force_model": float(np.hypot(mm.Cxd[0], mm.Cxd[1])),
        "horizontal_force_paper": float(np.hypot(targets.Cxd[0], targets.Cxd[1])),
        "C_entries_agree": int(np.sum(np.abs(err_c) <= tol * (1 + 1e-9))),
        "C_max_abs_error": float(np.abs(err_c).max()),
        "C_rotation_invariant": [
            {"index": [i, j], "model": float(mm.C[i, j]), "paper": float(targets.C0[i, j]), "error": float(err_c[i, j])}
            for i, j in ROTATION_INVARIANT_C_ENTRIES
        ],
    }


def fit_to_paper(
    params: PlatformParams | None = None,
    parameters: Sequence[str] = COG_PARAMETERS,
    data: Sequence[str] = ("M0", "G0"),
    targets: PaperMatrices | None = None,
    priors: bool = False,
    n_starts: int = 12,
    seed: int = 0,
    extra_starts: Sequence[Mapping[str, float]] = (),
    backend: str = "virtual_work",
    check_backend: bool = True,
) -> PaperFit:
    """Identify ``parameters`` from the printed (or given) matrices by multi-start least squares.

    Args:
        params: Starting parameter set (default: the shipped ``"paper"``);
            parameters not identified keep its values.
        parameters: Names from :data:`PARAMETERS`.
        data: Data blocks from :data:`DATA_BLOCKS`.
        targets: Matrices to fit (default :meth:`PaperMatrices.paper`).
        priors: Add Table-1 priors (module docstring).
        n_starts: Number of starts (the first is ``params`` itself, then
            ``extra_starts``, then random c.o.g. offsets in ``[0.02, l0]`` m and
            other parameters within +-5 %).
        seed: Seed of the random starts.
        extra_starts: Additional deterministic starts (name -> value).
        backend: Model inside the optimizer (``"virtual_work"`` or ``"pinocchio"``).
        check_backend: Verify the virtual-work model against Pinocchio first.

    Returns:
        :class:`PaperFit`; each solution re-evaluated with Pinocchio.

    Raises:
        IdentificationError: unknown names, a backend mismatch, or no start converged.
    """
    params = load_params() if params is None else params
    targets = PaperMatrices.paper() if targets is None else targets
    names = check_names(parameters)
    data = list(data)
    for d in data:
        if d not in DATA_BLOCKS:
            raise IdentificationError(f"unknown data block {d!r}; known: {DATA_BLOCKS}")
    problem = _Problem(params, names, data, targets, priors, backend)
    if problem.n_data + len(problem.prior_idx) < len(names):
        raise IdentificationError(
            f"{len(names)} parameters but only {problem.n_data} data and {len(problem.prior_idx)} priors"
        )
    check: dict[str, float] = {}
    if check_backend and backend == "virtual_work":
        check = verify_backend(params, targets.pose, targets.pose_rates)
        if max(check["M"], check["Cxd"], check["G"]) > 1e-9:
            raise IdentificationError(f"virtual-work and Pinocchio models differ at the paper state: {check}")
    found = _minima(problem, _starts(problem, n_starts, seed, extra_starts))
    solutions = [_finish(problem, x, n) for x, n in found]
    for s in solutions:
        s.c0 = _c0_check(apply_parameters(params, s.values), targets)
    # ascending residual; residuals equal to 1e-6 relative (the two M0+G0
    # branches) are ties, ordered by the C0 check
    lowest = min(s.residual for s in solutions)
    solutions.sort(key=lambda s: (round(s.residual / max(lowest, 1e-300), 6), abs(s.c0["Cxd_z_error"])))
    selected = int(np.argmin([abs(s.c0["Cxd_z_error"]) for s in solutions]))
    best = np.array([solutions[selected].values[n] for n in names])
    subsets = _identifiability_subsets(_Problem(params, names, list(DATA_BLOCKS), targets, False, backend), best)
    return PaperFit(names, data, priors, solutions, selected, subsets, n_starts, check)


def _minima(problem: _Problem, starts: Sequence[np.ndarray]) -> list[tuple[np.ndarray, int]]:
    """The distinct local minima reached from ``starts``: ``(x, starts that reached it)``."""
    scale = np.maximum(np.abs(problem.nominal), 1e-3)
    found: list[tuple[np.ndarray, int]] = []
    for x0 in starts:
        try:
            sol = least_squares(
                problem.residuals,
                x0,
                bounds=(problem.lower, problem.upper),
                x_scale=scale,
                xtol=1e-14,
                ftol=1e-14,
                gtol=1e-14,
                max_nfev=200 * (len(problem.names) + 1),
            )
        except StewartL1Error:
            continue  # a start that wandered into a non-physical or singular set
        if not np.all(np.isfinite(sol.x)) or sol.status < 0 or not problem.feasible(sol.x):
            continue
        for k, (x, n) in enumerate(found):
            if _same(x, sol.x, scale):
                better = float(problem.residuals(sol.x) @ problem.residuals(sol.x)) < float(
                    problem.residuals(x) @ problem.residuals(x)
                )
                found[k] = (sol.x if better else x, n + 1)
                break
        else:
            found.append((sol.x, 1))
    if not found:
        raise IdentificationError("no start converged")
    return found


def _identifiability_subsets(full: _Problem, best: np.ndarray) -> dict[str, Identifiability]:
    """The identifiability of the parameters at ``best`` from each data subset
    (``full``: the problem on every data block, no priors)."""
    subsets: dict[str, Identifiability] = {}
    J = full.data_jacobian(best)
    for label, blocks in (
        ("M0", ["M0"]),
        ("G0", ["G0"]),
        ("C0z", ["C0z"]),
        ("M0+G0", ["M0", "G0"]),
        ("M0+G0+C0z", ["M0", "G0", "C0z"]),
    ):
        rows = np.concatenate([np.arange(full.n_data)[full.block_slices[b]] for b in blocks])
        subsets[label] = Identifiability.from_jacobian(J[rows], blocks, full.names, best)
    return subsets


def evaluate_parameters(
    params: PlatformParams,
    parameters: Sequence[str] = COG_PARAMETERS,
    data: Sequence[str] = ("M0", "G0"),
    targets: PaperMatrices | None = None,
    priors: bool = False,
) -> Solution:
    """The statistics of :class:`Solution` for the values already in ``params``
    (no fit): residual, errors, identifiability at that point."""
    targets = PaperMatrices.paper() if targets is None else targets
    problem = _Problem(params, check_names(parameters), list(data), targets, priors, "virtual_work")
    sol = _finish(problem, problem.nominal, 0)
    sol.c0 = _c0_check(params, targets)
    return sol


def _finish(problem: _Problem, x: np.ndarray, starts: int) -> Solution:
    """Re-evaluate a minimum with Pinocchio and collect its statistics."""
    values = dict(zip(problem.names, map(float, x)))
    p = problem.build(x)
    model_pin = problem.model_data(x, "pinocchio")
    model_vw = problem.model_data(x, "virtual_work")
    err = model_pin - problem.values
    r_data = err / problem.sigma
    chi2_data = float(r_data @ r_data)
    prior_z = {}
    chi2_prior = 0.0
    for k, sig in zip(problem.prior_idx, problem.prior_sigma):
        z = (x[k] - problem.nominal[k]) / sig
        prior_z[problem.names[k]] = float(z)
        chi2_prior += float(z * z)
    tol = 0.5 * 10.0**-problem.targets.decimals * (1 + 1e-9)
    max_err, n_agree = {}, {}
    for name, sl in problem.block_slices.items():
        e = np.abs(err[sl])
        max_err[name] = float(e.max())
        n_agree[name] = (int(np.sum(e <= tol)), int(e.size))
    at_bound = [
        n for k, n in enumerate(problem.names) if x[k] <= problem.lower[k] + 1e-9 or x[k] >= problem.upper[k] - 1e-9
    ]
    ident = Identifiability.from_jacobian(problem.data_jacobian(x), problem.data, problem.names, x)
    diff = {"data": float(np.abs(model_pin - model_vw).max())}
    return Solution(
        values=values,
        residual=chi2_data + chi2_prior,
        chi2_data=chi2_data,
        chi2_prior=chi2_prior,
        errors=dict(zip(problem.labels, map(float, err))),
        max_abs_error=max_err,
        n_agree=n_agree,
        starts=starts,
        at_bound=at_bound,
        identifiability=ident,
        combinations=cog_combinations(p),
        pinocchio_vs_virtual_work=diff,
        prior_z=prior_z,
    )
