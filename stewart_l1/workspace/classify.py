"""Batched workspace classification of poses: THE code that decides "inside
the workspace" for a batch (grid samples, rays from home, scenario paths).

Stage of the data flow: kinematics -> **workspace classification** -> atlas,
path checks. One compiled kernel (:mod:`stewart_l1.kernels.workspace`) per
pose: the criteria and thresholds of
:meth:`stewart_l1.model.kinematics.Kinematics.check_workspace` (c.o.g. above
the base, stroke, universal-joint deflection from the home leg direction,
``cond_2(J_p) <= condition_number_max``; the tests hold the two to the same
decision and the same limiting constraint), the distance to singularity
``sigma_min(J_n)`` and ``det(J_p)``, and -- with actuator force limits -- the
dynamic capability at rest (:mod:`stewart_l1.workspace.capability`).

A path (poses along time) adds one criterion: a sign change of ``det(J_p)``
between consecutive samples is a crossing of a parallel singularity, however
well-conditioned the samples themselves are (:func:`classify_path`).

Conventions: poses ``[x, y, z, theta_x, theta_y, theta_z]`` (c.o.g. in world
[m], ``R = Rz Ry Rx`` [rad]); the normalized Jacobian ``J_n = J_p diag(1, 1,
1, 1/L, 1/L, 1/L)``, ``L = sqrt(mean_i |B_i|^2)`` [m] (:func:`normalization_length`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..conventions import as_batch
from ..dynamics.reference import LegModel
from ..dynamics.virtual_work import PARALLEL_MIN_BATCH, kernel_constants
from ..kernels import workspace as kw
from ..model.kinematics import limit_message
from ..model.params import PlatformParams
from .capability import Capability, force_limits, friction_margin

__all__ = [
    "CLASSES",
    "LIMITS",
    "Classification",
    "PathClassification",
    "classify_path",
    "classify_poses",
    "jacobian_normalization",
    "normalization_length",
    "pose_failure",
]

#: The kinematic limits, in the order ``check_workspace`` tests them (flag bit ``1 << i``).
LIMITS: tuple[str, ...] = ("below_base", "stroke", "joint", "condition")
#: The exception class ``check_workspace`` raises for each limit.
LIMIT_ERRORS = {
    "below_base": "UnreachablePoseError",
    "stroke": "UnreachablePoseError",
    "joint": "UnreachablePoseError",
    "condition": "SingularPoseError",
}
#: Class of a sample of a map: reachable, the limit reported first, or
#: pointwise inside but beyond a parallel singularity (the other sign of
#: det(J_p) than the reference) / not connected to the reference.
CLASSES: tuple[str, ...] = ("reachable", *LIMITS, "beyond_singularity", "disconnected")
REACHABLE, BEYOND, DISCONNECTED = 0, len(LIMITS) + 1, len(LIMITS) + 2
#: Kind of a singularity crossing between two path samples (as ``check_path`` names it).
CROSSING = "SingularityCrossing"
#: Largest batch classified in one kernel call (bounds the memory of a huge request).
CHUNK = 1 << 20


def normalization_length(params: PlatformParams) -> float:
    """``L = sqrt(mean_i |B_i|^2)`` [m]: the RMS distance of the platform
    anchors from the c.o.g., the length that makes ``J_n = J_p diag(1, 1, 1,
    1/L, 1/L, 1/L)`` dimensionless (``J_n`` maps ``[v; L omega]`` [m/s] to
    leg rates [m/s])."""
    return float(np.sqrt(np.mean(np.sum(params.platform_anchors_platform() ** 2, axis=1))))


def jacobian_normalization(params: PlatformParams) -> dict[str, Any]:
    """The normalization of ``J_p`` as JSON-ready data (formula and ``L``)."""
    return {
        "J_n": "J_p diag(1, 1, 1, 1/L, 1/L, 1/L); sigma_min(J_n) = 2-norm distance to the nearest singular J_n",
        "L": "sqrt(mean_i |B_i|^2): RMS distance of the platform anchors from the c.o.g. [m]",
        "L_m": normalization_length(params),
    }


@dataclass(frozen=True)
class Classification:
    """Workspace classification of ``N`` poses (arrays indexed by pose).

    Attributes:
        poses: The poses (N, 6) [m, rad].
        flags: Violated limits, bit ``1 << i`` for ``LIMITS[i]`` (N,) uint8;
            bit 16 (``kernels.workspace.HOLD``): the legs cannot hold gravity
            within their force limits (only with a capability).
        condition_number: ``cond_2(J_p)`` (N,) (``inf`` when singular).
        sigma_min: Distance to singularity ``sigma_min(J_n)`` (N,), dimensionless.
        det: ``det(J_p)`` (N,) [m^3].
        deflection: Largest universal-joint deflection from home (N,) [rad].
        deflection_leg: Its leg, 0..5 (N,).
        leg_lengths: Leg lengths (N, 6) [m].
        normalization_length: ``L`` of ``J_n`` [m].
        capability: Dynamic capability at rest (inside poses), or None.
        params: The parameter set (its limits name the thresholds).
    """

    poses: NDArray[np.float64]
    flags: NDArray[np.uint8]
    condition_number: NDArray[np.float64]
    sigma_min: NDArray[np.float64]
    det: NDArray[np.float64]
    deflection: NDArray[np.float64]
    deflection_leg: NDArray[np.int64]
    leg_lengths: NDArray[np.float64]
    normalization_length: float
    capability: Capability | None
    params: PlatformParams

    def __len__(self) -> int:
        return int(self.flags.shape[0])

    @property
    def inside(self) -> NDArray[np.bool_]:
        """Pose by pose: every kinematic criterion holds (``check_workspace`` would pass)."""
        return (self.flags & kw.KINEMATIC) == 0

    @property
    def limiting(self) -> NDArray[np.int64]:
        """Index into :data:`LIMITS` of the limit ``check_workspace`` would
        report (the first failing in its order), -1 inside, (N,)."""
        f = (self.flags & kw.KINEMATIC).astype(np.int64)
        low = f & -f  # lowest set bit
        out = np.full(f.shape, -1, dtype=np.int64)
        nz = low > 0
        out[nz] = np.log2(low[nz]).round().astype(np.int64)
        return out

    def limiting_name(self, i: int) -> str | None:
        """Name of the limiting constraint of pose ``i`` (None inside)."""
        k = int(self.limiting[i])
        return None if k < 0 else LIMITS[k]

    def counts(self) -> dict[str, int]:
        """Poses violating each limit (a pose may count under several)."""
        out = {name: int(np.count_nonzero(self.flags & (1 << i))) for i, name in enumerate(LIMITS)}
        if self.capability is not None:
            out["force"] = int(np.count_nonzero(self.flags & kw.HOLD))
        return out

    def message(self, i: int) -> str:
        """What ``check_workspace`` says of pose ``i`` (its wording,
        :func:`~stewart_l1.model.kinematics.limit_message`), or '' inside."""
        name = self.limiting_name(i)
        if name is None:
            return ""
        value = self.condition_number[i] if name == "condition" else self.deflection[i]
        return limit_message(self.params, name, self.poses[i], self.leg_lengths[i], int(self.deflection_leg[i]), value)


def classify_poses(
    params: PlatformParams,
    poses: ArrayLike,
    *,
    capability: bool | None = None,
    envelope: ArrayLike | None = None,
    leg_model: LegModel = "exact",
    parallel: bool | None = None,
) -> Classification:
    """Classify a batch of poses against the workspace limits of ``params``.

    Args:
        params: Platform parameters (their ``limits``).
        poses: ``[x, y, z, theta_x, theta_y, theta_z]`` [m, rad], (6,) or (N, 6).
        capability: Compute the dynamic capability at rest (needs
            ``limits.leg_force_min/max``); default: when the limits give them.
        envelope: Half-widths of a symmetric acceleration envelope ``|a_k| <=
            A_k`` (6) [m/s^2, rad/s^2] whose feasibility to check (with a capability).
        leg_model: Leg model of the capability's mass matrix (``"exact"`` or ``"tsai"``).
        parallel: Run on all cores; default from :data:`PARALLEL_MIN_BATCH` poses.

    Returns:
        A :class:`Classification` (a single pose gives N = 1).

    Raises:
        ShapeError: ``poses`` is not (6,) or (N, 6) finite numbers, or a bad ``envelope``.
        OptionError: ``capability=True`` without force limits.
    """
    X = np.ascontiguousarray(as_batch(poses, "pose")[0])
    if not X.flags.writeable:  # (one compiled specialisation: a read-only batch is copied)
        X = X.copy()
    n = X.shape[0]
    limits = force_limits(params, capability, envelope)
    geo = kernel_constants(params, "tsai")  # (J_p does not depend on the leg model; Tsai legs never stop early)
    dyn = kernel_constants(params, leg_model)
    flags = np.zeros(n, dtype=np.uint8)
    measures = np.empty((n, 5))
    lengths = np.empty((n, 6))
    want = limits is not None
    tau_hold = np.zeros((n, 6) if want else (0, 6))
    accel = np.zeros((n, 13) if want else (0, 13))
    lo, hi, env = limits if want else (np.zeros(6), np.zeros(6), np.zeros(6))
    if parallel is None:
        parallel = n >= PARALLEL_MIN_BATCH
    run = kw.classify_batch_parallel if parallel else kw.classify_batch
    run_capability = kw.capability_batch_parallel if parallel else kw.capability_batch
    for a in range(0, n, CHUNK):
        b = min(n, a + CHUNK)
        run(X[a:b], geo, flags[a:b], measures[a:b], lengths[a:b])
        if want:  # (a kernel of its own: a check without capability compiles no dynamics)
            run_capability(X[a:b], dyn, lo, hi, env, flags[a:b], tau_hold[a:b], accel[a:b])
    cap = None
    if want:
        scale = accel[:, 12] if env.any() else None
        cap = Capability(tau_hold, accel[:, :6], accel[:, 6:12], scale, lo, hi, env, friction_margin(params))
    return Classification(
        X,
        flags,
        measures[:, 0],
        measures[:, 1],
        measures[:, 2],
        measures[:, 3],
        measures[:, 4].astype(np.int64),
        lengths,
        normalization_length(params),
        cap,
        params,
    )


def pose_failure(params: PlatformParams, pose: ArrayLike) -> str | None:
    """``"<ErrorClass>: <message>"`` of what ``check_workspace`` rejects at
    ``pose`` [m, rad] (6,), or None inside (the initial-pose check of a path)."""
    c = classify_poses(params, np.asarray(pose, dtype=float).reshape(1, 6), capability=False)
    name = c.limiting_name(0)
    return None if name is None else f"{LIMIT_ERRORS[name]}: {c.message(0)}"


@dataclass(frozen=True)
class PathClassification:
    """Classification of the poses of a path sampled at times ``t``.

    Attributes:
        t: Sample times (n,) [s].
        samples: The :class:`Classification` of the poses (n,).
        crossings: Indices ``i`` where ``det(J_p)`` changes sign between
            samples ``i`` and ``i + 1``: the path crosses a parallel singularity (k,).
    """

    t: NDArray[np.float64]
    samples: Classification
    crossings: NDArray[np.int64]

    @property
    def condition_number(self) -> NDArray[np.float64]:
        return self.samples.condition_number

    @property
    def leg_lengths(self) -> NDArray[np.float64]:
        return self.samples.leg_lengths

    @property
    def reachable(self) -> bool:
        """Every sample inside, no singularity crossed."""
        return bool(self.samples.inside.all()) and self.crossings.size == 0

    @property
    def first_failure(self) -> int | None:
        """Index of the first failing sample (a rejected sample, or the sample
        just past a crossing), or None."""
        f = self.failures()
        return None if not f else int(np.searchsorted(self.t, f[0][0]))

    def failures(self) -> list[tuple[float, str, str]]:
        """``(time, kind, message)`` of every rejected sample and crossing,
        sorted by time: the failures of ``check_path`` (kind: the error class
        of ``check_workspace``, or ``"SingularityCrossing"`` at the sample just
        past a sign change of ``det(J_p)``)."""
        s = self.samples
        out = [
            (float(self.t[i]), LIMIT_ERRORS[LIMITS[int(s.limiting[i])]], s.message(int(i)))
            for i in np.flatnonzero(~s.inside)
        ]
        d = s.det
        for i in self.crossings:
            out.append(
                (
                    float(self.t[i + 1]),
                    CROSSING,
                    f"det(J_p) changes sign between t = {self.t[i]:.6g} and {self.t[i + 1]:.6g} s "
                    f"({d[i]:.3g} -> {d[i + 1]:.3g}): the path crosses a singular configuration",
                )
            )
        out.sort(key=lambda f: f[0])
        return out

    def crossing_times(self) -> NDArray[np.float64]:
        """Estimated time of each crossing [s]: ``det(J_p)`` interpolated
        linearly to zero between the two samples (k,)."""
        d, t = self.samples.det, self.t
        i = self.crossings
        w = d[i] / (d[i] - d[i + 1])
        return t[i] + w * (t[i + 1] - t[i])

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready summary: reachability, the first failure, crossings, extremes."""
        s = self.samples
        finite = np.isfinite(s.condition_number)
        first = self.failures()[:1]
        return {
            "samples": int(self.t.size),
            "reachable": self.reachable,
            "first_failure": list(first[0]) if first else None,
            "limits_hit": s.counts(),
            "crossings": int(self.crossings.size),
            "crossing_times": self.crossing_times().tolist(),
            "cond_J_p_max": float(s.condition_number[finite].max()) if finite.any() else None,
            "sigma_min_J_n_min": float(s.sigma_min.min()) if len(s) else None,
        }


def classify_path(
    params: PlatformParams,
    t: ArrayLike,
    poses: ArrayLike,
    *,
    capability: bool | None = False,
    parallel: bool | None = None,
) -> PathClassification:
    """Classify the poses of a path and find its singularity crossings.

    Args:
        params: Platform parameters.
        t: Sample times (n,) [s], increasing.
        poses: The poses at ``t`` (n, 6) [m, rad].
        capability: As :func:`classify_poses` (default off).
        parallel: As :func:`classify_poses` (a path of a few hundred samples
            takes milliseconds on one core: ``False`` spares the parallel
            kernel's compilation on a first run).

    Raises:
        ShapeError: ``poses`` is not (n, 6) finite numbers matching ``t``.
    """
    t = np.asarray(t, dtype=float).reshape(-1)
    X = as_batch(poses, "poses", t.size)[0]
    c = classify_poses(params, X, capability=capability, parallel=parallel)
    d = c.det
    crossings = np.flatnonzero(d[1:] * d[:-1] < 0.0).astype(np.int64)
    return PathClassification(t, c, crossings)
