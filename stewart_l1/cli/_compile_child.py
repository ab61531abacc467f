"""The child process of a background compilation (:mod:`stewart_l1.cli._background`).

``python -m stewart_l1.cli._compile_child <module> <job> <the command's argv...>``:
parses the argv with the command's parser and runs the command module's
``compile_ahead(args, job)``, which compiles kernels into the private cache
and writes nothing else. It never prints (its streams are ``/dev/null``), ends
at once on SIGINT or SIGTERM (their default action) and when its parent is gone;
any failure is its exit code only (harmless: the
command compiles what is missing itself).
"""

from __future__ import annotations

import os
import signal
import sys
from collections.abc import Sequence

__all__: list[str] = []


def _watch_parent(parent: int) -> None:
    """End this process when its parent is gone (the parent's death leaves no orphan compiling)."""
    import threading  # noqa: PLC0415 - the child only
    import time  # noqa: PLC0415 - the child only

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(0.2)
        os.kill(os.getpid(), signal.SIGKILL)

    threading.Thread(target=watch, daemon=True).start()


def _child(argv: Sequence[str]) -> int:
    """The child: ``<module> <job> <the command's argv...>``: parse the argv with
    the command's parser and run its ``compile_ahead(args, job)``."""
    import importlib  # noqa: PLC0415 - the child only

    for sig in (signal.SIGINT, signal.SIGTERM):  # (the default action: the process ends at once, silently)
        signal.signal(sig, signal.SIG_DFL)
    _watch_parent(os.getppid())
    module, job, *command = argv
    from .app import build_parser  # noqa: PLC0415 - after the signal handlers

    args = build_parser(command).parse_args(command)
    importlib.import_module(f"{__package__}.{module}").compile_ahead(args, job)
    return 0


if __name__ == "__main__":
    try:
        code = _child(sys.argv[1:])
    except BaseException:  # noqa: BLE001 - a failed child is harmless: the command compiles what is missing
        code = 1
    sys.exit(code)
