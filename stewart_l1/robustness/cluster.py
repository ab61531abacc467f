"""The worker processes of a local dask cluster: how they start and how they end (private helper of :mod:`.study`).

Stage of the data flow: robustness studies (the local cluster's processes).

A local cluster runs its scheduler and its nannies in this process, in the
cluster's event-loop thread; each nanny starts one worker process, and
starts another when that one dies. Three rules make a Ctrl-C end them all,
quietly, within a few seconds:

* **Signal mask** (:func:`threads_block_sigint`): the cluster's threads, and
  so the worker processes they spawn, keep SIGINT blocked, so a Ctrl-C of the
  terminal's process group reaches only this process, which ends the workers.
* **Start gate** (:meth:`WorkerProcesses.nanny_class`): once the cluster
  closes, its nannies start no worker process, not even to replace one that
  died. Without it, a nanny still running when the reaper ended its worker
  (the cluster's close cut short by the interrupt: dask's ``close`` fails at
  once when the interrupt came while the client waited for the workers, and
  times out when they are busy) started a new one after the reaper's last look;
  this process then exited under that child's start-up, which printed a
  traceback after the one-line interrupt message (``EOFError`` reading its
  preparation data, or ``FileNotFoundError`` rebuilding a semaphore already
  unlinked) and was left an orphan (measured, a worker delayed so that the
  interrupt came while one nanny ran and the other started: a start after
  the reaper's last look in 4 of 4 traced runs, a traceback in 2 of 24; in
  CI, 3 of 6 runs on two pytest workers).
* **No garbage-collector hook** (:func:`without_gc_diagnosis`): dask's
  scheduler, which runs in this process, hooks a diagnosis into the garbage
  collector; a Ctrl-C whose ``KeyboardInterrupt`` was raised inside that hook
  was swallowed by the interpreter (an exception in a gc callback is only
  reported as ignored), so the interrupt was lost and the command ran on
  (measured: 3 of 10 ``reproduce`` runs interrupted during a cold compile
  still ran 30 s later, each interrupt raised in that hook).
* **Reaper** (:meth:`WorkerProcesses.end`): with the gate closed, it ends the
  children this process started since the cluster was created (terminate,
  then kill), and looks again while a nanny's start is still in flight, until
  no child is alive and no start can come; :data:`END_PATIENCE` bounds it.
"""

from __future__ import annotations

import asyncio
import contextlib
import signal
import threading
import time
from typing import Any

from .tracker import start_resource_tracker

__all__ = ["END_PATIENCE", "WorkerProcesses", "threads_block_sigint", "without_gc_diagnosis"]

#: Longest time [s] :meth:`WorkerProcesses.end` waits for the nannies' starts in flight to end.
END_PATIENCE = 2.0
#: How often [s] the reaper looks again while a start is in flight.
_LOOK_EVERY = 0.05


@contextlib.contextmanager
def threads_block_sigint():
    """SIGINT blocked in this thread while the local cluster starts its threads. A thread inherits
    its creator's signal mask, and a process the mask of the thread that forks it, across ``exec``:
    the cluster's event-loop thread (and every worker process it spawns) keeps SIGINT blocked, so a
    Ctrl-C of the terminal's process group never reaches the workers (nor prints their tracebacks);
    this process's main thread gets it, and ends them. A SIGINT while the cluster starts is held
    pending, not lost: delivered when the block ends. (Ignoring SIGINT instead dropped a Ctrl-C
    that came in that window: the study ran on.) The resource tracker is started first, here:
    started later from the loop thread, it would unblock SIGINT there. A no-op outside the main
    thread or without POSIX thread masks."""
    if threading.current_thread() is not threading.main_thread() or not hasattr(signal, "pthread_sigmask"):
        yield
        return
    start_resource_tracker()
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def without_gc_diagnosis() -> None:
    """Remove dask's garbage-collector diagnosis (log lines on full collections) from this process,
    where a local cluster's scheduler installed it (module docstring: an interrupt raised inside it
    was lost). The workers keep theirs; a scheduler's close still finds its count consistent."""
    from distributed.gc import disable_gc_diagnosis

    disable_gc_diagnosis(force=True)


class WorkerProcesses:
    """The child processes this process starts from now on (a local cluster's workers): their start
    gate, open until :meth:`end`, and their end (module docstring)."""

    def __init__(self) -> None:
        import psutil

        self._me = psutil.Process()
        self._before = {c.pid for c in self._me.children(recursive=True)}
        self._cond = threading.Condition()
        self._open = True
        self._starting = 0
        #: Worker-process starts the gate refused (a nanny's, after :meth:`end` began).
        self.refused = 0

    def nanny_class(self) -> type:
        """A dask ``Nanny`` whose worker-process starts (the first one and every restart) pass this
        gate: while it is open, as dask's; once :meth:`end` began, none (the start reports
        ``Status.failed``, what a start reports when its process died)."""
        from distributed import Nanny
        from distributed.core import Status

        gate = self

        class GatedNanny(Nanny):
            async def instantiate(self) -> Status:
                if not gate._enter():
                    return Status.failed
                start = asyncio.ensure_future(super().instantiate())
                start.add_done_callback(gate._left)
                # (cancelled, e.g. by the nanny's close, the start runs on: the gate counts it until it ends)
                return await asyncio.shield(start)

        return GatedNanny

    def _enter(self) -> bool:
        with self._cond:
            if not self._open:
                self.refused += 1
                return False
            self._starting += 1
            return True

    def _left(self, start: asyncio.Future) -> None:
        with self._cond:
            self._starting -= 1
            self._cond.notify_all()
        if not start.cancelled():
            start.exception()  # (retrieved: a start that failed after its caller went is not logged at exit)

    def _new(self) -> list[Any]:
        return [c for c in self._me.children(recursive=True) if c.pid not in self._before]

    def end(self, grace: float = 1.0, patience: float = END_PATIENCE) -> None:
        """Close the gate, then end the children started since (terminate; kill those alive after
        ``grace`` s) and look again while a nanny's start is in flight (a start ends when its process
        is up or has died), until none is alive and none can start, or ``patience`` s have passed."""
        import psutil

        with self._cond:
            self._open = False
        deadline = time.monotonic() + patience
        while True:
            with self._cond:  # (read before the look: a start that ended had spawned its process before it)
                settled = self._starting == 0
            try:
                new = self._new()
            except psutil.Error:
                return
            if new:
                _terminate(new, grace)
            elif settled:
                return  # none alive, none starting, none can start
            if time.monotonic() >= deadline:
                return
            if not new:
                with self._cond:
                    self._cond.wait(min(_LOOK_EVERY, deadline - time.monotonic()))


def _terminate(processes: list[Any], grace: float) -> None:
    import psutil

    for child in processes:
        with contextlib.suppress(psutil.Error):
            child.terminate()
    _, alive = psutil.wait_procs(processes, timeout=grace)
    for child in alive:
        with contextlib.suppress(psutil.Error):
            child.kill()
    psutil.wait_procs(alive, timeout=grace)
