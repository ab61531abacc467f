"""Running robustness studies on dask.distributed: a local cluster of worker
processes, or an existing cluster at a scheduler address, by one code path.

Stage of the data flow: spec -> **tasks on a dask cluster** (chunks of
samples, :func:`~stewart_l1.robustness.runner.run_chunk`) -> rows assembled by
sample index -> :class:`~stewart_l1.robustness.result.RobustnessStudy`.

* **Cluster**: ``workers=W`` starts a ``LocalCluster`` of ``W`` worker
  processes, one thread each, every server on 127.0.0.1 only (the
  scheduler's HTTP endpoint, and its dashboard when bokeh is installed, on
  a free loopback port);
  ``scheduler="tcp://HOST:PORT"`` connects to a running cluster (every worker
  must have the same stewart-l1 installed: checked before anything runs). An
  address where nothing answers fails within ``connect_timeout`` seconds
  with :class:`~stewart_l1.exceptions.SchedulerUnreachableError`; so does a
  scheduler without workers.
* **Tasks**: the samples are cut into chunks (several samples per task, so
  the scheduling cost per run stays small: about 4 chunks per worker, at most
  16 samples each); each chunk is one task keyed by its first sample. A
  sample's rows depend only on the spec and its index, so the result is the
  same whatever the number of workers, the chunking, the order of completion
  or the cluster.
* **Resilience**: when a worker dies, dask reruns its unfinished tasks on
  the others (a task that kills more workers than dask's
  ``distributed.scheduler.allowed-failures`` stops the study with
  :class:`~stewart_l1.exceptions.StudyError`). Results are gathered with
  ``as_completed`` into a table keyed by ``(study, first sample)``, and the
  assembly checks that every sample 0..n-1 of every study is there exactly
  once with every controller: no sample lost, none counted twice.
* **Progress**: a bar on stderr (samples done, rate, time left), and an
  optional callback per finished chunk.
* **Bounded submission**: the spec is sent to the cluster once
  (``scatter``), and at most :data:`TASKS_IN_FLIGHT_PER_WORKER` tasks per
  worker (at least :data:`MIN_TASKS_IN_FLIGHT`) are submitted ahead of the
  results: a study of a million samples holds a few dozen futures, not
  62,500 copies of its spec.
* **Interruption**: on any error or Ctrl-C the outstanding tasks are
  cancelled and the cluster closed within a few seconds: the client and a
  local cluster get bounded timeouts, and the worker processes this process
  started that are still alive are then terminated (killed if they do not
  end), so a Ctrl-C of the terminal's process group ends everything within
  5 s (the local workers never get it: they are spawned with SIGINT
  blocked, and once the cluster closes its nannies start no worker, not even
  to replace one that ended: :mod:`~stewart_l1.robustness.cluster`);
  :func:`run_study` with ``out=`` then leaves ``study.json`` with
  ``"complete": false`` and the finished samples in ``table.partial.*``,
  never a file named like a complete table (:mod:`~stewart_l1.robustness.result`).
* **Reuse**: the cluster (:func:`dask_cluster`) and the bounded submission
  (:class:`TaskWindow`) are public, for other distributed runs (the OMCT of
  :mod:`stewart_l1.cueing.omct_study`).
* **Addresses**: ``user:password@`` in a scheduler address is refused and
  never echoed (messages show ``***@``); before dask connects, the address
  must answer with dask's handshake (a length-prefixed message naming its
  pickle protocol), so a server that is not a dask scheduler (SSH, HTTP, a
  port that accepts and stays silent) is one error line within the timeout,
  without dask's retries or a ``Client.__del__`` traceback.
"""

from __future__ import annotations

import contextlib
import gc
import logging
import math
import os
import re
import socket
import struct
import sys
import tempfile
import time
import uuid
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any
from urllib.parse import urlsplit

from ..exceptions import SchedulerUnreachableError, StewartL1Error, StudyError
from ..sim.progress import ProgressBar
from .cluster import WorkerProcesses, threads_block_sigint, without_gc_diagnosis
from .result import RobustnessStudy, mark_running, save_partial
from .runner import StudySpec, refused_samples, run_chunk
from .tracker import start_resource_tracker

__all__ = [
    "StudyBatch",
    "TaskWindow",
    "chunks",
    "dask_cluster",
    "default_workers",
    "run_studies",
    "run_study",
    "tasks_in_flight",
]

#: Most samples per task (about a second of work each on the 3 s step).
MAX_CHUNK = 16
#: Chunks per worker aimed at (load balance, and little lost work when a worker dies).
CHUNKS_PER_WORKER = 4
#: Tasks submitted ahead of the results, per worker (the rest wait in this process, unsubmitted).
TASKS_IN_FLIGHT_PER_WORKER = 4
#: Fewest tasks in flight (a cluster may gain workers while the study runs).
MIN_TASKS_IN_FLIGHT = 16
#: Seconds the client and a local cluster get to close (then its worker processes are ended).
CLOSE_TIMEOUT = 1.5
#: Largest dask handshake read from a scheduler address [bytes] (dask's is ~100).
_HANDSHAKE_MAX = 1 << 16


def max_workers() -> int:
    """Most workers of a local cluster: 4 per core (more only adds start-up time and memory)."""
    return max(8, 4 * default_workers())


def default_workers() -> int:
    """The cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def chunks(n: int, size: int) -> list[range]:
    """``range(n)`` cut into consecutive chunks of at most ``size`` samples."""
    return [range(i, min(i + size, n)) for i in range(0, n, size)]


def _task(spec: StudySpec, indices: range) -> tuple[list[dict[str, Any]], str, tuple[float, float]]:
    """What a worker runs: the chunk's rows, the worker's address and its compute (wall, CPU) time [s]."""
    from distributed import get_worker

    t0, c0 = time.perf_counter(), time.thread_time()
    rows = run_chunk(spec, indices)
    try:
        where = get_worker().address
    except ValueError:  # pragma: no cover - not on a worker
        where = "local"
    return rows, where, (time.perf_counter() - t0, time.thread_time() - c0)


def _warm_up() -> str:
    """Import the package and load its compiled kernels on a worker (a 5 ms run); returns its version."""
    import stewart_l1

    from .runner import StudySpec as Spec

    spec = Spec(n=1, duration=0.005, controllers=("l1",))
    run_chunk(spec, range(1))
    return stewart_l1.__version__


def redact(address: Any) -> str:
    """``address`` as it may be shown: credentials (``user:password@``) replaced by ``***@``."""
    return re.sub(r"(?<=//)[^/@]*@", "***@", address) if isinstance(address, str) else repr(address)


def _unreachable(message: str, address: str, timeout: float) -> SchedulerUnreachableError:
    return SchedulerUnreachableError(message, redact(address), timeout)


def _recv_exactly(sock: socket.socket, n: int, deadline: float) -> bytes | None:
    buf = b""
    while len(buf) < n:
        left = deadline - time.monotonic()
        if left <= 0:
            return None
        sock.settimeout(left)
        try:
            chunk = sock.recv(n - len(buf))
        except OSError:
            return None
        if not chunk:
            return None
        buf += chunk
    return buf


def _speaks_dask(sock: socket.socket, deadline: float) -> bool:
    """Whether the peer sends dask's TCP handshake: an 8-byte length, then a
    small message (msgpack) that names its pickle protocol."""
    head = _recv_exactly(sock, 8, deadline)
    if head is None:
        return False
    for order in ("<Q", ">Q"):
        (n,) = struct.unpack(order, head)
        if 8 <= n <= _HANDSHAKE_MAX:
            body = _recv_exactly(sock, n, deadline)
            return body is not None and b"pickle-protocol" in body
    return False


def _check_address(address: str, timeout: float) -> None:
    """Fail fast (a malformed address, credentials, a refused connection, an
    unknown host, a server that is not a dask scheduler) before dask's own retries."""
    shown = redact(address)
    if not isinstance(address, str) or "://" not in address:
        raise _unreachable(f"scheduler address must look like tcp://HOST:PORT, got {shown}", address, timeout)
    try:
        parts = urlsplit(address)
    except ValueError as exc:  # e.g. an unclosed IPv6 bracket
        raise _unreachable(f"scheduler address {shown} is not a URL: {exc}", address, timeout) from None
    if "@" in parts.netloc:
        raise _unreachable(
            f"scheduler address {shown} carries credentials (user:password@): dask does not take them (a secured "
            "cluster uses TLS certificates); give tcp://HOST:PORT",
            address,
            timeout,
        )
    if parts.scheme not in ("tcp", "tls"):
        raise _unreachable(f"scheduler address scheme must be tcp or tls, got {parts.scheme!r}", address, timeout)
    try:
        host, port = parts.hostname, parts.port
    except ValueError:
        host, port = None, None
    if not host or port is None:
        raise _unreachable(f"scheduler address lacks a host or port: {shown}", address, timeout)
    deadline = time.monotonic() + timeout
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except OSError as exc:
        raise _unreachable(
            f"no dask scheduler at {shown}: {exc.strerror or exc} (waited at most {timeout:g} s)", address, timeout
        ) from None
    with sock:
        if parts.scheme != "tcp":
            return  # (TLS: the server speaks after the client's hello; dask's own timeouts apply)
        if not _speaks_dask(sock, deadline):
            raise _unreachable(
                f"something listens at {shown} but it is not a dask scheduler (no dask handshake within {timeout:g} s)",
                address,
                timeout,
            )


@dataclass
class _Connection:
    """A client, and the local cluster (with its scratch directory and the
    reaper of its worker processes) when this process started one."""

    client: Any
    workers: int
    cluster: Any = None
    scratch: tempfile.TemporaryDirectory | None = None
    reaper: WorkerProcesses | None = None

    def close(self) -> None:
        """Close within about 2 x :data:`CLOSE_TIMEOUT` s, whatever the state
        (an interrupt, a worker still starting or busy): what does not close in
        time is ended."""
        with _quiet_shutdown():
            try:
                with contextlib.suppress(Exception):
                    self.client.close(timeout=CLOSE_TIMEOUT)
                if self.cluster is not None:
                    with contextlib.suppress(Exception):
                        self.cluster.close(timeout=CLOSE_TIMEOUT)
            finally:
                _end_local_cluster(self.cluster, self.reaper)
                if self.scratch is not None:
                    self.scratch.cleanup()


#: The loggers of the event loop that report the tasks a shutdown cut short (a worker
#: still starting, a task cancelled): expected then, and not the user's business.
_LOOP_LOGGERS = ("asyncio", "tornado.application", "distributed")


@contextlib.contextmanager
def _quiet_shutdown():
    """The loop's loggers silenced while a cluster closes (the collected
    tasks' reports included), restored after."""
    loggers = [logging.getLogger(name) for name in _LOOP_LOGGERS]
    levels = [lg.level for lg in loggers]
    for lg in loggers:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        gc.collect()  # (a failed task that nobody awaited reports itself when collected)
        for lg, level in zip(loggers, levels):
            lg.setLevel(level)


def _end_local_cluster(cluster: Any, reaper: WorkerProcesses | None) -> None:
    """End the worker processes still alive, none started after (:mod:`.cluster`), and mark
    ``cluster`` closed (dask's exit handler would otherwise try again and print a traceback)."""
    if reaper is not None:
        reaper.end()
    if cluster is not None:
        from distributed.core import Status

        cluster.status = Status.closed


def _client_class() -> type:
    from distributed import Client

    class QuietClient(Client):
        """dask's Client, closed at once (no ``__del__`` traceback) when it cannot connect."""

        def __init__(self, *args: Any, **kwargs: Any) -> None:
            self._failed = False
            try:
                super().__init__(*args, **kwargs)
            except BaseException:
                self._failed = True
                with contextlib.suppress(BaseException):
                    super().close(timeout=0.1)
                raise

        def __del__(self) -> None:
            if not self._failed:
                super().__del__()

    return QuietClient


def _connect_scheduler(scheduler: str, timeout: float) -> _Connection:
    _check_address(scheduler, timeout)
    try:
        client = _client_class()(scheduler, timeout=timeout, set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - any failure to talk to it is "unreachable"
        raise _unreachable(
            f"cannot connect to the dask scheduler at {redact(scheduler)}: {type(exc).__name__}: "
            + redact(str(exc))[:300],
            scheduler,
            timeout,
        ) from None
    try:
        client.wait_for_workers(1, timeout=timeout)
    except (TimeoutError, OSError):
        client.close(timeout=CLOSE_TIMEOUT)
        raise _unreachable(
            f"the dask scheduler at {redact(scheduler)} has no workers (waited {timeout:g} s)", scheduler, timeout
        ) from None
    return _Connection(client, len(client.scheduler_info(n_workers=-1)["workers"]))


def _connect(workers: int | None, scheduler: str | None, timeout: float, wait: bool = True) -> _Connection:
    from distributed import LocalCluster

    if scheduler is not None:
        if workers is not None:
            raise StudyError("give either workers (a local cluster) or scheduler (an existing one), not both")
        return _connect_scheduler(scheduler, timeout)
    n = default_workers() if workers is None else workers
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= max_workers():
        raise StudyError(f"workers must be an integer from 1 to {max_workers()}, got {workers!r}", "workers", workers)
    scratch = tempfile.TemporaryDirectory(prefix="stewart-l1-dask-")  # the workers' files, removed with the cluster
    # (the resource tracker is this process's for its whole life: started before the reaper looks, it is
    # not one of the cluster's processes that the reaper ends; ended, it dies noisily at exit)
    start_resource_tracker()
    reaper, cluster = WorkerProcesses(), None
    try:
        with threads_block_sigint():  # (a Ctrl-C of the terminal reaches this process, which ends the workers)
            cluster = LocalCluster(
                n_workers=0,
                worker_class=reaper.nanny_class(),  # (none starts a worker once the reaper began)
                threads_per_worker=1,
                processes=True,
                host="127.0.0.1",
                dashboard_address="127.0.0.1:0",
                # (the workers are this process's children: a task's error reaches the client as its
                # exception, lost workers as a StudyError; what they log while a Ctrl-C closes the
                # cluster under them, a heartbeat to a closed scheduler, is shutdown noise)
                silence_logs=logging.CRITICAL,
                local_directory=scratch.name,
            )
            without_gc_diagnosis()  # (its scheduler's gc hook would swallow a Ctrl-C: .cluster)
        if wait:
            cluster.scale(n)
        client = _client_class()(cluster, set_as_default=False)  # (it waits for the workers the cluster has)
        if not wait:
            cluster.scale(n)  # (now: the workers start in the cluster's loop while this thread goes on)
        try:
            if wait:
                client.wait_for_workers(n, timeout=max(timeout, 60.0))
        except (TimeoutError, OSError):
            raise StudyError(f"the local cluster's {n} workers did not start within {max(timeout, 60.0):g} s") from None
    except BaseException:  # (an interrupt while the workers start: none is left behind)
        with _quiet_shutdown():
            if cluster is not None:
                with contextlib.suppress(Exception):
                    cluster.close(timeout=CLOSE_TIMEOUT)
            _end_local_cluster(cluster, reaper)
            scratch.cleanup()
        raise
    return _Connection(client, n, cluster, scratch, reaper)


def _check_workers(client) -> None:
    import stewart_l1

    try:
        versions = client.run(_warm_up)
    except StewartL1Error:
        raise
    except Exception as exc:  # noqa: BLE001 - e.g. ModuleNotFoundError on a remote worker
        raise StudyError(
            f"a dask worker cannot run stewart-l1 ({type(exc).__name__}: {exc}); install stewart-l1 "
            f"{stewart_l1.__version__} on every worker machine"
        ) from None
    wrong = {w: v for w, v in versions.items() if v != stewart_l1.__version__}
    if wrong:
        raise StudyError(
            f"dask workers run another stewart-l1 version than this client ({stewart_l1.__version__}): {wrong}"
        )


def _assemble(specs: Sequence[StudySpec], parts: dict[tuple[int, int], list[dict[str, Any]]]) -> list[list[dict]]:
    """The rows of every study in sample order, checked complete and unique."""
    out = []
    for s, spec in enumerate(specs):
        rows = [row for (k, _), chunk_rows in sorted(parts.items()) if k == s for row in chunk_rows]
        order = {c: i for i, c in enumerate(spec.controllers)}
        rows.sort(key=lambda r: (r["sample"], order[r["controller"]]))
        expected = [(i, c) for i in range(spec.n) for c in spec.controllers]
        got = [(r["sample"], r["controller"]) for r in rows]
        if got != expected:
            missing = sorted(set(expected) - set(got))
            raise StudyError(
                f"study {s}: {len(got)} rows for {len(expected)} expected (missing {missing[:5]}, "
                f"{len(got) - len(set(got))} duplicated): samples were lost or counted twice"
            )
        out.append(rows)
    return out


def run_studies(
    specs: Sequence[StudySpec],
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    progress: bool | None = None,
    on_chunk: Callable[[int, int], None] | None = None,
    chunk_size: int | None = None,
    connect_timeout: float = 10.0,
    partial: dict[tuple[int, int], list[dict[str, Any]]] | None = None,
) -> list[RobustnessStudy]:
    """Run several studies on one cluster (module docstring).

    Args:
        specs: The studies.
        workers: Worker processes of a local cluster (default: the usable cores).
        scheduler: Address of a running dask scheduler (``tcp://HOST:PORT``) instead.
        progress: Progress bar on stderr (``None``: when stderr is a terminal).
        on_chunk: Called as ``on_chunk(samples_done, samples_total)`` after every finished chunk.
        chunk_size: Samples per task (default: module docstring).
        connect_timeout: Seconds to reach the scheduler and find a worker [s].
        partial: Filled with the finished chunks' rows as they arrive (what is
            left of an interrupted study).

    Raises:
        StudyError: bad options, workers that cannot run stewart-l1, lost samples.
        SchedulerUnreachableError: nothing answers at ``scheduler``, or no workers.
    """
    t0 = time.perf_counter()
    specs = StudyBatch.check(specs, chunk_size)
    refused = [refused_samples(spec) for spec in specs]  # before the study: reported, not run
    with dask_cluster(workers, scheduler, connect_timeout) as conn:
        batch = StudyBatch(conn, specs, chunk_size=chunk_size, partial=partial, t0=t0, refused=refused)
        studies = batch.studies(progress, on_chunk, connect_timeout)
    if scheduler:
        for study in studies:
            study.info["scheduler"] = redact(scheduler)
    return studies


class StudyBatch:
    """Studies submitted to a connection (:func:`dask_cluster`) now and
    collected later (:meth:`studies`): this process may do other work while
    the cluster runs them (the reproduction's peak claim). The rows are those
    of :func:`run_studies` (a sample's rows depend only on its spec and index).

    Args:
        conn: The connection (``dask_cluster(...)``'s).
        specs: The studies.
        chunk_size: Samples per task (default: module docstring).
        partial: Filled with the finished chunks' rows as they arrive.
        t0: Start of the wall time of ``info`` (default: now).
        refused: Each study's samples refused at the start
            (:func:`~stewart_l1.robustness.runner.refused_samples`), when the
            caller has scanned them; else they are scanned when collected, while
            the cluster runs (the workers refuse them in their rows either way).
    """

    def __init__(
        self,
        conn: Any,
        specs: Sequence[StudySpec],
        *,
        chunk_size: int | None = None,
        partial: dict[tuple[int, int], list[dict[str, Any]]] | None = None,
        t0: float | None = None,
        refused: list[dict[int, str]] | None = None,
    ) -> None:
        self.specs = self.check(specs, chunk_size)
        self.t0 = time.perf_counter() if t0 is None else t0
        self.conn, self.parts, self.refused = conn, {} if partial is None else partial, refused
        self.t_ready = time.perf_counter()
        self.total = sum(s.n for s in self.specs)
        self.size = chunk_size or max(1, min(MAX_CHUNK, math.ceil(self.total / (CHUNKS_PER_WORKER * conn.workers))))
        items = ((s, c, str(c.start)) for s, spec in enumerate(self.specs) for c in chunks(spec.n, self.size))
        # (scattered once unless the workers may still be starting: a scatter would wait for them)
        scatter = conn.cluster is None or bool(conn.client.scheduler_info(n_workers=1)["workers"])
        self.runs = TaskWindow(
            conn.client, _task, self.specs, items, tasks_in_flight(conn.workers), "robustness", scatter
        )
        self.tables: list[list[dict[str, Any]]] = []  # (each study's rows in sample order, once collected)
        self.runs.start()

    @staticmethod
    def check(specs: Sequence[StudySpec], chunk_size: int | None) -> list[StudySpec]:
        """The specs as a list (:class:`~stewart_l1.exceptions.StudyError` on bad ones or a bad chunk size)."""
        specs = list(specs)
        if not specs or not all(isinstance(s, StudySpec) for s in specs):
            raise StudyError("run_studies needs one or more StudySpec")
        if chunk_size is not None and (
            isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1
        ):
            raise StudyError(f"chunk_size must be an integer >= 1, got {chunk_size!r}", "chunk_size", chunk_size)
        return specs

    def studies(
        self, progress: bool | None = None, on_chunk: Callable[[int, int], None] | None = None, patience: float = 10.0
    ) -> list[RobustnessStudy]:
        """Wait for every task (as :func:`run_studies`; ``patience``: seconds without a worker: StudyError)."""
        if self.refused is None:
            self.refused = [refused_samples(spec) for spec in self.specs]
        show = sys.stderr.isatty() if progress is None else bool(progress)
        bar = ProgressBar(self.total, show, "robustness ", unit="samples")
        done, compute, cpu, by_worker = 0, 0.0, 0.0, {}
        with contextlib.closing(self.runs):
            for (s, chunk), (rows, worker, seconds) in self.runs.results(float(patience)):
                self.parts[(s, chunk.start)] = rows
                done += len(chunk)
                compute, cpu = compute + seconds[0], cpu + seconds[1]
                by_worker[worker] = by_worker.get(worker, 0) + len(chunk)
                bar.update(done)
                if on_chunk is not None:
                    on_chunk(done, self.total)
        bar.close(done)
        tables = self.tables = _assemble(self.specs, self.parts)
        info = {
            "workers": self.conn.workers,
            "scheduler": "LocalCluster (127.0.0.1)" if self.conn.cluster is not None else "scheduler",
            "chunk_size": self.size,
            "tasks": self.runs.submitted,
            "wall_time_s": time.perf_counter() - self.t0,
            "startup_s": self.t_ready - self.t0,
            "compute_s": compute,
            "cpu_s": cpu,  # (the tasks' CPU time on their workers, summed)
            "samples_per_worker": by_worker,
            "refused_at_start": [len(r) for r in self.refused],
        }
        return [RobustnessStudy.from_rows(spec, rows, dict(info)) for spec, rows in zip(self.specs, tables)]


def tasks_in_flight(workers: int) -> int:
    """Tasks kept in flight on a cluster of ``workers`` (module docstring, bounded submission)."""
    return max(MIN_TASKS_IN_FLIGHT, TASKS_IN_FLIGHT_PER_WORKER * workers)


@contextlib.contextmanager
def dask_cluster(
    workers: int | None = None, scheduler: str | None = None, connect_timeout: float = 10.0, *, wait: bool = True
) -> Iterator[Any]:
    """A checked dask client (module docstring: cluster, addresses, interruption).

    ``workers`` starts a local cluster of that many worker processes (default:
    the usable cores) on 127.0.0.1; ``scheduler`` (``tcp://HOST:PORT``) connects
    to a running one instead. Every worker is checked to run this stewart-l1
    version, its compiled kernels loaded. Yields the connection (``.client``,
    ``.workers``: the worker count); on leaving, also on an error or Ctrl-C,
    the client and a local cluster are closed within a few seconds and the
    worker processes this process started are ended.

    ``wait=False`` (a local cluster only: this interpreter and package, not checked) yields before the
    workers have started; tasks submitted meanwhile wait for them (:class:`StudyBatch`, the reproduction).

    Raises:
        StudyError: bad options, workers that cannot run this stewart-l1.
        SchedulerUnreachableError: nothing (or no dask scheduler, or no worker) at ``scheduler``.
    """
    if not wait and scheduler is not None:
        raise StudyError("wait=False is for a local cluster (workers=), not a scheduler address", "wait")
    if not (
        isinstance(connect_timeout, int | float)
        and not isinstance(connect_timeout, bool)
        and math.isfinite(connect_timeout)
        and connect_timeout > 0
    ):
        raise StudyError(f"connect_timeout must be > 0 s, got {connect_timeout!r}", "connect_timeout")
    conn = _connect(workers, scheduler, float(connect_timeout), wait)
    try:
        if wait:
            _check_workers(conn.client)
        yield conn
    finally:
        conn.close()


class TaskWindow:
    """Tasks ``fn(shared[s], arg)`` submitted at most ``window`` at a time,
    each shared object sent to the cluster once (``scatter``), and their
    results as they finish (module docstring, bounded submission).

    Args:
        client: A dask client (:func:`dask_cluster`).
        fn: The task (importable by the workers).
        shared: The objects the tasks share (e.g. the studies' specs).
        items: ``(s, arg, label)`` per task, consumed lazily: the task's key is
            ``stewart-l1-{name}-{token}-{s}-{label}`` (labels unique per ``s``).
        window: Most tasks in flight.
        name: The kind of task, in its key.
        scatter: Send each shared object to the cluster once (default), or
            with each task (small objects, a cluster whose workers are still starting).
    """

    def __init__(
        self,
        client: Any,
        fn: Callable[..., Any],
        shared: Sequence[Any],
        items: Iterable[tuple[int, Any, str]],
        window: int,
        name: str,
        scatter: bool = True,
    ) -> None:
        self.client, self.window, self.submitted = client, window, 0
        self._fn, self._name = fn, name
        # (one copy on the cluster, not per task; else a small object with each task: a scatter waits for a worker)
        self._shared = [client.scatter(obj, hash=False) for obj in shared] if scatter else list(shared)
        self._todo = iter(items)
        self._token = uuid.uuid4().hex[:12]
        self._where: dict[Any, tuple[int, Any]] = {}
        self._flight: set[Any] = set()
        self._ac: Any = None

    def _submit(self, ac: Any) -> None:
        while len(self._flight) < self.window:
            item = next(self._todo, None)
            if item is None:
                return
            s, arg, label = item
            key = f"stewart-l1-{self._name}-{self._token}-{s}-{label}"
            fut = self.client.submit(self._fn, self._shared[s], arg, key=key)
            self._where[fut.key] = (s, arg)
            self._flight.add(fut)
            self.submitted += 1
            ac.add(fut)

    def start(self) -> None:
        """Submit the first window of tasks now (they run while this process
        does something else; :meth:`results` submits the rest)."""
        from distributed import as_completed

        if self._ac is None:
            self._ac = as_completed([], loop=self.client.loop)
            self._submit(self._ac)

    def results(self, patience: float) -> Iterator[tuple[tuple[int, Any], Any]]:
        """``((s, arg), result)`` as tasks finish, the next tasks submitted as
        results come in (:meth:`close` ends it early); stops with
        :class:`~stewart_l1.exceptions.StudyError` when the cluster has had no
        worker for ``patience`` seconds or a task killed workers repeatedly."""
        self.start()
        ac = self._ac
        for fut in _completed(self.client, ac, lambda: bool(self._flight), patience):
            self._flight.discard(fut)
            item = self._where.pop(fut.key)
            result = _result(fut)
            self._submit(ac)
            yield item, result

    def close(self) -> None:
        """Cancel the tasks still in flight (after an error or an interrupt)."""
        if self._flight:
            with contextlib.suppress(Exception):
                self.client.cancel(list(self._flight))
            self._flight.clear()


def _completed(client, ac: Any, pending: Callable[[], bool], patience: float):
    """The futures of ``ac`` as they finish (while ``pending()``), stopping with
    :class:`~stewart_l1.exceptions.StudyError` when the cluster has had no
    worker for ``patience`` seconds (an external cluster whose workers all
    left would otherwise wait forever; a local cluster restarts its own)."""
    last_check, empty_since = 0.0, None
    while pending():
        batch = ac.next_batch(block=False)
        if batch:
            yield from batch
            continue
        time.sleep(0.02)
        now = time.monotonic()
        if now - last_check < 1.0:
            continue
        last_check = now
        if client.scheduler_info(n_workers=1)["workers"]:
            empty_since = None
        elif empty_since is None:
            empty_since = now
        elif now - empty_since > patience:
            raise StudyError(f"the dask cluster has had no workers for {patience:g} s; the study stopped")


def _result(fut):
    from distributed import KilledWorker

    try:
        return fut.result()
    except KilledWorker as exc:
        raise StudyError(
            f"a chunk of samples killed dask workers repeatedly ({exc}); the study stopped (run it with "
            "workers=1 to see the failure)"
        ) from None


def run_study(
    spec: StudySpec,
    *,
    out: str | Path | None = None,
    table_format: str = "parquet",
    figures: bool = True,
    **options: Any,
) -> RobustnessStudy:
    """Run one study (options of :func:`run_studies`) and, with ``out``, write it there
    (:meth:`~stewart_l1.robustness.result.RobustnessStudy.save`): the directory
    is marked incomplete before the first task and complete after the last
    file; an interrupted study leaves only ``table.partial.*``."""
    if out is not None:
        mark_running(out, spec)
    partial: dict[tuple[int, int], list[dict[str, Any]]] = {}
    try:
        (study,) = run_studies([spec], partial=partial, **options)
    except BaseException as exc:
        if out is not None:
            save_partial(out, spec, [r for _, rows in sorted(partial.items()) for r in rows], table_format, exc)
        raise
    if out is not None:
        study.save(out, table_format=table_format, figures=figures)
    return study
