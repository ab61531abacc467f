"""The batched workspace classification against Kinematics.check_workspace and
check_path (same decisions, same limiting constraint, same failures)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import stewart_l1
from stewart_l1.exceptions import OptionError, ShapeError, StewartL1Error
from stewart_l1.model.params import Limits
from stewart_l1.sim.scenarios import check_path, make_scenario
from stewart_l1.workspace.classify import (
    LIMIT_ERRORS,
    LIMITS,
    classify_path,
    classify_poses,
    normalization_length,
    pose_failure,
)

#: Limits that all bite near home, with the paper's geometry: over random poses within
#: +-0.3 m, +-0.6 rad of home, 95 % fail the stroke first, 4 % the joint, 0.2 % cond(J_p)
#: (3.8 at home), 0.45 % pass.
TIGHT = Limits(leg_length_min=0.38, leg_length_max=0.8, joint_angle_max=np.deg2rad(22.0), condition_number_max=4.8)


@pytest.fixture(scope="module")
def tight_platform() -> stewart_l1.Platform:
    return stewart_l1.load_platform(stewart_l1.load_params().replace(limits=TIGHT))


def _official(kin, pose) -> tuple[str, str] | None:
    try:
        kin.check_workspace(pose)
    except StewartL1Error as exc:
        return type(exc).__name__, str(exc)
    return None


def _no_leg(message: str) -> str:
    return re.sub(r"leg \d", "leg #", message)


def _boundary_poses(platform, rng, n: int) -> np.ndarray:
    """Pairs of poses 1e-6 (relative) on either side of the check_workspace
    boundary along the 12 axis rays and ``n`` random rays from home (found by
    bisection to 1e-12 relative)."""
    kin, home = platform.kinematics, platform.params.home_pose
    out = []
    scale = np.array([0.4, 0.4, 0.4, 0.8, 0.8, 0.8])
    axis_rays = [sign * scale[k] * np.eye(6)[k] for k in range(6) for sign in (-1.0, 1.0)]
    total = 2 * (n + len(axis_rays))
    while len(out) < total:
        d = axis_rays.pop() if axis_rays else rng.normal(size=6) * scale * rng.uniform(0.2, 1.0, 6)
        hi = 1.0
        while _official(kin, home + hi * d) is None and hi < 64:
            hi *= 2
        if _official(kin, home + hi * d) is None:
            continue
        lo = 0.0
        while hi - lo > 1e-12 * hi:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _official(kin, home + mid * d) is None else (lo, mid)
        out += [home + lo * (1 - 1e-6) * d, home + hi * (1 + 1e-6) * d]
    return np.array(out)


@pytest.mark.parametrize("which", ["paper", "tight"])
def test_same_decision_and_limit_as_check_workspace(platform, tight_platform, rng, which):
    plat = platform if which == "paper" else tight_platform
    kin = plat.kinematics
    near = _boundary_poses(plat, rng, 60)
    wide = plat.params.home_pose + rng.uniform(-1, 1, (400, 6)) * [0.6, 0.6, 0.5, 1.2, 1.2, 1.6]
    poses = np.concatenate([near, wide])
    c = classify_poses(plat.params, poses)
    seen = set()
    for i, pose in enumerate(poses):
        official = _official(kin, pose)
        name = c.limiting_name(i)
        assert (official is None) == (name is None) == bool(c.inside[i]), (i, official, name)
        if official is not None:
            seen.add(name)
            # Same class and wording; the leg number may differ only where two legs tie
            # (symmetric poses: equal deflections up to round-off), checked separately.
            assert official[0] == LIMIT_ERRORS[name]
            assert _no_leg(official[1]) == _no_leg(c.message(i))
            if name == "joint":
                legs = kin.legs(pose)
                tilt = np.arccos(np.clip(np.sum(legs.s * kin.s_home, axis=1), -1, 1))
                assert tilt[c.deflection_leg[i]] == pytest.approx(tilt.max(), rel=1e-9)
    # the sample reaches every limit the parameters set (the paper's has no stroke)
    expected = {"below_base", "joint", "condition"} | ({"stroke"} if which == "tight" else set())
    assert seen >= expected


def test_measures_against_numpy(platform, rng):
    kin = platform.kinematics
    poses = platform.params.home_pose + rng.uniform(-1, 1, (200, 6)) * [0.3, 0.3, 0.3, 0.6, 0.6, 0.6]
    c = classify_poses(platform.params, poses)
    L = normalization_length(platform.params)
    assert L == pytest.approx(0.504, rel=1e-12)  # paper: anchors on a 0.504 m circle through the c.o.g. plane
    for i, pose in enumerate(poses):
        legs = kin.legs(pose)
        sv = np.linalg.svd(legs.J_p, compute_uv=False)
        svn = np.linalg.svd(legs.J_p @ np.diag([1, 1, 1, 1 / L, 1 / L, 1 / L]), compute_uv=False)
        # both SVDs: absolute errors ~ eps sigma_max; cond here < 1e3, so 1e-12 relative holds with margin
        assert c.condition_number[i] == pytest.approx(sv[0] / sv[-1], rel=1e-12)
        assert c.sigma_min[i] == pytest.approx(svn[-1], rel=1e-12)
        assert c.det[i] == pytest.approx(np.linalg.det(legs.J_p), rel=1e-11)
        np.testing.assert_allclose(c.leg_lengths[i], legs.lengths, rtol=0, atol=1e-14)
        tilt = np.arccos(np.clip(np.sum(legs.s * kin.s_home, axis=1), -1, 1))
        # arccos near 0 loses digits: 1e-7 rad (sqrt(eps)) where the deflection is tiny
        assert c.deflection[i] == pytest.approx(tilt.max(), abs=1e-7)
        assert c.deflection_leg[i] == int(np.argmax(tilt)) or tilt.max() - tilt[c.deflection_leg[i]] < 1e-12


def test_serial_and_parallel_agree(platform, rng):
    poses = platform.params.home_pose + rng.uniform(-1, 1, (3000, 6)) * [0.5, 0.5, 0.4, 1.0, 1.0, 1.0]
    a = classify_poses(platform.params, poses, parallel=False)
    b = classify_poses(platform.params, poses, parallel=True)
    np.testing.assert_array_equal(a.flags, b.flags)
    np.testing.assert_array_equal(a.condition_number, b.condition_number)
    np.testing.assert_array_equal(a.det, b.det)
    counts = a.counts()
    assert set(counts) == set(LIMITS)
    assert counts["joint"] == int(np.count_nonzero(a.flags & 4))


def test_bad_input(platform):
    with pytest.raises(ShapeError):
        classify_poses(platform.params, np.zeros((3, 5)))
    with pytest.raises(ShapeError):
        classify_poses(platform.params, [0, 0, np.nan, 0, 0, 0])
    with pytest.raises(OptionError, match="force limits"):
        classify_poses(platform.params, platform.params.home_pose, capability=True)
    c = classify_poses(platform.params, np.zeros((0, 6)))
    assert len(c) == 0
    below = classify_poses(platform.params, [0, 0, -0.1, 0, 0, 0])
    assert below.limiting_name(0) == "below_base" and not below.inside[0]


@pytest.mark.parametrize(("scale", "duration", "n"), [(1.0, 2.0, 201), (0.8, 2.0, 201), (1.0, 4.0, 501)])
def test_path_reproduces_check_path_on_the_sine(platform, scale, duration, n):
    """The paper's sine crosses a parallel singularity between t = 1.47 and 1.48 s
    (tests/sim/test_scenarios.py); 80 % of its amplitude stays inside."""
    scenario = make_scenario("sine", amplitude_scale=scale)
    t = np.linspace(0.0, duration, n)
    path = classify_path(platform.params, t, scenario.reference(t))
    official = check_path(platform, scenario, duration, n)
    assert path.failures() == official.failures
    assert path.reachable == official.reachable == (scale != 1.0)
    np.testing.assert_allclose(path.condition_number, official.condition_number, rtol=1e-10)
    np.testing.assert_allclose(path.leg_lengths, official.leg_lengths, rtol=0, atol=1e-14)
    if scale == 1.0:
        first = path.first_failure  # the first sample past the crossing at t ~ 1.4704 s
        assert t[first - 1] < 1.4704 < t[first]
        tc = path.crossing_times()  # det(J_p) interpolated to zero between the samples
        assert t[first - 1] < tc[0] < t[first] and tc[0] == pytest.approx(1.4704, abs=2e-4)
        d = path.to_dict()
        assert d["crossings"] == path.crossings.size and not d["reachable"]
    else:
        assert path.first_failure is None and path.crossings.size == 0


def test_path_reproduces_check_path_on_planner(platform):
    """Table 2's planner path leaves the workspace (legs below 0.2 m): rejected
    samples, not only crossings, must match check_path too."""
    scenario = make_scenario("planner")
    t = np.linspace(0.0, 2 * np.pi / 1.6, 401)
    path = classify_path(platform.params, t, scenario.reference(t))
    official = check_path(platform, scenario, t[-1], 401)
    assert path.failures() == official.failures
    assert any(kind != "SingularityCrossing" for _, kind, _ in official.failures)


def test_pose_failure_matches_check_workspace(platform):
    kin = platform.kinematics
    # home, near the 90-degree-yaw singularity (cond 5e7: well above round-off), below the base, far out
    near_singular = [0, 0, 0.48, 0, 0, np.pi / 2 - 1e-7]
    for pose in ([0, 0, 0.48, 0, 0, 0], near_singular, [0, 0, -1, 0, 0, 0], [1.5, 0, 0.3, 0, 0, 0]):
        official = _official(kin, np.array(pose, dtype=float))
        got = pose_failure(platform.params, pose)
        assert got == (None if official is None else f"{official[0]}: {official[1]}")


_NO_DYNAMICS = """
import numpy as np
import stewart_l1
from stewart_l1.kernels import _jit
from stewart_l1.workspace.classify import classify_path
params = stewart_l1.load_params()
t = np.linspace(0.0, 1.0, 5)
with _jit.record_compilations() as record:
    classify_path(params, t, np.tile(params.home_pose, (5, 1)))
print(len(record.entries))
print(",".join(e[0] for e in record.entries))
"""


def test_the_path_check_compiles_no_dynamics(tmp_path):
    """A path check (no capability) on an empty kernel cache compiles the
    classification, not the dynamics (``vw_dynamics``) nor the capability:
    they were most of a first ``simulate``'s path check (docs/performance.md)."""
    root = Path(__file__).resolve().parents[2]
    env = {k: v for k, v in os.environ.items() if k not in ("STEWART_L1_CACHE_DIR", "NUMBA_CACHE_DIR")}
    env.update(PYTHONPATH=str(root), STEWART_L1_CACHE_DIR=str(tmp_path / "cache"))
    proc = subprocess.run(
        [sys.executable, "-c", _NO_DYNAMICS], env=env, capture_output=True, text=True, timeout=600, check=True
    )
    count, names = proc.stdout.split("\n")[:2]
    assert int(count) > 0 and "classify_pose" in names  # (the recorder saw the compilation)
    assert "vw_dynamics" not in names and "capability" not in names
