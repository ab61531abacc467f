"""The compiled forward solve (kernels.forward, projection.tree_forward_accel) against
its NumPy twin, ``TaskSpaceDynamics.forward`` / ``np.linalg.solve``."""

from __future__ import annotations

import numpy as np
import pytest

from stewart_l1.dynamics.result import TaskSpaceDynamics
from stewart_l1.kernels.forward import actuator_force, forward_accel, solve_mass
from stewart_l1.kernels.projection import tree_forward_accel


def _spd(rng, n=6):
    """A random symmetric positive definite matrix with cond ~ 10-100."""
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    return Q @ np.diag(rng.uniform(1.0, 50.0, n)) @ Q.T


def _terms(rng):
    M = _spd(rng)
    J_p = rng.normal(size=(6, 6))
    return M, rng.normal(size=6) * 10, rng.normal(size=6) * 100, J_p, rng.normal(size=6) * 300, rng.normal(size=6)


def test_forward_accel_equals_the_numpy_solve(rng):
    """Cholesky against LU: both backward stable, so they agree to ~cond(M) eps
    (cond <= 50 here): 1e-12 relative."""
    for _ in range(50):
        M, Cxd, G, J_p, tau, wrench = _terms(rng)
        a = np.empty(6)
        assert forward_accel(M, Cxd, G, J_p, tau, wrench, np.empty((6, 6)), a)
        ref = TaskSpaceDynamics(M, Cxd, G, J_p, np.ones(6), np.zeros(6), np.zeros(6)).forward(tau, wrench)
        np.testing.assert_allclose(a, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
        jt = J_p.T @ tau  # the generalized force of the legs, entry by entry (sums of 6 products: ulps apart)
        for i in range(6):
            expect = pytest.approx(1.5 + jt[i], rel=1e-13, abs=1e-13 * np.abs(jt).max())
            assert actuator_force(J_p, tau, i, 1.5) == expect


def test_tree_forward_accel_projects_the_tree_bias(rng):
    """With ``a = F - S^T b0`` on entry (``S^T b0 = Cxd + G``) the tree form is the same solve."""
    for _ in range(20):
        M, _, _, J_p, tau, wrench = _terms(rng)
        S, b0 = rng.normal(size=(30, 6)), rng.normal(size=30)
        a = wrench - S.T @ b0
        assert tree_forward_accel(J_p, tau, M, np.empty((6, 6)), a)
        ref = np.linalg.solve(M, wrench + J_p.T @ tau - S.T @ b0)
        np.testing.assert_allclose(a, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())


def test_a_mass_matrix_that_is_not_positive_definite_is_refused(rng):
    M, Cxd, G, J_p, tau, wrench = _terms(rng)
    M[2, 2] = -1.0
    a = np.empty(6)
    assert not forward_accel(M, Cxd, G, J_p, tau, wrench, np.empty((6, 6)), a)
    x = np.ones(6)
    assert not solve_mass(np.full((6, 6), np.nan), np.empty((6, 6)), x) and np.all(x == 1.0)
