"""The virtual-work leg and platform terms shared by vw_dynamics and its tangent,
against their NumPy statement (the formulas of :mod:`stewart_l1.kernels.virtual_work`)."""

from __future__ import annotations

import numpy as np
import pytest

from stewart_l1.conventions import UJOINT_COS2_MIN, rotation_from_euler
from stewart_l1.kernels.rotation import rotation_entries, trig
from stewart_l1.kernels.virtual_work import _batch_trig, anchor_force, leg_gravity, spin_terms, world_inertia
from stewart_l1.model.kernel_constants import constants_record
from tests.conftest import asymmetric_params


@pytest.fixture(scope="module")
def pc():
    return constants_record(asymmetric_params())[0]


def _unit(rng):
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def test_world_inertia_and_leg_gravity(pc, rng):
    for _ in range(20):
        angles = rng.uniform(-1.0, 1.0, 3)
        cs = np.empty(6)
        trig(np.r_[0, 0, 0, angles], cs)
        R = rotation_from_euler(angles)
        P = R @ pc["platform_inertia"] @ R.T  # (the tensor about the c.o.g., platform axes)
        np.testing.assert_allclose(world_inertia(pc, rotation_entries(cs)), P[np.triu_indices(3)], atol=1e-15)
        s, il = _unit(rng), rng.uniform(1.2, 2.5)
        g, m2, mu = pc["gravity"], pc["rod_mass"], pc["mu"]
        H, mul, sg = leg_gravity(pc, il, tuple(s))
        np.testing.assert_allclose(H, -m2 * g - mu * il * (g - (s @ g) * s), rtol=1e-14, atol=1e-14)
        assert mul == pytest.approx(mu * il, rel=1e-15) and sg == pytest.approx(s @ g, rel=1e-14)


def test_anchor_force_coefficients(pc, rng):
    """``F = alpha a + c_s s + c_sd s_dot`` with the lumped leg inertia of the record."""
    m2, e2, ka = pc["rod_mass"], pc["rod_cog_offset"], pc["k_alpha"]
    for _ in range(20):
        s, il, ld = _unit(rng), rng.uniform(1.2, 2.5), rng.normal()
        sd, a = rng.normal(size=3), rng.normal(size=3)
        sd -= (sd @ s) * s  # (s_dot is orthogonal to s)
        mr = rng.choice([0.0, rng.uniform(0.5, 50.0)])  # a reflected actuator mass [kg], or none
        f = anchor_force(pc, il, tuple(s), ld, tuple(sd), tuple(a), mr)
        alpha = (ka * il - 2 * m2 * e2) * il + m2
        # the rotor's m_r l_ddot s with l_ddot = s.a + l |s_dot|^2
        c_s = (m2 - alpha + mr) * (s @ a) + (m2 * e2 + mr / il) * (sd @ sd)
        c_sd = 2 * ld * il * (m2 * e2 - ka * il)
        assert f.alpha == pytest.approx(alpha, rel=1e-14) and f.gamma == pytest.approx(m2 - alpha + mr, rel=1e-12)
        np.testing.assert_allclose(f.F, alpha * a + c_s * s + c_sd * sd, rtol=1e-13, atol=1e-13)


def test_spin_terms_refuse_the_joint_singularity(pc, rng):
    """A leg along the joint's first axis (``cos^2 q2 <= UJOINT_COS2_MIN``) is
    flagged; just off it the terms are finite."""
    a1 = _unit(rng)
    u, sd, a = (tuple(rng.normal(size=3)) for _ in range(3))
    assert not spin_terms(tuple(a1), tuple(a1), 2.0, u, 0.1, sd, a, 0.01).ok
    tilt = np.sqrt(4 * UJOINT_COS2_MIN)  # cos^2 q2 ~ 4 UJOINT_COS2_MIN
    perp = np.cross(a1, _unit(rng))
    off = np.cos(tilt) * a1 + np.sin(tilt) * perp / np.linalg.norm(perp)
    sp = spin_terms(tuple(a1), tuple(off), 2.0, u, 0.1, sd, a, 0.01)
    assert sp.ok and np.all(np.isfinite(sp.F)) and sp.cos2 == pytest.approx(np.sin(tilt) ** 2, rel=1e-6)


def test_batch_trig_is_trig(rng):
    """The batch's cosines and sines (one ``sincos`` per angle where the C library
    has it) against :func:`trig`'s ``cos`` and ``sin``: within one unit in the last
    place (both are libm's correctly rounded-or-nearly results; glibc's agree bit for
    bit), over small, large and special angles."""
    angles = np.concatenate([rng.uniform(-0.5, 0.5, 3000), rng.uniform(-10, 10, 3000), rng.normal(size=3000) * 1e4])
    angles = np.concatenate([angles, [0.0, -0.0, 1e-300, np.pi / 2, -np.pi, 1e22]])
    for row in angles.reshape(-1, 3):
        pose = np.r_[0.0, 0.0, 0.0, row]
        a, b = np.empty(6), np.empty(6)
        _batch_trig(pose, a)
        trig(pose, b)
        assert np.all(np.abs(a - b) <= np.spacing(np.abs(b))), row
