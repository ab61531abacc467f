"""The figures of closed-loop runs, laid out like the paper's Figs. 7 and 8.

Stage of the data flow: run records -> **figures** (``RunRecord.plot``
and ``PairedRun.plot`` delegate here).

Columns: one per run (MRAC | L1 for a comparison); rows: all six DOF of the
pose against the reference (dashed) -- x, y, z [m] and roll, pitch, yaw
``theta_x, theta_y, theta_z`` [deg] (the pose convention's roll-pitch-yaw,
``R = Rz Ry Rx``; drawn in degrees, stored in radians) -- the controller output
``u`` (task-space generalized force, the paper's "torque u" panels g/h) as its
force part ``u1..u3`` [N] and its moment part ``u4..u6`` [N m] on separate
axes, and the leg (actuator) forces [N]. Every axis has one unit. Rows share
their y-axis across columns so the two controllers compare at a glance; one
controller or two give the same rows.

Rendered with matplotlib's Agg canvas (no pyplot state, no display, imported
inside the functions that draw): :func:`run_figure` gives the
:class:`matplotlib.figure.Figure`, :func:`figure_png` its PNG bytes, and
:func:`plot_run` / :func:`plot_comparison` write it atomically
(:func:`stewart_l1.io.files.write_bytes`).
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ..exceptions import OptionError
from ..io.files import write_bytes
from .records import RunRecord

__all__ = ["ROWS", "comparison_title", "figure_png", "plot_comparison", "plot_run", "plot_runs", "run_figure"]

_LABELS = {"l1": "L1 adaptive", "mrac": "MRAC"}


def _title(name: str, result: RunRecord) -> str:
    scenario = result.metadata.get("scenario", {}).get("name", "")
    return f"{_LABELS.get(name, name)} — {scenario}" if scenario else _LABELS.get(name, name)


_DOF = {"x": 0, "y": 1, "z": 2, "theta_x": 3, "theta_y": 4, "theta_z": 5}
#: Per DOF: the axis label and the factor from the record's unit (m, rad) to the drawn one.
_AXES = {
    "x": ("x [m]", 1.0),
    "y": ("y [m]", 1.0),
    "z": ("z [m]", 1.0),
    "theta_x": ("roll theta_x [deg]", 180.0 / math.pi),
    "theta_y": ("pitch theta_y [deg]", 180.0 / math.pi),
    "theta_z": ("yaw theta_z [deg]", 180.0 / math.pi),
}
#: The channel rows: the record's array, its channels, the label of channel i (from 1), the y-axis label.
_CHANNELS = {
    "u_force": ("u", (0, 1, 2), "u{}", "u force part [N]"),
    "u_moment": ("u", (3, 4, 5), "u{}", "u moment part [N m]"),
    "leg_forces": ("leg_forces", tuple(range(6)), "leg {}", "leg force [N]"),
}
#: The rows of every run figure: the six DOF, u's two parts, the leg forces.
ROWS = ("x", "y", "z", "theta_x", "theta_y", "theta_z", "u_force", "u_moment", "leg_forces")


def run_figure(
    results: Mapping[str, RunRecord] | Sequence[tuple[str, RunRecord]],
    *,
    rows: Sequence[str] = ROWS,
    dpi: int = 110,
    title: str | None = None,
) -> Any:
    """The Fig. 7/8 layout for one or more runs (one column each), as a
    :class:`matplotlib.figure.Figure` on an Agg canvas.

    Args:
        results: ``{name: result}`` (or pairs), in column order, e.g.
            ``{"mrac": r1, "l1": r2}``.
        rows: Subset/order of :data:`ROWS` (``"x"``, ``"y"``, ``"z"``,
            ``"theta_x"``, ``"theta_y"``, ``"theta_z"``, ``"u_force"``,
            ``"u_moment"``, ``"leg_forces"``); default all.
        dpi: Resolution.
        title: Figure title.

    Raises:
        OptionError: no results, or an unknown row.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    items = list(results.items()) if isinstance(results, Mapping) else list(results)
    if not items:
        raise OptionError("no results to plot", "results")
    unknown = [row for row in rows if row not in _DOF and row not in _CHANNELS]
    if unknown:
        raise OptionError(f"unknown row {unknown[0]!r} (choose from {', '.join([*_DOF, *_CHANNELS])})", "rows")
    ncol, nrow = len(items), len(rows)
    width, height = 5.2 * ncol, 1.45 * nrow + 0.8
    fig = Figure(figsize=(width, height), dpi=dpi)
    FigureCanvasAgg(fig)
    # Fixed margins in inches (labels and titles of every panel have one size): the
    # constrained layout measured every tick label of the 18 panels, half the figure's time.
    top = 0.55 + (0.25 if title else 0.0)
    grid = {"left": 0.95 / width, "right": 1 - 0.15 / width, "bottom": 0.45 / height, "top": 1 - top / height}
    axes = fig.subplots(
        nrow, ncol, squeeze=False, sharex="col", sharey="row", gridspec_kw={**grid, "hspace": 0.45, "wspace": 0.12}
    )
    letters = "abcdefghijklmnopqrstuvwxyz"
    for c, (name, res) in enumerate(items):
        for r, row in enumerate(rows):
            ax = axes[r, c]
            _panel(ax, res, row, c == ncol - 1, r == 0)
            ax.grid(True, lw=0.3, alpha=0.6)
            ax.set_title(f"({letters[(r * ncol + c) % 26]}) {row}", fontsize=8, loc="left")
        axes[0, c].set_title(_title(name, res), fontsize=10)
        axes[-1, c].set_xlabel("t [s]")
    if title:
        fig.suptitle(title, fontsize=11)
    return fig


def _panel(ax: Any, res: RunRecord, row: str, last_column: bool, first_row: bool) -> None:
    """One panel: a pose coordinate against its reference (dashed), or the six channels of ``u`` or the leg forces."""
    t = res.t
    if row in _DOF:
        j = _DOF[row]
        ylabel, factor = _AXES[row]
        ax.plot(t, factor * res.pose[:, j], color="C0", lw=1.4, label="pose")
        ax.plot(t, factor * res.reference[:, j], color="k", lw=1.0, ls="--", label="reference")
        ax.set_ylabel(ylabel, fontsize=8)
        if last_column and first_row:
            ax.legend(loc="best", fontsize=7)
        return
    key, channels, label, ylabel = _CHANNELS[row]
    values = getattr(res, key)
    for i in channels:
        ax.plot(t, values[:, i], lw=0.9, color=f"C{i}", label=label.format(i + 1))
    ax.set_ylabel(ylabel, fontsize=8)
    if last_column:
        ax.legend(loc="upper right", fontsize=6, ncol=3)


def figure_png(results: Mapping[str, RunRecord] | Sequence[tuple[str, RunRecord]], **options: Any) -> bytes:
    """PNG bytes of :func:`run_figure` (same arguments)."""
    buf = io.BytesIO()
    run_figure(results, **options).savefig(buf, format="png")
    return buf.getvalue()


def plot_runs(
    results: Mapping[str, RunRecord] | Sequence[tuple[str, RunRecord]],
    path: str | Path,
    title: str | None = None,
    **options: Any,
) -> Path:
    """Write :func:`run_figure` of ``results`` to ``path`` (PNG, atomic)."""
    return write_bytes(path, figure_png(results, title=title, **options))


def plot_run(result: RunRecord, path: str | Path, name: str | None = None, **options: Any) -> Path:
    """Write the one-column figure of a run to ``path`` (PNG, atomic)."""
    name = name or str(result.metadata.get("controller", "run"))
    return plot_runs({name: result}, path, **options)


def comparison_title(l1: RunRecord) -> str:
    """The title of the MRAC | L1 figure of a scenario (named in the run's metadata)."""
    return "MRAC vs L1 adaptive control — " + str(l1.metadata.get("scenario", {}).get("name", ""))


def plot_comparison(mrac: RunRecord, l1: RunRecord, path: str | Path, title: str | None = None, **options: Any) -> Path:
    """Write the MRAC | L1 side-by-side figure (the paper's Fig. 7/8 layout) to ``path``."""
    return plot_runs({"mrac": mrac, "l1": l1}, path, comparison_title(l1) if title is None else title, **options)
