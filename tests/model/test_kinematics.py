"""Inverse/forward kinematics, J_p, velocity map and drift, workspace checks."""

from __future__ import annotations

import dataclasses

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import stewart_l1
from stewart_l1.conventions import euler_from_rotation, rotation_from_euler
from stewart_l1.exceptions import (
    ForwardKinematicsError,
    OptionError,
    ShapeError,
    SingularPoseError,
    UnreachablePoseError,
)
from stewart_l1.model.kinematics import (
    centripetal_acceleration,
    condition_number,
    leg_accelerations,
    leg_geometry,
    leg_rates,
    limit_message,
    ujoint_angles,
    ujoint_direction_derivatives,
)
from tests.conftest import random_poses


def _move(pose, twist, h):
    """Pose after moving for time h at constant world-aligned twist."""
    R = pin.exp3(twist[3:] * h) @ rotation_from_euler(pose[3:])
    return np.concatenate([pose[:3] + twist[:3] * h, euler_from_rotation(R)])


def test_euler_round_trip(rng):
    angles = rng.uniform(-1.5, 1.5, (100, 3))
    np.testing.assert_allclose(euler_from_rotation(rotation_from_euler(angles)), angles, atol=1e-12)


def test_ik_closes_every_loop(platform, rng):
    kin = platform.kinematics
    for pose in random_poses(platform, rng, 50):
        assert kin.closure_residual(kin.configuration(pose)) <= 1e-12


def test_ik_fk_round_trip_200_poses(platform, rng):
    kin = platform.kinematics
    worst = 0.0
    for pose in random_poses(platform, rng, 200):
        back = kin.forward(kin.leg_lengths(pose))
        worst = max(worst, float(np.max(np.abs(back - pose))))
        np.testing.assert_allclose(kin.leg_lengths(back), kin.leg_lengths(pose), atol=1e-12)
    assert worst < 1e-10


def test_fk_converges_in_few_iterations(platform, rng):
    kin = platform.kinematics
    pose = random_poses(platform, rng, 1)[0]
    with pytest.raises(ForwardKinematicsError) as err:
        kin.forward(kin.leg_lengths(pose), max_iterations=1)
    assert err.value.iterations == 1
    kin.forward(kin.leg_lengths(pose), max_iterations=8)


def test_actuator_jacobian_against_finite_differences(platform, rng):
    kin = platform.kinematics
    h = 1e-6  # central differences: O(h^2) ~ 1e-12 truncation, ~1e-10 rounding
    for pose in random_poses(platform, rng, 20):
        J = kin.actuator_jacobian(pose)
        fd = np.column_stack(
            [(kin.leg_lengths(_move(pose, e, h)) - kin.leg_lengths(_move(pose, e, -h))) / (2 * h) for e in np.eye(6)]
        )
        np.testing.assert_allclose(J, fd, atol=1e-8)


def test_velocity_map_and_drift_against_finite_differences(platform, rng):
    kin, model = platform.kinematics, platform.chain.model
    h = 1e-6
    for pose in random_poses(platform, rng, 10):
        twist = rng.normal(size=6)
        q_plus, q_minus = kin.configuration(_move(pose, twist, h)), kin.configuration(_move(pose, twist, -h))
        np.testing.assert_allclose(
            kin.velocity(pose, twist), pin.difference(model, q_minus, q_plus) / (2 * h), atol=1e-8
        )
        v_plus, v_minus = kin.velocity(_move(pose, twist, h), twist), kin.velocity(_move(pose, twist, -h), twist)
        np.testing.assert_allclose(kin.drift_acceleration(pose, twist), (v_plus - v_minus) / (2 * h), atol=1e-7)


def test_velocity_map_matches_pinocchio_constraint_jacobian(platform, rng):
    for pose in random_poses(platform, rng, 10):
        S = platform.kinematics.velocity_map(pose)
        np.testing.assert_allclose(S, platform.dynamics.constraint_velocity_map(pose), atol=1e-12)


def test_home_pose_is_well_conditioned(platform):
    legs = platform.kinematics.check_workspace(platform.params.home_pose)
    assert condition_number(legs.J_p) < 10


def test_singular_pose_90deg_yaw(platform):
    """A 90 degree yaw at the home height aligns each leg pair: J_p is singular."""
    pose = platform.params.home_pose + np.array([0, 0, 0, 0, 0, np.pi / 2])
    with pytest.raises(SingularPoseError) as err:
        platform.kinematics.check_workspace(pose)
    assert err.value.condition_number > platform.params.limits.condition_number_max


def test_unreachable_pose(platform):
    with pytest.raises(UnreachablePoseError, match="not above the base"):
        platform.kinematics.check_workspace([0, 0, -0.2, 0, 0, 0])
    with pytest.raises(UnreachablePoseError, match="universal joint deflects"):
        platform.kinematics.check_workspace([0.9, 0, 0.1, 0, 0, 0])
    limited = stewart_l1.load_platform(
        platform.params.replace(limits=dataclasses.replace(platform.params.limits, leg_length_max=0.9))
    )
    with pytest.raises(UnreachablePoseError, match="stroke") as err:
        limited.kinematics.check_workspace([0, 0, 1.5, 0, 0, 0])
    assert err.value.leg_lengths.shape == (6,)


def test_fk_unreachable_lengths(platform):
    with pytest.raises(ForwardKinematicsError):
        platform.kinematics.forward([0.1, 5.0, 0.1, 5.0, 0.1, 5.0])
    with pytest.raises(ForwardKinematicsError, match="positive"):
        platform.kinematics.forward([-1.0] * 6)


@pytest.mark.parametrize("bad", [[0, 0, 0.5], [0, 0, np.nan, 0, 0, 0], [0, 0, np.inf, 0, 0, 0], "pose"])
def test_bad_pose_shapes(platform, bad):
    with pytest.raises(ShapeError):
        platform.kinematics.legs(bad)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.floats(-1.0, 1.0), min_size=6, max_size=6))
def test_fk_round_trip_property(platform, unit):
    pose = platform.params.home_pose + np.array(unit) * [0.1, 0.1, 0.1, 0.25, 0.25, 0.25]
    kin = platform.kinematics
    back = kin.forward(kin.leg_lengths(pose))
    np.testing.assert_allclose(back, pose, atol=1e-10)


def test_fk_from_home_across_the_paper_scenarios(platform):
    """From the home guess, Newton reaches every reference pose of the step and
    (0.8-amplitude) sine scenarios to 1e-12 m in leg length in <= 8 iterations
    (7 measured; the paths reach 66 deg universal-joint tilt and cond(J_p) 7.4e3)."""
    from stewart_l1.sim.scenarios import make_scenario

    kin = platform.kinematics
    for scenario in (make_scenario("step"), make_scenario("sine", amplitude_scale=0.8)):
        for t in np.linspace(0.0, 4.0, 81):
            pose = scenario.reference(t)
            back = kin.forward(kin.leg_lengths(pose), max_iterations=8)
            np.testing.assert_allclose(kin.leg_lengths(back), kin.leg_lengths(pose), atol=1e-12)


def _legs_at(platform, pose):
    p = platform.params
    R = rotation_from_euler(pose[..., 3:])
    return leg_geometry(pose[..., :3], R, p.platform_anchors_platform(), p.base_anchors_world())


def test_leg_expressions_batch_as_they_evaluate_one_pose(platform, rng):
    poses = random_poses(platform, rng, 8)
    twists = rng.normal(size=(8, 6))
    b, lengths, s = _legs_at(platform, poses)
    u, l_dot, s_dot = leg_rates(b, lengths, s, twists)
    for k in range(8):
        bk, lk, sk = _legs_at(platform, poses[k])
        uk, ldk, sdk = leg_rates(bk, lk, sk, twists[k])
        for batch, one in ((b, bk), (lengths, lk), (s, sk), (u, uk), (l_dot, ldk), (s_dot, sdk)):
            np.testing.assert_allclose(batch[k], one, rtol=1e-15, atol=1e-15)


def test_leg_rates_and_accelerations_against_finite_differences(platform, rng):
    """Along the motion at constant twist: ``l_dot``, ``s_dot`` by central
    differences (h = 1e-6: truncation ~1e-12, rounding ~1e-10) and ``l_ddot``,
    ``s_ddot`` with the centripetal anchor acceleration (h = 1e-4: rounding ~eps
    / h^2 ~ 2e-8; truncation ~(h w)^2 / 12 relative for the legs' angular rates
    w = |u| / l up to ~20 rad/s here, < 1e-5)."""
    for pose in random_poses(platform, rng, 10):
        twist = rng.normal(size=6)
        b, lengths, s = _legs_at(platform, pose)
        _, l_dot, s_dot = leg_rates(b, lengths, s, twist)
        l_ddot, s_ddot = leg_accelerations(lengths, s, l_dot, s_dot, centripetal_acceleration(b, twist[3:]))
        h = 1e-6
        (_, lp, sp), (_, lm, sm) = _legs_at(platform, _move(pose, twist, h)), _legs_at(platform, _move(pose, twist, -h))
        np.testing.assert_allclose(l_dot, (lp - lm) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(s_dot, (sp - sm) / (2 * h), atol=1e-8)
        h = 1e-4
        (_, lp, sp), (_, lm, sm) = _legs_at(platform, _move(pose, twist, h)), _legs_at(platform, _move(pose, twist, -h))
        np.testing.assert_allclose(l_ddot, (lp - 2 * lengths + lm) / h**2, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(s_ddot, (sp - 2 * s + sm) / h**2, rtol=1e-5, atol=1e-6)


def test_ujoint_angles_and_their_derivatives(platform, rng):
    """``s_U = [s2, -s1 c2, c1 c2]`` at the angles of :func:`ujoint_angles`, and
    its first and second derivatives against central differences (h = 1e-5:
    truncation ~1e-10, rounding ~1e-11 and ~1e-6 for the second)."""
    kin = platform.kinematics
    for pose in random_poses(platform, rng, 5):
        q1, q2, s_u = ujoint_angles(kin.R_u, kin.legs(pose).s)

        def s_of(a, b):
            return np.stack([np.sin(b), -np.sin(a) * np.cos(b), np.cos(a) * np.cos(b)], axis=-1)

        np.testing.assert_allclose(s_of(q1, q2), s_u, atol=1e-15)
        _, _, _, _, ds1, ds2, d11, d12, d22 = ujoint_direction_derivatives(q1, q2)
        h = 1e-5
        np.testing.assert_allclose(ds1, (s_of(q1 + h, q2) - s_of(q1 - h, q2)) / (2 * h), atol=1e-9)
        np.testing.assert_allclose(ds2, (s_of(q1, q2 + h) - s_of(q1, q2 - h)) / (2 * h), atol=1e-9)
        np.testing.assert_allclose(d11, (s_of(q1 + h, q2) - 2 * s_u + s_of(q1 - h, q2)) / h**2, atol=1e-5)
        np.testing.assert_allclose(d22, (s_of(q1, q2 + h) - 2 * s_u + s_of(q1, q2 - h)) / h**2, atol=1e-5)
        d12_fd = (s_of(q1 + h, q2 + h) - s_of(q1 + h, q2 - h) - s_of(q1 - h, q2 + h) + s_of(q1 - h, q2 - h)) / (
            4 * h * h
        )
        np.testing.assert_allclose(d12, d12_fd, atol=1e-5)


def test_limit_messages_are_what_check_workspace_raises(platform):
    kin, params = platform.kinematics, platform.params
    low = params.home_pose.copy()
    low[2] = params.base_anchor_height - 0.01
    with pytest.raises(UnreachablePoseError) as err:
        kin.check_workspace(low)
    assert str(err.value) == limit_message(params, "below_base", low)
    with pytest.raises(OptionError):
        limit_message(params, "elbow", low)


def test_joint_limit_verdict_and_message_at_the_limit_edge(platform):
    """check_workspace's tilt screen (cosines compared with a 1e-12 margin
    before any arccos) gives the verdict of the tilts themselves, also with the
    limit placed exactly at a pose's largest tilt and 1e-9 rad either side (the
    screen falls back there), and the message names that leg and tilt."""
    rng = np.random.default_rng(28)
    kin = platform.kinematics
    for pose in random_poses(platform, rng, 5):
        legs = kin.legs(pose)
        tilt = np.arccos(np.clip(np.einsum("ij,ij->i", legs.s, kin.s_home), -1.0, 1.0))
        worst = int(np.argmax(tilt))
        for offset in (-1e-9, 0.0, 1e-9, 1e-3):
            limit = float(tilt[worst]) + offset
            params = platform.params.replace(limits=dataclasses.replace(platform.params.limits, joint_angle_max=limit))
            limited = stewart_l1.load_platform(params)
            if offset < 0.0:  # (the worst leg beyond the limit: the same message as the tilts give)
                with pytest.raises(UnreachablePoseError) as err:
                    limited.kinematics.check_workspace(pose)
                expected = limit_message(params, "joint", pose, leg=worst, value=float(tilt[worst]))
                assert str(err.value) == expected
            else:
                limited.kinematics.check_workspace(pose)
