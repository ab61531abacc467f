"""The OMCT through the whole chain: the window, the closed loop's lead, the
table and its checks, the files, the distributed path (a `dask scheduler` and
a `dask worker` process on 127.0.0.1) and the command line's bad input."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from stewart_l1.cli import main
from stewart_l1.cueing import (
    CommandedMotion,
    measure_followers,
    measure_omct,
    omct_input,
    omct_window,
)
from stewart_l1.cueing.closed_loop import ClosedLoopFollower
from stewart_l1.cueing.omct_figures import omct_summary
from stewart_l1.cueing.omct_study import COLUMNS, OmctSpec, cueing_source, load_omct, run_omct_study
from stewart_l1.cueing.session import make_cueing
from stewart_l1.exceptions import CueingError

ROOT = Path(__file__).resolve().parents[2]
DASK = Path(sys.executable).parent / "dask"
HEAD = (0.0, 0.0, 0.8)


def test_the_window_is_whole_periods():
    for w in (0.1, 0.398, 1.0, 15.85):
        win = omct_window(w)
        P = 2 * math.pi / w
        assert win.settle >= max(40.0, 2 * P) - 1e-9 and win.settle / P == pytest.approx(round(win.settle / P))
        assert win.fit_s >= min(10.0, P) - 1e-9 and win.periods == max(1, math.ceil(10.0 / P - 1e-9))
        assert win.start == pytest.approx(win.settle - 5.0)
    assert omct_window(1.0, periods=3).periods == 3
    for bad in ({"omega": 0.0}, {"omega": float("nan")}, {"omega": 1.0, "periods": 0}, {"omega": 1.0, "lead_s": -1}):
        with pytest.raises(CueingError):
            omct_window(**bad)


class _Clip:
    """A follower whose pitch saturates at +-limit [rad] (a stand-in for a stroke limit)."""

    def __init__(self, limit: float) -> None:
        self.limit = limit

    def follow(self, c: CommandedMotion) -> CommandedMotion:
        pose = c.pose.copy()
        pose[:, 4] = np.clip(pose[:, 4], -self.limit, self.limit)
        twist = np.gradient(pose, c.t, axis=0)
        return CommandedMotion(c.t, pose, twist, np.gradient(twist, c.t, axis=0), c.status)


def test_a_saturation_shows_in_the_residual(classical_paper):
    mca = classical_paper
    w = 1.0
    exact = measure_omct(mca, "q-q", w, settle_s=15.0)
    win = omct_window(w, settle_s=15.0)
    pitch = mca.run(omct_input("q-q", w, mca.rate_hz, win.end)).pose[:, 4]
    amp = np.abs(pitch[int(win.settle * mca.rate_hz) :]).max()
    clipped = measure_omct(mca, "q-q", w, follower=_Clip(0.5 * amp), settle_s=15.0)
    # linear: the residual is the fit's round-off and the small-angle terms (< 1e-3); a pitch clipped at
    # half its amplitude is a trapezoid whose rate is a train of pulses: far from a sine (> 0.3)
    assert exact.residual < 1e-3 and clipped.residual > 0.3


def test_a_longer_lead_changes_nothing(classical_paper):
    """The closed loop starts on the reference ``lead_s`` before the fit: its transient is gone by then
    (4 s instead of 2 s changes the gain by < 0.01 dB and the phase by < 0.1 deg: the adaptive
    transient decays within a second, what remains is the fit's round-off; the default lead is 5 s)."""
    mca = classical_paper
    follower = ClosedLoopFollower("paper", "l1")
    w = 2.51188643
    p_short, p_long = (
        measure_followers(mca, "fx-fx", w, {"l1": follower}, HEAD, window=omct_window(w, lead_s=lead, min_fit_s=2.0))[
            "l1"
        ]
        for lead in (2.0, 4.0)
    )
    assert p_short.info["start_s"] == pytest.approx(p_long.info["start_s"] + 2.0)
    assert abs(p_short.gain_db - p_long.gain_db) < 0.01 and abs(p_short.phase_deg - p_long.phase_deg) < 0.1


@pytest.fixture(scope="module")
def small_spec() -> OmctSpec:
    return OmctSpec(tests=("q-q", "fy-fy"), frequencies=(1.584893, 6.309573), min_fit_s=3.0, lead_s=2.0)


@pytest.fixture(scope="module")
def small(small_spec):
    return run_omct_study(small_spec, workers=0, progress=False)


def test_the_table_and_its_checks(small, small_spec):
    df = small.table
    assert list(df.columns) == list(COLUMNS) and len(df) == 2 * 2 * 3
    assert list(df["measurement"][:3]) == ["mca", "l1", "mrac"]
    for c in ("gain_db", "phase_deg", "residual", "delta_gain_db", "delta_phase_deg", "ref_gain_db"):
        assert df[c].notna().all(), c
    a = df[df["measurement"] == "mca"]
    # (a): python-control's analytic response within the 0.1 dB and 1 deg (docs/cueing.md: measured 0.02 dB)
    assert (a["delta_gain_db"].abs() < 0.1).all() and (a["delta_phase_deg"].abs() < 1.0).all()
    assert (a["gain_db"] - a["ref_gain_db"] - a["delta_gain_db"]).abs().max() < 1e-12
    for c in ("l1", "mrac"):
        b = df[df["measurement"] == c].reset_index(drop=True)
        d = (b["gain_db"] - a["gain_db"].reset_index(drop=True) - b["delta_gain_db"]).abs().max()
        assert d < 1e-12 and (b["delta_vs"] == "mca").all()
        assert (b["peak_leg_force_N"] > 0).all() and (b["residual"] < 0.05).all()
    s = small.summary()
    assert s["check_a"]["passed"] is True and s["check_a"]["points"] == 4
    for c in ("l1", "mrac"):
        for t in ("q-q", "fy-fy"):
            v = s["controllers"][c][t]
            b = df[(df["measurement"] == c) & (df["test"] == t)]
            assert v["max_abs_delta_gain_db"] == pytest.approx(float(b["delta_gain_db"].abs().max()))


def test_the_check_finds_the_first_frequency_over_the_thresholds():
    """A synthetic table: (b) - (a) crosses 20 deg at the third frequency only: the check says so, and
    3 dB at the second for another test; none for a third."""
    rows = []
    ws = (0.1, 1.0, 10.0)
    for test, dg, dp in (("p-p", (0, 0, 1), (5, 10, 25)), ("q-q", (1, 3.5, 1), (0, 0, 0)), ("r-r", (0,) * 3, (0,) * 3)):
        for k, w in enumerate(ws):
            base = {"test": test, "k": k, "omega_rad_s": w, "residual": 0.0, "diverged": False}
            rows.append({**base, "measurement": "mca", "delta_gain_db": 0.0, "delta_phase_deg": 0.0})
            rows.append({**base, "measurement": "l1", "delta_gain_db": dg[k], "delta_phase_deg": -dp[k]})
    s = omct_summary(pd.DataFrame(rows).assign(peak_leg_force_N=1.0))
    per = s["controllers"]["l1"]
    assert per["p-p"]["first_omega_over_rad_s"] == 10.0 and per["p-p"]["exceeds"] == "phase"
    assert per["q-q"]["first_omega_over_rad_s"] == 1.0 and per["q-q"]["exceeds"] == "gain"
    assert per["r-r"]["first_omega_over_rad_s"] is None and per["r-r"]["exceeds"] is None
    assert s["first_over_any_test"]["l1"] == {"omega_rad_s": 1.0, "test": "q-q"}


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_save_and_load(small, tmp_path, fmt):
    files = small.save(tmp_path / fmt, table_format=fmt, figures=fmt == "csv")
    back = load_omct(tmp_path / fmt)
    cols = ["gain_db", "phase_deg", "residual"]
    # CSV carries 12 significant digits: far below the fit's own precision
    np.testing.assert_allclose(back.table[cols].to_numpy(float), small.table[cols].to_numpy(float), rtol=1e-10)
    assert json.loads((tmp_path / fmt / "omct.json").read_text())["complete"] is True
    if fmt == "csv":
        assert {p.name for p in (tmp_path / fmt / "figures").iterdir()} == {"bode_q-q.png", "bode_fy-fy.png"}
        assert files["bode_q-q"].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_specs_are_refused():
    for bad in ({"controllers": ("pid",)}, {"tests": ("x-x",)}, {"frequencies": (0.0,)}, {"head": (0, 0)},
                {"cueing": "washout"}, {"plant": "mujoco"}, {"dt": -1.0}, {"tests": ("q-q", "q-q")}):  # fmt: skip
        with pytest.raises(CueingError):
            OmctSpec(**bad)


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([str(ROOT), env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


def test_on_a_dask_scheduler_and_worker_the_same_table(tmp_path):
    """The CLI on a `dask scheduler` and a `dask worker` started as processes: the table equals the
    in-process one (same machine, same compiled code: to the last bit in practice; 1e-9 relative keeps
    the test independent of it while another point's row would differ by O(1))."""
    scheduler_file, procs = tmp_path / "scheduler.json", []

    def start(*args: str) -> None:
        procs.append(subprocess.Popen([str(DASK), *args], env=_env(), cwd=tmp_path, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.DEVNULL, start_new_session=True))  # fmt: skip

    try:
        start("scheduler", "--host", "127.0.0.1", "--port", "0", "--dashboard-address", "127.0.0.1:0",
              "--scheduler-file", str(scheduler_file))  # fmt: skip
        deadline = time.monotonic() + 60
        while not scheduler_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(scheduler_file.read_text())["address"]
        start("worker", address, "--nthreads", "1", "--nworkers", "1", "--host", "127.0.0.1", "--no-dashboard")
        argv = ["omct", "--tests", "p-p", "--k", "11", "--controller", "mrac", "--min-fit", "1", "--lead", "1",
                "--scheduler", address, "--timeout", "60", "--out", str(tmp_path / "o"), "--csv", "--no-plot",
                "--json"]  # fmt: skip
        assert main(argv) == 0
    finally:
        for p in reversed(procs):  # only the processes this test started, by their group id
            os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            p.wait(timeout=30)
    study = load_omct(tmp_path / "o")
    assert study.info["workers"] == 1 and study.info["scheduler"] == address
    w = float(study.table["omega_rad_s"][0])
    spec = OmctSpec(tests=("p-p",), frequencies=(w,), controllers=("mrac",), min_fit_s=1.0, lead_s=1.0)
    ref = run_omct_study(spec, workers=0, progress=False).table
    cols = ["gain_db", "phase_deg", "residual", "delta_gain_db"]
    np.testing.assert_allclose(study.table[cols].to_numpy(float), ref[cols].to_numpy(float), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--cueing", "missing.toml"], "CueingParameterError"),
        (["--scheduler", "tcp://127.0.0.1:1", "--timeout", "1"], "SchedulerUnreachableError"),
        (["--tests", "q-q,x-x"], "CueingError: tests must be"),
        (["--params", "nosuchset"], "ParameterError: parameter file not found"),
        (["--head", "0", "0", "nan", "--workers", "0"], "CueingError: head must be"),
    ],
)
def test_cli_bad_input(tmp_path, capsys, argv, message):
    assert main(["omct", *argv, "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and "Traceback" not in err[0]
    assert not (tmp_path / "o").exists()


def test_cueing_files_are_told_apart_as_the_session_does(tmp_path, capsys):
    """`omct --cueing FILE` and `cue --cueing FILE` read a file by the same rule
    (:func:`stewart_l1.cueing.config.cueing_file_kind`): a predictive file with
    only a [target] table is predictive for both (the OMCT once took anything
    without [horizon] for classical), and a file of neither kind is one line, exit 2."""
    from importlib import resources

    from stewart_l1.cueing import ClassicalWashout, PredictiveCueing
    from stewart_l1.platform import load_platform

    paper = load_platform("paper")
    shipped = resources.files("stewart_l1.data")
    files = {
        "classical": shipped.joinpath("cueing_classical.toml").read_text(),
        "predictive": shipped.joinpath("cueing_mpc.toml").read_text(),
        "target-only": "[target]\nspecific_force_gain = [0.5, 0.5, 0.5]\n",
    }
    built = {"classical": ClassicalWashout, "predictive": PredictiveCueing}
    for name, text in files.items():
        (tmp_path / f"{name}.toml").write_text(text)
        kind, data = cueing_source(tmp_path / f"{name}.toml")
        assert kind == ("classical" if name == "classical" else "predictive") and data is not None
        assert isinstance(make_cueing(tmp_path / f"{name}.toml", paper), built[kind])
    assert cueing_source("simona")[0] == "classical"  # a shipped classical set by name
    (tmp_path / "neither.toml").write_text('[meta]\nname = "neither"\n')
    with pytest.raises(CueingError, match="neither a classical"):
        make_cueing(tmp_path / "neither.toml", paper)
    assert main(["omct", "--cueing", str(tmp_path / "neither.toml"), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "CueingError" in err[0] and "neither a classical" in err[0], err
    assert not (tmp_path / "o").exists()
