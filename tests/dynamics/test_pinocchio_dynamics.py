"""Task-space dynamics from Pinocchio: against constraintDynamics, and properties
(SPD mass matrix, gravity as potential gradient, Christoffel-consistent C,
power balance along a simulated trajectory)."""

from __future__ import annotations

import re

import numpy as np
import pinocchio as pin
import pytest

from stewart_l1.conventions import euler_from_rotation, rotation_from_euler
from stewart_l1.exceptions import NumericalError, ShapeError
from tests.conftest import random_poses


def _move(pose, twist, h):
    R = pin.exp3(twist[3:] * h) @ rotation_from_euler(pose[3:])
    return np.concatenate([pose[:3] + twist[:3] * h, euler_from_rotation(R)])


def _states(platform, rng, n):
    for pose in random_poses(platform, rng, n):
        yield pose, rng.normal(size=6) * [0.5, 0.5, 0.5, 1.0, 1.0, 1.0]


def test_forward_dynamics_matches_constraint_dynamics(platform, rng):
    """Task-space forward dynamics vs Pinocchio's full-coordinate
    constraintDynamics (proximal solver, converged): <= 1e-8 relative."""
    worst = 0.0
    for pose, twist in _states(platform, rng, 50):
        tau = rng.normal(size=6) * 200
        wrench = rng.normal(size=6) * 20
        a_task = platform.forward_dynamics(pose, twist, tau, wrench)
        a_full = platform.dynamics.constraint_dynamics(pose, twist, tau, wrench)
        worst = max(worst, np.max(np.abs(a_task - a_full)) / np.max(np.abs(a_full)))
    assert worst <= 1e-8


def test_inverse_dynamics_inverts_forward(platform, rng):
    for pose, twist in _states(platform, rng, 20):
        tau = rng.normal(size=6) * 100
        accel = platform.forward_dynamics(pose, twist, tau)
        np.testing.assert_allclose(platform.inverse_dynamics(pose, twist, accel), tau, rtol=1e-9, atol=1e-8)


def test_mass_matrix_symmetric_positive_definite(platform, rng):
    for pose, twist in _states(platform, rng, 30):
        M = platform.task_space_dynamics(pose, twist, coriolis_matrix=False).M
        np.testing.assert_array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0


def test_gravity_is_the_gradient_of_potential_energy(platform, rng):
    """G_k = dU/dX_k along world-aligned directions; central differences with
    h = 1e-5: truncation ~h^2 |U'''| ~ 1e-8, so 1e-6 absolute on ~300 N."""
    model, kin = platform.chain.model, platform.kinematics
    data = model.createData()

    def U(pose):
        return pin.computePotentialEnergy(model, data, kin.configuration(pose))

    h = 1e-5
    for pose in random_poses(platform, rng, 10):
        G = platform.task_space_dynamics(pose, coriolis_matrix=False).G
        grad = [(U(_move(pose, e, h)) - U(_move(pose, e, -h))) / (2 * h) for e in np.eye(6)]
        np.testing.assert_allclose(G, grad, atol=1e-6)


def test_coriolis_matrix_is_christoffel_consistent(platform, rng):
    """C Xdot = Cxd exactly, and Mdot - 2C is skew (Mdot by central
    differences along the motion, h = 1e-6: error ~1e-9)."""
    h = 1e-6
    for pose, twist in _states(platform, rng, 10):
        dyn = platform.task_space_dynamics(pose, twist)
        np.testing.assert_allclose(dyn.C @ twist, dyn.Cxd, atol=1e-11)
        M_plus = platform.task_space_dynamics(_move(pose, twist, h), coriolis_matrix=False).M
        M_minus = platform.task_space_dynamics(_move(pose, twist, -h), coriolis_matrix=False).M
        N = (M_plus - M_minus) / (2 * h) - 2 * dyn.C
        np.testing.assert_allclose(N + N.T, 0, atol=1e-7)


def test_euler_coordinates(platform, rng):
    """Paper coordinates: the same motion seen through twist = T(theta) rates."""
    from stewart_l1.conventions import angular_velocity_from_euler_rates_matrix_dot, twist_from_euler_rates_matrix

    for pose, rates in _states(platform, rng, 10):
        tau = rng.normal(size=6) * 100
        T = twist_from_euler_rates_matrix(pose)
        T_dot = np.zeros((6, 6))
        T_dot[3:, 3:] = angular_velocity_from_euler_rates_matrix_dot(pose[3:], rates[3:])
        e = platform.task_space_dynamics_euler(pose, rates)
        np.testing.assert_allclose(e.C @ rates, e.Cxd, atol=1e-10)
        rates_ddot = np.linalg.solve(e.M, e.J_p.T @ tau - e.Cxd - e.G)
        twist_dot = platform.forward_dynamics(pose, T @ rates, tau)
        np.testing.assert_allclose(T @ rates_ddot + T_dot @ rates, twist_dot, rtol=1e-9, atol=1e-9)


def test_power_balance_along_a_simulated_trajectory(platform, rng):
    """d/dt (T + U) = tau . l_dot: integrate the Euler-coordinate dynamics and
    the leg-force work together with RK4 (dt = 1 ms, 0.3 s); the energy
    balance must hold to 1e-6 relative (RK4 error ~dt^4)."""
    model, kin = platform.chain.model, platform.kinematics
    data = model.createData()
    tau = np.array([320.0, 300.0, 340.0, 310.0, 330.0, 325.0]) + rng.normal(size=6) * 20

    def energy(x):
        e = platform.task_space_dynamics_euler(x[:6], x[6:12], coriolis_matrix=False)
        return 0.5 * x[6:12] @ e.M @ x[6:12] + pin.computePotentialEnergy(model, data, kin.configuration(x[:6]))

    def f(x):
        e = platform.task_space_dynamics_euler(x[:6], x[6:12], coriolis_matrix=False)
        acc = np.linalg.solve(e.M, e.J_p.T @ tau - e.Cxd - e.G)
        return np.concatenate([x[6:12], acc, [tau @ (e.J_p @ x[6:12])]])

    x = np.concatenate([platform.params.home_pose, [0.0, 0.3, 0.0, 0.2, -0.1, 0.3], [0.0]])
    E0, dt = energy(x), 1e-3
    for _ in range(300):
        k1 = f(x)
        k2 = f(x + dt / 2 * k1)
        k3 = f(x + dt / 2 * k2)
        k4 = f(x + dt * k3)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    delta_E, work = energy(x) - E0, x[12]
    assert abs(work) > 1.0  # the test is not vacuous
    assert abs(delta_E - work) <= 1e-6 * max(abs(work), abs(E0))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"pose": [0, 0, 0.48]},
        {"twist": [0, np.nan, 0, 0, 0, 0]},
        {"leg_forces": [0, 0, 0, 0, 0, np.inf]},
        {"wrench": np.ones((2, 3))},
    ],
)
def test_bad_inputs_raise_shape_errors(platform, kwargs):
    args = {"pose": platform.params.home_pose, "twist": np.zeros(6), "leg_forces": np.zeros(6), "wrench": None}
    args.update(kwargs)
    with pytest.raises(ShapeError):
        platform.forward_dynamics(**args)


# ------------------------------------------- the API refuses what the CLI refuses, by the same code
OUTSIDE = {
    "50 m away": [50.0, 0.0, 0.48, 0.0, 0.0, 0.0],
    "below the base": [0.0, 0.0, -0.3, 0.0, 0.0, 0.0],
    "singular": [0.0, 0.0, 0.48, 0.0, 0.0, np.pi / 2],
}


def _said(exc: Exception) -> tuple[type, str]:
    """An error's type and message; the condition number of an exactly singular J_p is
    rounding (1e16 or 5e16 from two evaluations of the same J_p): not compared."""
    return type(exc), re.sub(r"cond\(J_p\) = [0-9.e+-]+e\+1[5-9]", "cond(J_p) = (singular)", str(exc))


def _official(platform, pose):
    """What the CLI says (``dynamics``/``kinematics`` run ``Kinematics.check_workspace``)."""
    try:
        platform.kinematics.check_workspace(pose)
    except Exception as exc:  # noqa: BLE001 - compared by type and message
        return _said(exc)
    return None


@pytest.mark.parametrize("where", sorted(OUTSIDE))
def test_the_public_calls_refuse_a_pose_outside_the_workspace(platform, where):
    pose = np.array(OUTSIDE[where])
    kind, message = _official(platform, pose)
    calls = {
        "task_space_dynamics": lambda: platform.task_space_dynamics(pose),
        "task_space_dynamics_euler": lambda: platform.task_space_dynamics_euler(pose),
        "forward_dynamics": lambda: platform.forward_dynamics(pose, np.zeros(6), np.zeros(6)),
        "inverse_dynamics": lambda: platform.inverse_dynamics(pose, np.zeros(6), np.zeros(6)),
    }
    for name, call in calls.items():
        with pytest.raises(kind) as err:
            call()
        assert _said(err.value)[1] == message, name
    assert np.all(np.isfinite(platform.task_space_dynamics(pose, check_workspace=False).M))  # on request


def test_the_screen_decides_exactly_as_the_check(platform, rng):
    """The compiled screen only lets through poses that are surely inside; every
    other pose gets the official check. Over poses around home, out to the
    limits and beyond (the joint limit, the singularities), the public call
    raises exactly where ``check_workspace`` does, with the same message."""
    scale = np.array([0.6, 0.6, 0.5, 0.9, 0.9, 1.6])
    poses = platform.params.home_pose + rng.uniform(-1, 1, (400, 6)) * scale
    outside = 0
    for pose in poses:
        expected = _official(platform, pose)
        try:
            platform.task_space_dynamics(pose, coriolis_matrix=False)
            got = None
        except Exception as exc:  # noqa: BLE001
            got = _said(exc)
        assert got == expected, pose
        outside += expected is not None
    assert 40 < outside < 360  # both sides are exercised


@pytest.mark.parametrize(
    "accel, error, match",
    [
        ([np.nan] * 6, ShapeError, "finite values"),
        ([1e308] * 6, NumericalError, "leg forces are not finite"),
        ([1.0] * 5, ShapeError, r"expected \(6,\)"),
    ],
)
def test_the_inverse_refuses_what_it_cannot_answer(platform, accel, error, match):
    dyn = platform.task_space_dynamics(platform.params.home_pose)
    with pytest.raises(error, match=match):
        dyn.inverse(accel)


def test_the_forward_refuses_huge_forces(platform):
    dyn = platform.task_space_dynamics(platform.params.home_pose)
    with pytest.raises(NumericalError, match="accelerations are not finite"):
        dyn.forward([1e308] * 6)
    with pytest.raises(ShapeError, match="finite"):
        dyn.forward([np.inf] * 6)


@pytest.mark.parametrize("n", [1, 3, 64])
def test_a_batch_with_a_huge_twist_raises_naming_the_row(platform, n):
    """The batched virtual-work call returned NaN rows for huge twists."""
    from stewart_l1.dynamics.virtual_work import virtual_work_dynamics

    poses = np.tile(platform.params.home_pose, (n, 1))
    twists = np.zeros((n, 6))
    twists[n - 1] = 1e200
    with pytest.raises(NumericalError, match=f"row {n - 1}" if n > 1 else "not finite"):
        virtual_work_dynamics(platform.params, poses if n > 1 else poses[0], twists if n > 1 else twists[0])


def test_every_input_layout_gives_the_same_terms(platform, rng):
    """The hot path calls compiled entry points that read C-contiguous float (6,)
    arrays only: lists, read-only, strided, integer and float32 inputs are converted
    first and give the terms of the plain array (bit for bit, float32 up to its rounding)."""
    dyn = platform.dynamics
    pose = platform.params.home_pose + np.array([0.01, -0.02, 0.03, 0.05, -0.04, 0.02])
    twist = np.array([0.1, -0.2, 0.05, 0.3, -0.1, 0.2])
    tau = np.array([300.0, 310.0, 290.0, 305.0, 295.0, 300.0])
    ref = dyn.evaluate(pose, twist, False)
    acc = dyn.forward_dynamics(pose, twist, tau)

    def layouts(x):
        ro = x.copy()
        ro.flags.writeable = False
        strided = np.repeat(x, 2)[::2]
        return [x.tolist(), ro, strided, np.stack([x, 2.0 * x], axis=1)[:, 0]]  # (the last: a column)

    for p, t, f in zip(layouts(pose), layouts(twist), layouts(tau), strict=True):
        got = dyn.evaluate(p, t, False)
        for name in ("M", "Cxd", "G", "J_p", "leg_lengths", "pose", "velocity"):
            np.testing.assert_array_equal(getattr(got, name), getattr(ref, name))
        np.testing.assert_array_equal(dyn.forward_dynamics(p, t, f), acc)
    # integer leg forces are exact in float; float32 poses round at 6e-8 relative: the
    # terms move by about that (loose 1e-5 bound: the mass matrix's condition number)
    np.testing.assert_array_equal(dyn.forward_dynamics(pose, twist, tau.astype(int)), acc)
    got32 = dyn.evaluate(pose.astype(np.float32), twist.astype(np.float32), False)
    np.testing.assert_allclose(got32.M, ref.M, rtol=1e-5, atol=1e-5 * np.abs(ref.M).max())
