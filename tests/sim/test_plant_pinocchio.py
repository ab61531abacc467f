"""The Pinocchio plant's fused RK4 (Pinocchio's crba and nonLinearEffects around one
compiled stage call) equals the readable RK4 over its evaluate()-based
acceleration, and reports bad states."""

from __future__ import annotations

import numpy as np
import pytest

from stewart_l1.exceptions import NumericalError
from stewart_l1.sim.plant_pinocchio import PinocchioPlant
from stewart_l1.sim.scenarios import Disturbance
from tests.conftest import random_poses


def _readable_rk4(plant, t, pose, rates, tau, h):
    """Classical RK4 on (X, Xdot_e) from plant.acceleration (PinocchioDynamics.evaluate)."""
    acc, hh = plant.acceleration, 0.5 * h
    a1 = acc(t, pose, rates, tau)
    v2 = rates + hh * a1
    a2 = acc(t + hh, pose + hh * rates, v2, tau)
    v3 = rates + hh * a2
    a3 = acc(t + hh, pose + hh * v2, v3, tau)
    v4 = rates + h * a3
    a4 = acc(t + h, pose + h * v3, v4, tau)
    return pose + h / 6 * (rates + 2 * (v2 + v3) + v4), rates + h / 6 * (a1 + 2 * (a2 + a3) + a4)


@pytest.mark.parametrize("disturbed", [False, True])
def test_fused_rk4_step_equals_the_readable_one(platform, rng, disturbed):
    # the wrench switches on inside the step's second half: stages 2-3 without it, stage 4 with it
    disturbance = Disturbance([40.0, -30.0, 20.0, 2.0, -1.0, 3.0], start=0.0108, stop=1.0) if disturbed else None
    plant = PinocchioPlant(platform, disturbance)
    h = 1e-2  # a long step: large stage differences, every stage matters
    for pose in random_poses(platform, rng, 8):
        rates = rng.normal(size=6) * [0.2, 0.2, 0.2, 0.5, 0.5, 0.5]
        tau = plant.leg_forces(pose, rng.normal(size=6) * 50 + [0, 0, 330, 0, 0, 0], plant.evaluate(pose, rates).J_p)
        fused = plant.rk4_step(0.0, pose, rates, tau, h)
        readable = _readable_rk4(plant, 0.0, pose, rates, tau, h)
        # the two differ by the summation order of S^T b0 vs Cxd + G (24-term sums) and by b0 = nle + M_f S_dot Xdot
        # vs rnea(q, v, S_dot Xdot): round-off
        np.testing.assert_allclose(fused[0], readable[0], rtol=0, atol=1e-13)
        np.testing.assert_allclose(fused[1], readable[1], rtol=0, atol=1e-11 * max(1.0, np.abs(readable[1]).max()))


def test_rk4_step_rejects_a_non_finite_state(platform):
    plant = PinocchioPlant(platform)
    pose = platform.params.home_pose.copy()
    with pytest.raises(NumericalError):
        plant.rk4_step(0.0, np.full(6, np.nan), np.zeros(6), np.zeros(6), 1e-3)
    with pytest.raises(NumericalError):  # a stage's acceleration is not finite
        plant.rk4_step(0.0, pose, np.zeros(6), np.full(6, np.inf), 1e-3)
    # a finite step near the Euler singularity is returned as it is (the caller checks it)
    tilted = pose.copy()
    tilted[4] = np.pi / 2 - 1e-9
    new_pose, _ = plant.rk4_step(0.0, tilted, np.zeros(6), np.zeros(6), 1e-3)
    assert np.all(np.isfinite(new_pose))
