"""The compiled projection of the tree terms equals the dense NumPy products."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from stewart_l1.kernels._jit import CompiledCall
from stewart_l1.kernels.projection import (
    RESULT_ROWS,
    ROW_CXD,
    ROW_G,
    ROW_J_P,
    ROW_LENGTHS,
    ROW_M,
    ROW_POSE,
    ROW_TWIST,
    forward,
    project,
)
from tests.conftest import random_poses


def _generic_model(platform, rng):
    """The platform's tree with generic inertias (off-axis c.o.g., products of
    inertia): a full M_f pattern, unlike the axisymmetric shipped legs."""
    model = platform.chain.model.copy()
    for j in range(1, model.njoints):
        A = rng.normal(size=(3, 3))
        model.inertias[j] = pin.Inertia(1.0 + rng.random(), rng.normal(size=3) * 0.1, A @ A.T + np.eye(3))
    return model


def test_sparse_projection_equals_the_dense_products(platform, rng):
    kin = platform.kinematics
    model = _generic_model(platform, rng)
    data = model.createData()
    for pose in random_poses(platform, rng, 10):
        twist = rng.normal(size=6)
        st = kin.chain_state(pose, twist)
        Mf_upper = pin.crba(model, data, st.q).copy()  # (upper triangle only, as crba leaves it)
        g = pin.computeGeneralizedGravity(model, data, st.q).copy()
        b0 = pin.rnea(model, data, st.q, st.v, st.drift).copy()
        Mf = np.triu(Mf_upper) + np.triu(Mf_upper, 1).T
        S = st.S.copy()
        out = np.empty((RESULT_ROWS, 6))
        assert project(Mf_upper, g, b0, kin.chain_record, out)
        # 24-term sums of O(1-10) products: round-off well below 1e-12 relative
        scale = np.abs(S.T @ Mf @ S).max()
        np.testing.assert_allclose(out[ROW_M:ROW_J_P], S.T @ Mf @ S, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(out[ROW_G], S.T @ g, rtol=0, atol=1e-12 * np.abs(S.T @ g).max())
        np.testing.assert_allclose(out[ROW_CXD], S.T @ b0 - S.T @ g, rtol=0, atol=1e-12 * np.abs(S.T @ b0).max())
        np.testing.assert_array_equal(out[ROW_J_P:ROW_CXD], st.J_p)
        np.testing.assert_array_equal(out[ROW_LENGTHS], st.lengths)
        np.testing.assert_array_equal(out[ROW_POSE], pose)
        np.testing.assert_array_equal(out[ROW_TWIST], twist)
        tau, wrench = rng.normal(size=6) * 100, rng.normal(size=6)
        acc = np.empty(6)
        assert forward(Mf_upper, b0, tau, wrench, kin.chain_record, acc) == 0
        expected = np.linalg.solve(S.T @ Mf @ S, st.J_p.T @ tau + wrench - S.T @ b0)
        np.testing.assert_allclose(acc, expected, rtol=1e-10, atol=1e-10 * np.abs(expected).max())


def test_non_finite_terms_are_reported(platform, rng):
    kin = platform.kinematics
    pose = platform.params.home_pose
    st = kin.chain_state(pose, np.zeros(6))
    model = platform.chain.model
    data = model.createData()
    Mf = pin.crba(model, data, st.q).copy()
    g = pin.computeGeneralizedGravity(model, data, st.q).copy()
    b0 = g.copy()
    out = np.empty((RESULT_ROWS, 6))
    assert project(Mf, g, b0, kin.chain_record, out)
    for bad in (g, b0):
        saved = bad[3]
        bad[3] = np.nan
        assert not project(Mf, g, b0, kin.chain_record, out)
        bad[3] = saved
    acc = np.empty(6)
    assert forward(Mf, b0, np.full(6, np.inf), np.zeros(6), kin.chain_record, acc) == 1
    assert forward(np.zeros_like(Mf), b0, np.zeros(6), np.zeros(6), kin.chain_record, acc) == 2


def test_a_compiled_call_skips_the_dispatcher_after_its_first_call(platform, rng):
    """``CompiledCall``: the first call through numba's dispatcher, then the entry
    point of that specialisation, with the same results (bit for bit: the same code)."""
    kin = platform.kinematics
    model = platform.chain.model
    data = model.createData()
    pose = platform.params.home_pose + rng.uniform(-0.05, 0.05, 6)
    st = kin.chain_state(pose, rng.normal(size=6))
    Mf = pin.crba(model, data, st.q).copy()
    b0 = rng.normal(size=model.nv)
    tau, wrench = rng.normal(size=6) * 100.0, rng.normal(size=6)
    fast = CompiledCall(forward)
    first, second, direct = np.empty(6), np.empty(6), np.empty(6)
    assert fast.call(Mf, b0, tau, wrench, kin.chain_record, first) == 0
    assert fast.call != fast._first  # (the entry point from now on)
    assert fast.call(Mf, b0, tau, wrench, kin.chain_record, second) == 0
    assert forward(Mf, b0, tau, wrench, kin.chain_record, direct) == 0
    np.testing.assert_array_equal(first, direct)
    np.testing.assert_array_equal(second, direct)
