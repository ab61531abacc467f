"""Reference model (Eqs. 32-34): structure, k_g, Lyapunov P, exact ZOH."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
import scipy.signal

from stewart_l1.control import (
    PAPER_C0,
    PAPER_G0,
    PAPER_M0,
    ReferenceModel,
    expm_action,
    lyapunov_p,
    matched_estimates,
    zoh_discretize,
)
from stewart_l1.control.reference_model import TAYLOR_TOL, taylor_degree
from stewart_l1.exceptions import ControllerError, ShapeError, StewartL1Error


@pytest.fixture
def ref() -> ReferenceModel:
    return ReferenceModel(PAPER_M0)


def test_structure_matches_eq34(ref):
    I6 = np.eye(6)
    np.testing.assert_array_equal(ref.A_m[:6, :6], 0.0)
    np.testing.assert_array_equal(ref.A_m[:6, 6:], I6)
    np.testing.assert_allclose(ref.A_m[6:, :6], -100.0 * I6)
    np.testing.assert_allclose(ref.A_m[6:, 6:], -14.0 * I6)
    np.testing.assert_array_equal(ref.b[:6], 0.0)
    np.testing.assert_allclose(ref.b[6:] @ PAPER_M0, I6, atol=1e-12)
    np.testing.assert_array_equal(ref.c, np.hstack([I6, np.zeros((6, 6))]))


def test_k_g_closed_form_and_unit_dc_gain(ref):
    # k_g = -(c A_m^-1 b)^-1 = M0 Wn^2.
    np.testing.assert_allclose(ref.k_g, 100.0 * PAPER_M0, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(ref.dc_gain(), np.eye(6), atol=1e-12)
    # DC gain from the transfer function at s -> 0 as well.
    G0 = ref.c @ np.linalg.solve(1e-9 * np.eye(12) - ref.A_m, ref.b @ ref.k_g)
    np.testing.assert_allclose(G0, np.eye(6), atol=1e-8)


def test_per_axis_wn_zeta(rng):
    wn = rng.uniform(2.0, 20.0, 6)
    zeta = rng.uniform(0.3, 1.2, 6)
    m0 = np.diag(rng.uniform(1.0, 40.0, 6))
    ref = ReferenceModel(m0, wn=wn, zeta=zeta)
    np.testing.assert_allclose(np.diag(ref.A_m[6:, :6]), -(wn**2))
    np.testing.assert_allclose(np.diag(ref.A_m[6:, 6:]), -2.0 * zeta * wn)
    np.testing.assert_allclose(ref.k_g, m0 @ np.diag(wn**2), rtol=1e-12)
    np.testing.assert_allclose(ref.dc_gain(), np.eye(6), atol=1e-10)
    # Each axis is the second-order system of Eq. 32: poles -zeta wn +- wn sqrt(zeta^2 - 1).
    poles = np.sort_complex(np.linalg.eigvals(ref.A_m))
    expected = np.sort_complex(
        np.concatenate([-zeta * wn + wn * np.sqrt(zeta**2 - 1 + 0j), -zeta * wn - wn * np.sqrt(zeta**2 - 1 + 0j)])
    )
    np.testing.assert_allclose(poles, expected, rtol=1e-8, atol=1e-8)


def test_lyapunov_solution(ref):
    P, A = ref.P, ref.A_m
    np.testing.assert_allclose(A.T @ P + P @ A, -np.eye(12), atol=1e-12)
    np.testing.assert_allclose(P, P.T, atol=0)
    assert np.linalg.eigvalsh(P).min() > 0
    # Closed form per axis: A = [[0, 1], [-w^2, -2 z w]], Q = I.
    w, z = 10.0, 0.7
    p22 = (1.0 + 1.0 / w**2) / (4.0 * z * w)
    p12 = 1.0 / (2.0 * w**2)
    p11 = 2.0 * z * w * p12 + w**2 * p22  # from the off-diagonal entry of the equation
    np.testing.assert_allclose([P[0, 0], P[0, 6], P[6, 6]], [p11, p12, p22], rtol=1e-12)


def test_zoh_matches_expm_and_scipy_signal(ref):
    dt = 1e-3
    zoh = ref.discretize(dt)
    np.testing.assert_allclose(zoh.Phi, scipy.linalg.expm(ref.A_m * dt), rtol=1e-13, atol=1e-15)
    # Gamma = A^-1 (e^{A dt} - I) b for invertible A.
    np.testing.assert_allclose(zoh.Gamma, np.linalg.solve(ref.A_m, zoh.Phi - np.eye(12)) @ ref.b, rtol=1e-9, atol=1e-15)
    Ad, Bd, *_ = scipy.signal.cont2discrete((ref.A_m, ref.b, ref.c, np.zeros((6, 6))), dt, method="zoh")
    np.testing.assert_allclose(zoh.Phi, Ad, atol=1e-14)
    np.testing.assert_allclose(zoh.Gamma, Bd, atol=1e-14)


def test_zoh_step_matches_ode_solution(ref, rng):
    dt = 0.02
    zoh = ref.discretize(dt)
    x0 = rng.normal(size=12)
    v = rng.normal(size=6) * 50.0
    sol = scipy.integrate.solve_ivp(
        lambda _t, x: ref.A_m @ x + ref.b @ v, (0.0, dt), x0, rtol=1e-12, atol=1e-14, method="DOP853"
    )
    np.testing.assert_allclose(zoh.step(x0, v), sol.y[:, -1], rtol=1e-9, atol=1e-11)


def test_zoh_singular_A():
    # Double integrator: A singular, Gamma = [dt^2/2, dt].
    z = zoh_discretize([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], 0.1)
    np.testing.assert_allclose(z.Phi, [[1.0, 0.1], [0.0, 1.0]], atol=1e-15)
    np.testing.assert_allclose(z.Gamma[:, 0], [0.005, 0.1], atol=1e-15)


def test_expm_action_matches_expm(rng):
    for scale in (0.0, 0.01, 0.3, 3.0, 40.0):
        M = rng.normal(size=(18, 18)) * scale
        w = rng.normal(size=18)
        expected = scipy.linalg.expm(M) @ w
        np.testing.assert_allclose(expm_action(M, w), expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


@pytest.mark.parametrize("norm", [0.0, 1e-20, 0.0029, 0.1, 0.5])
def test_taylor_degree_is_the_smallest_meeting_its_bound(norm):
    k = taylor_degree(norm)
    bound = [norm ** (j + 1) / math.factorial(j + 1) for j in range(k + 1)]
    assert bound[k] <= TAYLOR_TOL
    assert k == 0 or bound[k - 1] > TAYLOR_TOL
    assert taylor_degree(0.0029) == 5  # the paper's design (||M||_1 ~ 0.003: module docstring)


def test_the_compiled_predictor_uses_the_same_taylor_tolerance():
    from stewart_l1.kernels import controllers

    assert controllers.TAYLOR_TOL == TAYLOR_TOL


def test_expm_action_at_the_predictors_scale_is_exact_to_round_off(ref, rng):
    # the L1 predictor's augmented matrix for the paper's design (theta = matched: ||M||_1 ~ 3e-3)
    est0 = matched_estimates(ref, PAPER_C0, PAPER_G0)
    M = np.zeros((18, 18))
    M[:12, :12] = (ref.A_m + ref.b @ est0.theta) * 1e-3
    M[:12, 12:] = ref.b * 1e-3
    w = np.concatenate([rng.normal(size=12), 300.0 * rng.normal(size=6)])
    expected = scipy.linalg.expm(M) @ w
    # the truncation is <= 4/3 TAYLOR_TOL ||w||_1; what is left is the rounding of both sides (a few ulp)
    assert np.max(np.abs(expm_action(M, w) - expected)) <= 8 * np.finfo(float).eps * np.abs(w).max()


def test_derivative(ref, rng):
    x, um = rng.normal(size=12), rng.normal(size=6)
    np.testing.assert_allclose(ref.derivative(x, um), ref.A_m @ x + ref.b @ ref.k_g @ um)


def test_arrays_are_read_only_and_copied():
    m0 = np.array(PAPER_M0)
    ref = ReferenceModel(m0)
    m0[0, 0] = 1.0  # the caller's array is not aliased
    assert ref.m0[0, 0] == PAPER_M0[0, 0]
    with pytest.raises(ValueError):
        ref.A_m[0, 0] = 1.0


@pytest.mark.parametrize(
    ("kwargs", "exc"),
    [
        ({"m0": np.zeros((6, 6))}, ControllerError),
        ({"m0": np.eye(5)}, ShapeError),
        ({"m0": np.full((6, 6), np.nan)}, ShapeError),
        ({"m0": np.eye(6), "wn": -1.0}, ControllerError),
        ({"m0": np.eye(6), "zeta": 0.0}, ControllerError),
        ({"m0": np.eye(6), "wn": [1.0, 2.0]}, ShapeError),
        ({"m0": np.eye(6), "q": -np.eye(12)}, ControllerError),
        ({"m0": np.eye(6), "q": np.triu(np.ones((12, 12)))}, ControllerError),
    ],
)
def test_invalid_inputs(kwargs, exc):
    with pytest.raises(exc) as info:
        ReferenceModel(**kwargs)
    assert isinstance(info.value, StewartL1Error)


def test_lyapunov_rejects_unstable():
    with pytest.raises(ControllerError):
        lyapunov_p(np.eye(2))
    with pytest.raises(ControllerError):
        zoh_discretize(np.eye(2), np.ones((2, 1)), 0.0)
