"""Studies on real dask clusters: the same table whatever the workers, the
chunking or the cluster (a LocalCluster, or a `dask scheduler` and a `dask
worker` started as separate processes on 127.0.0.1); a worker killed mid-run
loses and duplicates nothing; an unreachable scheduler fails within seconds;
an interrupted study leaves no complete-looking table."""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pandas as pd
import pytest

from stewart_l1.cli import main
from stewart_l1.exceptions import SchedulerUnreachableError, StudyError
from stewart_l1.robustness.result import load_study
from stewart_l1.robustness.runner import MAX_SAMPLES, StudySpec, run_chunk
from stewart_l1.robustness.study import StudyBatch, dask_cluster, run_studies, run_study
from stewart_l1.robustness.table import build_table
from stewart_l1.robustness.uncertainty import load_uncertainty
from tests.conftest import BannerServer

ROOT = Path(__file__).resolve().parents[2]
DASK = Path(sys.executable).parent / "dask"


@pytest.fixture(scope="module")
def spec() -> StudySpec:
    return StudySpec(load_uncertainty(), n=8, duration=0.3, seed=11)


@pytest.fixture(scope="module")
def serial(spec) -> pd.DataFrame:
    """The reference: every sample run in this process, in order, without dask."""
    return build_table(run_chunk(spec, range(spec.n)))


@pytest.fixture(scope="module")
def cluster2():
    """A local cluster of two worker processes shared by the tests that do not harm it."""
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as cluster:  # fmt: skip
        yield cluster.scheduler_address


def _same(table: pd.DataFrame, reference: pd.DataFrame) -> None:
    # Same machine, same compiled code, same inputs: equal to the last bit in practice; the tolerance
    # (1e-12 relative) only keeps the test independent of it, while a mis-assembled table (another
    # sample's row) differs by O(1).
    pd.testing.assert_frame_equal(table, reference, check_exact=False, rtol=1e-12, atol=0.0)


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


def _blocked(status_file: str) -> set[int]:
    """The signals blocked in a /proc status file's thread or process (its SigBlk bit mask)."""
    (line,) = [ln for ln in open(status_file) if ln.startswith("SigBlk:")]
    bits = int(line.split()[1], 16)
    return {k + 1 for k in range(64) if bits >> k & 1}


def _worker_processes() -> set[int]:
    """The pids of this process's multiprocessing children (dask's worker processes)."""
    import psutil

    return {c.pid for c in psutil.Process().children(recursive=True) if "spawn_main" in " ".join(c.cmdline())}


def test_same_table_whatever_the_workers_and_chunks(spec, serial, cluster2):
    # (and, while the local cluster runs: a Ctrl-C of the terminal's process group must reach this
    # process, which ends the study, and not the workers, which would print tracebacks: the cluster's
    # threads, and so the worker processes they spawn, keep SIGINT blocked while this thread does not;
    # a SIGINT ignored during the spawn instead was lost when it came then)
    seen, before = [], _worker_processes()  # (the shared cluster's workers are not the study's)

    def look(done: int, total: int) -> None:
        if Path("/proc/self/status").exists():
            seen.append([signal.SIGINT in _blocked(f"/proc/{pid}/status") for pid in _worker_processes() - before])

    one = run_studies([spec], workers=1, chunk_size=3, progress=False, on_chunk=look)[0]
    if Path("/proc/self/status").exists():
        assert seen and all(flags == [True] for flags in seen), seen
        assert signal.SIGINT not in _blocked(f"/proc/self/task/{threading.get_native_id()}/status")
    two = run_studies([spec], scheduler=cluster2, progress=False)[0]
    assert one.info["workers"] == 1 and two.info["workers"] == 2 and one.info["tasks"] == 3
    assert len(two.info["samples_per_worker"]) == 2  # both workers took part
    _same(one.table, serial)
    _same(two.table, serial)
    assert one.summary().to_dict() == two.summary().to_dict()


def test_a_worker_killed_mid_run_loses_and_duplicates_nothing(spec, serial):
    from distributed import Client, LocalCluster

    killed = {}
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as cluster, Client(cluster) as observer:  # fmt: skip

        def kill_one(done: int, total: int) -> None:
            if killed:
                return
            busy = {w: keys for w, keys in observer.processing().items() if keys}
            worker = sorted(busy)[0]  # a worker with unfinished tasks of the study
            pid = observer.run(os.getpid, workers=[worker])[worker]
            os.kill(pid, signal.SIGKILL)
            killed.update(worker=worker, pid=pid, tasks=list(busy[worker]), done=done)

        study = run_studies(
            [spec], scheduler=cluster.scheduler_address, chunk_size=1, on_chunk=kill_one, progress=False
        )[0]
    assert killed and killed["tasks"] and killed["done"] < spec.n
    _same(study.table, serial)  # every sample once, each equal to the undisturbed run
    assert sum(study.info["samples_per_worker"].values()) == spec.n


def test_real_scheduler_and_worker_processes(tmp_path, serial, spec):
    scheduler_file = tmp_path / "scheduler.json"
    procs = []

    def start(*args: str) -> subprocess.Popen:
        p = subprocess.Popen([str(DASK), *args], env=_env(), cwd=tmp_path, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL, start_new_session=True)  # fmt: skip
        procs.append(p)
        return p

    try:
        start("scheduler", "--host", "127.0.0.1", "--port", "0", "--dashboard-address", "127.0.0.1:0",
              "--scheduler-file", str(scheduler_file))  # fmt: skip
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        # a scheduler without workers: a clear error within the timeout, not a hang
        t0 = time.monotonic()
        with pytest.raises(SchedulerUnreachableError, match="no workers"):
            run_studies([spec], scheduler=address, connect_timeout=2.0, progress=False)
        assert time.monotonic() - t0 < 10
        start("worker", address, "--nthreads", "1", "--nworkers", "1", "--host", "127.0.0.1", "--no-dashboard")
        out = tmp_path / "study"
        argv = ["robustness", "--n", str(spec.n), "--duration", "0.3", "--seed", "11", "--scheduler", address,
                "--timeout", "60", "--out", str(out), "--no-plot", "--json"]  # fmt: skip
        assert main(argv) == 0
    finally:
        for p in reversed(procs):  # only the processes this test started, by their group id
            os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            p.wait(timeout=30)
    study = load_study(out)
    assert study.info["scheduler"] == address and study.info["workers"] == 1
    _same(study.table, serial)


def test_unreachable_scheduler_fails_within_seconds():
    with socket.socket() as s:  # a free port: nothing listens there
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    t0 = time.monotonic()
    with pytest.raises(SchedulerUnreachableError, match="no dask scheduler"):
        run_studies([StudySpec(n=1)], scheduler=f"tcp://127.0.0.1:{port}", connect_timeout=2.0)
    assert time.monotonic() - t0 < 3
    # something listens, but it is not a dask scheduler: dask's handshake times out
    with socket.socket() as server:
        server.bind(("127.0.0.1", 0))
        server.listen()
        t0 = time.monotonic()
        with pytest.raises(SchedulerUnreachableError, match="not a dask scheduler"):
            run_studies([StudySpec(n=1)], scheduler=f"tcp://127.0.0.1:{server.getsockname()[1]}", connect_timeout=2)
        assert time.monotonic() - t0 < 3
    for bad in ("localhost", "http://127.0.0.1:8786", "tcp://127.0.0.1"):
        with pytest.raises(SchedulerUnreachableError, match="address"):
            run_studies([StudySpec(n=1)], scheduler=bad)
    with pytest.raises(StudyError, match="not both"):
        run_studies([StudySpec(n=1)], scheduler="tcp://127.0.0.1:1", workers=2)
    with pytest.raises(StudyError, match="workers"):
        run_studies([StudySpec(n=1)], workers=0)


def test_interrupted_study_leaves_no_complete_table(tmp_path, spec, cluster2):
    out = tmp_path / "study"
    run_study(spec, out=out, scheduler=cluster2, chunk_size=4, progress=False, figures=False)  # a complete one first
    assert (out / "table.parquet").exists()

    def interrupt(done: int, total: int) -> None:
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_study(spec, out=out, scheduler=cluster2, chunk_size=4, on_chunk=interrupt, progress=False)
    desc = json.loads((out / "study.json").read_text())
    assert desc["complete"] is False and desc["status"] == "interrupted"
    assert desc["samples"] in ([0, 1, 2, 3], [4, 5, 6, 7])  # the first chunk that finished
    assert not (out / "table.parquet").exists() and (out / "table.partial.parquet").exists()
    assert not (out / "summary.json").exists()


def test_cli_interrupted_by_sigint(tmp_path):
    # The CLI writes a run directory (io.rundir): built beside --out, swapped in when complete. Interrupted,
    # it leaves the previous run untouched and nothing of its own.
    out = tmp_path / "study"
    out.mkdir()
    (out / "manifest.json").write_text(json.dumps({"kind": "stewart-l1 run directory", "files": {}}))
    (out / "previous.txt").write_text("the previous run")
    cmd = [sys.executable, "-m", "stewart_l1", "robustness", "--n", "400", "--duration", "0.5", "--workers", "1",
           "--out", str(out), "--no-progress"]  # fmt: skip
    proc = subprocess.Popen(cmd, env=_env(), cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None:  # wait until the study runs
            if list(tmp_path.glob(".study.staging-*/study.json")):
                break
            time.sleep(0.1)
        time.sleep(2.0)  # some samples run
        proc.send_signal(signal.SIGINT)
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 130, err
    assert "interrupted" in err.splitlines()[-1]
    assert sorted(p.name for p in out.iterdir()) == ["manifest.json", "previous.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["study"]  # no staging left, nothing else written


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--uncertainty", "{bad}"], "UncertaintyError"),
        (["--scheduler", "tcp://127.0.0.1:1", "--timeout", "1"], "SchedulerUnreachableError"),
        (["--controllers", "l1,pid"], "StudyError: controllers must be"),
    ],
)
def test_cli_bad_input(tmp_path, capsys, argv, message):
    if "{bad}" in argv:
        bad = tmp_path / "u.toml"
        bad.write_text("[payload.mass]\ndist = 'uniform'\nlow = -1.0\nhigh = 1.0\n")
        argv = [str(bad) if a == "{bad}" else a for a in argv]
    assert main(["robustness", *argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0]


@pytest.mark.parametrize("n", [0, -5, 1.5, float("inf"), float("nan"), MAX_SAMPLES + 1])
def test_a_study_size_out_of_range_is_refused(n):
    with pytest.raises(StudyError, match="n must be"):
        StudySpec(n=n)


def test_cli_workers_and_scheduler_are_exclusive(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["robustness", "--workers", "2", "--scheduler", "tcp://127.0.0.1:8786"])
    assert exc.value.code == 2


def test_progress_bar(spec, capsys, cluster2):
    study = run_studies([StudySpec(spec.uncertainty, n=2, duration=0.1)], scheduler=cluster2, progress=True)[0]
    assert "2/2 samples" in capsys.readouterr().err
    assert len(study.table) == 4


# ------------------------------------------------ addresses that are not a dask scheduler
@pytest.fixture
def banner_server():
    """A server that greets like SSH does (it speaks first, unlike HTTP): past a
    first-byte check, it used to reach dask's Client, which waited twice the
    timeout and left a Client.__del__ traceback."""
    with BannerServer() as server:
        yield server.address


def test_a_server_that_is_not_dask_is_refused_within_the_timeout(banner_server):
    t0 = time.monotonic()
    with pytest.raises(SchedulerUnreachableError, match="not a dask scheduler"):
        run_studies([StudySpec(n=1)], scheduler=f"tcp://{banner_server}", connect_timeout=2.0)
    assert time.monotonic() - t0 < 3.0


@pytest.mark.parametrize("address", ["tcp://user:s3cr3t@{host}", "tcp://s3cr3t@{host}"])
def test_credentials_in_the_address_are_refused_and_never_shown(tmp_path, banner_server, address, capsys):
    # Refused before any client exists (so in this process: no exit-time report to miss; the real
    # process's exit is the next test's, and the bad-input matrix runs both addresses at the fd level).
    where = address.format(host=banner_server)
    argv = ["robustness", "--n", "2", "--duration", "0.01", "--no-plot", "--scheduler", where, "--timeout", "2",
            "--out", str(tmp_path / "o")]  # fmt: skip
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert err.count("\n") == 1, err
    assert "s3cr3t" not in err + out and "***@" in err and "credentials" in err
    assert not (tmp_path / "o").exists()


def test_the_cli_refuses_a_non_dask_server_in_one_line(tmp_path, banner_server):
    cmd = [sys.executable, "-m", "stewart_l1", "robustness", "--n", "2", "--duration", "0.01", "--no-plot",
           "--scheduler", f"tcp://{banner_server}", "--timeout", "2", "--out", str(tmp_path / "o")]  # fmt: skip
    proc = subprocess.run(cmd, env=_env(), cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2 and proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert "not a dask scheduler" in proc.stderr


# ------------------------------------------------ bounded submission
def test_a_huge_study_submits_a_bounded_window(cluster2):
    """``--n 1000000`` grew the client by 1.6 GB a minute while it submitted
    62,500 tasks, each with its own copy of the spec: now the spec is sent once
    and a window of tasks is in flight, topped up as results come in."""
    from distributed import Client

    from stewart_l1.robustness.study import MIN_TASKS_IN_FLIGHT, TASKS_IN_FLIGHT_PER_WORKER

    window = max(MIN_TASKS_IN_FLIGHT, TASKS_IN_FLIGHT_PER_WORKER * 2)
    seen = []
    with Client(cluster2, set_as_default=False) as observer:

        def count(dask_scheduler=None):
            return sum(str(k).startswith("stewart-l1-robustness-") for k in dask_scheduler.tasks)

        def check(done: int, total: int) -> None:
            seen.append(observer.run_on_scheduler(count))
            if len(seen) == 5:
                raise KeyboardInterrupt  # (stop the study: a million samples would take days)

        t0 = time.monotonic()
        with pytest.raises(KeyboardInterrupt):
            run_studies([StudySpec(n=1_000_000, duration=0.005)], scheduler=cluster2, chunk_size=1, on_chunk=check)
        assert time.monotonic() - t0 < 60
        # The window in flight plus the finished chunks whose release has not reached the scheduler yet
        # (a release is an asynchronous message: 16 + 2 seen on a loaded machine); a window that grew
        # with the study would hold thousands of its 1e6 tasks by the fifth chunk.
        assert 0 < max(seen) <= 2 * window, seen
        deadline = time.monotonic() + 10  # cancelled: none of the study's tasks stays on the cluster
        while observer.run_on_scheduler(count) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert observer.run_on_scheduler(count) == 0


def test_a_batch_submitted_before_the_workers_start_equals_the_serial_table(spec, serial):
    # dask_cluster(wait=False) yields before its worker has started; the batch's tasks (the spec sent
    # with each: a scatter would wait for a worker) queue until it has, then run while this process
    # does other work (the reproduction), and the table is the serial one
    with dask_cluster(1, wait=False) as conn:
        batch = StudyBatch(conn, [spec], chunk_size=4)
        assert batch.runs.submitted == 2  # (submitted at once: the window holds them)
        (study,) = batch.studies(progress=False, patience=30.0)
    _same(study.table, serial)
    assert study.info["tasks"] == 2 and study.info["workers"] == 1


def test_not_waiting_is_for_a_local_cluster_only():
    with pytest.raises(StudyError, match="wait=False"), dask_cluster(scheduler="tcp://127.0.0.1:1", wait=False):
        pass
