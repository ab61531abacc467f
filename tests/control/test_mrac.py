"""MRAC baseline: matched gains, zero tracking error with exact knowledge, step tracking."""

from __future__ import annotations

import numpy as np
import pytest

from stewart_l1.control import (
    DEFAULT_GAMMA,
    PAPER_C0,
    PAPER_G0,
    PAPER_M0,
    LinearPlant,
    MRACBounds,
    MRACController,
    ReferenceModel,
    adaptation_gain_limit,
    adaptation_loop_matrix,
    channel_gain_limits,
    closed_loop,
    matched_estimates,
    matched_gains,
    mrac_regressor_sq,
)
from stewart_l1.control import mrac as mrac_module
from stewart_l1.exceptions import ControllerError, ShapeError

DT = 1e-3
R_STEP = np.array([0.2, 0.3, 0.78, 0.25, 0.5, 1.0])


def x0_table2() -> np.ndarray:
    x0 = np.zeros(12)
    x0[2] = 0.48
    x0[7] = 1.0
    return x0


def test_matched_gains_values_and_signs():
    ref = ReferenceModel(PAPER_M0)
    g = matched_gains(ref, PAPER_C0, PAPER_G0)
    est = matched_estimates(ref, PAPER_C0, PAPER_G0)
    np.testing.assert_allclose(g.k, 100.0 * PAPER_M0, rtol=1e-12, atol=1e-9)
    np.testing.assert_array_equal(g.f, -est.theta)
    np.testing.assert_array_equal(g.delta, PAPER_G0)


def test_matched_closed_loop_is_the_reference_model(rng):
    # u = k_g r + F x + delta on the design plant gives x' = A_m x + b k_g r (continuous time).
    ref = ReferenceModel(PAPER_M0)
    g = matched_gains(ref, PAPER_C0, PAPER_G0)
    plant = LinearPlant(PAPER_M0, PAPER_C0, PAPER_G0, DT)
    for _ in range(5):
        x, r = rng.normal(size=12), rng.normal(size=6)
        u = g.k @ r + g.f @ x + g.delta
        np.testing.assert_allclose(
            plant.A @ x + plant.B @ (u - PAPER_G0), ref.A_m @ x + ref.b @ ref.k_g @ r, rtol=1e-9, atol=1e-8
        )


def test_exact_plant_zero_error_and_step_tracking():
    ctrl = MRACController(PAPER_M0, PAPER_C0, PAPER_G0, dt=DT)
    plant = LinearPlant(PAPER_M0, PAPER_C0, PAPER_G0, DT)
    _, xs, us = closed_loop(ctrl, plant, x0_table2(), R_STEP, 3000)
    assert np.abs(ctrl.error).max() < 1e-10  # x = x_m to round-off (sampled-data reference)
    assert np.abs(xs[-1, :6] - R_STEP).max() < 1e-6
    np.testing.assert_allclose(ctrl.k_hat, ctrl.initial_gains.k, rtol=1e-10, atol=1e-8)
    np.testing.assert_allclose(ctrl.f_hat, ctrl.initial_gains.f, rtol=1e-10, atol=1e-8)
    np.testing.assert_allclose(us[-1], PAPER_G0, atol=1e-3)
    # First control: the full reference step through k_g (no filter), plus gravity.
    np.testing.assert_allclose(us[0], ctrl.initial_gains.k @ R_STEP + ctrl.initial_gains.f @ x0_table2() + PAPER_G0)


def test_uncertain_plant_tracks_with_per_channel_adaptation():
    # A 10 % heavier payload. A scalar Gamma is capped by the roll/pitch channels
    # ((b^T P b)_jj = 1.1e-2 against 2.4e-5 for x, y), so it hardly adapts x, y, z;
    # per-channel gains at a quarter of each channel's sampled limit do.
    ref = ReferenceModel(PAPER_M0)
    theta0 = matched_estimates(ref, PAPER_C0, PAPER_G0).theta
    phi2 = mrac_regressor_sq(R_STEP, np.r_[R_STEP, np.zeros(6)])
    scalar_limit = adaptation_gain_limit(ref, DT, phi2, theta0)
    assert scalar_limit > 100 * DEFAULT_GAMMA  # MRAC regressors [r, x, 1] are small
    limits = channel_gain_limits(ref, DT, phi2, theta0)
    assert limits[3] == pytest.approx(scalar_limit, rel=0.02)  # roll is the binding channel
    assert limits[0] > 300 * limits[3]
    gamma = limits / 4.0
    assert np.abs(np.linalg.eigvals(adaptation_loop_matrix(ref, DT, gamma * phi2, theta0))).max() <= 1.0 + 1e-10
    plant = LinearPlant(1.1 * PAPER_M0, PAPER_C0, 1.1 * PAPER_G0, DT)
    errs = {}
    for name, g in (("per_channel", gamma), ("scalar", scalar_limit / 4.0), ("frozen", 0.0)):
        ctrl = MRACController(PAPER_M0, PAPER_C0, PAPER_G0, dt=DT, gamma=g)
        _, xs, _ = closed_loop(ctrl, plant, x0_table2(), R_STEP, 2500)
        errs[name] = np.abs(xs[-1, :6] - R_STEP).max()
        for key in ("k", "f", "delta"):
            assert getattr(ctrl.bounds, key).contains(getattr(ctrl.gains(), key))
    assert errs["frozen"] > 5e-3
    assert errs["scalar"] > 0.7 * errs["frozen"]
    assert errs["per_channel"] < 0.2 * errs["frozen"]


def test_default_gamma_is_shared_with_l1():
    assert mrac_module.DEFAULT_GAMMA == DEFAULT_GAMMA
    ctrl = MRACController(PAPER_M0, PAPER_C0, PAPER_G0)
    for key in ("k", "f", "delta"):
        np.testing.assert_array_equal(ctrl.gamma[key], DEFAULT_GAMMA)


def test_no_aliasing_reset_and_errors():
    ctrl = MRACController(PAPER_M0, PAPER_C0, PAPER_G0)
    x = x0_table2()
    ctrl.step(0.0, x, R_STEP)
    xm = ctrl.x_m
    x[:] = 5.0
    np.testing.assert_array_equal(ctrl.x_m, xm)
    ctrl.f_hat[0, 0] = 0.0
    assert ctrl.f_hat[0, 0] == pytest.approx(-3919.78)
    with pytest.raises(ControllerError, match="every dt"):
        ctrl.step(2 * DT, x0_table2(), R_STEP)
    ctrl.reset()
    assert ctrl.t is None
    assert np.all(np.isnan(ctrl.x_m))
    with pytest.raises(ShapeError):
        ctrl.step(0.0, x0_table2(), np.zeros(5))
    with pytest.raises(ControllerError):
        MRACController(PAPER_M0, PAPER_C0, PAPER_G0, gamma={"k": 1.0, "f": 1.0})
    bad = MRACBounds.around(ctrl.initial_gains, delta_max=100.0)  # |G0_z| = 329.6 > 100
    with pytest.raises(ControllerError, match="delta"):
        MRACController(PAPER_M0, PAPER_C0, PAPER_G0, bounds=bad)


def test_compiled_step_equals_the_reference_step():
    """The compiled kernel reproduces the readable NumPy path to round-off over
    400 closed-loop ticks on an uncertain plant with strong per-channel gains
    (so the projection acts)."""
    ref = ReferenceModel(PAPER_M0)
    theta0 = matched_estimates(ref, PAPER_C0, PAPER_G0).theta
    phi2 = mrac_regressor_sq(R_STEP, np.r_[R_STEP, np.zeros(6)])
    gamma = channel_gain_limits(ref, DT, phi2, theta0) / 4.0
    plant = LinearPlant(1.3 * PAPER_M0, PAPER_C0, 1.3 * PAPER_G0, DT)
    freqs = np.array([1.3, 2.1, 2.9, 3.7, 4.3, 5.9])
    hist = {}
    for compiled in (True, False):
        bounds = MRACBounds.around(matched_gains(ref, PAPER_C0, PAPER_G0), gain_max=20.0)
        ctrl = MRACController(PAPER_M0, PAPER_C0, PAPER_G0, dt=DT, gamma=gamma, bounds=bounds, compiled=compiled)
        assert ctrl.compiled is compiled
        x, rows = x0_table2(), []
        for k in range(400):
            r = R_STEP + 0.05 * np.sin(freqs * k * DT)
            u = ctrl.step(k * DT, x, r)
            rows.append(np.concatenate([u, ctrl.k_hat.ravel(), ctrl.f_hat.ravel(), ctrl.delta_hat, ctrl.x_m]))
            x = plant.step(x, u)
        hist[compiled] = (np.array(rows), ctrl)
    (fast, cf), (slow, cs) = hist[True], hist[False]
    scale = np.maximum(np.abs(slow).max(axis=0), 1e-3)
    assert np.max(np.abs(fast - slow) / scale) < 1e-10
    assert np.max(np.abs(cf.error - cs.error)) < 1e-12
    assert np.abs(cs.k_hat - cs.initial_gains.k).max() > 1.0  # the gains did adapt
    buf, fields = cf.estimate_buffer()
    assert set(fields) == {"k_hat", "f_hat", "delta_hat", "x_m"}
    np.testing.assert_array_equal(buf[fields["f_hat"][0] :][:72].reshape(6, 12), cf.f_hat)
    assert cs.estimate_buffer() is None


def test_compiled_step_rejects_bad_input_without_changing_state():
    ctrl = MRACController(PAPER_M0, PAPER_C0, PAPER_G0)
    ctrl.step(0.0, x0_table2(), R_STEP)
    xm, t = ctrl.x_m, ctrl.t
    with pytest.raises(ShapeError):
        ctrl.step(DT, np.full(12, np.nan), R_STEP)
    np.testing.assert_array_equal(ctrl.x_m, xm)
    assert ctrl.t == t
    ctrl._K = ctrl.k_hat + 1.0  # an attribute replaced from outside is picked up
    u = ctrl.step(DT, x0_table2(), R_STEP)
    ref = MRACController(PAPER_M0, PAPER_C0, PAPER_G0, compiled=False)
    ref.step(0.0, x0_table2(), R_STEP)
    ref._K = ref.k_hat + 1.0
    np.testing.assert_allclose(u, ref.step(DT, x0_table2(), R_STEP), rtol=1e-13)


def test_fast_step_returns_fresh_arrays_and_takes_any_vector():
    """The fast path of step() (after a checked first step) returns a new array
    every period, and a read-only or strided state takes the checked path to the
    same control as a contiguous copy (twin controllers, same inputs: equal bits)."""
    a, b = MRACController(PAPER_M0, PAPER_C0, PAPER_G0), MRACController(PAPER_M0, PAPER_C0, PAPER_G0)
    x = x0_table2()
    us = [a.step(0.0, x, R_STEP)]
    b.step(0.0, x.copy(), R_STEP.copy())
    wide = np.zeros((12, 2))
    for k in range(1, 6):
        x = x + 1e-3 * k
        ro = x.copy()
        ro.flags.writeable = False
        wide[:, 0] = x
        given = (ro, R_STEP) if k % 2 else (wide[:, 0], R_STEP[::1])
        us.append(a.step(k * DT, *given))
        np.testing.assert_array_equal(us[-1], b.step(k * DT, x.copy(), R_STEP.copy()))
    assert all(not np.shares_memory(u, v) for i, u in enumerate(us) for v in us[i + 1 :])
    np.testing.assert_array_equal(a.k_hat, b.k_hat)
    with pytest.raises(ShapeError):
        a.step(6 * DT, x[:6], R_STEP)  # (the fast path's kernel refuses the size; nothing changed)
    np.testing.assert_array_equal(a.x_m, b.x_m)
