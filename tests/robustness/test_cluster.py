"""The local cluster's worker processes: the start gate and the reaper (stewart_l1.robustness.cluster)."""

from __future__ import annotations

import gc
import logging
import time

import psutil

from stewart_l1.robustness.cluster import WorkerProcesses, threads_block_sigint, without_gc_diagnosis
from stewart_l1.robustness.tracker import start_resource_tracker


def dask_gc_hooks() -> list:
    return [cb for cb in gc.callbacks if getattr(cb, "__module__", "").startswith("distributed")]


def test_a_nanny_starts_no_worker_once_the_reaper_began():
    """The race CI showed: a Ctrl-C cut the cluster's close short (dask's close fails at once when the
    interrupt comes while the client waits for the workers), so a nanny still ran when the reaper ended
    its worker, and dask's nanny started another one after the reaper's last look; this process then
    exited under that child's start-up (a traceback after the one-line message, an orphan). Here the
    nanny is left running on purpose: its restart must be refused, and no child be left."""
    from distributed import LocalCluster
    from distributed.core import Status

    start_resource_tracker()  # (this process's, before the reaper looks: not one of the cluster's)
    before = {c.pid for c in psutil.Process().children(recursive=True)}
    procs = WorkerProcesses()

    def new() -> set[int]:
        return {c.pid for c in psutil.Process().children(recursive=True)} - before

    with threads_block_sigint():
        cluster = LocalCluster(
            n_workers=1,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address="127.0.0.1:0",
            silence_logs=logging.CRITICAL,
            worker_class=procs.nanny_class(),
        )
    try:
        # (and this process keeps no gc callback of dask's scheduler: CPython reports an exception
        # raised in one as ignored, so a Ctrl-C that landed there was lost and the command ran on)
        assert dask_gc_hooks(), "dask's scheduler no longer hooks the gc: drop without_gc_diagnosis"
        without_gc_diagnosis()
        assert dask_gc_hooks() == []
        (nanny,) = cluster.workers.values()
        assert nanny.status == Status.running
        worker = nanny.process.pid
        procs.end()  # (the cluster is not closed: its nanny runs, as after an interrupted close)
        assert not psutil.pid_exists(worker) or psutil.Process(worker).status() == psutil.STATUS_ZOMBIE
        deadline = time.monotonic() + 60  # (generous: the nanny reacts through the cluster's event loop)
        while procs.refused == 0 and not new() and time.monotonic() < deadline:
            time.sleep(0.02)  # until the nanny, seeing its worker end, tried to start another
        assert procs.refused == 1 and new() == set()  # refused; (without the gate: a new worker here)
    finally:
        cluster.close(timeout=10)
