"""One cueing run end to end: aircraft motion -> cueing algorithm -> L1 / MRAC
on the platform -> the simulator cue at the pilot's head -> perception ->
scores, aircraft vs simulator; and the L1-vs-MRAC comparison of the paper on it.

Stage of the data flow: the whole chain of :mod:`stewart_l1.cueing`, one
function (:func:`run_cueing`) and its result (:class:`CueingRun`: ``.summary()``,
``.comparison()``, ``.save()``, ``.plot()``); ``stewart-l1 cue`` is a thin
layer over it. :func:`compare_on_maneuvers` repeats the comparison on every
shipped manoeuvre.

* **The pilot's head** ``head`` is a point of the platform frame, relative
  to the motion reference point (the platform frame origin) [m]; the cue of
  the command (the platform following exactly, measurement (a)) and of each
  closed-loop run (measurement (b)) are taken there (:func:`.cue.simulator_cue`).
* **Limits** are the platform's own (:func:`.limits.cueing_limits`); a closed
  loop is checked at every controller tick (poses, twists of the 1 kHz
  record), the command at its own samples.
* **Scores** per run (:func:`.scores.score_cueing`): per-axis perceived
  errors, correlation, false cues; the command's tilt-coordination rate (the
  exact cue's ``max_tilt_rate_deg_s``) or, for a closed loop, the achieved
  roll/pitch rate; the leg forces of the 1 kHz record (peak, RMS, time at a
  declared force limit).
* **Comparison** (both controllers): per controller the peak and RMS leg
  force [N] (over legs and ticks), the tracking error (RMS and max, position
  [m] and angle [rad], of ``X - r`` over the ticks), the perceived-cue RMS
  error per axis and its mean over the force and the rate axes, each
  normalised by the axis's perception threshold; and the L1 reductions
  ``100 (MRAC - L1) / MRAC`` [%].

Frames: :func:`.frames.cueing_conventions` (in every JSON written).
"""

from __future__ import annotations

import dataclasses
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import CueingError
from ..io.files import write_json, write_text
from ..model.params import PlatformParams
from ..platform import Platform, load_platform
from ..sim import SimulationResult
from .base import CueingAlgorithm
from .classical import ClassicalWashout, load_classical
from .closed_loop import ClosedLoopFollower
from .command import CommandedMotion
from .config import cueing_file_kind, load_toml
from .cue import command_cue, simulator_cue
from .frames import STANDARD_GRAVITY, cueing_conventions
from .limits import CueingLimits, check_motion, cueing_limits
from .motion import AircraftMotion
from .mpc import PredictiveCueing, load_mpc
from .perception import PerceptionModel, load_perception
from .recorded import write_motion_csv
from .scores import AXES, CueingScores, score_cueing

__all__ = ["MAX_HEAD_M", "ControllerCue", "CueingRun", "compare_on_maneuvers", "make_cueing", "run_cueing"]

#: Farthest head point from the motion reference point accepted [m] (a cab is a few metres).
MAX_HEAD_M = 100.0


def make_cueing(cueing: str | Path | CueingAlgorithm, platform: Platform) -> CueingAlgorithm:
    """The cueing algorithm ``"classical"`` (SIMONA's set, the platform's
    workspace scales: :func:`.classical.load_classical`), ``"mpc"`` (within the platform's limits), a TOML file of
    either (told apart by its tables: ``[translation]`` / ``[tilt]`` classical,
    ``[horizon]`` / ``[target]`` predictive), or an algorithm already built.

    Raises:
        CueingParameterError: a bad file; CueingError: a file of neither kind.
    """
    if isinstance(cueing, CueingAlgorithm):
        return cueing
    params = platform.params
    if cueing == "classical":
        return ClassicalWashout(platform=params)
    if cueing == "mpc":
        return PredictiveCueing(platform=params)
    data = load_toml(Path(cueing), {}, "cueing parameter")
    if cueing_file_kind(data, str(cueing)) == "predictive":
        return PredictiveCueing(load_mpc(data), platform=params)
    return ClassicalWashout(load_classical(data, params))


@dataclass
class ControllerCue:
    """One controller's closed-loop run of a command.

    Attributes:
        controller: ``"l1"`` or ``"mrac"``.
        achieved: The achieved motion at the command's times (:class:`.closed_loop.ClosedLoopFollower`).
        cue: The simulator cue of the achieved motion at the head (body axes).
        scores: Its scores (limits checked at every tick; leg forces of every tick).
        result: The simulation (every tick).
    """

    controller: str
    achieved: CommandedMotion
    cue: AircraftMotion
    scores: CueingScores
    result: SimulationResult

    def tracking(self) -> dict[str, float]:
        """RMS and max of the tracking error ``X - r`` over the ticks: position [m], angle [rad]."""
        e = self.result.error
        pos, ang = np.linalg.norm(e[:, :3], axis=1), np.linalg.norm(e[:, 3:], axis=1)
        return {
            "position_rms_m": float(np.sqrt(np.mean(pos**2))),
            "position_max_m": float(pos.max()),
            "angle_rms_rad": float(np.sqrt(np.mean(ang**2))),
            "angle_max_rad": float(ang.max()),
        }

    def leg_force(self) -> dict[str, float]:
        """Peak |tau| and RMS tau over every leg and tick [N]."""
        F = self.result.leg_forces
        return {"peak_n": float(np.abs(F).max()), "rms_n": float(np.sqrt(np.mean(F**2)))}


@dataclass
class CueingRun:
    """The chain on one aircraft motion (module docstring).

    Attributes:
        aircraft: The aircraft motion (pilot station, body axes).
        algorithm: The cueing algorithm's name and parameters.
        command: Its command (MRP reference, offsets from home).
        exact_cue, exact_scores: Measurement (a): the command's cue and scores.
        runs: Controller name -> :class:`ControllerCue`.
        platform: The platform.
        limits: Its cueing limits.
        head: The pilot's head in the platform frame, relative to the MRP [m], (3,).
        perception: The perception models used.
    """

    aircraft: AircraftMotion
    algorithm: dict[str, Any]
    command: CommandedMotion
    exact_cue: AircraftMotion
    exact_scores: CueingScores
    runs: dict[str, ControllerCue]
    platform: Platform
    limits: CueingLimits
    head: NDArray[np.float64]
    perception: PerceptionModel
    info: dict[str, Any] = field(default_factory=dict)

    def comparison(self) -> dict[str, Any] | None:
        """The L1-vs-MRAC comparison (module docstring); ``None`` without both runs."""
        if not {"l1", "mrac"} <= set(self.runs):
            return None
        thr = np.concatenate([self.perception.f_threshold, self.perception.w_threshold])
        rows: dict[str, Any] = {}
        for name in ("mrac", "l1"):
            run = self.runs[name]
            norm = [run.scores.axes[a].rms_error / thr[i] for i, a in enumerate(AXES)]
            rows[name] = {
                "leg_force": run.leg_force(),
                "tracking": run.tracking(),
                "perceived_rms_error": {a: run.scores.axes[a].rms_error for a in AXES},
                "perceived_error_over_threshold": {"f": float(np.mean(norm[:3])), "omega": float(np.mean(norm[3:]))},
            }

        def red(a: float, b: float) -> float | None:
            return None if a == 0 else 100.0 * (a - b) / a

        m, l1 = rows["mrac"], rows["l1"]
        rows["l1_reduction_percent"] = {
            "peak_leg_force": red(m["leg_force"]["peak_n"], l1["leg_force"]["peak_n"]),
            "rms_leg_force": red(m["leg_force"]["rms_n"], l1["leg_force"]["rms_n"]),
            "position_rms": red(m["tracking"]["position_rms_m"], l1["tracking"]["position_rms_m"]),
            "angle_rms": red(m["tracking"]["angle_rms_rad"], l1["tracking"]["angle_rms_rad"]),
        }
        return rows

    def summary(self) -> dict[str, Any]:
        """The JSON summary: ``max_tilt_rate_deg_s`` (the command's tilt
        coordination), ``stroke_violations`` (the worst of the command and every
        closed loop), the scores of the exact cue and of each run, the comparison."""
        viol = [self.exact_scores.stroke_violations or 0]
        viol += [r.scores.stroke_violations or 0 for r in self.runs.values()]
        return {
            "aircraft": self.aircraft.to_dict(),
            "algorithm": self.algorithm,
            "platform": self.platform.params.name,
            "head_m": self.head.tolist(),
            "max_tilt_rate_deg_s": self.exact_scores.max_tilt_rate_deg_s,
            "stroke_violations": int(max(viol)),
            "command": self.command.to_dict(),
            "scores": {"exact": self.exact_scores.to_dict(), **{k: r.scores.to_dict() for k, r in self.runs.items()}},
            "tracking": {k: r.tracking() for k, r in self.runs.items()},
            "comparison": self.comparison(),
            "limits": self.limits.to_dict(),
            "info": dict(self.info),
            "conventions": cueing_conventions(),
        }

    def save(self, out_dir: str | Path, *, figures: bool = True) -> dict[str, Path]:
        """Write into ``out_dir``: ``aircraft.csv``, ``commanded.csv``,
        ``achieved_<controller>.csv`` (12 significant digits), each run's
        ``<controller>/`` (``run.npz``, ``metrics.json``, ``timing.json``: what
        ``stewart-l1 play`` reads), ``summary.json`` and, with ``figures``, the
        figures of :mod:`.figures` (``perceived.png``, ``tilt_rate.png``, ``leg_strokes.png``).

        Returns:
            Name -> written path.
        """
        out = Path(out_dir)
        written = {"aircraft": write_motion_csv(self.aircraft, out / "aircraft.csv")}
        written["commanded"] = write_text(out / "commanded.csv", _command_csv(self.command, "commanded"))
        for name, run in self.runs.items():
            written[f"achieved_{name}"] = write_text(out / f"achieved_{name}.csv", _command_csv(run.achieved, name))
            for k, p in run.result.save(out / name).items():
                written[f"{name}_{k}"] = p
        written["summary"] = write_json(out / "summary.json", self.summary())
        if figures:
            from .figures import plot_cueing

            written.update(plot_cueing(self, out))
        return written

    def plot(self, out_dir: str | Path) -> dict[str, Path]:
        """Write the figures only (:func:`.figures.plot_cueing`)."""
        from .figures import plot_cueing

        return plot_cueing(self, Path(out_dir))


def _command_csv(c: CommandedMotion, what: str) -> str:
    """A command or an achieved motion as CSV text (12 significant digits)."""
    names = ["x", "y", "z", "theta_x", "theta_y", "theta_z"]
    cols = ["t", *names, *(f"v{n}" for n in ("x", "y", "z")), "wx", "wy", "wz"]
    cols += [f"{n}_rate" for n in ("vx", "vy", "vz", "wx", "wy", "wz")]
    table = [c.t[:, None], c.pose, c.twist, c.twist_rate]
    if "leg_forces" in c.extras:
        cols += [f"leg_force_{i + 1}" for i in range(6)] + [f"error_{n}" for n in names]
        table += [c.extras["leg_forces"], c.extras["tracking_error"]]
    buf = io.StringIO()
    buf.write(f"# stewart-l1 {what} motion of the motion reference point (platform frame origin): t [s];\n")
    buf.write("# pose offset from home [m, rad] (R = Rz Ry Rx); world twist [m/s, rad/s], its rate; leg forces [N]\n")
    buf.write(",".join(cols) + "\n")
    for row in np.hstack(table):
        buf.write(",".join(f"{v + 0.0:.12g}" for v in row) + "\n")
    return buf.getvalue()


def _closed_loop(
    follower: ClosedLoopFollower,
    aircraft: AircraftMotion,
    command: CommandedMotion,
    head: NDArray[np.float64],
    limits: CueingLimits,
    model: PerceptionModel,
    tilt_limit: float,
) -> ControllerCue:
    """One controller's run, its cue at the head and its scores (module docstring)."""
    achieved = follower.follow(command)
    res = follower.result
    g = follower.platform.params.gravity
    cue = simulator_cue(achieved.t, achieved.pose, achieved.twist, achieved.twist_rate, head, g)
    p = follower.platform.params.limits
    force_limits = None if p.leg_force_min is None else (p.leg_force_min, p.leg_force_max)
    scores = score_cueing(
        aircraft,
        cue,
        model=model,
        command=achieved,
        leg_forces=res.leg_forces,
        force_limits=force_limits,
        tilt_rate_limit=tilt_limit,
        leg_force_dt=res.dt,
    )
    report = check_motion(limits, res.t, res.pose, res.twist)
    scores = dataclasses.replace(scores, limits=report)
    return ControllerCue(follower.controller, achieved, cue, scores, res)


def run_cueing(
    motion: AircraftMotion,
    cueing: str | Path | CueingAlgorithm = "classical",
    platform: Platform | PlatformParams | str | Path | None = None,
    controllers: Sequence[str] = ("l1",),
    head: ArrayLike = (0.0, 0.0, 0.0),
    *,
    perception: PerceptionModel | None = None,
    duration: float | None = None,
    **follower_options: Any,
) -> CueingRun:
    """The chain on ``motion`` (module docstring).

    Args:
        motion: Aircraft motion (:func:`.aircraft.fly_maneuver`, :func:`.recorded.read_motion_csv`).
        cueing: ``"classical"``, ``"mpc"``, a TOML file or an algorithm (:func:`make_cueing`).
        platform: A platform, its parameters, a shipped set name or a TOML path (``None``: the shipped default).
        controllers: Closed loops to run: any of ``"l1"``, ``"mrac"`` (none: measurement (a) only).
        head: The pilot's head in the platform frame, relative to the MRP [m], (3,),
            at most :data:`MAX_HEAD_M` from it.
        perception: Perception models (default the shipped set).
        duration: Cue only the first ``duration`` seconds of ``motion``.
        **follower_options: :class:`.closed_loop.ClosedLoopFollower` options
            (``plant``, ``compiled``, ``dt``, ``gamma``, ...).

    Raises:
        CueingError: a bad head point, duration or controller;
        SimulationDivergenceError: a closed loop diverged.
    """
    plat = platform if isinstance(platform, Platform) else load_platform(platform)
    h = np.asarray(head, dtype=float)
    if h.shape != (3,) or not np.isfinite(h).all() or np.abs(h).max() > MAX_HEAD_M or np.linalg.norm(h) > MAX_HEAD_M:
        raise CueingError(
            f"head: expected 3 finite numbers [m] (platform frame), at most {MAX_HEAD_M:g} m from the MRP, "
            f"got {np.array2string(np.atleast_1d(h)[:6], precision=4)}"
        )
    if duration is not None:
        if not (np.isfinite(duration) and duration > 0):
            raise CueingError(f"duration must be > 0 s, got {duration!r}")
        motion = motion.window(float(motion.t[0]), float(motion.t[0]) + float(duration))
    mca = make_cueing(cueing, plat)
    limits = mca.limits if isinstance(mca, PredictiveCueing) else cueing_limits(plat.params)
    model = perception or load_perception()
    tilt_limit = mca.params.tilt_rate_limit if isinstance(mca, ClassicalWashout) else math.radians(3.0)
    command = mca.run(motion)
    g = plat.params.gravity
    exact = command_cue(command, h, g)
    exact_scores = score_cueing(motion, exact, model=model, command=command, limits=limits, tilt_rate_limit=tilt_limit)
    runs = {}
    for name in dict.fromkeys(controllers):
        follower = ClosedLoopFollower(plat, name, **follower_options)
        runs[name] = _closed_loop(follower, motion, command, h, limits, model, tilt_limit)
    algorithm = {"name": mca.name, "parameters": mca.parameters(), "run": command.info}
    info = {
        "gravity_m_s2": g.tolist(),
        "standard_gravity_m_s2": STANDARD_GRAVITY,
        "tilt_rate_limit_deg_s": math.degrees(tilt_limit),
        "cue": "the platform's gravity; the cueing algorithm's own (standard) gravity in its tilt coordination",
    }
    return CueingRun(motion, algorithm, command, exact, exact_scores, runs, plat, limits, h, model, info)


def compare_on_maneuvers(
    platform: Platform | PlatformParams | str | Path | None = None,
    cueing: str | Path = "classical",
    maneuvers: Sequence[str] | None = None,
    duration: float | None = None,
    head: ArrayLike = (0.0, 0.0, 0.0),
    **follower_options: Any,
) -> dict[str, dict[str, Any]]:
    """The L1-vs-MRAC comparison (:meth:`CueingRun.comparison`, plus each run's
    ``stroke_violations`` and the command's ``max_tilt_rate_deg_s``) on every
    shipped manoeuvre (or those named), each flown by JSBSim at its own duration
    (or ``duration`` [s]).

    Returns:
        Manoeuvre name -> comparison.
    """
    from .aircraft import fly_maneuver, maneuver_names

    plat = platform if isinstance(platform, Platform) else load_platform(platform)
    out = {}
    for name in maneuvers or maneuver_names():
        run = run_cueing(fly_maneuver(name, duration=duration), cueing, plat, ("mrac", "l1"), head, **follower_options)
        row = run.comparison() or {}
        row["stroke_violations"] = run.summary()["stroke_violations"]
        row["max_tilt_rate_deg_s"] = run.exact_scores.max_tilt_rate_deg_s
        row["duration_s"] = run.aircraft.duration
        out[name] = row
    return out
