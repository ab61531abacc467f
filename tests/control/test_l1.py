"""L1 adaptive controller: matching, filter, predictor, closed loop on linear plants."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.integrate

from stewart_l1.control import (
    DEFAULT_GAMMA,
    PAPER_C0,
    PAPER_G0,
    PAPER_M0,
    L1AdaptiveController,
    L1Bounds,
    L1ControlLaw,
    L1Estimates,
    L1Estimator,
    LinearPlant,
    MRACController,
    ReferenceModel,
    adaptation_gain_limit,
    adaptation_loop_matrix,
    closed_loop,
    l1_regressor_sq,
    lowpass_state_space,
    matched_estimates,
    zoh_discretize,
)
from stewart_l1.control.projection import Box
from stewart_l1.exceptions import ControllerError, ShapeError

DT = 1e-3
R_STEP = np.array([0.2, 0.3, 0.78, 0.25, 0.5, 1.0])  # Table 2 / Fig. 7 step


def x0_table2() -> np.ndarray:
    x0 = np.zeros(12)
    x0[2] = 0.48  # Table 2: x0 = [0, 0, 0.48]
    x0[7] = 1.0  # Table 2: x0_dot = [0, 1.0, 0]
    return x0


@pytest.fixture(scope="module")
def ref() -> ReferenceModel:
    return ReferenceModel(PAPER_M0)


def test_initial_estimates_eq35_values_and_signs(ref):
    est = matched_estimates(ref, PAPER_C0, PAPER_G0)
    np.testing.assert_array_equal(est.omega, np.ones(6))
    np.testing.assert_allclose(est.theta[:, :6], 100.0 * PAPER_M0, rtol=1e-14)
    np.testing.assert_allclose(est.theta[:, 6:], 14.0 * PAPER_M0 - PAPER_C0, rtol=1e-14, atol=1e-12)
    np.testing.assert_array_equal(est.sigma, [0.0, 0.0, -329.5711, 0.0, 0.0, 0.0])
    assert est.theta[0, 0] == pytest.approx(3919.78)


def test_matched_estimates_make_model_equal_plant(ref, rng):
    est = matched_estimates(ref, PAPER_C0, PAPER_G0)
    plant = LinearPlant(PAPER_M0, PAPER_C0, PAPER_G0, DT)
    for _ in range(10):
        x, u = rng.normal(size=12), rng.normal(size=6) * 300
        model = ref.A_m @ x + ref.b @ (est.omega * u + est.theta @ x + est.sigma)
        truth = plant.A @ x + plant.B @ (u - PAPER_G0)
        np.testing.assert_allclose(model, truth, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("omega", [0.8, 1.0, 1.2])
def test_filter_step_response_is_first_order(omega):
    # With omega_hat = omega (no adaptation) and a unit step of the desired force,
    # the effective control omega u is C(s) = omega k / (s + omega k): 1 - exp(-omega k t).
    k = 80.0
    law = L1ControlLaw(k, DT)
    t = np.arange(1, 201) * DT
    out = np.array([omega * law.step(np.full(6, omega), -np.ones(6))[0] for _ in t])
    np.testing.assert_allclose(out, 1.0 - np.exp(-omega * k * t), rtol=1e-12, atol=1e-14)
    # The same low pass from its state space (used by the L1-norm tools).
    A, B, C, D = lowpass_state_space(omega, k)
    z = zoh_discretize(A, B, DT)
    y, s = [], np.zeros(6)
    for _ in t:
        s = z.step(s, np.ones(6))
        y.append((C @ s)[0])
    np.testing.assert_allclose(y, out, rtol=1e-12, atol=1e-14)


def test_filter_exact_against_ode(rng):
    k = rng.uniform(20, 100, 6)
    law = L1ControlLaw(k, 0.01, u0=rng.normal(size=6))
    u0 = law.u
    omega_hat, rest = rng.uniform(0.8, 1.2, 6), rng.normal(size=6) * 100
    sol = scipy.integrate.solve_ivp(lambda _t, u: -k * (omega_hat * u + rest), (0, 0.01), u0, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(law.step(omega_hat, rest), sol.y[:, -1], rtol=1e-9, atol=1e-9)
    # omega_hat -> 0: a pure integrator, still exact.
    law.reset(np.zeros(6))
    np.testing.assert_allclose(law.step(np.zeros(6), np.ones(6)), -k * 0.01, rtol=1e-14)


def _param_plant(ref, omega, theta, sigma, dt):
    """Exact ZOH of x' = A_m x + b (omega u + theta x + sigma)."""
    zoh = zoh_discretize(ref.A_m + ref.b @ theta, ref.b, dt)
    return lambda x, u: zoh.step(x, omega * u + sigma)


def test_predictor_is_exact_when_estimates_are_true(ref, rng):
    est = matched_estimates(ref, PAPER_C0, PAPER_G0)
    bounds = L1Bounds.paper(theta_center=est.theta)
    estimator = L1Estimator(ref, DT, est, bounds, gamma=DEFAULT_GAMMA)
    step = _param_plant(ref, est.omega, est.theta, est.sigma, DT)
    x = x0_table2()
    estimator.start(x)
    for _ in range(300):
        u = PAPER_G0 + rng.normal(size=6) * 50.0
        e = estimator.step(x, u)
        x = step(x, u)
        assert np.abs(e).max() < 1e-10
    np.testing.assert_allclose(estimator.omega_hat, 1.0, atol=1e-9)
    np.testing.assert_allclose(estimator.sigma_hat, est.sigma, atol=1e-6)


def _generic_estimator(gamma, q=None):
    """Estimator on a generic reference model (b = [0; I]) with zero initial estimates."""
    ref = ReferenceModel(np.eye(6), q=q)
    initial = L1Estimates(omega=np.ones(6), theta=np.zeros((6, 12)), sigma=np.zeros(6))
    bounds = L1Bounds(
        omega=Box.from_limits(np.full(6, 0.8), np.full(6, 1.2)),
        theta=Box(np.zeros((6, 12)), 50.0),
        sigma=Box(np.zeros(6), 100.0),
    )
    return ref, L1Estimator(ref, DT, initial, bounds, gamma=gamma)


@pytest.mark.parametrize(("q_position", "gamma"), [(1.0, 1e5), (100.0, 2e4)])
def test_predictor_error_decays_for_constant_disturbance(q_position, gamma):
    # x' = A_m x + b sigma, sigma unknown and constant, u = 0. Per channel the
    # loop (e_p, e_v, sigma_tilde) has the characteristic polynomial
    # s^3 + 2 zeta wn s^2 + (wn^2 + Gamma P_vv) s + Gamma P_pv: e decays at its
    # slowest root, which tends to -P_pv / P_vv (0.139 1/s for Q = I) as Gamma grows.
    # Both gains are below the sampled stability limit (3.8e5 and 9.9e4).
    sigma = np.array([10.0, -8.0, 5.0, -3.0, 6.0, -4.0])
    q = np.diag(np.r_[np.full(6, q_position), np.ones(6)])
    ref, estimator = _generic_estimator({"omega": 0.0, "theta": 0.0, "sigma": gamma}, q=q)
    step = _param_plant(ref, np.ones(6), np.zeros((6, 12)), sigma, DT)
    x = np.zeros(12)
    estimator.start(x)
    errs = []
    for _ in range(2500):
        errs.append(np.abs(estimator.step(x, np.zeros(6))).max())
        x = step(x, np.zeros(6))
    p_pv, p_vv = ref.P[0, 6], ref.P[6, 6]
    slowest = np.roots([1.0, 14.0, 100.0 + gamma * p_vv, gamma * p_pv]).real.max()
    assert slowest < 0
    assert gamma < adaptation_gain_limit(ref, DT, np.ones(6)) / 3
    # The sampled loop (exact predictor step, Euler adaptation) has its own slowest mode.
    loop = adaptation_loop_matrix(ref, DT, np.full(6, gamma))
    slowest_sampled = np.log(np.abs(np.linalg.eigvals(loop)).max()) / DT
    if q_position == 1.0:  # slow real root -0.135 1/s, well separated from the others (about -7)
        measured = np.log(errs[2000] / errs[1500]) / (500 * DT)
        assert measured == pytest.approx(slowest, rel=0.03)
        assert measured == pytest.approx(slowest_sampled, rel=0.03)
    else:  # slowest: an oscillatory pair at -3.6 1/s (-2.9 1/s sampled): sigma is learnt
        assert slowest_sampled < -2.5
        assert errs[-1] < 1e-2 * max(errs)
        np.testing.assert_allclose(estimator.sigma_hat, sigma, rtol=1e-2)


def test_predictor_error_decays_for_constant_unknowns(rng):
    # x' = A_m x + b (omega u + theta x + sigma) with constant omega, theta, sigma and an
    # exciting u: the prediction error falls, and stays far below the non-adaptive one.
    omega = np.array([0.9, 1.1, 0.85, 1.15, 0.95, 1.05])
    theta = rng.uniform(-3.0, 3.0, (6, 12))
    sigma = np.array([10.0, -8.0, 5.0, -3.0, 6.0, -4.0])
    freqs = np.array([1.3, 2.1, 2.9, 3.7, 4.3, 5.9])
    late = {}
    for name, gamma in (("adaptive", {"omega": 300.0, "theta": 3e4, "sigma": 1e5}), ("frozen", 0.0)):
        ref, estimator = _generic_estimator(gamma)
        step = _param_plant(ref, omega, theta, sigma, DT)
        x = np.zeros(12)
        estimator.start(x)
        errs = []
        for n in range(3000):
            u = 20.0 * np.sin(freqs * n * DT) + 5.0 * np.sin(3.1 * freqs * n * DT + 1.0)
            errs.append(np.abs(estimator.step(x, u)).max())
            x = step(x, u)
        late[name] = max(errs[-1000:])
        if name == "adaptive":
            assert late[name] < 0.5 * max(errs[:1000])
            eta_err = np.abs(estimator.eta_hat(u, x) - (omega * u + theta @ x + sigma)).max()
            assert eta_err < 0.1 * np.abs(sigma).max()
            for key in ("omega", "theta", "sigma"):
                box = getattr(estimator.bounds, key)
                assert box.contains(getattr(estimator, f"{key}_hat"))
    assert late["adaptive"] < 0.1 * late["frozen"]


def test_closed_loop_exact_linear_plant_tracks_step():
    ctrl = L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, dt=DT)
    plant = LinearPlant(PAPER_M0, PAPER_C0, PAPER_G0, DT)
    _, xs, us = closed_loop(ctrl, plant, x0_table2(), R_STEP, 3000)
    assert np.abs(xs[-1, :6] - R_STEP).max() < 1e-6
    assert np.abs(xs[-1, 6:]).max() < 1e-5
    # Exact knowledge: nothing to learn, the estimates stay put.
    est0 = ctrl.initial_estimates
    np.testing.assert_allclose(ctrl.omega_hat, est0.omega, atol=1e-8)
    np.testing.assert_allclose(ctrl.theta_hat, est0.theta, rtol=1e-10, atol=1e-8)
    np.testing.assert_allclose(ctrl.sigma_hat, est0.sigma, atol=1e-8)
    assert np.abs(ctrl.error).max() < 1e-10
    # Steady state holds gravity: u -> G0.
    np.testing.assert_allclose(us[-1], PAPER_G0, atol=1e-3)
    # The low-pass filter reduces the actuator peak with respect to MRAC (same plant, same step).
    mrac = MRACController(PAPER_M0, PAPER_C0, PAPER_G0, dt=DT)
    _, xm, um = closed_loop(mrac, plant, x0_table2(), R_STEP, 500)
    assert np.all(np.abs(us).max(axis=0) <= np.abs(um).max(axis=0) + 1e-9)
    assert np.abs(us[:, 0]).max() < 0.85 * np.abs(um[:, 0]).max()


def test_closed_loop_uncertain_linear_plant_adapts():
    # 20 % heavier platform and payload (true omega = 1/1.2 inside [0.8, 1.2]).
    plant = LinearPlant(1.2 * PAPER_M0, PAPER_C0, 1.2 * PAPER_G0, DT)
    adaptive = L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, dt=DT)
    frozen = L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, dt=DT, gamma=0.0)
    _, xa, _ = closed_loop(adaptive, plant, x0_table2(), R_STEP, 3000)
    _, xf, _ = closed_loop(frozen, plant, x0_table2(), R_STEP, 3000)
    err_adaptive = np.abs(xa[-1, :6] - R_STEP).max()
    err_frozen = np.abs(xf[-1, :6] - R_STEP).max()
    assert err_frozen > 1e-2  # static error without adaptation
    assert err_adaptive < 2e-3
    assert np.all(adaptive.omega_hat < 1.0)  # learns the smaller input gain
    assert adaptive.bounds.omega.contains(adaptive.omega_hat)


def test_initial_control_modes():
    x0 = x0_table2()
    ref = ReferenceModel(PAPER_M0)
    hold = L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0).step(0.0, x0, R_STEP)
    v0 = x0[6:]
    np.testing.assert_allclose(hold, PAPER_G0 - (14.0 * PAPER_M0 - PAPER_C0) @ v0, atol=1e-9)
    zero = L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, u0="zero").step(0.0, x0, R_STEP)
    np.testing.assert_array_equal(zero, 0.0)
    steady = L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, u0="steady").step(0.0, x0, R_STEP)
    mrac = MRACController(PAPER_M0, PAPER_C0, PAPER_G0).step(0.0, x0, R_STEP)
    np.testing.assert_allclose(steady, mrac, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(
        steady, ref.k_g @ R_STEP - matched_estimates(ref, PAPER_C0, PAPER_G0).theta @ x0 + PAPER_G0, atol=1e-9
    )
    given = L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, u0=np.arange(6.0)).step(0.0, x0, R_STEP)
    np.testing.assert_array_equal(given, np.arange(6.0))


def test_no_aliasing_and_reset_reproduces():
    ctrl = L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0)
    plant = LinearPlant(PAPER_M0, PAPER_C0, PAPER_G0, DT)
    x = x0_table2()
    u = ctrl.step(0.0, x, R_STEP)
    x_hat = ctrl.x_hat
    x[:] = 99.0  # mutate the caller's state after the call
    u[:] = -1.0
    np.testing.assert_array_equal(ctrl.x_hat, x_hat)
    assert not np.any(ctrl.u == -1.0)
    ctrl.theta_hat[0, 0] = 0.0  # properties are copies
    assert ctrl.theta_hat[0, 0] == pytest.approx(3919.78)
    # reset() replays identically.
    ctrl.reset()
    runs = []
    for _ in range(2):
        _, _, us = closed_loop(ctrl, plant, x0_table2(), R_STEP, 50)
        runs.append(us)
        ctrl.reset()
    np.testing.assert_array_equal(runs[0], runs[1])


def test_literal_paper_theta_box_excludes_paper_initial_estimate():
    # Table 2 prints |theta_ij| <= 3800 but Eq. 35 gives theta_hat(0)_11 = M0_11 wn^2 = 3919.78.
    with pytest.raises(ControllerError, match="3919.78"):
        L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, bounds=L1Bounds.paper())


def test_default_gamma_is_within_the_sampled_stability_limit(ref):
    theta0 = matched_estimates(ref, PAPER_C0, PAPER_G0).theta
    limit = adaptation_gain_limit(ref, DT, l1_regressor_sq(PAPER_G0, x0_table2()), theta0)
    assert limit == pytest.approx(4.03e3, rel=0.01)
    assert DEFAULT_GAMMA <= limit / 4.0


def test_gamma_above_the_limit_drifts_below_it_does_not(ref):
    theta0 = matched_estimates(ref, PAPER_C0, PAPER_G0).theta
    x0 = np.zeros(12)
    x0[2] = 0.48
    limit = adaptation_gain_limit(ref, DT, l1_regressor_sq(PAPER_G0, x0), theta0)
    plant = LinearPlant(PAPER_M0, PAPER_C0, PAPER_G0, DT)
    # A tiny kick, then hold the initial pose.
    x_start = x0.copy()
    x_start[8] = 1e-3
    drift = {}
    for factor in (0.5, 4.0):
        ctrl = L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, gamma=factor * limit)
        ctrl.step(0.0, x0, x0[:6])  # start the predictor at rest, then the plant gets a kick
        x = plant.step(x_start, ctrl.u)
        for n in range(1, 1500):
            x = plant.step(x, ctrl.step(n * DT, x, x0[:6]))
        drift[factor] = np.abs(ctrl.omega_hat - 1.0).max()
    assert drift[0.5] < 1e-4
    assert drift[4.0] > 100 * drift[0.5]


def test_invalid_configuration():
    with pytest.raises(ControllerError):
        L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, k=-1.0)
    with pytest.raises(ControllerError):
        L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, gamma=-1.0)
    with pytest.raises(ControllerError):
        L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, gamma={"omega": 1.0})
    with pytest.raises(ControllerError):
        L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, dt=0.0)
    with pytest.raises(ControllerError):
        L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, u0="bogus")
    with pytest.raises(ShapeError):
        L1AdaptiveController(PAPER_M0, PAPER_C0, np.zeros(7))
    ctrl = L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0)
    with pytest.raises(ShapeError):
        ctrl.step(0.0, np.zeros(6), R_STEP)
    with pytest.raises(ShapeError):
        ctrl.step(0.0, np.full(12, np.nan), R_STEP)
    ctrl.step(0.0, x0_table2(), R_STEP)
    with pytest.raises(ControllerError, match="every dt"):
        ctrl.step(0.5, x0_table2(), R_STEP)


def test_per_estimate_gains():
    ctrl = L1AdaptiveController(
        PAPER_M0, PAPER_C0, PAPER_G0, gamma={"omega": 100.0, "theta": np.arange(6.0), "sigma": 1e4}
    )
    np.testing.assert_array_equal(ctrl.gamma["theta"], np.arange(6.0))
    np.testing.assert_array_equal(ctrl.gamma["omega"], np.full(6, 100.0))


# -------------------------------------------------------- compiled path
def _exciting_reference(n: int) -> np.ndarray:
    freqs = np.array([1.3, 2.1, 2.9, 3.7, 4.3, 5.9])
    return R_STEP + 0.05 * np.sin(np.outer(np.arange(n) * DT, freqs))


def _run_pair(plant, n, **kwargs):
    """The compiled step and the readable reference step on the same closed loop."""
    out = {}
    refs = _exciting_reference(n)
    for compiled in (True, False):
        ctrl = L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, dt=DT, compiled=compiled, **kwargs)
        assert ctrl.compiled is compiled
        x, hist = x0_table2(), []
        for k in range(n):
            u = ctrl.step(k * DT, x, refs[k])
            hist.append(
                np.concatenate([u, ctrl.omega_hat, ctrl.theta_hat.ravel(), ctrl.sigma_hat, ctrl.x_hat, ctrl.eta_hat])
            )
            x = plant.step(x, u)
        out[compiled] = (np.array(hist), ctrl)
    return out


@pytest.mark.parametrize("mass_factor", [1.0, 1.2])
def test_compiled_step_equals_the_reference_step(mass_factor):
    """The compiled kernel reproduces the readable NumPy path to round-off over
    400 closed-loop ticks, with the projection active (a 20 % heavier plant
    drives omega_hat to its bound) and per-channel gains."""
    plant = LinearPlant(mass_factor * PAPER_M0, PAPER_C0, mass_factor * PAPER_G0, DT)
    gamma = {"omega": 3000.0, "theta": np.linspace(500, 1500, 6), "sigma": 2000.0}
    out = _run_pair(plant, 400, gamma=gamma)
    (fast, cf), (ref, cr) = out[True], out[False]
    scale = np.maximum(np.abs(ref).max(axis=0), 1e-3)
    assert np.max(np.abs(fast - ref) / scale) < 1e-10
    assert np.max(np.abs(cf.error - cr.error)) < 1e-12
    assert np.max(np.abs(cf.u - cr.u)) < 1e-10 * np.abs(cr.u).max()
    if mass_factor > 1.0:  # the adaptation did act (the test is not vacuous)
        assert np.abs(cr.omega_hat - 1.0).max() > 1e-3


def test_compiled_step_projection_at_the_bounds():
    # a tight omega box and a strong gain: the estimates sit on their bounds
    ref = ReferenceModel(PAPER_M0)
    est0 = matched_estimates(ref, PAPER_C0, PAPER_G0)
    bounds = L1Bounds(
        omega=Box.from_limits(np.full(6, 0.98), np.full(6, 1.02)),
        theta=Box(est0.theta, 50.0),
        sigma=Box(np.zeros(6), 400.0),
    )
    plant = LinearPlant(1.3 * PAPER_M0, PAPER_C0, 1.3 * PAPER_G0, DT)
    out = _run_pair(plant, 300, gamma=3000.0, bounds=bounds)
    (fast, _), (ref_hist, cr) = out[True], out[False]
    scale = np.maximum(np.abs(ref_hist).max(axis=0), 1e-3)
    assert np.max(np.abs(fast - ref_hist) / scale) < 1e-10
    assert np.isclose(cr.omega_hat, 0.98).any() or np.isclose(cr.omega_hat, 1.02).any()


def test_compiled_step_rejects_bad_input_without_changing_state():
    ctrl = L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0)
    ctrl.step(0.0, x0_table2(), R_STEP)
    snapshot = (ctrl.u, ctrl.x_hat, ctrl.theta_hat, ctrl.t)
    bad = x0_table2()
    bad[3] = np.nan
    with pytest.raises(ShapeError):
        ctrl.step(DT, bad, R_STEP)
    with pytest.raises(ShapeError):
        ctrl.step(DT, x0_table2(), np.full(6, np.inf))
    np.testing.assert_array_equal(ctrl.u, snapshot[0])
    np.testing.assert_array_equal(ctrl.x_hat, snapshot[1])
    np.testing.assert_array_equal(ctrl.theta_hat, snapshot[2])
    assert ctrl.t == snapshot[3]
    # lists and other array types go through the checked copies
    u = ctrl.step(DT, list(x0_table2()), tuple(R_STEP))
    assert u.shape == (6,)


def test_compiled_state_follows_parts_stepped_on_their_own():
    """The estimator and the filter stay usable on their own: when they replace
    their arrays, the next compiled step picks the new values up."""
    ctrls = [L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, compiled=f) for f in (True, False)]
    plant = LinearPlant(PAPER_M0, PAPER_C0, PAPER_G0, DT)
    x, us = x0_table2(), []
    for k in range(30):
        if k == 10:
            for c in ctrls:
                c.estimator.step(x, c.u)  # an extra estimator step
                c.law.reset(c.u + 1.0)
        us.append([c.step(k * DT, x, R_STEP) for c in ctrls])
        x = plant.step(x, us[-1][1])
    us = np.array(us)
    np.testing.assert_allclose(us[:, 0], us[:, 1], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(ctrls[0].theta_hat, ctrls[1].theta_hat, rtol=1e-12)


@pytest.mark.parametrize(
    "detach",
    [
        lambda c, x: c.estimator.reset(x),
        lambda c, x: c.estimator.start(x + 1e-3),
        lambda c, x: c.estimator.step(x, c.u),
        lambda c, x: c.law.reset(c.u + 1.0),
        lambda c, x: c.law.step(c.omega_hat, np.full(6, 5.0)),
    ],
    ids=["estimator.reset", "estimator.start", "estimator.step", "law.reset", "law.step"],
)
def test_fast_step_sees_every_way_the_parts_leave_the_buffer(detach):
    """The compiled step's hot path tests nothing but ``t``: each operation that
    replaces the estimator's or the filter's arrays must close it, so that the
    next step continues from the parts' new values exactly as the readable path
    does (same operation on both controllers, then the same steps)."""
    ctrls = [L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, compiled=f) for f in (True, False)]
    plant = LinearPlant(1.1 * PAPER_M0, PAPER_C0, PAPER_G0, DT)
    x, us = x0_table2(), []
    for k in range(20):
        if k == 8:
            for c in ctrls:
                detach(c, x)
        us.append([c.step(k * DT, x, R_STEP) for c in ctrls])
        x = plant.step(x, us[-1][1])
    us = np.array(us)
    # (the two paths differ by round-off only, amplified by 20 ticks of adaptation: 1e-12 relative)
    np.testing.assert_allclose(us[:, 0], us[:, 1], rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(ctrls[0].theta_hat, ctrls[1].theta_hat, rtol=1e-12)
    np.testing.assert_allclose(ctrls[0].x_hat, ctrls[1].x_hat, rtol=1e-12, atol=1e-15)


def test_fast_step_checks_the_period_and_returns_fresh_arrays():
    ctrl = L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0)
    x = x0_table2()
    u0 = ctrl.step(0.0, x, R_STEP)
    u1 = ctrl.step(DT, x, R_STEP)  # the hot path from here on
    u2 = ctrl.step(2 * DT, x, R_STEP)
    assert u1 is not u2 and not np.shares_memory(u1, u2) and not np.shares_memory(u0, u1)
    kept = u1.copy()
    ctrl.step(3 * DT, x, R_STEP)
    np.testing.assert_array_equal(u1, kept)  # a returned u is the caller's: never written again
    for t in (3 * DT, 5 * DT, np.nan, np.inf):  # repeated, skipped, not finite
        with pytest.raises(ControllerError):
            ctrl.step(t, x, R_STEP)
    assert ctrl.t == 3 * DT
    ctrl.step(np.float64(4 * DT), x, R_STEP)  # another number type: the checked path
    ctrl.step(5 * DT, x, R_STEP)
    assert ctrl.t == 5 * DT


def test_step_gives_the_same_u_for_every_input_layout():
    """float64 contiguous vectors take the kernel directly; lists, other dtypes,
    read-only and strided arrays are converted first: the same result."""
    ref_ctrl, ctrl = (L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0) for _ in range(2))
    x = x0_table2()
    wide = np.zeros(24)
    wide[::2] = x
    ro = x.copy()
    ro.setflags(write=False)
    layouts = [x, list(x), x.astype(np.longdouble), ro, wide[::2], x.reshape(1, 12)[0]]
    for k, xk in enumerate(layouts + layouts):
        np.testing.assert_array_equal(ctrl.step(k * DT, xk, R_STEP), ref_ctrl.step(k * DT, x, R_STEP))
    with pytest.raises(ShapeError):
        ctrl.step(len(layouts) * 2 * DT, x.reshape(2, 6), R_STEP)
    with pytest.raises(ShapeError):
        ctrl.step(len(layouts) * 2 * DT, x.astype(np.float32)[:6], R_STEP)


def test_kernel_constants_need_the_reference_models_block_structure(ref):
    initial = matched_estimates(ref, PAPER_C0, PAPER_G0)
    est = L1Estimator(ref, DT, initial, L1Bounds.paper(theta_center=initial.theta), 1.0)
    assert est.kernel_constants().shape == (144 + 72 + 72,)
    est._b_dt = est._b_dt.copy()
    est._b_dt[0, 0] = 1e-9  # a position row of b that is not zero: the kernel's shortcut would be wrong
    with pytest.raises(ControllerError, match="block structure"):
        est.kernel_constants()


def test_estimate_buffer_is_a_live_view():
    ctrl = L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0)
    buf, fields = ctrl.estimate_buffer()
    assert set(fields) == {"x_hat", "omega_hat", "theta_hat", "sigma_hat"}
    plant = LinearPlant(1.1 * PAPER_M0, PAPER_C0, PAPER_G0, DT)
    x = x0_table2()
    for k in range(5):
        x = plant.step(x, ctrl.step(k * DT, x, R_STEP))
        for name, (at, shape) in fields.items():
            np.testing.assert_array_equal(buf[at : at + int(np.prod(shape))].reshape(shape), getattr(ctrl, name))
    assert L1AdaptiveController(PAPER_M0, PAPER_C0, PAPER_G0, compiled=False).estimate_buffer() is None


def test_sigma_box_is_table2_unless_the_platform_is_heavier():
    """Table 2's |sigma| <= 400 for the paper's G0 (329.6 N); a heavier
    platform widens it to 1.25 max|G0| so sigma_hat(0) = -G0 lies inside."""
    from stewart_l1.control import MRACController
    from stewart_l1.control import paper_values as pv

    paper = L1AdaptiveController(pv.PAPER_M0, pv.PAPER_C0, pv.PAPER_G0)
    np.testing.assert_array_equal(paper.bounds.sigma.half_width, 400.0)
    heavy_g0 = np.array([0.0, 0.0, 600.0, 0.0, 0.0, 0.0])
    heavy = L1AdaptiveController(pv.PAPER_M0, pv.PAPER_C0, heavy_g0)
    np.testing.assert_allclose(heavy.bounds.sigma.half_width, 750.0)
    np.testing.assert_allclose(MRACController(pv.PAPER_M0, pv.PAPER_C0, heavy_g0).bounds.delta.half_width, 750.0)
