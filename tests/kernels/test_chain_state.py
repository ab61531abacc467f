"""The compiled kinematics kernel equals the readable NumPy kinematics."""

from __future__ import annotations

import numpy as np
import pytest

from stewart_l1.kernels.chain_state import closed_chain_state, closed_chain_state_finite
from stewart_l1.kernels.rotation import trig
from tests.conftest import random_poses


def test_kernel_matches_numpy_reference(platform, rng):
    kin = platform.kinematics
    for pose in random_poses(platform, rng, 30):
        twist = rng.normal(size=6)
        st = kin.chain_state(pose, twist)
        legs = kin.legs(pose)
        np.testing.assert_allclose(st.q, kin.configuration(pose), atol=1e-14)
        np.testing.assert_allclose(st.S, kin.velocity_map(pose), atol=1e-13)
        np.testing.assert_allclose(st.drift, kin.drift_acceleration(pose, twist), atol=1e-12)
        np.testing.assert_allclose(st.J_p, legs.J_p, atol=1e-14)
        np.testing.assert_allclose(st.lengths, legs.lengths, atol=1e-15)
        np.testing.assert_allclose(st.R, legs.R, atol=1e-15)


def test_kernel_quaternion_branches(platform):
    """Large rotations exercise every branch of the matrix-to-quaternion code."""
    kin = platform.kinematics
    for angles in ([3.0, 0.1, 0.2], [0.1, 3.0, 0.2], [0.1, 0.2, 3.0], [0.0, 0.0, 0.0]):
        pose = np.concatenate([platform.params.home_pose[:3], angles])
        np.testing.assert_allclose(kin.chain_state(pose, np.zeros(6)).q, kin.configuration(pose), atol=1e-14)


def test_checked_kernel_writes_the_same_state_and_reports_non_finite_rows(platform, rng):
    """closed_chain_state_finite (the Pinocchio plant's: cosines and sines
    passed in, finiteness probed as written) writes exactly what
    closed_chain_state writes, and is False where an entry is not finite (an
    overflow) or an input is."""
    kin = platform.kinematics
    plain, checked = kin.chain_record.copy(), kin.chain_record.copy()
    fields = ("q", "S", "drift", "v", "J_p", "lengths", "R", "cs", "pose", "twist")
    for pose in random_poses(platform, rng, 5):
        twist = rng.normal(size=6)
        cs = np.empty(6)
        trig(pose, cs)
        assert closed_chain_state(pose, twist, plain)
        assert closed_chain_state_finite(pose, twist, cs, checked)
        for name in fields:  # (the same arithmetic in the same kernels; 1e-15: room for a compiler's FMA only)
            np.testing.assert_allclose(checked[0][name], plain[0][name], rtol=1e-15, atol=1e-15, err_msg=name)
    # a finite but huge twist: the drift overflows to inf (the plain kernel leaves that to its caller)
    pose = platform.params.home_pose.copy()
    trig(pose, cs)
    huge = np.full(6, 1e200)
    assert closed_chain_state(pose, huge, plain)
    assert not np.all(np.isfinite(plain[0]["drift"]))
    assert not closed_chain_state_finite(pose, huge, cs, checked)
    assert closed_chain_state_finite(pose, np.zeros(6), cs, checked)
    assert not closed_chain_state_finite(pose, np.full(6, np.nan), cs, checked)


def test_a_zero_length_leg_gives_nan_rows_and_a_typed_error(platform):
    """A pose that puts a platform anchor on its base anchor (leg 0 of length 0):
    the kernels write NaN rows for that leg instead of raising numba's
    ZeroDivisionError, the checked kernel reports them, and the public dynamics
    raise a StewartL1Error (the pose is far outside any workspace, but the API
    must still refuse it cleanly)."""
    from stewart_l1.exceptions import StewartL1Error

    kin = platform.kinematics
    home = platform.params.home_pose.copy()
    legs = kin.legs(home)
    pose = home.copy()
    pose[:3] -= legs.lengths[0] * legs.s[0]  # (the c.o.g. moved by minus leg 0's vector: that leg's length is 0)
    with np.errstate(invalid="ignore"):  # (the readable leg directions divide by that length)
        assert abs(kin.leg_lengths(pose)[0]) < 1e-12
    record = kin.chain_record.copy()
    twist = np.array([0.1, -0.2, 0.05, 0.3, 0.1, -0.2])
    assert closed_chain_state(pose, twist, record)  # (False is kept for non-finite inputs)
    assert np.isnan(record[0]["S"]).any() and np.isnan(record[0]["drift"]).any()
    cs = np.empty(6)
    trig(pose, cs)
    assert not closed_chain_state_finite(pose, twist, cs, record)
    with pytest.raises(StewartL1Error):
        platform.task_space_dynamics(pose, twist)
