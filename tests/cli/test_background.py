"""The background compilation of a first run (stewart_l1.cli._background, _compile_child)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

import stewart_l1.cli._background as background
import stewart_l1.cli.simulate as simulate_cli
import stewart_l1.kernels._jit as jit
from stewart_l1.cli.app import run_cli
from stewart_l1.exceptions import SimulationSetupError

ROOT = Path(__file__).resolve().parents[2]
ARGV = ["simulate", "--controller", "both", "--duration", "0.01", "--no-plot"]

# A cold `simulate` in a fresh interpreter on an empty private cache, with the
# background compilation on: every compilation of the main process is recorded
# with whether it came after the join (numba's compile event), and the child's
# exit code.
_DRIVER = r"""
import json, sys
from numba.core import event
import stewart_l1.cli._background as bg
state = {"joined": False, "after": [], "before": 0, "children": []}
class L(event.Listener):
    def on_start(self, ev):
        pass
    def on_end(self, ev):
        d = ev.data["dispatcher"].py_func
        if state["joined"]:
            state["after"].append(f"{d.__module__}.{d.__qualname__}")
        else:
            state["before"] += 1
event.register("numba:compile", L())
wait = bg.Background.wait
def joined(self, timeout=300.0):
    wait(self, timeout)
    state["joined"] = True
    state["children"] = [p.returncode for p in self.procs]
bg.Background.wait = joined
from stewart_l1.cli import main
code = main(sys.argv[1:])
print(json.dumps({"code": code, **state}))
"""


def _env(**extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_CACHE_DIR", background.ENV)}
    return {**env, "PYTHONPATH": str(ROOT), **extra}


@pytest.fixture(scope="module")
def cold_run(tmp_path_factory):
    """One cold run (the slow part of this file: the kernels compiled once, on two processes)."""
    tmp = tmp_path_factory.mktemp("cold")
    argv = [*ARGV, "--out", str(tmp / "run")]
    proc = subprocess.run(
        [sys.executable, "-c", _DRIVER, *argv],
        env=_env(STEWART_L1_CACHE_DIR=str(tmp / "cache"), STEWART_L1_COMPILE_AHEAD="on"),  # (whatever the load)
        cwd=tmp,
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1]), tmp


def test_the_loop_loads_what_the_background_compiled(cold_run):
    """After the join, the closed loops compile nothing: every kernel they call
    is in the cache (the child's, or the main's own first share)."""
    state, tmp = cold_run
    assert state["code"] == 0
    assert state["children"] == [0]  # one child (the loop's), ended by itself
    assert state["joined"] and state["before"] > 0  # (a cold cache: the main compiled its share)
    assert state["after"] == [], state["after"]
    assert sorted(p.name for p in tmp.iterdir()) == ["cache", "run"]  # the child wrote nothing else


def test_a_warm_run_starts_no_child(cold_run, monkeypatch):
    """The probe of a warm cache: the loop's driver kernel has an index."""
    _, tmp = cold_run
    (cache,) = (tmp / "cache").iterdir()
    listed = sorted(p.name for p in cache.glob("closed_loop.pinocchio_tick-*.nbi"))
    assert listed, "the cold run left no index of the driver kernel"
    monkeypatch.setattr(jit, "CACHE_DIR", cache)
    monkeypatch.setattr(jit, "cache_enabled", lambda: True)
    monkeypatch.setattr(subprocess, "Popen", _refuse)
    assert background.start("simulate", simulate_cli.COMPILE_AHEAD, ARGV) is None


def _refuse(*args, **kwargs):
    raise AssertionError("a child process was started")


@pytest.fixture
def cold_cache(monkeypatch, tmp_path):
    """This process's cache seen as enabled and empty (an empty private directory)."""
    cache = tmp_path / "kernels-x"
    cache.mkdir(mode=0o700)
    monkeypatch.setattr(jit, "CACHE_DIR", cache)
    monkeypatch.setattr(jit, "cache_enabled", lambda: True)
    monkeypatch.setenv(background.ENV, "on")
    return cache


def test_no_child_without_a_cache_or_when_switched_off(cold_cache, monkeypatch):
    monkeypatch.setattr(subprocess, "Popen", _refuse)
    monkeypatch.setattr(jit, "cache_enabled", lambda: False)
    assert background.start("simulate", simulate_cli.COMPILE_AHEAD, ARGV) is None
    monkeypatch.setattr(jit, "cache_enabled", lambda: True)
    for off in ("off", "0", "no"):
        monkeypatch.setenv(background.ENV, off)
        assert background.start("simulate", simulate_cli.COMPILE_AHEAD, ARGV) is None
    monkeypatch.setenv(background.ENV, "auto")  # (the default: a busy machine, or one core, has no core to spare)
    monkeypatch.setattr(background, "_busy_cores", lambda: 8.0)
    assert background.start("simulate", simulate_cli.COMPILE_AHEAD, ARGV) is None
    monkeypatch.setattr(background, "_busy_cores", lambda: 0.0)
    monkeypatch.setattr(background, "_cores", lambda: 1)
    assert background.start("simulate", simulate_cli.COMPILE_AHEAD, ARGV) is None
    monkeypatch.setenv(background.ENV, "on")
    assert background.start("simulate", simulate_cli.COMPILE_AHEAD, [*ARGV, "--no-compiled"]) is None


def test_by_default_a_child_when_a_core_is_free(cold_cache, monkeypatch):
    sleepers = _Sleepers()
    monkeypatch.setattr(subprocess, "Popen", sleepers)
    monkeypatch.setenv(background.ENV, "auto")
    monkeypatch.setattr(background, "_busy_cores", lambda: 0.5)
    monkeypatch.setattr(background, "_cores", lambda: 2)
    started = background.start("simulate", simulate_cli.COMPILE_AHEAD, ARGV)
    try:
        assert started is not None and len(sleepers.procs) == 1
    finally:
        if started is not None:
            started.close()
    assert sleepers.procs[0].returncode == -signal.SIGKILL


class _Sleepers:
    """``subprocess.Popen`` that starts a sleeping Python instead of the compile child."""

    def __init__(self):
        self.procs = []
        self.popen = subprocess.Popen

    def __call__(self, args, **kwargs):
        assert args[1:3] == ["-m", "stewart_l1.cli._compile_child"] and kwargs["stdout"] == subprocess.DEVNULL
        proc = self.popen([sys.executable, "-c", "import time; time.sleep(120)"], **kwargs)
        self.procs.append(proc)
        return proc


@pytest.mark.parametrize(
    ("error", "code"), [(SimulationSetupError("boom", "x"), 2), (KeyboardInterrupt(), 130)], ids=["error", "ctrl-c"]
)
def test_the_child_ends_with_the_command(cold_cache, monkeypatch, capsys, tmp_path, error, code):
    """An error or an interrupt in the command ends its child at once: the
    CLI's one line and exit code as without it, no process left."""
    sleepers = _Sleepers()
    monkeypatch.setattr(subprocess, "Popen", sleepers)
    monkeypatch.setattr(background.Background, "compile_first", lambda self, args: None)

    def fail(args):
        assert sleepers.procs and sleepers.procs[0].poll() is None  # (running while the command works)
        raise error

    monkeypatch.setattr(simulate_cli, "run", fail)
    t0 = time.monotonic()
    assert run_cli([*ARGV, "--out", str(tmp_path / "run")]) == code
    assert time.monotonic() - t0 < 30.0  # (ended, not waited for: the sleeper sleeps 120 s)
    assert [p.returncode for p in sleepers.procs] == [-signal.SIGKILL]
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err


def test_the_child_ends_silently_on_sigint(tmp_path):
    """A terminal's Ctrl-C reaches the child too: it ends at once and prints nothing."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "stewart_l1.cli._compile_child", "simulate", "loop", *ARGV],
        env=_env(STEWART_L1_CACHE_DIR=str(tmp_path / "cache")),
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    time.sleep(1.5)  # (inside its imports or its compilation: both end silently)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=10)
    assert proc.returncode in (1, -signal.SIGINT), (proc.returncode, err)
    assert out == "" and err == ""


def test_busy_cores_sees_a_busy_loop():
    """The machine's busy cores now, from /proc/stat: a process spinning for the
    window adds about one core (bounds: the window is 0.1 s of 100 Hz ticks, so
    +-10 % per core, and the rest of the machine may be anything from 0 to the
    other cores)."""
    import multiprocessing

    if not os.path.exists("/proc/stat"):
        pytest.skip("no /proc/stat")
    idle = background._busy_cores(0.3)
    ctx = multiprocessing.get_context("fork")
    stop = ctx.Event()
    spinner = ctx.Process(target=_spin, args=(stop,))
    spinner.start()
    try:
        busy = background._busy_cores(0.3)
    finally:
        stop.set()
        spinner.join(5)
    cores = os.cpu_count() or 1
    assert 0.0 <= idle <= cores + 0.1 and 0.0 <= busy <= cores + 0.1
    assert busy >= 0.8  # (the spinner alone)


def _spin(stop):
    while not stop.is_set():
        pass
