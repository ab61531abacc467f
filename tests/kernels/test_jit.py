"""The kernel cache: private or none, and never broken by a damaged file.

Numba loads a cache's index and data files with pickle: whoever can write
into the cache directory runs code as the user. These tests plant such a
file (a harmless payload that creates a marker directory when unpickled)
in a directory another user controls, and check that it is never loaded;
and they damage real cache files and check that the kernels still run
(the files are rebuilt).
"""

from __future__ import annotations

import os
import pickle
import stat
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from stewart_l1.kernels import _jit
from stewart_l1.kernels.linalg import cond1_6

ROOT = Path(__file__).resolve().parents[2]
AS_ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
OTHER_UID = 65534  # nobody


class Payload:
    """Unpickling it creates the directory ``marker`` (what an attacker's code could do instead)."""

    def __init__(self, marker: Path):
        self.marker = str(marker)

    def __reduce__(self):
        return (os.mkdir, (self.marker,))


def _mode(path: Path) -> int:
    return stat.S_IMODE(os.lstat(path).st_mode)


# ------------------------------------------------------------ private_directory
def test_a_new_cache_directory_is_created_private(tmp_path):
    target = tmp_path / "a" / "b" / "kernels-x"
    assert _jit.private_directory(target) == (True, None)
    assert _mode(target) == 0o700 and _mode(target.parent) == 0o700  # the parents it created, too


@pytest.mark.parametrize("mode", [0o777, 0o755, 0o750, 0o707])
def test_a_directory_open_to_others_is_refused(tmp_path, mode):
    target = tmp_path / "kernels-x"
    target.mkdir()
    target.chmod(mode)
    ok, why = _jit.private_directory(target)
    assert not ok and "mode" in why and f"{mode:o}" in why


def test_a_symbolic_link_is_never_followed(tmp_path):
    real = tmp_path / "real"
    real.mkdir(mode=0o700)
    link = tmp_path / "kernels-x"
    link.symlink_to(real)
    ok, why = _jit.private_directory(link)
    assert not ok and "symbolic link" in why


def test_a_file_in_the_way_is_refused(tmp_path):
    (tmp_path / "kernels-x").write_text("x")
    ok, why = _jit.private_directory(tmp_path / "kernels-x")
    assert not ok and "not a directory" in why


def test_an_ancestor_writable_by_others_is_refused_unless_sticky(tmp_path):
    shared = tmp_path / "shared"
    shared.mkdir()
    shared.chmod(0o777)  # anyone may rename our directory away and put theirs in its place
    ok, why = _jit.private_directory(shared / "mine" / "kernels-x")
    assert not ok and "writable by other users" in why
    shared.chmod(0o1777)  # /tmp: sticky, so nobody can rename what is ours
    assert _jit.private_directory(shared / "mine2" / "kernels-x") == (True, None)


@pytest.mark.skipif(not AS_ROOT, reason="giving a directory to another user needs root")
def test_a_directory_of_another_user_is_refused(tmp_path):
    target = tmp_path / "kernels-x"
    target.mkdir(mode=0o700)
    os.chown(target, OTHER_UID, OTHER_UID)
    ok, why = _jit.private_directory(target)
    assert not ok and f"uid {OTHER_UID}" in why


def test_an_unwritable_place_is_skipped_without_a_warning(tmp_path):
    (tmp_path / "file").write_text("x")
    assert _jit.private_directory(tmp_path / "file" / "kernels-x") == (False, None)


# ------------------------------------------------------------ select_cache_dir
def test_a_refused_candidate_falls_back_to_the_next_with_one_warning(tmp_path):
    bad1, bad2, good = tmp_path / "bad1", tmp_path / "bad2", tmp_path / "good"
    for bad in (bad1, bad2):
        (bad / "kernels-s").mkdir(parents=True)
        (bad / "kernels-s").chmod(0o777)
    (tmp_path / "file-ish").write_text("a file where a directory would go: skipped silently")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        chosen = _jit.select_cache_dir([str(bad1), str(tmp_path / "file-ish" / "x"), str(bad2), str(good)], "s")
    assert chosen == good / "kernels-s"
    assert [w.category for w in caught] == [_jit.CacheWarning]
    assert str(bad1) in str(caught[0].message) and str(bad2) in str(caught[0].message)


def test_no_private_candidate_means_no_cache(tmp_path):
    bad = tmp_path / "bad"
    (bad / "kernels-s").mkdir(parents=True)
    (bad / "kernels-s").chmod(0o770)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        assert _jit.select_cache_dir([str(bad)], "s") is None
    assert len(caught) == 1 and "without a cache" in str(caught[0].message)
    with warnings.catch_warnings(record=True) as caught:  # nothing refused, nothing said
        warnings.simplefilter("always")
        (tmp_path / "file").write_text("x")
        assert _jit.select_cache_dir([str(tmp_path / "file" / "x")], "s") is None
    assert caught == []


# ------------------------------------------------------------ in a real process
_SCRIPT = """
import numpy as np
from stewart_l1.kernels import _jit
from stewart_l1.kernels.linalg import cond1_6
print(_jit.CACHE_DIR)
print(cond1_6(np.diag([1.0, 2, 3, 4, 5, 8])))
print(sum(cond1_6.stats.cache_hits.values()), sum(cond1_6.stats.cache_misses.values()))
"""


def _run(env: dict[str, str], cwd: Path) -> subprocess.CompletedProcess:
    base = {k: v for k, v in os.environ.items() if k not in ("STEWART_L1_CACHE_DIR", "NUMBA_CACHE_DIR")}
    base["PYTHONPATH"] = str(ROOT)
    return subprocess.run(
        [sys.executable, "-c", _SCRIPT], env={**base, **env}, cwd=cwd, capture_output=True, text=True, timeout=300
    )


def _plant(directory: Path, marker: Path) -> Path:
    """The attacker's move: the kernel's index file, as numba names it, holding the payload."""
    leaf = directory / f"kernels-{_jit._fingerprint()}"
    leaf.mkdir(parents=True)
    index = leaf / cond1_6._cache._cache_file._index_name
    index.write_bytes(pickle.dumps(Payload(marker)))
    for p in (directory, leaf, index):
        p.chmod(0o777)
        if AS_ROOT:
            os.chown(p, OTHER_UID, OTHER_UID)
    return index


def test_a_planted_cache_index_is_never_loaded(tmp_path):
    marker = tmp_path / "payload-ran"
    planted = _plant(tmp_path / "shared" / "stewart-l1-cache", marker)
    probe = tmp_path / "probe-ran-x"  # the payload is live: unpickling it runs it (same length of path)
    pickle.loads(planted.read_bytes().replace(os.fsencode(marker), os.fsencode(probe)))
    assert probe.is_dir()
    proc = _run({"STEWART_L1_CACHE_DIR": str(tmp_path / "shared" / "stewart-l1-cache")}, tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert not marker.exists(), "the planted index was unpickled"
    assert proc.stderr.count("\n") == 1 and "CacheWarning: kernel cache refused" in proc.stderr, proc.stderr
    assert "stewart-l1-cache" in proc.stderr
    used, value = proc.stdout.split("\n")[:2]
    assert "stewart-l1-cache" not in used and float(value) == pytest.approx(8.0)


def test_a_damaged_cache_file_is_ignored_and_rebuilt(tmp_path):
    cache = tmp_path / "cache"
    env = {"STEWART_L1_CACHE_DIR": str(cache)}
    first = _run(env, tmp_path)
    assert first.returncode == 0, first.stderr
    leaf = Path(first.stdout.split("\n")[0])
    assert leaf.parent == cache and _mode(leaf) == 0o700
    index = leaf / cond1_6._cache._cache_file._index_name
    data = sorted(leaf.glob(index.name.replace(".nbi", ".*.nbc")))
    assert index.is_file() and data
    for damage in ("truncate-index", "garble-index", "garble-data", "truncate-data"):
        target = index if damage.endswith("index") else data[0]
        raw = target.read_bytes()
        target.write_bytes(raw[: len(raw) // 3] if damage.startswith("truncate") else raw[:4] + os.urandom(64))
        proc = _run(env, tmp_path)
        assert proc.returncode == 0, (damage, proc.stderr)
        assert float(proc.stdout.split("\n")[1]) == pytest.approx(8.0), damage
        assert proc.stdout.split("\n")[2] == "0 1", damage  # a miss: compiled again
        again = _run(env, tmp_path)  # ... and written again: the next process loads it
        assert again.stdout.split("\n")[2] == "1 0", (damage, again.stdout, again.stderr)


def test_the_cache_can_be_switched_off(tmp_path):
    proc = _run({"STEWART_L1_CACHE_DIR": "off"}, tmp_path)
    assert proc.returncode == 0 and proc.stdout.split("\n")[0] == "None", proc.stderr


# ------------------------------------------------ the compilation machinery (docs/performance.md)
def _sum(a):
    acc = 0.0
    for v in a:
        acc += v
    return acc


def test_compile_once_compiles_the_first_types_only():
    """After its first compilation a ``compile_once`` kernel refuses other
    types with a TypeError (its caller converts), instead of compiling again."""
    f = _jit.kernel(_jit.variant(_sum, "_once"), cache=False, compile_once=True)
    assert f(np.arange(4.0)) == 6.0
    assert f(np.ones(3)) == 3.0  # (the same types: no new specialisation)
    with pytest.raises(TypeError):
        f(np.arange(4))  # int64: not compiled for it
    with pytest.raises(TypeError):
        f(np.arange(8.0)[::2])  # a strided view: another layout
    assert len(f.signatures) == 1


def test_an_explicit_signature_takes_constants_and_both_kinds_of_arrays():
    """One compilation for writable and read-only arrays (the signature's
    parameter is read-only), and none at the call."""
    from numba import types

    ro = types.Array(types.float64, 1, "C", readonly=True)
    f = _jit.kernel(_jit.variant(_sum, "_sig"), cache=False, signature=types.float64(ro))
    frozen = np.arange(3.0)
    frozen.setflags(write=False)
    assert f(np.arange(3.0)) == 3.0 and f(frozen) == 3.0
    assert len(f.signatures) == 1


def test_the_compile_recorder_names_each_compilation_and_its_own_time():
    def outer(a):
        return inner(a) + 1.0

    inner = _jit.kernel(_jit.variant(_sum, "_inner"), cache=False)
    outer_kernel = _jit.kernel(outer, cache=False)
    with _jit.record_compilations() as rec:
        assert outer_kernel(np.ones(2)) == 3.0
    names = [e[0] for e in rec.entries]
    assert any(n.endswith("_sum_inner") for n in names) and any(n.endswith("outer") for n in names)
    for _, signature, inclusive, exclusive in rec.entries:
        assert "float64" in signature and 0.0 < exclusive <= inclusive
    (outer_entry,) = [e for e in rec.entries if e[0].endswith("outer")]
    (inner_entry,) = [e for e in rec.entries if e[0].endswith("_sum_inner")]
    assert outer_entry[2] >= inner_entry[2]  # the callee compiled inside the caller


_PRELOAD = """
import numpy as np
from stewart_l1.kernels import _jit
from stewart_l1.kernels.linalg import cond1_6
if __import__("sys").argv[1] == "preload":
    print(_jit.preload("stewart_l1.kernels.linalg"), len(cond1_6.signatures))
else:
    print(cond1_6(np.diag([1.0, 2, 3, 4, 5, 8])))
"""


def test_preload_loads_the_cached_specialisations_without_a_call(tmp_path):
    """A first process compiles and saves ``cond1_6``; a second one loads it
    by :func:`_jit.preload`, before any call; with no cache entry it loads nothing."""
    base = {k: v for k, v in os.environ.items() if k not in ("STEWART_L1_CACHE_DIR", "NUMBA_CACHE_DIR")}
    env = {**base, "PYTHONPATH": str(ROOT), "STEWART_L1_CACHE_DIR": str(tmp_path / "cache")}

    def run(mode: str) -> str:
        proc = subprocess.run(
            [sys.executable, "-c", _PRELOAD, mode], env=env, capture_output=True, text=True, timeout=300
        )
        assert proc.returncode == 0, proc.stderr
        return proc.stdout.split()

    assert run("preload") == ["0", "0"]  # (an empty cache: nothing loaded, nothing compiled)
    assert float(run("call")[0]) == pytest.approx(8.0)
    loaded, signatures = map(int, run("preload"))
    assert loaded >= 1 and signatures == 1  # (cond1_6 and the callees it compiled and saved)


def test_entry_point_is_cached_per_argument_types_and_computes_the_kernels_result():
    """``entry_point``: one compiled entry point per dispatcher and argument types
    (the same callable again for arrays of the same types, another for another
    layout), giving the dispatcher's result."""
    from stewart_l1.kernels._jit import entry_point
    from stewart_l1.kernels.rotation import trig

    pose, cs, direct = np.array([0.1, -0.2, 0.5, 0.3, -0.4, 0.2]), np.empty(6), np.empty(6)
    call = entry_point(trig, pose, cs)
    assert entry_point(trig, pose.copy(), np.empty(6)) is call
    assert entry_point(trig, pose[::-1][::-1].copy(), np.empty(6)) is call
    read_only = pose.copy()
    read_only.flags.writeable = False
    assert entry_point(trig, read_only, cs) is not call  # (numba types the read-only flag)
    call(pose, cs)
    trig(pose, direct)
    np.testing.assert_array_equal(cs, direct)
