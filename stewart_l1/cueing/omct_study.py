"""The Objective Motion Cueing Test through the whole chain: every test at
every frequency, (a) the cueing algorithm alone and (b) its command flown by
L1 and/or MRAC on the nonlinear platform, in this process or on a dask cluster.

Stage of the data flow: :class:`OmctSpec` -> **points** (one task per test and
frequency: one run of the cueing algorithm, its cue fitted (a), its command
flown by each controller (:class:`~.closed_loop.ClosedLoopFollower`) and the
achieved motion's cue fitted (b); :func:`run_point`) -> table
(:class:`OmctStudy`, one row per test, frequency and measurement) -> checks
(:meth:`OmctStudy.summary`), Bode figures (:mod:`.omct_figures`), files.

* **Measurements** (column ``measurement``): ``"mca"`` (a), and one per
  controller (``"l1"``, ``"mrac"``) (b): the chain MCA -> inverse kinematics
  (the controllers act in task space; the legs are the plant's) -> L1 or MRAC
  -> the nonlinear plant (``plant``: the compiled virtual-work model or
  Pinocchio's, with the actuators ``actuator`` when given) -> achieved
  motion -> cue at the pilot's ``head`` (a platform-frame point relative to
  the motion reference point [m]).
* **Columns**: ``test``, ``input``, ``output``, ``k`` (frequency index),
  ``omega_rad_s``, ``measurement``, ``gain_db``, ``phase_deg`` (wrapped to
  (-180, 180]), ``residual`` (:func:`~.omct.fit_sine`), ``amplitude`` (the
  input's, in ``input_unit``), ``output_unit``; ``ref_gain_db``,
  ``ref_phase_deg``: python-control's analytic response of the cueing
  algorithm (:meth:`~.classical.ClassicalWashout.transfer_functions`; null for
  an algorithm without one); ``delta_gain_db``, ``delta_phase_deg``: this row
  minus its reference, ``delta_vs`` naming it (``"analytic"`` for (a),
  ``"mca"`` for (b): the platform and controller's share); ``settle_s``,
  ``fit_s``, ``periods``, ``start_s`` (:func:`~.omct.omct_window`);
  ``peak_leg_force_N`` and ``rms_tracking_error`` [m, rad mixed] of (b) over
  the fit; ``diverged`` and ``divergence_reason`` (a closed loop that left the
  workspace: its gain and phase are null). Nulls are ``<NA>``, never NaN.
* **Checks** (:meth:`OmctStudy.summary`): (a) against the analytic response
  within :data:`CHECK_GAIN_DB` and :data:`CHECK_PHASE_DEG` at every
  frequency; per test and controller, the first frequency where (b) - (a)
  exceeds :data:`SHARE_GAIN_DB` or :data:`SHARE_PHASE_DEG`.
* **Cluster**: :func:`~stewart_l1.robustness.study.dask_cluster` and
  :class:`~stewart_l1.robustness.study.TaskWindow`, the robustness study's
  (local cluster on 127.0.0.1 or a scheduler address, checked; bounded
  submission; Ctrl-C ends everything); ``workers=0`` runs in this process.
  The points are submitted slowest first (the lowest frequencies). A point's
  rows depend only on the spec and the point: the same table whatever the
  cluster.

Frames, units and the OMCT's inputs: :mod:`.omct` (body axes at the pilot
station, specific force ``f = a - g`` [m/s^2], rates [rad/s]).
"""

from __future__ import annotations

import json
import math
import sys
import threading
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from ..exceptions import CueingError, SimulationDivergenceError
from ..model.params import load_params, params_from_dict
from .frames import cueing_conventions
from .omct import (
    LEAD_S,
    MIN_FIT_S,
    OMCT_FREQUENCIES,
    OMCT_TESTS,
    SETTLE_S,
    measure_followers,
    omct_reference,
    omct_window,
)
from .omct_figures import (
    CHECK_GAIN_DB,
    CHECK_PHASE_DEG,
    SHARE_GAIN_DB,
    SHARE_PHASE_DEG,
    omct_summary,
    plot_omct,
    summary_markdown,
)

__all__ = [
    "CHECK_GAIN_DB",
    "CHECK_PHASE_DEG",
    "CUEING_KINDS",
    "SHARE_GAIN_DB",
    "SHARE_PHASE_DEG",
    "OmctSpec",
    "OmctStudy",
    "cueing_source",
    "load_omct",
    "run_omct_study",
    "run_point",
]

#: The cueing algorithms a spec names.
CUEING_KINDS = ("classical", "predictive")
_CONTROLLERS = ("l1", "mrac")
_PLANTS = ("virtual-work", "pinocchio")
COLUMNS = (
    "test", "input", "output", "k", "omega_rad_s", "measurement", "gain_db", "phase_deg", "residual",
    "amplitude", "input_unit", "output_unit", "ref_gain_db", "ref_phase_deg", "delta_gain_db",
    "delta_phase_deg", "delta_vs", "settle_s", "fit_s", "periods", "start_s", "peak_leg_force_N",
    "rms_tracking_error", "diverged", "divergence_reason",
)  # fmt: skip
_TEXT = ("test", "input", "output", "measurement", "input_unit", "output_unit", "delta_vs", "divergence_reason")
_INT = ("k", "periods")


def _fail(message: str) -> CueingError:
    return CueingError(message)


def _seconds(value: Any, name: str, low: float, high: float) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _fail(f"{name} must be a number of seconds, got {value!r}")
    if not low <= value <= high:
        raise _fail(f"{name} must be from {low:g} to {high:g} s, got {value!r}")
    return float(value)


@dataclass(frozen=True)
class OmctSpec:
    """An OMCT study (small and picklable: what a worker needs).

    Attributes:
        cueing: ``"classical"`` (:class:`~.classical.ClassicalWashout`) or
            ``"predictive"`` (:class:`~.mpc.PredictiveCueing`).
        cueing_params: The algorithm's parameter set as TOML-shaped data
            (``None``: the shipped set), with the platform's workspace scales.
        controllers: Controllers of measurement (b) (``"l1"``, ``"mrac"``; may be empty).
        tests: OMCT tests (default all ten, :data:`~.omct.OMCT_TESTS`).
        frequencies: Frequencies [rad/s] (default :data:`~.omct.OMCT_FREQUENCIES`).
        params: The platform as TOML-shaped data (default the shipped ``paper`` set).
        head: The pilot's head in the platform frame, relative to the motion
            reference point [m] (default 0.8 m above it: this toolkit's choice).
        plant: ``"virtual-work"`` (compiled, default) or ``"pinocchio"``.
        dt: Controller period [s].
        compiled: Compiled kernels (default) or the readable reference paths.
        settle_s, min_fit_s, lead_s: The window (:func:`~.omct.omct_window`) [s].
        actuator: Leg actuators (:class:`~stewart_l1.sim.actuator.Actuator`), or ``None`` (exact).

    Raises:
        CueingError: unknown names, duplicated entries, bad numbers.
        ParameterError: a bad platform.
    """

    cueing: str = "classical"
    cueing_params: Mapping[str, Any] | None = None
    controllers: tuple[str, ...] = _CONTROLLERS
    tests: tuple[str, ...] = tuple(OMCT_TESTS)
    frequencies: tuple[float, ...] = tuple(float(w) for w in OMCT_FREQUENCIES)
    params: Mapping[str, Any] = field(default_factory=lambda: load_params().to_dict())
    head: tuple[float, float, float] = (0.0, 0.0, 0.8)
    plant: str = "virtual-work"
    dt: float = 1e-3
    compiled: bool = True
    settle_s: float = SETTLE_S
    min_fit_s: float = MIN_FIT_S
    lead_s: float = LEAD_S
    actuator: Any = None

    def __post_init__(self) -> None:
        if self.cueing not in CUEING_KINDS:
            raise _fail(f"unknown cueing algorithm {str(self.cueing)[:40]!r} (choose from {', '.join(CUEING_KINDS)})")
        for name, allowed in (("controllers", _CONTROLLERS), ("tests", tuple(OMCT_TESTS))):
            got = tuple(getattr(self, name))
            if any(v not in allowed for v in got) or len(set(got)) < len(got):
                raise _fail(f"{name} must be distinct names from {', '.join(allowed)}, got {list(got)[:12]}")
            object.__setattr__(self, name, got)
        if not self.tests:
            raise _fail("tests must name at least one OMCT test")
        freqs = tuple(float(w) for w in np.asarray(self.frequencies, dtype=float).reshape(-1))
        if not freqs or len(freqs) > 100 or not all(math.isfinite(w) and 1e-3 <= w <= 1e3 for w in freqs):
            raise _fail(f"frequencies must be 1 to 100 values from 1e-3 to 1e3 rad/s, got {list(freqs)[:12]}")
        object.__setattr__(self, "frequencies", freqs)
        head = np.asarray(self.head, dtype=float).reshape(-1)
        if head.shape != (3,) or not np.all(np.isfinite(head)) or np.abs(head).max() > 100:
            raise _fail(f"head must be 3 finite coordinates [m] within 100 m, got {self.head!r}")
        object.__setattr__(self, "head", tuple(float(v) for v in head))
        if self.plant not in _PLANTS:
            raise _fail(f"unknown plant {str(self.plant)[:40]!r} (choose from {', '.join(_PLANTS)})")
        object.__setattr__(self, "dt", _seconds(self.dt, "dt", 1e-5, 0.1))
        for name in ("settle_s", "min_fit_s", "lead_s"):
            object.__setattr__(self, name, _seconds(getattr(self, name), name, 0.0, 1e4))
        params_from_dict(dict(self.params))  # validated here, not on every worker
        _spec_cueing(self)  # the algorithm's set too

    @property
    def platform_name(self) -> str:
        return str(dict(self.params).get("meta", {}).get("name", ""))

    def points(self) -> list[tuple[str, int]]:
        """``(test, frequency index)`` of every point, slowest first (longest window)."""
        pts = [(t, k) for t in self.tests for k in range(len(self.frequencies))]
        return sorted(pts, key=lambda p: (self.frequencies[p[1]], self.tests.index(p[0])))

    def to_dict(self) -> dict[str, Any]:
        return {
            "cueing": self.cueing,
            "cueing_params": None if self.cueing_params is None else dict(self.cueing_params),
            "controllers": list(self.controllers),
            "tests": list(self.tests),
            "frequencies_rad_s": list(self.frequencies),
            "platform": self.platform_name,
            "head_m": list(self.head),
            "plant": self.plant,
            "dt_s": self.dt,
            "compiled": self.compiled,
            "settle_s": self.settle_s,
            "min_fit_s": self.min_fit_s,
            "lead_s": self.lead_s,
            "actuator": None if self.actuator is None else self.actuator.to_dict(),
        }


def cueing_source(source: str | Path | None) -> tuple[str, dict[str, Any] | None]:
    """``(cueing, cueing_params)`` of an :class:`OmctSpec` from ``"classical"``
    (default), ``"predictive"`` (or ``"mpc"``), a shipped classical set's name, or a
    parameter TOML file (read bounded), told apart as :func:`.session.make_cueing`
    does (:func:`.config.cueing_file_kind`).

    Raises:
        CueingParameterError: a file that is missing, unreadable, too large or not TOML;
        CueingError: a file of neither kind.
    """
    from .classical import CLASSICAL_SETS
    from .config import cueing_file_kind, load_toml

    if source is None or source == "classical":
        return "classical", None
    if source in ("predictive", "mpc"):
        return "predictive", None
    data = load_toml(source, CLASSICAL_SETS, "cueing parameter")
    return cueing_file_kind(data, str(source)), data


def _spec_cueing(spec: OmctSpec) -> Any:
    """The spec's cueing algorithm for its platform (with the platform's workspace scales)."""
    from .classical import ClassicalWashout
    from .mpc import PredictiveCueing

    src = None if spec.cueing_params is None else dict(spec.cueing_params)
    if spec.cueing == "classical":
        return ClassicalWashout(src, platform=spec.platform_name or None)
    return PredictiveCueing(src, platform=params_from_dict(dict(spec.params)))


_SETUPS: dict[tuple[str, int], tuple[Any, dict[str, Any], Any]] = {}
_SETUPS_LOCK = threading.Lock()


def _setup(spec: OmctSpec) -> tuple[Any, dict[str, Any], Any]:
    """The algorithm, the followers and the analytic response of a spec, built once per
    worker thread (a Platform's Pinocchio data is not shared between threads)."""
    key = (json.dumps([spec.to_dict(), dict(spec.params)], sort_keys=True, default=str), threading.get_ident())
    with _SETUPS_LOCK:
        if key in _SETUPS:
            return _SETUPS[key]
    built = _build(spec)
    with _SETUPS_LOCK:
        if len(_SETUPS) >= 8:
            _SETUPS.pop(next(iter(_SETUPS)))
        _SETUPS[key] = built
    return built


def _build(spec: OmctSpec) -> tuple[Any, dict[str, Any], Any]:
    from ..platform import Platform
    from .closed_loop import ClosedLoopFollower

    mca = _spec_cueing(spec)
    platform = Platform(params_from_dict(dict(spec.params)))
    options: dict[str, Any] = {"record_estimates": False}  # (the adaptive estimates are not used here)
    if spec.actuator is not None:
        options["actuator"] = spec.actuator
    followers = {"mca": None}
    for c in spec.controllers:
        followers[c] = ClosedLoopFollower(platform, c, compiled=spec.compiled, plant=spec.plant, dt=spec.dt, **options)
    G = mca.transfer_functions(spec.head) if hasattr(mca, "transfer_functions") else None
    return mca, followers, G


def _wrap(deg: float) -> float:
    """An angle in (-180, 180] [deg]."""
    w = (deg + 180.0) % 360.0 - 180.0
    return 180.0 if w == -180.0 else w


def run_point(spec: OmctSpec, point: tuple[str, int]) -> list[dict[str, Any]]:
    """The rows of one test at one frequency: (a), then (b) per controller (module docstring)."""
    test, k = point
    omega = spec.frequencies[k]
    mca, followers, G = _setup(spec)
    window = omct_window(omega, spec.settle_s, None, spec.min_fit_s, spec.lead_s)
    t = OMCT_TESTS[test]
    base = {"test": test, "input": t.input, "output": t.output, "k": k, "omega_rad_s": omega}
    base.update(input_unit=t.input_unit, output_unit=t.output_unit)
    ref_g, ref_p = (math.nan, math.nan) if G is None else (float(v[0]) for v in omct_reference(G, test, omega))
    base.update(ref_gain_db=ref_g, ref_phase_deg=_wrap(ref_p) if math.isfinite(ref_p) else math.nan)
    rows, a = [], None
    for name, follower in followers.items():
        row = {**base, "measurement": name, "diverged": False, "divergence_reason": ""}
        try:
            p = measure_followers(mca, test, omega, {name: follower}, spec.head, window=window)[name]
        except SimulationDivergenceError as exc:
            row.update(diverged=True, divergence_reason=str(exc)[:300], gain_db=math.nan, phase_deg=math.nan)
            row.update(residual=math.nan, amplitude=math.nan, delta_gain_db=math.nan, delta_phase_deg=math.nan)
            row.update(delta_vs="mca", settle_s=window.settle, fit_s=window.fit_s, periods=window.periods)
            rows.append({**row, "start_s": window.start})
            continue
        row.update(gain_db=p.gain_db, phase_deg=_wrap(p.phase_deg), residual=p.residual, amplitude=p.amplitude)
        row.update({c: p.info.get(c, math.nan) for c in ("settle_s", "fit_s", "periods", "start_s")})
        row.update({c: p.info.get(c, math.nan) for c in ("peak_leg_force_N", "rms_tracking_error")})
        if name == "mca":
            a = p
            row.update(delta_vs="analytic", delta_gain_db=p.gain_db - ref_g, delta_phase_deg=_wrap(p.phase_deg - ref_p))
        else:
            row.update(delta_vs="mca", delta_gain_db=p.gain_db - a.gain_db)
            row["delta_phase_deg"] = _wrap(p.phase_deg - a.phase_deg)
        rows.append(row)
    return rows


def _task(spec: OmctSpec, point: tuple[str, int]) -> tuple[list[dict[str, Any]], str, tuple[float, float]]:
    """What a worker runs: the point's rows, the worker's address, its wall and CPU time [s]."""
    from distributed import get_worker

    t0, c0 = time.perf_counter(), time.process_time()
    rows = run_point(spec, point)
    try:
        where = get_worker().address
    except ValueError:  # pragma: no cover - not on a worker
        where = "local"
    return rows, where, (time.perf_counter() - t0, time.process_time() - c0)


def build_omct_table(rows: list[dict[str, Any]], spec: OmctSpec) -> pd.DataFrame:
    """The table of ``rows`` in the spec's test, frequency and measurement order (module docstring)."""
    order = {"mca": 0, **{c: i + 1 for i, c in enumerate(spec.controllers)}}
    tests = {t: i for i, t in enumerate(spec.tests)}
    rows = sorted(rows, key=lambda r: (tests[r["test"]], r["k"], order[r["measurement"]]))
    expected = [(t, k, m) for t in spec.tests for k in range(len(spec.frequencies)) for m in order]
    got = [(r["test"], r["k"], r["measurement"]) for r in rows]
    if got != expected:
        raise CueingError(f"the OMCT table has {len(got)} rows for {len(expected)} expected: points lost or repeated")
    df = pd.DataFrame(rows, columns=list(COLUMNS))
    for c in COLUMNS:
        if c in _TEXT:
            df[c] = df[c].astype("string")
        elif c in _INT:
            df[c] = df[c].astype("int64")
        elif c == "diverged":
            df[c] = df[c].astype(bool)
        else:
            df[c] = pd.array(df[c].to_numpy(dtype=float), dtype="Float64")  # NaN -> <NA>
    return df


def run_omct_study(
    spec: OmctSpec,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool | None = None,
    connect_timeout: float = 10.0,
    on_point: Callable[[int, int], None] | None = None,
) -> OmctStudy:
    """Run every point of ``spec`` (module docstring).

    Args:
        spec: The study.
        workers: ``0``: in this process; else worker processes of a local dask
            cluster (default: the usable cores).
        scheduler: Address of a running dask scheduler (``tcp://HOST:PORT``) instead.
        progress: Progress bar on stderr (``None``: when stderr is a terminal).
        connect_timeout: Seconds to reach the scheduler and find a worker [s].
        on_point: Called as ``on_point(points_done, points_total)`` after every point.

    Returns:
        The study; its ``info``: workers, scheduler, ``wall_time_s``, ``startup_s``
        (cluster), ``compute_s`` and ``cpu_s`` (the points' summed wall and CPU
        time on their workers: on a busy machine the CPU time is the load-independent one).

    Raises:
        CueingError: a bad spec; StudyError: bad cluster options, workers that
        cannot run stewart-l1; SchedulerUnreachableError: nothing answers at ``scheduler``.
    """
    from ..sim.progress import ProgressBar

    if not isinstance(spec, OmctSpec):
        raise CueingError("run_omct_study needs an OmctSpec")
    points = spec.points()
    show = sys.stderr.isatty() if progress is None else bool(progress)
    bar = ProgressBar(len(points), show, "omct ", unit="points")
    t0 = time.perf_counter()
    rows: list[dict[str, Any]] = []
    done, compute, cpu, info = 0, 0.0, 0.0, {}

    def record(new: list[dict[str, Any]], seconds: tuple[float, float]) -> None:
        nonlocal done, compute, cpu
        rows.extend(new)
        done, compute, cpu = done + 1, compute + seconds[0], cpu + seconds[1]
        bar.update(done)
        if on_point is not None:
            on_point(done, len(points))

    if workers == 0 and scheduler is None:
        for p in points:
            t1, c1 = time.perf_counter(), time.process_time()
            record(run_point(spec, p), (time.perf_counter() - t1, time.process_time() - c1))
        info.update(workers=0, scheduler="this process")
    else:
        info.update(_run_on_cluster(spec, points, workers, scheduler, connect_timeout, record))
    bar.close(done)
    info.update(wall_time_s=time.perf_counter() - t0, compute_s=compute, cpu_s=cpu, points=len(points))
    return OmctStudy(spec, build_omct_table(rows, spec), info)


def _run_on_cluster(
    spec: OmctSpec,
    points: list[tuple[str, int]],
    workers: int | None,
    scheduler: str | None,
    connect_timeout: float,
    record: Callable[[list[dict[str, Any]], tuple[float, float]], None],
) -> dict[str, Any]:
    """The points as tasks on a dask cluster (the robustness study's machinery)."""
    import contextlib

    from ..robustness.study import TaskWindow, dask_cluster, redact, tasks_in_flight

    t0 = time.perf_counter()
    by_worker: dict[str, int] = {}
    with dask_cluster(workers, scheduler, connect_timeout) as conn:
        startup = time.perf_counter() - t0
        items = ((0, p, f"{p[0]}-{p[1]}") for p in points)
        runs = TaskWindow(conn.client, _task, [spec], items, tasks_in_flight(conn.workers), "omct")
        with contextlib.closing(runs):
            for _, (new, worker, seconds) in runs.results(float(connect_timeout)):
                by_worker[worker] = by_worker.get(worker, 0) + 1
                record(new, seconds)
    return {
        "workers": conn.workers,
        "scheduler": redact(scheduler) if scheduler else "LocalCluster (127.0.0.1)",
        "startup_s": startup,
        "tasks": runs.submitted,
        "points_per_worker": by_worker,
    }


@dataclass
class OmctStudy:
    """A finished OMCT study (module docstring).

    Attributes:
        spec: What was run, or its ``to_dict()`` for a study read back from files.
        table: One row per test, frequency and measurement.
        info: How it ran (workers, wall and compute time [s]; varies from run to run).
    """

    spec: OmctSpec | dict[str, Any]
    table: pd.DataFrame
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def spec_dict(self) -> dict[str, Any]:
        return self.spec.to_dict() if isinstance(self.spec, OmctSpec) else dict(self.spec)

    def to_pandas(self) -> pd.DataFrame:
        """The table (a copy)."""
        return self.table.copy()

    def summary(self) -> dict[str, Any]:
        """The checks (module docstring): ``{"check_a": {...}, "controllers": {c: {test: {...}}}}``."""
        return omct_summary(self.table)

    def to_dict(self) -> dict[str, Any]:
        return {
            "spec": self.spec_dict,
            "summary": self.summary(),
            "info": self.info,
            "conventions": cueing_conventions(),
        }

    def plot(self, out_dir: str | Path) -> dict[str, Path]:
        """One Bode figure per test, (a) and (b) overlaid (:mod:`.omct_figures`)."""
        return plot_omct(self.table, out_dir)

    def save(self, out_dir: str | Path, table_format: str = "parquet", figures: bool = True) -> dict[str, Path]:
        """Write ``table.parquet`` (or ``.csv``), ``summary.json``, ``summary.md``,
        ``figures/bode_<test>.png`` and, last, ``omct.json`` (spec, info, conventions, files).

        Raises:
            OutputError: unknown format, or a file cannot be written.
        """
        from ..io.files import ensure_dir, write_json, write_text
        from ..robustness.table import write_table

        out = ensure_dir(out_dir)
        desc = {"kind": "stewart-l1 omct", **self.to_dict()}
        files = {"table": write_table(self.table, out / f"table.{table_format}", table_format, desc)}
        files["summary"] = write_json(out / "summary.json", self.summary())
        files["summary_md"] = write_text(out / "summary.md", summary_markdown(self.summary()))
        if figures:
            files.update(self.plot(out / "figures"))
        names = {k: str(Path(v).relative_to(out)) for k, v in files.items()}
        files["omct"] = write_json(out / "omct.json", {**desc, "complete": True, "files": names})
        return files


def load_omct(out_dir: str | Path) -> OmctStudy:
    """Read a study directory written by :meth:`OmctStudy.save` back.

    Raises:
        RunFileError: no readable ``omct.json``, or an unreadable table.
    """
    from ..exceptions import RunFileError

    out = Path(out_dir)
    try:
        desc = json.loads((out / "omct.json").read_text(encoding="utf-8"))
        name = desc["files"]["table"]
        path = out / Path(name).name
        if path.suffix == ".csv":
            df = pd.read_csv(path, keep_default_na=False, na_values=[""])
        else:
            df = pd.read_parquet(path)
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise RunFileError(f"{out} holds no readable OMCT study: {exc}", out) from None
    return OmctStudy(desc.get("spec", {}), df, desc.get("info", {}))
