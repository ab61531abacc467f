"""The hostile-input audit as a test: a table of bad invocations of every
command, each of which must end in exit code 2 with ONE line on stderr, no
traceback, no write outside the ``--out`` it was given (the working directory
and its neighbours stay untouched), within 10 s and 2 GB of peak memory.

The classes: unknown and missing options, non-numbers, NaN, inf, negative
and absurd numbers (1e308, 1e-320, 1e9 substeps), negative numbers in
scientific notation; malformed, hostile and non-physical parameter files
(booleans, strings and 400-digit integers as numbers, deep nesting, masses
and inertias MuJoCo refuses); hostile and corrupted run files, reference
files (duplicate keys, deep nesting, too many states) and logs (forces of
zeros, a time column in milliseconds, too many rows); inputs that are not
regular files (``/dev/zero``, a FIFO, a socket, a 3 GB sparse file, a link
to a device); outputs that must not be replaced (a link, a FIFO or a device
at an output path, a user's JSON beside a trajectory, an unreadable manifest
at ``--out``); scheduler addresses that are not dask's (an SSH-like server,
credentials that must never be echoed).

**How the cases run.** Each in a long-lived worker process (two of them,
fed from one queue), in its own empty working directory: the worker runs the
CLI's ``main`` in-process, captures stderr at the file-descriptor level (what
a terminal would show, C-level writes included), times the case and reads
its peak resident memory (``VmHWM``, reset before every case through
``/proc/self/clear_refs``; the worker's imports, ~0.5 GB, are part of it, so
the 2 GB bound is conservative). A case that does not end within
:data:`HANG_AFTER` seconds counts as a hang: its worker is killed and
replaced. The process-level cases (interrupts with real SIGINTs, an
unwritable HOME, ``--debug``) run as separate processes at the end.
"""

from __future__ import annotations

import collections
import contextlib
import io
import json
import os
import selectors
import signal
import socket
import stat
import subprocess
import sys
import textwrap
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from stewart_l1.io.rundir import run_directory, verify_run_directory
from tests.conftest import BannerServer

ROOT = Path(__file__).resolve().parents[2]
POSE = ["0", "0", "0.48", "0", "0", "0"]
HOME_TOML = ROOT / "stewart_l1" / "data" / "paper.toml"
EXAMPLE_LOG = ROOT / "docs" / "examples" / "identification_log.csv"
#: The bounds every refused input must meet: CPU seconds of the refusing process (its threads
#: included; the work it does, independent of the machine's load: the wall time is printed beside it)
#: and peak resident memory [MB].
MAX_SECONDS, MAX_PEAK_MB = 10.0, 2048.0
#: Seconds after which a case counts as a hang (its worker is replaced).
HANG_AFTER = 60.0
AS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
SECRET = "s3cr3t"


# ---------------------------------------------------------------------------- inputs
def _toml_variants() -> dict[str, str]:
    """Parameter files, each wrong in one way (text edits of the shipped file)."""
    base = HOME_TOML.read_text()

    def sub(old: str, new: str) -> str:
        assert old in base, old
        return base.replace(old, new, 1)

    return {
        "malformed": base + "\n[geometry\n",
        "unknown_table": base + "\n[wheels]\ncount = 4\n",
        "unknown_key": sub("mass = 28.7", "mass = 28.7\nmas = 3"),
        "negative_mass": sub("mass = 28.7", "mass = -28.7"),
        "zero_radius": sub("base_radius = 0.504", "base_radius = 0.0"),
        "nan_radius": sub("base_radius = 0.504", "base_radius = nan"),
        "inf_inertia": sub("inertia = [1.13, 1.13, 2.23]", "inertia = [1.13, inf, 2.23]"),
        "triangle": sub("inertia = [1.13, 1.13, 2.23]", "inertia = [1.0, 1.0, 3.0]"),
        "five_angles": sub("[30.0, 30.0, 150.0, 150.0, 270.0, 270.0]", "[30.0, 30.0, 150.0, 150.0, 270.0]"),
        "text_angle": sub("[30.0, 30.0, 150.0, 150.0, 270.0, 270.0]", '[30.0, "x", 150.0, 150.0, 270.0, 270.0]'),
        "home_below": sub("home_pose = [0.0, 0.0, 0.48", "home_pose = [0.0, 0.0, -0.1"),
        "home_outside_stroke": sub("joint_angle_max_deg = 85.0", "joint_angle_max_deg = 85.0\nleg_length_max = 0.3"),
        "cond_inf": sub("condition_number_max = 1.0e5", "condition_number_max = inf"),
        "cond_one": sub("condition_number_max = 1.0e5", "condition_number_max = 1.0"),
        "joint_limit_91": sub("joint_angle_max_deg = 85.0", "joint_angle_max_deg = 91.0"),
        "stroke_reversed": sub(
            "joint_angle_max_deg = 85.0", "joint_angle_max_deg = 85.0\nleg_length_min = 2.0\nleg_length_max = 1.0"
        ),
        "axial_too_big": sub("inertia_axial = 0.001", "inertia_axial = 1.0"),
        "gravity_zero": sub("gravity = [0.0, 0.0, -9.8]", "gravity = [0.0, 0.0, 0.0]"),
        "gravity_two": sub("gravity = [0.0, 0.0, -9.8]", "gravity = [0.0, -9.8]"),
        "name_traversal": sub('name = "paper"', 'name = "../../escape"'),
        "name_markup": sub('name = "paper"', "name = \"x--> <robot name='evil'><link name='a'/></robot> <!--\""),
        "name_newline": sub('name = "paper"', 'name = "a\\nclosed_loop: []"'),
        "name_empty": sub('name = "paper"', 'name = ""'),
        "name_number": sub('name = "paper"', "name = 7"),
        "force_limits_half": sub("joint_angle_max_deg = 85.0", "joint_angle_max_deg = 85.0\nleg_force_min = -100.0"),
        "binary": "\x00\x01\x02 not toml",
        # numbers that are not numbers, and parsers' limits
        "mass_bool": sub("mass = 28.7", "mass = true"),
        "mass_string": sub("mass = 28.7", 'mass = "28.7"'),
        "mass_400_digits": sub("mass = 28.7", "mass = " + "9" * 400),
        "mass_20_digits": sub("mass = 28.7", "mass = 12345678901234567890"),
        "gravity_nested": sub("gravity = [0.0, 0.0, -9.8]", "gravity = " + "[" * 200 + "]" * 200),
        "angles_bool": sub("[30.0, 30.0, 150.0, 150.0, 270.0, 270.0]", "[30.0, true, 150.0, 150.0, 270.0, 270.0]"),
        # what MuJoCo would refuse in an export
        "mass_tiny": sub("mass = 28.7", "mass = 1e-300"),
        "inertia_denormal": sub("inertia = [1.13, 1.13, 2.23]", "inertia = [1e-320, 1e-320, 1e-320]"),
        "axial_zero": sub("inertia_axial = 0.001", "inertia_axial = 0.0"),
        "visual_radius_zero": sub("platform_visual_radius = 0.6", "platform_visual_radius = 0.0"),
        "part_radius_zero": sub("radius = 0.035", "radius = 0.0"),
        "part_length_tiny": sub("length = 0.55", "length = 1e-9"),
    }


def _reference_texts() -> dict[str, str]:
    from stewart_l1.fidelity.reference_check import MAX_STATES

    state = '{"pose": [0, 0, 0.48, 0, 0, 0]}'
    return {
        "ref_bad": '{"states": [{"twist": [0, 0, 0, 0, 0, 0]}]}',
        "ref_broken": "{",
        "ref_unknown": '{"states": [{"pose": [0, 0, 0.48, 0, 0, 0]}], "flavour": 1}',
        "ref_outside": '{"states": [{"pose": [0, 0, -0.1, 0, 0, 0], "G": [0, 0, 1, 0, 0, 0]}]}',
        "ref_deep": '{"states": ' + "[" * 100_000 + "]" * 100_000 + "}",
        "ref_duplicate": '{"states": [{"pose": [0, 0, 0.48, 0, 0, 0], "pose": [0, 0, 0.5, 0, 0, 0]}]}',
        "ref_bool": '{"states": [{"pose": [0, 0, 0.48, 0, 0, true]}]}',
        "ref_string": '{"states": [{"pose": [0, 0, "0.48", 0, 0, 0]}]}',
        "ref_400_digits": '{"states": [{"pose": [0, 0, 0.48, 0, 0, ' + "9" * 400 + "]}]}",
        "ref_overflow": '{"states": [{"pose": [0, 0, 0.48, 0, 0, 1e400]}]}',
        "ref_nan": '{"states": [{"pose": [0, 0, 0.48, 0, 0, NaN]}]}',
        "ref_tolerance_bool": '{"states": [' + state + '], "tolerance": true}',
        "ref_too_many": '{"states": [' + ",".join([state] * (MAX_STATES + 1)) + "]}",
        "ref_huge_array": '{"states": [{"pose": [' + ",".join(["0.5"] * 1_000_000) + "]}]}",
    }


def _uncertainty_texts() -> dict[str, str]:
    head = '[meta]\nname = "u"\n[payload.mass]\ndist = "uniform"\n'
    return {
        "unc_bool": head + "low = true\nhigh = 3.0\n",
        "unc_string": head + 'low = "0"\nhigh = 3.0\n',
        "unc_400_digits": head + "low = 0.0\nhigh = " + "9" * 400 + "\n",
        "unc_nested": head + "low = 0.0\nhigh = " + "[" * 200 + "]" * 200 + "\n",
    }


def _log_texts() -> dict[str, str]:
    from stewart_l1.identification.log import MAX_LINES, MAX_ROWS

    header = "t,x,y,z,theta_x,theta_y,theta_z,tau1,tau2,tau3,tau4,tau5,tau6\n"
    lines = [ln for ln in EXAMPLE_LOG.read_text().splitlines() if ln and not ln.startswith("#")][1:]
    rows = [ln.split(",") for ln in lines]
    zero = "".join(",".join(r[:7] + ["0"] * 6) + "\n" for r in rows)
    ms = "".join(",".join([f"{float(r[0]) * 1000:.12g}", *r[1:]]) + "\n" for r in rows)
    return {
        "log_zero_forces": header + zero,
        "log_ms": header + ms,
        "log_too_many_rows": header + "".join(f"{k},0,0,0.48,0,0,0,1,1,1,1,1,1\n" for k in range(MAX_ROWS + 1)),
        "log_blank_lines": header + "\n" * (MAX_LINES + 1),
    }


def _run_files(d: Path) -> None:
    hdr = io.BytesIO()
    np.lib.format.write_array_header_1_0(hdr, {"descr": "<f8", "fortran_order": False, "shape": (10**15,)})
    with zipfile.ZipFile(d / "huge_header.npz", "w") as z:
        z.writestr("t.npy", hdr.getvalue())
        z.writestr("pose.npy", hdr.getvalue())
    (d / "truncated.npz").write_bytes(b"PK\x03\x04" + b"\x00" * 40)
    (d / "text.npz").write_text("t,x\n0,1\n")
    (d / "bad.csv").write_text("t,x,y,z,theta_x,theta_y,theta_z\n0,0,0,0.48,0,0,0\n0,0,0,0.48,0,0,0\n")
    (d / "nan.csv").write_text("t,x,y,z,theta_x,theta_y,theta_z\n0,0,0,0.48,0,0,0\n1,nan,0,0.48,0,0,0\n")
    (d / "empty.csv").write_text("")
    (d / "blank.csv").write_text("\n" * 3_000_000)
    (d / "good_traj.csv").write_text(
        "t,x,y,z,theta_x,theta_y,theta_z\n" + "".join(f"{k / 50},0,0,0.48,0,0,0\n" for k in range(20))
    )
    np.savez(d / "no_pose.npz", t=np.arange(3.0))
    np.savez(d / "wrong_shape.npz", t=np.arange(3.0), pose=np.zeros((3, 5)))
    np.savez(d / "backwards.npz", t=np.array([0.0, 2.0, 1.0]), pose=np.tile([0, 0, 0.48, 0, 0, 0], (3, 1)))


def _special_files(d: Path, keep: list) -> dict[str, Path]:
    """Inputs that are not regular files: a FIFO, a socket, a link to a device, a 3 GB sparse file."""
    out = {"dev_zero": Path("/dev/zero")}
    os.mkfifo(d / "fifo")
    out["fifo"] = d / "fifo"
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(d / "socket"))
    keep.append(sock)
    out["socket"] = d / "socket"
    (d / "link_to_zero").symlink_to("/dev/zero")
    out["link_to_zero"] = d / "link_to_zero"
    with open(d / "sparse_3gb", "wb") as fh:
        fh.truncate(3 * 1024**3)  # (no disk used: a hole)
    out["sparse_3gb"] = d / "sparse_3gb"
    return out


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("inputs")
    out: dict[str, Path] = {}
    for texts, suffix in (
        (_toml_variants(), ".toml"),
        (_reference_texts(), ".json"),
        (_uncertainty_texts(), ".toml"),
        (_log_texts(), ".csv"),
    ):
        for name, text in texts.items():
            (d / f"{name}{suffix}").write_text(text)
            out[name] = d / f"{name}{suffix}"
    _run_files(d)
    out.update({p.stem: p for p in d.iterdir() if p.suffix in (".npz", ".csv") and p.stem not in out})
    keep: list = []
    out.update(_special_files(d, keep))
    (d / "a_file").write_text("not a directory")
    out["a_file"] = d / "a_file"
    mine = d / "users_dir"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    out["users_dir"] = mine
    yield out
    for sock in keep:
        sock.close()


@pytest.fixture(scope="module")
def banner_server():
    """A server that speaks first like SSH (not dask): ``host:port``."""
    with BannerServer() as server:
        yield server.address


# ---------------------------------------------------------------------------- cases
BAD_NUMBERS = ["nan", "inf", "-inf", "x", "1e400", ""]
#: The smallest robustness study (the cluster is never started when the input is bad); --out last.
ROBUSTNESS = ["robustness", "--n", "2", "--workers", "1", "--duration", "0.01", "--no-plot", "--out", "OUT"]
ON_SCHEDULER = [a for a in ROBUSTNESS if a not in ("--workers", "1")]
EXCITE = ["excite", "--duration", "3", "--iterations", "1", "--starts", "1"]
#: Inputs that are not regular files (or too large to be one).
SPECIAL = ("dev_zero", "fifo", "socket", "link_to_zero", "sparse_3gb")
OUT_COMMANDS = {
    "urdf": ["--out", "OUT"],
    "validate": ["--out", "OUT", "--quick", "--starts", "1"],
    "simulate": ["--duration", "0.01", "--out", "OUT", "--plant", "virtual-work", "--no-plot"],
    "export": ["--format", "mjcf", "--out", "OUT"],
    "workspace": ["--resolution", "4", "--no-convergence", "--no-paths", "--out", "OUT"],
    "design-fidelity": ["--quick", "--out", "OUT"],
    "robustness": ROBUSTNESS[1:],
    "excite": ["--duration", "2", "--iterations", "1", "--starts", "1", "--out", "OUT/traj.csv"],
}
COMMANDS = (
    "params", "urdf", "kinematics", "dynamics", "validate", "simulate", "play", "bench", "export", "workspace",
    "reproduce", "linearize", "design-fidelity", "robustness", "identify", "excite", "synthesize",
)  # fmt: skip

Case = tuple[str, list[str], str | None]  # (id, argv, setup); {name}: an input, OUT: the case's --out, {server}


def _params_cases() -> list[Case]:
    """Every bad parameter file on every command that reads one."""
    pose_commands = {c: ["--pose", *POSE] for c in ("kinematics", "dynamics", "linearize")}
    out = []
    for cmd, extra in {"params": [], **pose_commands, **OUT_COMMANDS}.items():
        for name in [*_toml_variants(), *SPECIAL]:
            out.append((f"{cmd}-params-{name}", [cmd, "--params", f"{{{name}}}", *extra], None))
        out.append((f"{cmd}-params-missing", [cmd, "--params", "/no/such/file.toml", *extra], None))
        out.append((f"{cmd}-params-dir", [cmd, "--params", "{users_dir}", *extra], None))
    return out


def _option_cases() -> list[Case]:
    """Unknown options, stray arguments, missing arguments; poses and twists."""
    out: list[Case] = []
    for cmd in COMMANDS:
        out.append((f"{cmd}-unknown-option", [cmd, "--frobnicate"], None))
        out.append((f"{cmd}-stray", [cmd, "stray", "words"] if cmd not in ("play", "identify") else [cmd], None))
    out += [("no-command", [], None), ("unknown-command", ["fly"], None), ("help-typo", ["--hepl"], None)]
    for cmd in ("kinematics", "dynamics"):
        out.append((f"{cmd}-pose-5", [cmd, "--pose", *POSE[:5]], None))
        out.append((f"{cmd}-no-pose", [cmd], None))
        for k, bad in enumerate(BAD_NUMBERS):
            pose = list(POSE)
            pose[k % 6] = bad
            out.append((f"{cmd}-pose-{bad or 'empty'}", [cmd, "--pose", *pose], None))
        for name, pose in (
            ("below-base", ["0", "0", "-0.2", "0", "0", "0"]),
            ("unreachable", ["5", "0", "0.48", "0", "0", "0"]),
            ("50m-away", ["50", "0", "0.48", "0", "0", "0"]),
            ("singular", ["0", "0", "0.48", "0", "0", "1.5707963267948966"]),
            ("1e308", ["1e308", "0", "0.48", "0", "0", "0"]),
        ):
            out.append((f"{cmd}-pose-{name}", [cmd, "--pose", *pose], None))
    for bad in ("nan", "inf", "1e200", "x"):
        out.append(
            (f"dynamics-twist-{bad}", ["dynamics", "--pose", *POSE, "--twist", bad, "0", "0", "0", "0", "0"], None)
        )
    gimbal = ["dynamics", "--pose", "0", "0", "0.48", "0", "1.5707963267948966", "0", "--euler"]
    out.append(("dynamics-euler-gimbal", gimbal, None))
    return out


def _simulate_cases() -> list[Case]:
    """simulate: every numeric option with every bad value class."""
    sim = ["simulate", "--plant", "virtual-work", "--no-plot", "--out", "OUT"]
    numeric = {
        "--duration": ["0", "-1", "1e308", "nan", "inf", "x"],
        "--dt": ["0", "-1e-3", "1e-320", "nan", "inf", "x", "2"],
        "--substeps": ["0", "-1", "1000000000", "1.5", "x"],
        "--gamma": ["0", "-5", "nan", "inf", "x"],
        "--scale": ["0", "-1", "nan", "inf", "x"],
        "--amplitude-scale": ["-1", "nan", "x"],
        "--payload-mass": ["-50", "nan", "inf", "x", "-1e5"],  # (a negative payload removes mass: -5 is legal)
        "--disturbance-start": ["nan", "x", "1"],  # (1: a schedule without --disturbance)
        "--disturbance-stop": ["nan", "x", "0.5"],
    }
    out: list[Case] = []
    for opt, values in numeric.items():
        for v in values:
            extra = ["--duration", "0.01"] if opt != "--duration" else []
            out.append((f"simulate{opt}-{v}", [*sim, *extra, opt, v], None))
    for vec_opt, n in (
        ("--disturbance", 6),
        ("--initial-pose", 6),
        ("--initial-velocity", 3),
        ("--payload-inertia", 3),
    ):
        out.append((f"simulate{vec_opt}-short", [*sim, "--duration", "0.01", vec_opt, *(["0"] * (n - 1))], None))
        for bad in ("nan", "inf", "x", "1e300"):
            argv = [*sim, "--duration", "0.01", vec_opt, bad, *(["0"] * (n - 1))]
            out.append((f"simulate{vec_opt}-{bad}", argv, None))
    out += [
        ("simulate-scenario", [*sim, "--scenario", "loop"], None),
        ("simulate-controller", [*sim, "--controller", "pid"], None),
        ("simulate-plant", ["simulate", "--plant", "mujoco"], None),
        ("simulate-design", [*sim, "--design", "guess"], None),
        ("simulate-sine-singular", [*sim, "--scenario", "sine", "--duration", "2"], None),
        ("simulate-initial-outside", [*sim, "--duration", "0.01", "--initial-pose", "3", *POSE[1:]], None),
        ("simulate-disturbance-huge", [*sim, "--duration", "0.5", "--disturbance", "0", "0", "-1e7", *POSE[3:]], None),
        ("simulate-out-file", [*sim[:-2], "--out", "{a_file}", "--duration", "0.01"], None),
        ("simulate-out-users-dir", [*sim[:-2], "--out", "{users_dir}", "--duration", "0.01"], None),
        ("simulate-duration-not-multiple", [*sim, "--duration", "0.0105"], None),
    ]  # fmt: skip
    for name in ("deep", "fifo", "duplicate"):  # a manifest at --out that cannot be read: refused, never blocking
        out.append((f"simulate-out-manifest-{name}", [*sim, "--duration", "0.01"], f"manifest-{name}"))
    return out


def _file_cases() -> list[Case]:
    """Run files, reference files, uncertainty files, logs, trajectories, README: hostile and not regular."""
    out: list[Case] = []
    run_names = ("huge_header", "truncated", "text", "bad", "nan", "empty", "blank", "no_pose", "wrong_shape")
    for name in (*run_names, "backwards", *SPECIAL):
        out.append((f"play-{name}", ["play", f"{{{name}}}", "--html", "OUT/x.html"], None))
    out += [
        ("play-missing", ["play", "/no/such/run.npz", "--html", "OUT/x.html"], None),
        ("play-dir", ["play", "{users_dir}", "--html", "OUT/x.html"], None),
    ]
    for opt, bad in (("--speed", "0"), ("--speed", "nan"), ("--speed", "-1"), ("--fps", "0"), ("--fps", "1e12"),
                     ("--fps", "x"), ("--speed", "1e300")):  # fmt: skip
        out.append((f"play{opt}-{bad}", ["play", "{bad}", "--html", "OUT/x.html", opt, bad], None))
    validate = ["validate", "--out", "OUT", "--quick", "--starts", "1", "--reference"]
    for name in (*_reference_texts(), *SPECIAL):
        out.append(
            (f"validate-{name}" if name.startswith("ref") else f"validate-ref-{name}", [*validate, f"{{{name}}}"], None)
        )
    for name in (*_uncertainty_texts(), *SPECIAL):
        out.append((f"robustness-uncertainty-{name}", [*ROBUSTNESS, "--uncertainty", f"{{{name}}}"], None))
    for name in (*_log_texts(), *SPECIAL, "bad", "empty"):
        out.append((f"identify-{name}", ["identify", f"{{{name}}}", "--out", "OUT", "--no-plot"], None))
    for name in (*SPECIAL, "blank", "bad"):
        out.append((f"synthesize-{name}", ["synthesize", f"{{{name}}}", "--out", "OUT/log.csv"], None))
    for name in SPECIAL:
        out.append((f"bench-readme-{name}", ["bench", "--quick", "--readme", f"{{{name}}}"], None))
    return out


def _writer_cases() -> list[Case]:
    """Outputs that must not be replaced (set up inside the case's --out before it runs)."""
    out: list[Case] = [
        ("excite-out-json", [*EXCITE, "--out", "OUT/traj.json"], None),
        ("excite-foreign-json-beside", [*EXCITE, "--out", "OUT/data.csv"], "foreign-json"),
        ("excite-out-symlink", [*EXCITE, "--out", "OUT/traj.csv"], "symlink:traj.csv"),
        ("excite-out-fifo", [*EXCITE, "--out", "OUT/traj.csv"], "fifo:traj.csv"),
        ("excite-design-symlink", [*EXCITE, "--out", "OUT/traj.csv"], "symlink:traj.json"),
        ("synthesize-out-symlink", ["synthesize", "{good_traj}", "--out", "OUT/log.csv"], "symlink:log.csv"),
        ("export-out-symlink", ["export", "--format", "mjcf", "--out", "OUT"], "symlink:stewart_paper.xml"),
        ("export-out-fifo", ["export", "--format", "mjcf", "--out", "OUT"], "fifo:stewart_paper.xml"),
        ("urdf-out-symlink", ["urdf", "--out", "OUT"], "symlink:stewart_paper.urdf"),
        ("play-html-symlink", ["play", "{good_traj}", "--html", "OUT/x.html"], "symlink:x.html"),
    ]
    if AS_ROOT:
        out.append(("excite-out-device", [*EXCITE, "--out", "OUT/traj.csv"], "device:traj.csv"))
        out.append(("export-out-device", ["export", "--format", "mjcf", "--out", "OUT"], "device:stewart_paper.xml"))
    return out


def _misc_cases() -> list[Case]:
    """validate, export, workspace, bench, reproduce, robustness options and outputs."""
    out: list[Case] = []
    for bad in ("0", "-1", "99999999999", "x", "1.5"):
        out.append((f"validate-starts-{bad}", ["validate", "--out", "OUT", "--starts", bad], None))
    out += [
        ("validate-reference-missing", ["validate", "--out", "OUT", "--reference", "/no/such.json"], None),
        ("validate-out-users-dir", ["validate", "--out", "{users_dir}", "--quick", "--starts", "1"], None),
        ("export-format", ["export", "--format", "sdf", "--out", "OUT"], None),
        ("export-no-format", ["export", "--out", "OUT"], None),
        ("export-timestep-0", ["export", "--format", "mjcf", "--out", "OUT", "--timestep", "0"], None),
        ("export-timestep-nan", ["export", "--format", "mjcf", "--out", "OUT", "--timestep", "nan"], None),
        ("export-out-file", ["export", "--format", "mjcf", "--out", "{a_file}"], None),
        ("urdf-out-file", ["urdf", "--out", "{a_file}"], None),
        ("bench-out-file", ["bench", "--out", "{a_file}", "--quick"], None),
        ("reproduce-out-file", ["reproduce", "--out", "{a_file}"], None),
        ("reproduce-out-users-dir", ["reproduce", "--out", "{users_dir}", "--quick"], None),
    ]
    ws = ["workspace", "--no-convergence", "--no-paths"]
    for opt, vals in (("--resolution", ["0", "-3", "x", "100000"]), ("--orientation", ["nan", "x"]),
                      ("--position", ["inf", "x"])):  # fmt: skip
        for v in vals:
            n = 1 if opt == "--resolution" else 3
            out.append((f"workspace{opt}-{v}", [*ws, opt, v, *(["0"] * (n - 1))], None))
    out += [
        ("workspace-both-sections", [*ws, "--orientation", "0", "0", "0", "--position", "0", "0", "0.48"], None),
        ("workspace-html-without-out", [*ws, "--resolution", "4", "--html"], None),
        ("workspace-box-reversed", [*ws, "--resolution", "4", "--box", "1", "0", "1", "0", "1", "0"], None),
    ]
    return out


def _robustness_cases() -> list[Case]:
    sched = [*ON_SCHEDULER, "--timeout", "2", "--scheduler"]
    out: list[Case] = [
        ("robustness-out-file", [*ROBUSTNESS[:-1], "{a_file}"], None),
        ("robustness-out-users-dir", [*ROBUSTNESS[:-1], "{users_dir}"], None),
        ("robustness-scheduler-nothing", [*sched, "tcp://127.0.0.1:9"], None),
        ("robustness-scheduler-garbage", [*sched, "tcp://[::1"], None),
        ("robustness-scheduler-http", [*sched, "http://127.0.0.1:9"], None),
        ("robustness-scheduler-not-dask", [*sched, "tcp://{server}"], None),
        ("robustness-scheduler-credentials", [*sched, f"tcp://user:{SECRET}@{{server}}"], None),
        ("robustness-scheduler-token", [*sched, f"tcp://{SECRET}@127.0.0.1:9"], None),
        ("robustness-scheduler-and-workers", [*ROBUSTNESS, "--scheduler", "tcp://127.0.0.1:9", "--workers", "1"], None),
        ("robustness-uncertainty-missing", [*ROBUSTNESS, "--uncertainty", "/no/such.toml"], None),
        ("robustness-uncertainty-malformed", [*ROBUSTNESS, "--uncertainty", "{malformed}"], None),
        ("robustness-uncertainty-params", [*ROBUSTNESS, "--uncertainty", "{unknown_key}"], None),
        ("robustness-controller", [*ROBUSTNESS, "--controllers", "l1,pid"], None),
        ("robustness-controllers-empty", [*ROBUSTNESS, "--controllers", ","], None),
        ("robustness-scenario", [*ROBUSTNESS, "--scenario", "loop"], None),
        ("robustness-plant", [*ROBUSTNESS, "--plant", "mujoco"], None),
    ]
    for opt, vals in (
        ("--n", ["0", "-1", "1e9", "1000001", "1000000001", "x", "1.5"]),
        ("--workers", ["0", "-1", "100000", "x"]),
        ("--duration", ["0", "-1", "1e308", "nan", "x"]),
        ("--dt", ["0", "1e-320", "nan", "x"]),
        ("--gamma", ["0", "nan", "inf"]),
        ("--timeout", ["0", "nan", "-1"]),
        ("--seed", ["-1", "x", "1.5"]),
    ):
        for v in vals:
            out.append((f"robustness{opt}-{v}", [*ROBUSTNESS, opt, v], None))
    return out


#: The cases by class (the rows of the summary table).
CASE_CLASSES: dict[str, list[Case]] = {
    "parameter files": _params_cases(),
    "options, poses, numbers": _option_cases(),
    "simulate numbers": _simulate_cases(),
    "input files (runs, references, logs; hostile, not regular)": _file_cases(),
    "outputs not to replace": _writer_cases(),
    "validate, export, workspace, bench options": _misc_cases(),
    "robustness and schedulers": _robustness_cases(),
}
CASES: list[Case] = [case for cases in CASE_CLASSES.values() for case in cases]
CLASS_OF = {case[0]: name for name, cases in CASE_CLASSES.items() for case in cases}


def test_the_matrix_is_large_enough():
    assert len(CASES) >= 700, len(CASES)
    assert len({c[0] for c in CASES}) == len(CASES)


# ---------------------------------------------------------------------------- the workers
WORKER = textwrap.dedent(
    r"""
    import contextlib, io, json, os, resource, sys, time
    from pathlib import Path
    protocol = os.fdopen(os.dup(1), "w")
    os.dup2(os.open(os.devnull, os.O_WRONLY), 1)  # (the commands' own stdout is captured below)
    from stewart_l1.cli import main
    from stewart_l1.cli.app import build_parser
    build_parser()  # every command imported once: a case's time is its own work, not the imports
    try:
        import distributed  # noqa: F401  (as the robustness cases' scheduler checks would, on their first)
    except ImportError:
        pass

    def snapshot(root):
        return sorted((str(p), p.lstat().st_mtime_ns) for p in Path(root).rglob("*"))

    def peak_kb():
        for line in open("/proc/self/status"):
            if line.startswith("VmHWM:"):
                return int(line.split()[1])
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss

    protocol.write("ready\n"); protocol.flush()
    for line in sys.stdin:
        case = json.loads(line)
        root, inputs = Path(case["root"]), case["inputs"]
        os.chdir(root / "cwd")
        before = snapshot(inputs)
        err_file = open(root / "stderr.capture", "w+")
        saved_err = os.dup(2)
        os.dup2(err_file.fileno(), 2)
        try:
            with open("/proc/self/clear_refs", "w") as fh:
                fh.write("5")  # (the peak resident memory restarts here)
        except OSError:
            pass
        out, err, exc = io.StringIO(), io.StringIO(), None
        t0, c0 = time.monotonic(), time.process_time()
        try:
            with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
                try:
                    code = main(case["argv"])
                except SystemExit as e:  # argparse
                    code = e.code if isinstance(e.code, int) else 2
        except BaseException as e:  # a traceback in a real process
            code, exc = 1, f"{type(e).__name__}: {e}"[:500]
        elapsed, cpu = time.monotonic() - t0, time.process_time() - c0
        peak = peak_kb()
        sys.stderr.flush()
        os.dup2(saved_err, 2)
        os.close(saved_err)
        err_file.seek(0)
        stderr = err.getvalue() + err_file.read()
        err_file.close()
        os.unlink(root / "stderr.capture")
        os.chdir(root)
        result = {
            "id": case["id"], "code": int(code), "stderr": stderr[-3000:], "exception": exc,
            "nan_in_stdout": "nan" in out.getvalue().lower().split(),
            "elapsed": elapsed, "cpu": cpu, "peak_mb": peak / 1024,
            "cwd": [p.name for p in (root / "cwd").iterdir()],
            "outside": sorted(p.name for p in root.iterdir() if p.name not in ("cwd", "out")),
            "inputs_changed": snapshot(inputs) != before,
        }
        protocol.write(json.dumps(result) + "\n"); protocol.flush()
    """
)


def _setup(root: Path, setup: str | None, files: dict[str, Path]) -> None:
    """Prepare the case's --out (``root/out``): what must not be replaced, or an unreadable manifest."""
    if setup is None:
        return
    out = root / "out"
    out.mkdir()
    kind, _, name = setup.partition(":")
    if kind == "symlink":
        (out / name).symlink_to(files["a_file"])
    elif kind == "fifo":
        os.mkfifo(out / name)
    elif kind == "device":
        os.mknod(out / name, 0o600 | stat.S_IFCHR, os.makedev(1, 3))  # /dev/null's numbers
    elif kind == "foreign-json":
        (out / "data.json").write_text('{"the user\'s": "data"}')
    elif kind == "manifest-deep":
        (out / "manifest.json").write_text("[" * 100_000 + "]" * 100_000)
    elif kind == "manifest-fifo":
        os.mkfifo(out / "manifest.json")
    elif kind == "manifest-duplicate":
        (out / "manifest.json").write_text('{"kind": "stewart-l1 run directory", "kind": "x", "files": {}}')
        (out / "x.txt").write_text("x")
    else:
        raise AssertionError(setup)


class _Pool:
    """Worker processes (started by this test, ended by their pid) fed from one queue."""

    def __init__(self, size: int):
        self.size = size
        self.sel = selectors.DefaultSelector()
        self.busy: dict[subprocess.Popen, tuple[dict, float]] = {}
        self.idle: list[subprocess.Popen] = []

    def _start(self) -> subprocess.Popen:
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        proc = subprocess.Popen([sys.executable, "-c", WORKER], stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                stderr=subprocess.DEVNULL, text=True, env=env)  # fmt: skip
        assert proc.stdout.readline().strip() == "ready"
        self.sel.register(proc.stdout, selectors.EVENT_READ, proc)
        return proc

    def _send(self, proc: subprocess.Popen, case: dict) -> None:
        proc.stdin.write(json.dumps(case) + "\n")
        proc.stdin.flush()
        self.busy[proc] = (case, time.monotonic())

    def _retire(self, proc: subprocess.Popen) -> None:
        self.sel.unregister(proc.stdout)
        proc.kill()  # (this worker, by its own handle)
        proc.wait(timeout=30)

    def run(self, cases: list[dict]) -> dict[str, dict]:
        todo, results = collections.deque(cases), {}
        workers = [self._start() for _ in range(min(self.size, len(cases)))]
        for proc in workers:
            self._send(proc, todo.popleft())
        while self.busy:
            for key, _ in self.sel.select(timeout=0.5):
                proc = key.data
                result = json.loads(proc.stdout.readline())
                results[result["id"]] = result
                del self.busy[proc]
                if todo:
                    self._send(proc, todo.popleft())
                else:
                    self._retire(proc)
            for proc, (case, t0) in list(self.busy.items()):
                if time.monotonic() - t0 > HANG_AFTER:  # a hang: recorded, its worker replaced
                    results[case["id"]] = {"id": case["id"], "hang": True, "elapsed": time.monotonic() - t0}
                    del self.busy[proc]
                    self._retire(proc)
                    if todo:
                        self._send(self._start(), todo.popleft())
        return results


def _warm_kernel_cache(directory: Path) -> None:
    """One valid short ``simulate`` and one reference check of a pose outside the workspace
    here, before the workers start: the kernels the refused runs reach (the scenario's path
    check, the plant, both controllers, the reference's dynamics) are compiled into the kernel
    cache once, so a worker's case loads them. A case's time is its own work, not a cold
    compilation: on a fresh clone with this module first, ``validate --reference`` of a pose
    outside took 15.9 CPU s (> :data:`MAX_SECONDS`) and a `simulate` case more than
    :data:`HANG_AFTER` on a loaded machine; run after the other tests had compiled them (the
    order of a serial run), they passed."""
    from stewart_l1.cli import main

    ref = directory / "outside.json"
    ref.write_text(_reference_texts()["ref_outside"])
    runs = [
        (["simulate", "--duration", "0.01", "--plant", "virtual-work", "--no-plot", "--out", str(directory / "s")], 0),
        (["validate", "--out", str(directory / "v"), "--quick", "--starts", "1", "--reference", str(ref)], 2),
    ]
    for argv, code in runs:
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            assert main(argv) == code, argv


@pytest.fixture(scope="module")
def results(files, banner_server, tmp_path_factory) -> dict[str, dict]:
    _warm_kernel_cache(tmp_path_factory.mktemp("warm"))
    base = tmp_path_factory.mktemp("cases")
    inputs = str(files["a_file"].parent)
    names = {k: str(v) for k, v in files.items()}
    cases = []
    for k, (case_id, argv, setup) in enumerate(CASES):
        root = base / f"c{k:04d}"
        (root / "cwd").mkdir(parents=True)
        _setup(root, setup, files)
        out = str(root / "out")
        argv = [a.replace("OUT", out).replace("{server}", banner_server).format(**names) for a in argv]
        cases.append({"id": case_id, "argv": argv, "root": str(root), "inputs": inputs})
    return _Pool(2).run(cases)


@pytest.mark.parametrize("case_id", [c[0] for c in CASES])
def test_bad_input_is_one_clean_line(case_id, results):
    r = results[case_id]
    assert not r.get("hang"), f"{case_id}: no answer within {HANG_AFTER:g} s"
    assert r["exception"] is None, r["exception"]
    assert r["code"] == 2, (case_id, r["code"], r["stderr"][-500:])
    err = r["stderr"]
    assert err.count("\n") == 1 and err.endswith("\n"), err
    assert err.startswith("stewart-l1") and "Traceback" not in err, err
    assert SECRET not in err, err  # credentials are never echoed
    assert not r["nan_in_stdout"]
    assert r["cpu"] <= MAX_SECONDS, (case_id, r["cpu"], r["elapsed"])  # (CPU: the work to refuse, whatever the load)
    assert r["peak_mb"] <= MAX_PEAK_MB, (case_id, r["peak_mb"])
    # nothing written outside --out: the working directory, the inputs, the case's directory
    assert r["cwd"] == [] and r["outside"] == [] and not r["inputs_changed"], r


def test_the_summary(results):
    """The matrix in numbers (printed with ``-s``): every refusal clean, in time and memory."""
    done = [r for r in results.values() if not r.get("hang")]
    clean = [r for r in done if r["code"] == 2 and r["stderr"].count("\n") == 1 and r["exception"] is None]
    row = {
        "tried": len(results),
        "clean one-line errors (exit 2)": len(clean),
        "tracebacks": sum(r["exception"] is not None or "Traceback" in r["stderr"] for r in done),
        "hangs": len(results) - len(done),
        "writes outside --out": sum(bool(r["cwd"] or r["outside"] or r["inputs_changed"]) for r in done),
        "max time to refuse [s]": round(max(r["elapsed"] for r in done), 2),
        "max CPU to refuse [s]": round(max(r["cpu"] for r in done), 2),
        "max peak RSS [MB]": round(max(r["peak_mb"] for r in done)),
    }
    slowest = max(done, key=lambda r: r["elapsed"])["id"]
    heaviest = max(done, key=lambda r: r["peak_mb"])["id"]
    print("\n| " + " | ".join(row) + " |\n|" + "---|" * len(row) + "\n| " + " | ".join(map(str, row.values())) + " |")
    print(f"(slowest: {slowest}; largest peak: {heaviest})")
    print("\n| class | cases | max time to refuse [s] | max CPU [s] | max peak RSS [MB] |\n|---|---|---|---|---|")
    for name in CASE_CLASSES:
        rows = [r for r in done if CLASS_OF[r["id"]] == name]
        worst_t, worst_m = max(r["elapsed"] for r in rows), max(r["peak_mb"] for r in rows)
        worst_c = max(r["cpu"] for r in rows)
        print(f"| {name} | {len(rows)} | {worst_t:.2f} | {worst_c:.2f} | {worst_m:.0f} |")
    assert row["tried"] == row["clean one-line errors (exit 2)"] == len(CASES)
    assert row["tracebacks"] == row["hangs"] == row["writes outside --out"] == 0
    assert row["max CPU to refuse [s]"] <= MAX_SECONDS and row["max peak RSS [MB]"] <= MAX_PEAK_MB


# ------------------------------------------------------------- processes
def _cli(*args: str, env: dict | None = None, **kw) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "stewart_l1", *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env={**os.environ, "PYTHONPATH": str(ROOT), **(env or {})},
        **kw,
    )


def _wait_for(proc: subprocess.Popen, ready, timeout: float = 120.0) -> bool:
    """Poll ``ready()`` until true (True) or the process has ended (False)."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            return False
        if ready():
            return True
        time.sleep(0.002)
    raise AssertionError("the command neither reached the point nor ended")


def _maps(proc: subprocess.Popen) -> str:
    try:
        return Path(f"/proc/{proc.pid}/maps").read_text()
    except OSError:
        return ""


# Where the interrupt lands, observed rather than timed (a fixed delay can land
# in the interpreter's own start-up on a loaded machine, which is not ours):
# the heavy imports (Pinocchio's library mapped), the work (the staging
# directory of the run exists), or the end of the work (the run is there).
INTERRUPT_POINTS = {
    "imports": lambda proc, tmp: "libpinocchio" in _maps(proc),
    "work": lambda proc, tmp: any(p.name.startswith(".v.staging") for p in tmp.iterdir()),
    "late": lambda proc, tmp: any(p.name.startswith(".v.staging") for p in tmp.iterdir()) and time.sleep(0.5) is None,
}


@pytest.mark.skipif(not Path("/proc/self/maps").exists(), reason="observes the process through /proc")
@pytest.mark.parametrize("point", sorted(INTERRUPT_POINTS))
def test_an_interrupt_is_one_line_and_exit_130(tmp_path, point):
    """SIGINT during the imports or the work: one line, status 130, nothing half-written.

    The status is 130, or the process ends BY SIGINT (-2 here; a shell shows
    130 for both): CPython 3.11 re-raises SIGINT at exit once an interrupt
    has landed inside code an extension ran through ``PyRun_*`` during an
    import, even though the CLI caught it (the interpreter's
    ``unhandled_keyboard_interrupt`` flag). Measured: 4 of 50 random-delay
    interrupts of ``validate``.
    """
    proc = _cli("validate", "--out", str(tmp_path / "v"), cwd=tmp_path)
    if _wait_for(proc, lambda: INTERRUPT_POINTS[point](proc, tmp_path)):
        proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    if proc.returncode == 0:  # finished before the signal: nothing to check
        return
    assert proc.returncode in (130, -signal.SIGINT), (proc.returncode, err)
    assert err.count("\n") == 1 and "interrupted" in err and "Traceback" not in err, err
    assert not (tmp_path / "v").exists() or (tmp_path / "v" / "manifest.json").is_file()
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def _group(pgid: int) -> list[int]:
    """The processes of the process group ``pgid`` still alive (zombies excepted)."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            fields = (d / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid and fields[0] != "Z":
            out.append(int(d.name))
    return out


GROUP_INTERRUPTS = {
    # command, the file in its staging directory that says the work runs (a study: its cluster is up)
    "simulate": (["simulate", "--duration", "20", "--controller", "both", "--plant", "virtual-work"], "."),
    "robustness": (["robustness", "--n", "400", "--workers", "2", "--duration", "1", "--no-plot"], "study.json"),
    "workspace": (["workspace", "--resolution", "160"], "."),
    "omct": (["omct", "--workers", "2", "--no-plot", "--no-progress"], "."),  # (a local dask cluster)
}


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="observes the process group through /proc")
@pytest.mark.parametrize("command", sorted(GROUP_INTERRUPTS))
def test_ctrl_c_of_the_process_group_ends_everything_within_5_s(tmp_path, command):
    """What a terminal's Ctrl-C does: SIGINT to the whole process group (the
    command and, for a study, its local cluster's worker processes). Within
    5 s every process of the group has ended, the command said one line, and
    the previous run in --out is intact (nothing of the new one is left)."""
    out = tmp_path / "run"
    with run_directory(out, "previous", ["x"]) as stage:
        (stage / "previous.txt").write_text("the previous run")
    argv, marker = GROUP_INTERRUPTS[command]
    proc = _cli(*argv, "--out", str(out), cwd=tmp_path, start_new_session=True)
    try:
        staged = lambda: [p for p in tmp_path.glob(".run.staging-*/" + marker)]  # noqa: E731
        assert _wait_for(
            proc, lambda: bool(staged()) and (command not in ("robustness", "omct") or len(_group(proc.pid)) >= 3)
        )
        time.sleep(1.0)  # well inside the work
        assert proc.poll() is None, "the command ended before the interrupt: make its work longer"
        t0 = time.monotonic()
        os.killpg(proc.pid, signal.SIGINT)
        _, err = proc.communicate(timeout=30)
        while _group(proc.pid) and time.monotonic() - t0 < 30:
            time.sleep(0.05)
        ended = time.monotonic() - t0
    finally:
        for pid in _group(proc.pid):  # (only this test's own process group)
            os.kill(pid, signal.SIGKILL)
    assert ended <= 5.0, ended
    assert proc.returncode in (130, -signal.SIGINT), (proc.returncode, err)
    assert err.count("\n") == 1 and "interrupted" in err and "Traceback" not in err, err
    assert verify_run_directory(out).command == "previous" and (out / "previous.txt").read_text() == "the previous run"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run"]


def test_help_works_with_an_unwritable_home(tmp_path):
    home = tmp_path / "home"
    home.mkdir()
    home.chmod(0o500)
    try:
        proc = _cli("--help", env={"HOME": str(home), "XDG_CACHE_HOME": str(home / ".cache")})
        out, err = proc.communicate(timeout=120)
    finally:
        home.chmod(0o700)
    assert proc.returncode == 0, err
    assert "usage: stewart-l1" in out and "Traceback" not in err


def test_debug_shows_the_traceback(tmp_path):
    proc = _cli("--debug", "kinematics", "--pose", "5", "0", "0.48", "0", "0", "0")
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0 and "Traceback" in err
