"""The compiled capability kernel on a hand-solvable case; the classification's
kinematics against the dynamics kernel's."""

from __future__ import annotations

import numpy as np
import pytest

import stewart_l1
from stewart_l1.dynamics.virtual_work import kernel_constants
from stewart_l1.kernels.rotation import trig
from stewart_l1.kernels.virtual_work import OK, vw_dynamics
from stewart_l1.kernels.workspace import capability_pose, pose_jacobian


def test_capability_closed_form():
    # J_p = I, M = diag(m): tau = G + M a, so along +e_k: (hi_k - G_k) / m_k, along -e_k: (G_k - lo_k) / m_k
    m = np.array([1.0, 2.0, 4.0, 0.5, 0.25, 1.0])
    G = np.array([10.0, 0.0, -20.0, 1.0, 0.0, 3.0])
    lo, hi = -100.0 * np.ones(6), 100.0 * np.ones(6)
    tau, up, down = np.empty(6), np.empty(6), np.empty(6)
    env = np.array([10.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    ok, scale = capability_pose(np.eye(6), np.diag(m), G, lo, hi, env, tau, up, down)
    assert ok
    np.testing.assert_allclose(tau, G)
    np.testing.assert_allclose(up, (hi - G) / m)
    np.testing.assert_allclose(down, (G - lo) / m)
    assert scale == pytest.approx(min(hi[0] - G[0], G[0] - lo[0]) / (m[0] * env[0]))
    # a coupled J_p: the forces are J_p^-T (G + M a)
    J = np.eye(6)
    J[0, 1] = 0.5
    ok, _ = capability_pose(J, np.diag(m), G, lo, hi, np.zeros(6), tau, up, down)
    np.testing.assert_allclose(tau, np.linalg.solve(J.T, G))
    for k in range(6):
        t = np.linalg.solve(J.T, G + np.diag(m)[:, k] * up[k])
        assert np.max(t) == pytest.approx(100.0) or np.min(t) == pytest.approx(-100.0)
    # gravity beyond the limits, and a singular J_p
    ok, scale = capability_pose(np.eye(6), np.diag(m), 200.0 * np.ones(6), lo, hi, np.zeros(6), tau, up, down)
    assert not ok and scale == 0.0 and np.all(up == 0) and tau[0] == 200.0
    ok, _ = capability_pose(np.zeros((6, 6)), np.diag(m), G, lo, hi, np.zeros(6), tau, up, down)
    assert not ok and np.all(tau == 0)


def test_pose_jacobian_is_the_kinematic_half_of_vw_dynamics():
    """``pose_jacobian`` (the path check's kinematics) gives the ``J_p`` and leg
    lengths of ``vw_dynamics`` at random poses near home (the same helpers:
    equal to rounding; 1e-13 covers a different operation order on another
    CPU), and False for a non-finite pose."""
    params = stewart_l1.load_params()
    pc = kernel_constants(params, "tsai")[0]
    rng = np.random.default_rng(7)
    cs, J, lengths = np.empty(6), np.empty((6, 6)), np.empty(6)
    M, J_ref, lengths_ref = np.empty((6, 6)), np.empty((6, 6)), np.empty(6)
    Cxd, G, R, rows = np.empty(6), np.empty(6), np.empty((3, 3)), np.empty((2, 6))
    for _ in range(20):
        pose = params.home_pose + rng.uniform(-1, 1, 6) * np.array([0.1, 0.1, 0.1, 0.3, 0.3, 0.3])
        trig(pose, cs)
        assert pose_jacobian(pose, cs, pc, J, lengths)
        assert vw_dynamics(pose, np.zeros(6), cs, pc, M, Cxd, G, J_ref, lengths_ref, R, rows) == OK
        np.testing.assert_allclose(J, J_ref, rtol=0, atol=1e-13)
        np.testing.assert_allclose(lengths, lengths_ref, rtol=0, atol=1e-13)
    bad = params.home_pose.copy()
    bad[3] = np.nan
    trig(bad, cs)
    assert not pose_jacobian(bad, cs, pc, J, lengths)
