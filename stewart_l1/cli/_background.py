"""Background compilation of a first run: the second core compiles the closed loop's kernels.

Stage of the data flow: the **CLI**, around a command that declares
``COMPILE_AHEAD`` (a literal in its source: job name -> the kernels whose
cache index says the cache is warm). On an empty kernel cache
(docs/performance.md, "The first run"), :func:`start` spawns one process per
job, ``python -m stewart_l1.cli._compile_child <module> <job> <argv...>``, at
the start of the command, while the command's own process imports, checks
the path and designs the controllers. Each child parses the same argv and
runs the command's ``compile_ahead(args, job)`` (:mod:`stewart_l1.sim.compile_ahead`:
a short run of the same loop), which compiles the kernels into the same
private cache. The command joins the children at its loop's first
:func:`~stewart_l1.kernels._jit.preload` and loads what they compiled.

The rules:

* only with the kernel cache enabled and private (``kernels._jit.CACHE_DIR``),
  and only when it is cold: no index of any of the job's kernels (a warm run
  spawns nothing; the check is a directory listing);
* only when a core is free: at least two, and at most their number less one
  busy over 0.1 s (``/proc/stat``, watched on a cold cache only; on a busy
  machine the child would only share the command's own share of the cores); ``STEWART_L1_COMPILE_AHEAD=on``
  spawns it whatever the load, ``off`` (or ``0``, ``no``, ``false``) never;
  ``--no-compiled`` and ``--help`` never do;
* a child writes nothing but the kernel cache (numba writes each index and
  data file to a temporary name and ``os.replace``\\ s it: a child ended at any
  moment leaves no half-written entry); its stdin, stdout and stderr are
  ``/dev/null`` (it never prints);
* a child's failure or crash is harmless: what it did not compile, the
  command compiles itself at first use;
* the command ends its children when it ends, however it ends (an error, a
  Ctrl-C: :meth:`Background.close` in the CLI's ``finally``); a child ends
  itself at once on SIGINT or SIGTERM (a terminal's Ctrl-C reaches the whole
  process group) and when its parent is gone.
"""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Mapping, Sequence

__all__ = ["ENV", "Background", "start"]

#: The environment variable that turns the background compilation off.
ENV = "STEWART_L1_COMPILE_AHEAD"
_OFF = ("0", "off", "no", "false", "none")
_ON = ("1", "on", "yes", "true", "always")
#: Arguments with which a command compiles nothing ahead (the readable paths, or no run at all).
_NEVER = ("--no-compiled", "--help", "-h")
#: Longest wait for the children at the join [s] (then they are ended: the command compiles the rest).
JOIN_TIMEOUT = 300.0


class Background:
    """The background compile processes of one command, and the jobs its own
    process runs first (``first``: while the children compile, before its own work)."""

    def __init__(self, procs: Sequence[subprocess.Popen], module: str = "", first: Sequence[str] = ()):
        self.procs = list(procs)
        self.module, self.first = module, tuple(first)

    def compile_first(self, args: object) -> None:
        """Run the command's ``compile_ahead(args, job)`` of every job in
        :attr:`first`, in this process (a failure is ignored: the command
        meets it again in its own work, and reports it there)."""
        import importlib  # noqa: PLC0415 - only for a command that compiles

        for job in self.first:
            try:
                importlib.import_module(f"{__package__}.{self.module}").compile_ahead(args, job)
            except Exception:  # noqa: BLE001, S112 - the command's own work raises it properly
                continue

    def wait(self, timeout: float = JOIN_TIMEOUT) -> None:
        """Wait for every child to end (ending those still running after ``timeout`` s)."""
        for proc in self.procs:
            try:
                proc.wait(timeout)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()

    def close(self) -> None:
        """End every child still running, now, and reap it (no orphan, no zombie)."""
        from ..kernels._jit import forget_before_preload  # noqa: PLC0415 - (imported by start already)

        forget_before_preload(self.wait)
        for proc in self.procs:
            if proc.poll() is None:
                try:
                    proc.kill()
                except OSError:  # (ended in between)
                    pass
            proc.wait()


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):  # (not on Linux)
        return os.cpu_count() or 1


#: How long :func:`_busy_cores` watches the machine [s] (a cold run only: after the cache check).
BUSY_WINDOW = 0.1


def _busy_cores(window: float = BUSY_WINDOW) -> float:
    """How many of this process's cores (its CPU affinity) every process keeps
    busy now: the non-idle share of their ``/proc/stat`` CPU times over
    ``window`` s (not the 1-minute load average, which still counts a command
    that has just ended, e.g. the ``pip install`` before a first run); the
    1-minute load average where there is no ``/proc/stat``, 0 where there is
    neither."""
    import time  # noqa: PLC0415 - a cold run only

    try:
        mine = {f"cpu{i}" for i in os.sched_getaffinity(0)}
    except (AttributeError, OSError):  # (not on Linux: every core's line)
        mine = None

    def sample() -> tuple[int, int]:
        total = idle = 0
        with open("/proc/stat", encoding="ascii") as f:
            for line in f:
                name, *fields = line.split()
                if name == "cpu" or not name.startswith("cpu") or (mine is not None and name not in mine):
                    continue
                values = [int(v) for v in fields[:8]]  # user nice system idle iowait irq softirq steal
                total, idle = total + sum(values), idle + values[3] + values[4]
        return total, idle

    try:
        total0, idle0 = sample()
        time.sleep(window)
        total1, idle1 = sample()
    except (OSError, ValueError, IndexError):
        try:
            return os.getloadavg()[0]
        except (AttributeError, OSError):
            return 0.0
    total, cores = total1 - total0, len(mine) if mine else (os.cpu_count() or 1)
    return 0.0 if total <= 0 else cores * (1.0 - (idle1 - idle0) / total)


def _mode() -> str:
    """``STEWART_L1_COMPILE_AHEAD``: ``"off"``, ``"on"`` (always) or ``"auto"``
    (unset: when a core is free, :func:`_core_free`)."""
    value = os.environ.get(ENV, "auto").strip().lower()
    return "off" if value in _OFF else "on" if value in _ON else "auto"


def _core_free() -> bool:
    """At least two cores, and at most one less than their number busy now
    (:func:`_busy_cores`): on a busy machine a child only shares the command's
    own share of the cores, and costs its imports on top."""
    return _cores() >= 2 and _busy_cores() <= _cores() - 1


def start(
    module: str,
    jobs: Mapping[str, Sequence[str]],
    argv: Sequence[str],
    first: Mapping[str, Sequence[str]] | None = None,
) -> Background | None:
    """Spawn a background compile process per job of the command module
    ``module`` (``"simulate"``) whose kernels the cache does not list yet
    (``jobs``: job name -> kernel names, :func:`~stewart_l1.kernels._jit.cache_lists`),
    or ``None`` (nothing to do: off, no private cache, a warm cache, a failure to spawn).
    ``first``: the jobs (and their kernels) this process runs itself
    (:meth:`Background.compile_first`) when a child was spawned."""
    mode = _mode()
    if not jobs or mode == "off" or any(a in _NEVER for a in argv):
        return None
    from ..kernels._jit import CACHE_DIR, before_preload, cache_enabled, cache_lists  # noqa: PLC0415 - numba

    if not cache_enabled() or CACHE_DIR is None:
        return None
    cold = [job for job, kernels in jobs.items() if not cache_lists(*kernels)]
    if not cold or (mode == "auto" and not _core_free()):  # (a warm run does not watch the machine)
        return None
    env = {**os.environ, ENV: "off", "STEWART_L1_CACHE_DIR": str(CACHE_DIR.parent)}
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    procs = []
    for job in cold:
        try:
            procs.append(
                subprocess.Popen(
                    [sys.executable, "-m", f"{__package__}._compile_child", module, job, *argv],
                    stdin=subprocess.DEVNULL,
                    stdout=subprocess.DEVNULL,
                    stderr=subprocess.DEVNULL,
                    env=env,
                    close_fds=True,
                )
            )
        except OSError:  # (no process: the command compiles everything itself)
            break
    if not procs:
        return None
    mine = [job for job, kernels in (first or {}).items() if not cache_lists(*kernels)]
    background = Background(procs, module, mine)
    before_preload(background.wait)
    return background
