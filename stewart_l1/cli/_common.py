"""Argument helpers shared by the CLI commands."""

from __future__ import annotations

import argparse
import contextlib
import math
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..io.files import dumps_json
from ..io.rundir import run_directory


def add_params_argument(parser: argparse.ArgumentParser) -> None:
    """``--params FILE|NAME``: a TOML file or a shipped set (default ``paper``)."""
    parser.add_argument(
        "--params",
        default=None,
        metavar="FILE",
        help="parameter TOML file, or a shipped set name ('paper' default, 'paper-literal', 'tsai2000', "
        "'mathworks-fsim', 'desktop-hexapod')",
    )


def add_json_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print the result as JSON")


def print_json(obj: Any) -> None:
    sys.stdout.write(dumps_json(obj))


def add_pose_argument(parser: argparse.ArgumentParser) -> None:
    """``--pose X Y Z RX RY RZ``: c.o.g. position [m] and roll-pitch-yaw [rad]."""
    parser.add_argument(
        "--pose",
        nargs=6,
        type=float,
        required=True,
        metavar=("X", "Y", "Z", "RX", "RY", "RZ"),
        help="c.o.g. position in the base frame [m] and roll-pitch-yaw [rad] (R = Rz Ry Rx)",
    )


def add_twist_argument(parser: argparse.ArgumentParser, default: list[float] | None, extra: str = "") -> None:
    """``--twist VX VY VZ WX WY WZ``: world-aligned c.o.g. velocity [m/s] and angular velocity [rad/s]."""
    parser.add_argument(
        "--twist",
        nargs=6,
        type=float,
        default=default,
        metavar=("VX", "VY", "VZ", "WX", "WY", "WZ"),
        help="world-aligned c.o.g. velocity [m/s] and angular velocity [rad/s] (default 0)" + extra,
    )


def positive_float(text: str) -> float:
    """argparse type: a finite number > 0."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a finite number > 0, got {text}")
    return value


def comma_list(text: str) -> tuple[str, ...]:
    """argparse type: a comma-separated list of names (blanks around and empty items dropped),
    at least one (``"l1, mrac"`` -> ``("l1", "mrac")``)."""
    names = tuple(n.strip() for n in text.split(",") if n.strip())
    if not names:
        raise argparse.ArgumentTypeError(f"expected a comma-separated list such as a,b, got {text!r}")
    return names


def bounded_int(low: int, high: int):
    """argparse type: an integer in ``[low, high]``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"expected an integer from {low} to {high}, got {value}")
        return value

    return parse


def _int_at_least(text: str, low: int, expected: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {expected}, got {text!r}") from None
    if value < low:
        raise argparse.ArgumentTypeError(f"expected {expected}, got {value}")
    return value


def positive_int(text: str) -> int:
    """argparse type: an integer >= 1."""
    return _int_at_least(text, 1, "a positive integer")


def nonnegative_int(text: str) -> int:
    """argparse type: an integer >= 0 (a seed)."""
    return _int_at_least(text, 0, "an integer >= 0")


@dataclass(frozen=True)
class RunOutput:
    """Where a command writes its run: ``stage`` now, ``final`` once it completes."""

    stage: Path
    final: Path

    def final_path(self, path: str | Path) -> Path:
        """Where ``path`` (written under :attr:`stage`) will be after the swap."""
        return self.final / Path(path).relative_to(self.stage)


@contextlib.contextmanager
def run_output(args: argparse.Namespace, out: str | Path, params: Any = None) -> Iterator[RunOutput]:
    """The command's run directory ``out`` (:func:`stewart_l1.io.rundir.run_directory`):
    built beside, with a manifest, swapped in when the command succeeds; it
    holds the parameter set the command ran with (``params.toml``): ``params``
    (a :class:`~stewart_l1.model.params.PlatformParams`), default the set of
    the command's ``--params`` (the shipped default without one)."""
    from ..model.params import load_params
    from ..model.run_params import run_params_text

    text = run_params_text(params if params is not None else load_params(getattr(args, "params", None)))
    with run_directory(out, args.command, getattr(args, "argv", None), params_text=text) as stage:
        yield RunOutput(stage, Path(out))


# ----------------------------------------------------------------- a platform's scenario
def add_scenario_arguments(parser: argparse.ArgumentParser, *, scenario: str | None = "step") -> None:
    """The options of a platform's scenario, the same in every command that runs
    or checks a path: ``--scenario`` (when ``scenario`` names its default),
    ``--scale``, ``--initial-pose``, ``--initial-velocity``
    (:func:`stewart_l1.sim.platform_scenario`)."""
    from ..sim.scenarios import SCENARIOS

    if scenario is not None:
        parser.add_argument(
            "--scenario", choices=SCENARIOS, default=scenario, help=f"reference scenario (default {scenario})"
        )
    parser.add_argument(
        "--scale",
        type=positive_float,
        default=None,
        metavar="S",
        help="scale every offset of the scenario from the platform's home pose (step displacement, amplitudes) "
        "by S (default: the parameter file's [scenario] scale, else 1)",
    )
    parser.add_argument(
        "--initial-pose",
        type=float,
        nargs=6,
        default=None,
        metavar=("X", "Y", "Z", "RX", "RY", "RZ"),
        help="initial pose: c.o.g. in world [m] and roll-pitch-yaw [rad] (default: the parameter file's "
        "[scenario] initial_pose, else the platform's home pose)",
    )
    parser.add_argument(
        "--initial-velocity",
        type=float,
        nargs="+",
        default=None,
        metavar="V",
        help="initial c.o.g. velocity VX VY VZ [m/s] in world, optionally followed by the Euler-angle rates "
        "RX_DOT RY_DOT RZ_DOT [rad/s] (default: the parameter file's [scenario] initial_velocity, else rest; "
        "the paper's sets: Table 2's 0 1.0 0)",
    )


def scenario_scale(args: argparse.Namespace, params: Any) -> float:
    """The scale a command runs at: ``--scale``, else the file's ``[scenario] scale``."""
    scale = getattr(args, "scale", None)
    return params.scenario.scale if scale is None else scale


def platform_scenario_from_args(args: argparse.Namespace, params: Any, name: str | None = None, **options: Any):
    """The platform's scenario of a command's options (:func:`add_scenario_arguments`).

    Raises:
        OptionError: ``--initial-velocity`` with other than 3 or 6 numbers.
        ScenarioError: a bad scenario option.
    """
    from ..exceptions import OptionError
    from ..sim.placement import platform_scenario

    velocity = getattr(args, "initial_velocity", None)
    if velocity is not None and len(velocity) not in (3, 6):
        raise OptionError(
            f"--initial-velocity takes 3 numbers (VX VY VZ) or 6 (and the Euler-angle rates), got {len(velocity)}",
            "initial_velocity",
        )
    return platform_scenario(
        params,
        name or args.scenario,
        scale=scenario_scale(args, params),
        initial_pose=getattr(args, "initial_pose", None),
        initial_velocity=velocity,
        **options,
    )


def checked_scenario(
    args: argparse.Namespace,
    platform: Any,
    duration: float | None = None,
    n: int = 501,
    *,
    name: str | None = None,
    force: bool = False,
    hint: str = "",
    **options: Any,
):
    """``(scenario, path check)`` of a command: the platform's scenario and the
    pre-check (:func:`stewart_l1.sim.require_fit`) that refuses a path that
    leaves the workspace, naming the first failing time and the largest scale
    that fits (``force``: check and report, do not refuse).

    Raises:
        PathOutOfWorkspaceError: the path does not fit and ``force`` is false.
    """
    from ..sim.placement import require_fit
    from ..sim.scenarios import check_path

    params = platform.params
    scale = scenario_scale(args, params)
    scenario = platform_scenario_from_args(args, params, name, **options)
    if force:
        return scenario, check_path(platform, scenario, duration, n)

    def build(factor: float):
        return platform_scenario_from_args(_with_scale(args, factor * scale), params, name, **options)

    return scenario, require_fit(platform, build, duration, n, scale=scale, hint=hint)


def _with_scale(args: argparse.Namespace, scale: float) -> argparse.Namespace:
    copy = argparse.Namespace(**vars(args))
    copy.scale = scale
    return copy
