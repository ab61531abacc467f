"""The command-line application: argument parsing, command discovery, error handling.

Stage of the data flow: the **CLI**, a thin layer over the Python API. Each
command lives in its own module of :mod:`stewart_l1.cli` and exposes ``NAME``,
``HELP``, ``ORDER``, ``add_arguments(parser)`` and ``run(args) -> int``; this
module discovers them. Errors of the toolkit
(:class:`~stewart_l1.exceptions.StewartL1Error`) and of the command line become
ONE line on stderr and exit code 2 (``--debug`` shows the traceback); Ctrl-C is
one line and exit code 130; a closed pipe on stdout is a quiet exit 0.
"""

from __future__ import annotations

import argparse
import ast
import functools
import importlib
import importlib.util
import os
import pkgutil
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import NoReturn

from ..exceptions import StewartL1Error
from ..io.rundir import check_run_target

__all__ = ["CommandLineParser", "build_parser", "run_cli"]

#: What a negative number looks like on the command line (argparse's own
#: pattern misses the scientific notation: ``--disturbance 0 0 -1e5 0 0 0``).
NEGATIVE_NUMBER = re.compile(r"^-(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|inf|infinity|nan)$", re.IGNORECASE)


class CommandLineParser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` with a one-line error (exit 2) and negative
    numbers in scientific notation read as values, not options."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = NEGATIVE_NUMBER

    def error(self, message: str) -> NoReturn:
        message = " ".join(message.split())
        self.exit(2, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _command_names() -> list[str]:
    package = importlib.import_module(__package__)
    return [m.name for m in pkgutil.iter_modules(package.__path__) if not m.name.startswith("_") and m.name != "app"]


def _command_modules() -> list:
    mods = [importlib.import_module(f"{__package__}.{name}") for name in _command_names()]
    mods = [m for m in mods if hasattr(m, "NAME") and hasattr(m, "run")]
    return sorted(mods, key=lambda m: (getattr(m, "ORDER", 100), m.NAME))


_LISTED = ("NAME", "HELP", "ORDER", "COMPILE_AHEAD", "COMPILE_FIRST")


@functools.cache
def _listing(module: str) -> dict[str, object] | None:
    """The literal ``NAME``, ``HELP``, ``ORDER`` (and ``COMPILE_AHEAD``) of the command module
    ``module``, read from its source without importing it (a command's imports
    are paid only when it runs); ``None`` when the source is not at hand or a
    value is not a literal (then the module is imported)."""
    spec = importlib.util.find_spec(f"{__package__}.{module}")
    try:
        source = Path(spec.origin).read_text(encoding="utf-8") if spec and spec.origin else None
        tree = ast.parse(source) if source is not None else None
    except (OSError, SyntaxError, ValueError):
        return None
    if tree is None:
        return None
    found: dict[str, object] = {}
    for node in tree.body:
        if isinstance(node, ast.Assign) and len(node.targets) == 1 and isinstance(node.targets[0], ast.Name):
            name = node.targets[0].id
            if name in _LISTED:
                try:
                    found[name] = ast.literal_eval(node.value)
                except ValueError:
                    return None
    has_run = any(isinstance(n, ast.FunctionDef) and n.name == "run" for n in tree.body)
    return found if has_run and "NAME" in found and "HELP" in found else None


class _Listed:
    """A command known by its listing only (:func:`_listing`), imported when it runs."""

    def __init__(self, module: str, listing: dict[str, object]):
        self.module = module
        self.NAME, self.HELP = listing["NAME"], listing["HELP"]
        self.ORDER = listing.get("ORDER", 100)


def _commands(argv: Sequence[str]) -> list:
    """Every command: the one ``argv`` names as its module, the others as
    listings (or modules, when their listing cannot be read from the source)."""
    out = []
    for name in _command_names():
        listing = _listing(name)
        if listing is None or listing["NAME"] in argv:
            mod = importlib.import_module(f"{__package__}.{name}")
            if hasattr(mod, "NAME") and hasattr(mod, "run"):
                out.append(mod)
        else:
            out.append(_Listed(name, listing))
    return sorted(out, key=lambda m: (getattr(m, "ORDER", 100), m.NAME))


def build_parser(argv: Sequence[str] | None = None) -> argparse.ArgumentParser:
    """The argument parser with every discovered command; with ``argv``, only
    the command that ``argv`` names is imported and given its arguments (the
    others are listed with their help, so ``--help`` and a light command pay
    for no other command's imports)."""
    parser = CommandLineParser(
        prog="stewart-l1",
        description="Model fidelity and L1 adaptive control of Stewart-Gough flight-simulator platforms.",
    )
    parser.add_argument("--debug", action="store_true", help="show full tracebacks on errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for mod in _command_modules() if argv is None else _commands(argv):
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=getattr(mod, "DESCRIPTION", mod.HELP))
        p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
        if isinstance(mod, _Listed):
            continue
        mod.add_arguments(p)
        p.set_defaults(run_command=mod.run, run_directory_option=getattr(mod, "RUN_DIRECTORY", None))
    return parser


def _interrupted(exc: BaseException) -> bool:
    """Whether ``exc`` is an interrupt, or an extension's failed initialization
    caused by one (``ImportError: initialization failed`` from a KeyboardInterrupt)."""
    seen = 0
    while exc is not None and seen < 16:
        if isinstance(exc, KeyboardInterrupt):
            return True
        exc, seen = exc.__cause__ or exc.__context__, seen + 1
    return False


def _compile_ahead(argv: Sequence[str]):
    """The background compilation of the command ``argv`` runs, when its
    source declares ``COMPILE_AHEAD`` (:mod:`stewart_l1.cli._background`:
    started before the command's imports, so that they overlap), or ``None``."""
    command = next((a for a in argv if not a.startswith("-")), None)
    for name in _command_names():
        listing = _listing(name)
        if listing is not None and listing["NAME"] == command and isinstance(listing.get("COMPILE_AHEAD"), dict):
            from ._background import start  # noqa: PLC0415 - only for a command that compiles

            first = listing.get("COMPILE_FIRST")
            return start(name, listing["COMPILE_AHEAD"], argv, first if isinstance(first, dict) else None)
    return None


def run_cli(argv: Sequence[str] | None = None) -> int:
    """Parse ``argv`` and run the command; returns the exit code. A background
    compilation the command started (:func:`_compile_ahead`) ends with it."""
    argv = list(sys.argv[1:] if argv is None else argv)
    background = None
    try:
        background = _compile_ahead(argv)
        return _run_cli(argv, background)
    except (KeyboardInterrupt, ImportError) as exc:  # (in the start of the background compilation)
        if not _interrupted(exc):
            raise
        print("stewart-l1: interrupted", file=sys.stderr)
        return 130
    finally:
        if background is not None:
            background.close()


def _run_cli(argv: list[str], background) -> int:
    try:
        parser = build_parser(argv)  # imports the command run (and pinocchio, numba): interruptible
    except (KeyboardInterrupt, ImportError) as exc:
        if not _interrupted(exc):
            raise
        print("stewart-l1: interrupted", file=sys.stderr)
        return 130
    args = parser.parse_args(argv)
    args.argv = argv
    try:
        target = getattr(args, args.run_directory_option or "", None)
        if target is not None:  # refused before any work, not after it (io.rundir)
            check_run_target(target)
        if background is not None:  # (a first run: its share of the compilation, while the children do theirs)
            background.compile_first(args)
        return int(args.run_command(args) or 0)
    except StewartL1Error as exc:
        if getattr(args, "debug", False):
            raise
        message = " ".join(str(exc).split())
        print(f"stewart-l1 {args.command}: error: {type(exc).__name__}: {message}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"stewart-l1 {args.command}: interrupted", file=sys.stderr)
        return 130
    except ImportError as exc:  # a deferred import (matplotlib, ...) the interrupt landed in
        if not _interrupted(exc):
            raise
        print(f"stewart-l1 {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # e.g. `stewart-l1 dynamics ... | head`: the reader left
        try:  # silence the interpreter's final flush of the dead pipe
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError, AttributeError):
            pass
        return 0
