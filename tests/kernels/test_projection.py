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
    block_pattern_holds,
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
        b0 = pin.rnea(model, data, st.q, st.v, st.drift).copy()  # (the kernels' b0 = nle + M_f drift)
        nle = pin.nonLinearEffects(model, data, st.q, st.v).copy()
        Mf = np.triu(Mf_upper) + np.triu(Mf_upper, 1).T
        S = st.S.copy()
        out = np.empty((RESULT_ROWS, 6))
        assert project(Mf_upper, g, nle, kin.chain_record, out)
        # 24-term sums of O(1-10) products: round-off well below 1e-12 relative
        scale = np.abs(S.T @ Mf @ S).max()
        np.testing.assert_allclose(out[ROW_M:ROW_J_P], S.T @ Mf @ S, rtol=0, atol=1e-12 * scale)
        np.testing.assert_allclose(kin.chain_record[0]["W"], Mf @ S, rtol=0, atol=1e-12 * np.abs(Mf @ S).max())
        np.testing.assert_allclose(out[ROW_G], S.T @ g, rtol=0, atol=1e-12 * np.abs(S.T @ g).max())
        np.testing.assert_allclose(out[ROW_CXD], S.T @ b0 - S.T @ g, rtol=0, atol=1e-12 * np.abs(S.T @ b0).max())
        np.testing.assert_array_equal(out[ROW_J_P:ROW_CXD], st.J_p)
        np.testing.assert_array_equal(out[ROW_LENGTHS], st.lengths)
        np.testing.assert_array_equal(out[ROW_POSE], pose)
        np.testing.assert_array_equal(out[ROW_TWIST], twist)
        tau, wrench = rng.normal(size=6) * 100, rng.normal(size=6)
        acc = np.empty(6)
        assert forward(Mf_upper, nle, tau, wrench, kin.chain_record, acc) == 0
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
    nle = g.copy()
    out = np.empty((RESULT_ROWS, 6))
    assert project(Mf, g, nle, kin.chain_record, out)
    for bad in (g, nle):
        saved = bad[3]
        bad[3] = np.nan
        assert not project(Mf, g, nle, kin.chain_record, out)
        bad[3] = saved
    acc = np.empty(6)
    assert forward(Mf, nle, np.full(6, np.inf), np.zeros(6), kin.chain_record, acc) == 1
    assert forward(np.zeros_like(Mf), nle, np.zeros(6), np.zeros(6), kin.chain_record, acc) == 2


def test_a_compiled_call_skips_the_dispatcher_after_its_first_call(platform, rng):
    """``CompiledCall``: the first call through numba's dispatcher, then the entry
    point of that specialisation, with the same results (bit for bit: the same code)."""
    kin = platform.kinematics
    model = platform.chain.model
    data = model.createData()
    pose = platform.params.home_pose + rng.uniform(-0.05, 0.05, 6)
    st = kin.chain_state(pose, rng.normal(size=6))
    Mf = pin.crba(model, data, st.q).copy()
    nle = rng.normal(size=model.nv)
    tau, wrench = rng.normal(size=6) * 100.0, rng.normal(size=6)
    fast = CompiledCall(forward)
    first, second, direct = np.empty(6), np.empty(6), np.empty(6)
    assert fast.call(Mf, nle, tau, wrench, kin.chain_record, first) == 0
    assert fast.call != fast._first  # (the entry point from now on)
    assert fast.call(Mf, nle, tau, wrench, kin.chain_record, second) == 0
    assert forward(Mf, nle, tau, wrench, kin.chain_record, direct) == 0
    np.testing.assert_array_equal(first, direct)
    np.testing.assert_array_equal(second, direct)


def test_the_projection_sums_over_the_trees_blocks(platform):
    """``mass_matrix`` sums over the legs' 3x3 blocks and the free flyer's 6x6 one:
    the tree's pattern lies in those blocks, and a pair coupling two legs does not."""
    w = platform.kinematics.chain_record[0]
    pairs, idx_v = w["mass_pairs"], w["idx_v"]
    assert block_pattern_holds(pairs, idx_v)
    leg0, leg1, ff = int(idx_v[0]), int(idx_v[1]), int(idx_v[18])
    assert not block_pattern_holds(np.vstack([pairs, [[min(leg0, leg1), max(leg0, leg1)]]]), idx_v)
    assert not block_pattern_holds(np.vstack([pairs, [[min(leg0, ff), max(leg0, ff)]]]), idx_v)
