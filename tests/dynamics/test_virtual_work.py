"""The virtual-work task-space dynamics (stewart_l1.dynamics.virtual_work, its
compiled kernel and its readable NumPy reference), checked
against the paper's printed numbers and against first principles that do not
share its formulas: the kinetic and potential energy of the 13 bodies from
finite differences of their positions and orientations, the Lagrange equations
in Euler-angle coordinates, the power balance, and a body-by-body evaluation
of the generalized inertia force that goes through the universal-joint angles
literally. No Pinocchio here (that cross-check is tests/dynamics/test_cross_check.py).
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from stewart_l1.conventions import (
    angular_velocity_from_euler_rates_matrix_dot,
    euler_from_rotation,
    rotation_from_euler,
    twist_from_euler_rates_matrix,
)
from stewart_l1.dynamics import reference as ref
from stewart_l1.dynamics import virtual_work as vw
from stewart_l1.exceptions import LegModelError, OptionError, PoseError, ShapeError, StewartL1Error
from stewart_l1.model.geometry import ujoint_rotations_world
from stewart_l1.model.params import MIN_INERTIA, load_params

MODELS = ("tsai", "exact")

#: Central differences with step H: truncation ~ H^2 |f'''| / 6 ~ 1e-11 relative
#: for these smooth O(1)-scaled functions, rounding ~ eps |f| / H ~ 1e-11
#: relative; 1e-7 leaves four orders of margin and still catches any O(1) error.
H = 1e-5
FD_RTOL = 1e-7


@pytest.fixture(scope="module")
def params():
    return load_params()


@pytest.fixture(scope="module", params=["shipped", "big-axial"])
def pset(request):
    """The shipped set, and one with the largest axial inertias an
    axisymmetric body allows (2 x transverse): there the spin that the
    universal joint imposes carries O(1) energy, so the energy-based checks
    below resolve the exact model's spin terms (with the shipped 1e-3 kg m^2
    they are ~1e-5 of the total, below the finite-difference resolution)."""
    p = load_params()
    if request.param == "big-axial":
        p = p.with_leg_parts(
            cylinder_inertia_axial=2 * p.cylinder.inertia_transverse, rod_inertia_axial=2 * p.rod.inertia_transverse
        )
    return p


@pytest.fixture
def rng():
    return np.random.default_rng(20261213)


def _states(params, rng, n):
    poses, twists = vw.random_states(params, n, seed=int(rng.integers(1 << 31)))
    return poses, twists


def _rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - np.asarray(b))) / max(np.max(np.abs(b)), 1e-300))


def _move(pose, twist, h):
    """Pose after moving with the (world-aligned) twist for time h."""
    R = Rotation.from_rotvec(h * twist[3:]).as_matrix() @ rotation_from_euler(pose[3:])
    return np.concatenate([pose[:3] + h * twist[:3], euler_from_rotation(R)])


# --------------------------------------------------------------------------- #
# independent body kinematics (positions and orientations only)


def _bodies(params, pose):
    """c.o.g. positions of the 12 leg parts and the leg directions, (6, 3) each."""
    R = rotation_from_euler(pose[3:])
    B = pose[:3] + params.platform_anchors_platform() @ R.T
    A = params.base_anchors_world()
    s = (B - A) / np.linalg.norm(B - A, axis=1, keepdims=True)
    return A + params.cylinder.cog_offset * s, B - params.rod.cog_offset * s, s


def _leg_rotations(params, s):
    """World orientation R_U Rx(q1) Ry(q2) of each leg's universal-joint body,
    with the joint angles from arcsin/atan2 as in the URDF, (6, 3, 3)."""
    RU = ujoint_rotations_world(params)
    sU = np.einsum("lji,lj->li", RU, s)
    q2 = np.arcsin(sU[:, 0])
    q1 = np.arctan2(-sU[:, 1], sU[:, 2])
    out = []
    for i in range(6):
        Rx = Rotation.from_euler("x", q1[i]).as_matrix()
        Ry = Rotation.from_euler("y", q2[i]).as_matrix()
        out.append(RU[i] @ Rx @ Ry)
    return np.array(out)


def _angular_velocity(R_minus, R_plus, h):
    return Rotation.from_matrix(R_plus @ R_minus.T).as_rotvec() / (2 * h)


def _kinetic_energy_fd(params, pose, rates, leg_model):
    """Kinetic energy along pose(t) = pose + t rates, from central differences
    of every body's c.o.g. position and orientation."""
    cyl, rod = params.cylinder, params.rod
    pm, pp = pose - H * rates, pose + H * rates
    c1m, c2m, sm = _bodies(params, pm)
    c1p, c2p, sp = _bodies(params, pp)
    Rm, Rp = rotation_from_euler(pm[3:]), rotation_from_euler(pp[3:])
    R = rotation_from_euler(pose[3:])
    w = _angular_velocity(Rm, Rp, H)
    v = rates[:3]
    T = 0.5 * params.platform_mass * v @ v + 0.5 * w @ (R @ np.diag(params.platform_inertia) @ R.T) @ w
    v1, v2 = (c1p - c1m) / (2 * H), (c2p - c2m) / (2 * H)
    T += 0.5 * cyl.mass * np.sum(v1 * v1) + 0.5 * rod.mass * np.sum(v2 * v2)
    It = cyl.inertia_transverse + rod.inertia_transverse
    Ia = cyl.inertia_axial + rod.inertia_axial
    if leg_model == "tsai":
        sd = (sp - sm) / (2 * H)
        T += 0.5 * It * np.sum(sd * sd)  # omega = s x s_dot, perpendicular to s
    else:
        Lm, Lp = _leg_rotations(params, sm), _leg_rotations(params, sp)
        _, _, s = _bodies(params, pose)
        for i in range(6):
            om = _angular_velocity(Lm[i], Lp[i], H)
            spin = om @ s[i]
            T += 0.5 * It * (om @ om - spin**2) + 0.5 * Ia * spin**2
    return T


def _potential(params, pose):
    c1, c2, _ = _bodies(params, pose)
    g = params.gravity
    return -(
        params.platform_mass * g @ pose[:3] + params.cylinder.mass * np.sum(c1 @ g) + params.rod.mass * np.sum(c2 @ g)
    )


# --------------------------------------------------------------------------- #
# the paper's numbers


# Eq. 31 of the reference, M0 and G0 at the home pose (4 decimals printed)
PAPER_M0 = np.array(
    [
        [39.1978, 0, 0, 0, 0.2242, 0],
        [0, 39.1978, 0, -0.2242, 0, 0],
        [0, 0, 33.8082, 0, 0, 0],
        [0, -0.2242, 0, 1.7788, 0, 0],
        [0.2242, 0, 0, 0, 1.7788, 0],
        [0, 0, 0, 0, 0, 4.6912],
    ]
)


@pytest.mark.parametrize("leg_model", MODELS)
def test_home_pose_reproduces_the_papers_M0_and_G0(leg_model):
    """Every printed entry of M0 within 2e-4 (the printing is to 1e-4 and the
    shipped c.o.g. offsets were identified from these numbers), G0_z = 329.5711."""
    p = load_params("paper")
    d = vw.virtual_work_dynamics(p, p.home_pose, np.zeros(6), leg_model)
    assert np.max(np.abs(d.M - PAPER_M0)) <= 2e-4
    assert d.G[2] == pytest.approx(329.5711, abs=2e-4)
    assert np.max(np.abs(np.delete(d.G, 2))) <= 1e-12
    np.testing.assert_array_equal(d.Cxd, np.zeros(6))


def test_paper_literal_offsets_do_not_reproduce_M0():
    p = load_params("paper-literal")
    d = vw.virtual_work_dynamics(p, p.home_pose, np.zeros(6))
    assert d.M[0, 0] == pytest.approx(49.26, abs=5e-3)


# --------------------------------------------------------------------------- #
# structure and identities


@pytest.mark.parametrize("leg_model", MODELS)
def test_mass_matrix_symmetric_positive_definite(pset, rng, leg_model):
    poses, twists = _states(pset, rng, 200)
    M = vw.virtual_work_dynamics(pset, poses, twists, leg_model).M
    np.testing.assert_array_equal(M, np.swapaxes(M, 1, 2))
    assert np.min(np.linalg.eigvalsh(M)) > 0.1


@pytest.mark.parametrize("leg_model", MODELS)
def test_terms_sum_to_the_body_by_body_generalized_force(pset, rng, leg_model):
    """M Xdd + Cxd + G equals sum_b J_b^T (inertia force - weight), evaluated
    body by body (exact legs through arcsin/atan2 joint angles), for any Xdd."""
    poses, twists = _states(pset, rng, 100)
    acc = rng.normal(size=(100, 6)) * [2, 2, 2, 5, 5, 5]
    d = vw.virtual_work_dynamics(pset, poses, twists, leg_model)
    lhs = np.einsum("nij,nj->ni", d.M, acc) + d.Cxd + d.G
    F = ref.virtual_work_generalized_force(pset, poses, twists, acc, leg_model)
    assert _rel(lhs, F) <= 1e-12
    F0 = ref.virtual_work_generalized_force(pset, poses, twists, np.zeros(6), leg_model, gravity=False)
    assert _rel(d.Cxd, F0) <= 1e-12
    Fg = ref.virtual_work_generalized_force(pset, poses, np.zeros(6), np.zeros(6), leg_model)
    assert _rel(d.G, Fg) <= 1e-12


@pytest.mark.parametrize("leg_model", MODELS)
def test_kinetic_energy_from_body_velocities(pset, rng, leg_model):
    """1/2 Xd^T M Xd equals the 13 bodies' kinetic energy from finite
    differences of their positions and orientations (exact legs: the URDF's
    universal-joint body R_U Rx(q1) Ry(q2), with its spin)."""
    poses, _ = _states(pset, rng, 20)
    for pose in poses:
        rates = rng.normal(size=6) * [0.3, 0.3, 0.3, 1.0, 1.0, 1.0]
        twist = twist_from_euler_rates_matrix(pose) @ rates
        M = vw.virtual_work_dynamics(pset, pose, twist, leg_model).M
        T_fd = _kinetic_energy_fd(pset, pose, rates, leg_model)
        assert 0.5 * twist @ M @ twist == pytest.approx(T_fd, rel=FD_RTOL)


@pytest.mark.parametrize("leg_model", MODELS)
def test_gravity_is_the_gradient_of_the_potential(pset, rng, leg_model):
    """G = dU/dX with U = -sum m g . p_cog; the angular part by rotating the
    platform about its c.o.g., exp([dw]x) R (world-aligned twist)."""
    poses, _ = _states(pset, rng, 10)
    G = vw.virtual_work_dynamics(pset, poses, np.zeros(6), leg_model).G
    for pose, g in zip(poses, G):
        grad = np.empty(6)
        for k in range(6):
            e = np.zeros(6)
            e[k] = 1.0
            grad[k] = (_potential(pset, _move(pose, e, H)) - _potential(pset, _move(pose, e, -H))) / (2 * H)
        assert np.max(np.abs(grad - g)) <= FD_RTOL * np.max(np.abs(g))


@pytest.mark.parametrize("leg_model", MODELS)
def test_power_balance_coriolis_vs_mass_matrix_rate(pset, rng, leg_model):
    """Xd^T Cxd = 1/2 Xd^T Mdot Xd (the inertia forces do no net work on the
    kinetic energy's own change), Mdot by central differences along the motion."""
    poses, twists = _states(pset, rng, 20)
    d = vw.virtual_work_dynamics(pset, poses, twists, leg_model)
    moved = np.array([[_move(x, xd, h) for h in (H, -H)] for x, xd in zip(poses, twists)])
    Mp = vw.virtual_work_dynamics(pset, moved[:, 0], twists, leg_model).M
    Mm = vw.virtual_work_dynamics(pset, moved[:, 1], twists, leg_model).M
    Mdot = (Mp - Mm) / (2 * H)
    lhs = np.einsum("ni,ni->n", twists, d.Cxd)
    rhs = 0.5 * np.einsum("ni,nij,nj->n", twists, Mdot, twists)
    scale = np.einsum("ni,ni->n", twists, twists) * np.max(np.abs(Mdot), axis=(1, 2))
    assert np.max(np.abs(lhs - rhs) / scale) <= FD_RTOL


@pytest.mark.parametrize("leg_model", MODELS)
def test_lagrange_equations_in_euler_coordinates(pset, rng, leg_model):
    """The whole Coriolis vector, not only its power: with q the pose and
    Mq = T^T M T (twist = T(q) qdot), the Lagrange equations demand
    T^T (M Tdot qdot + Cxd) = Mq_dot qdot - 1/2 d/dq (qdot^T Mq qdot)."""
    poses, _ = _states(pset, rng, 8)
    for q in poses:
        qd = rng.normal(size=6) * [0.3, 0.3, 0.3, 1.0, 1.0, 1.0]
        T = twist_from_euler_rates_matrix(q)
        Td = np.zeros((6, 6))
        Td[3:, 3:] = angular_velocity_from_euler_rates_matrix_dot(q[3:], qd[3:])
        twist = T @ qd
        d = vw.virtual_work_dynamics(pset, q, twist, leg_model)
        lhs = T.T @ (d.M @ Td @ qd + d.Cxd)
        steps = np.array([q + H * qd, q - H * qd] + [q + s * H * e for e in np.eye(6) for s in (1, -1)])
        Ts = twist_from_euler_rates_matrix(steps)
        Mq = np.swapaxes(Ts, 1, 2) @ vw.virtual_work_dynamics(pset, steps, np.zeros(6), leg_model).M @ Ts
        Mq_dot = (Mq[0] - Mq[1]) / (2 * H)
        dT = np.array([(qd @ Mq[2 + 2 * k] @ qd - qd @ Mq[3 + 2 * k] @ qd) / (2 * H) for k in range(6)])
        rhs = Mq_dot @ qd - 0.5 * dT
        assert np.max(np.abs(lhs - rhs)) <= FD_RTOL * np.max(np.abs(Mq_dot)) * (qd @ qd)


@pytest.mark.parametrize("leg_model", MODELS)
def test_actuator_jacobian_gives_leg_rates(params, rng, leg_model):
    poses, twists = _states(params, rng, 20)
    d = vw.virtual_work_dynamics(params, poses, twists, leg_model)
    for pose, twist, Jp in zip(poses, twists, d.J_p):
        lp = vw.virtual_work_dynamics(params, _move(pose, twist, H), twist, leg_model).leg_lengths
        lm = vw.virtual_work_dynamics(params, _move(pose, twist, -H), twist, leg_model).leg_lengths
        np.testing.assert_allclose(Jp @ twist, (lp - lm) / (2 * H), rtol=0, atol=FD_RTOL * np.abs(twist).max())
    c1, c2, s = _bodies(params, poses[0])
    B = c2 + params.rod.cog_offset * s
    np.testing.assert_allclose(d.leg_lengths[0], np.linalg.norm(B - params.base_anchors_world(), axis=1), rtol=1e-15)


@pytest.mark.parametrize("leg_model", MODELS)
def test_eq14_coriolis_matrix_reproduces_the_coriolis_vector(pset, rng, leg_model):
    poses, twists = _states(pset, rng, 50)
    C = ref.virtual_work_coriolis_matrix(pset, poses, twists, leg_model)
    Cxd = vw.virtual_work_dynamics(pset, poses, twists, leg_model).Cxd
    assert _rel(np.einsum("nij,nj->ni", C, twists), Cxd) <= 1e-12
    C1 = ref.virtual_work_coriolis_matrix(pset, poses[0], twists[0], leg_model)
    np.testing.assert_allclose(C1, C[0], rtol=1e-13, atol=1e-13)


def test_models_agree_without_axial_inertia(params, rng):
    """Lagrangian argument: with I_axial = 0 the spin the universal joint
    imposes carries no energy, so the Tsai and exact legs give the same
    dynamics (to rounding). A set's smallest axial inertia is MIN_INERTIA
    (1e-12 kg m^2, no rigid body has none): its spin energy is below the rounding."""
    p = params.with_leg_parts(cylinder_inertia_axial=MIN_INERTIA, rod_inertia_axial=MIN_INERTIA)
    poses, twists = _states(p, rng, 200)
    t = vw.virtual_work_dynamics(p, poses, twists, "tsai")
    e = vw.virtual_work_dynamics(p, poses, twists, "exact")
    for key in ("M", "Cxd", "G", "J_p"):
        assert _rel(getattr(e, key), getattr(t, key)) <= 1e-12, key


def test_spin_effect_is_small_but_real(params):
    """Report the size of the exact-vs-Tsai difference with the shipped axial
    inertias (run with -s to see it)."""
    effect = vw.spin_effect(params, n=2000, seed=1)
    print("\nspin effect (exact vs tsai legs, shipped axial inertias):", {k: f"{v:.2e}" for k, v in effect.items()})
    assert 1e-7 < effect["M_max"] < 1e-3
    assert 1e-5 < effect["Cxd_max"] < 1e-1
    assert 0.0 < effect["tau_max"] < 1e-2


# --------------------------------------------------------------------------- #
# batching, solvers, validation


@pytest.mark.parametrize("leg_model", MODELS)
def test_batch_equals_loop_of_single_poses(pset, rng, leg_model, monkeypatch):
    """The batch is the single-pose kernel in a loop, on one core and on all
    cores (the parallel variant forced on a small batch, one pose per chunk)."""
    poses, twists = _states(pset, rng, 11)
    full = vw.virtual_work_dynamics(pset, poses, twists, leg_model)
    monkeypatch.setattr(vw, "PARALLEL_MIN_BATCH", 1)
    chunked = vw.virtual_work_dynamics(pset, poses, twists, leg_model)
    for k in range(len(poses)):
        one = vw.virtual_work_dynamics(pset, poses[k], twists[k], leg_model)
        for key in ("M", "Cxd", "G", "J_p", "leg_lengths"):
            a = getattr(one, key)
            assert a.shape == getattr(full, key).shape[1:]
            np.testing.assert_allclose(a, getattr(full, key)[k], rtol=1e-14, atol=1e-14 * np.abs(a).max())
            np.testing.assert_allclose(a, getattr(chunked, key)[k], rtol=1e-14, atol=1e-14 * np.abs(a).max())


@pytest.mark.parametrize("leg_model", MODELS)
def test_forward_and_inverse_dynamics_invert_each_other(pset, rng, leg_model):
    poses, twists = _states(pset, rng, 30)
    tau = rng.normal(size=(30, 6)) * 200
    wrench = rng.normal(size=(30, 6)) * 20
    acc = vw.virtual_work_forward_dynamics(pset, poses, twists, tau, wrench, leg_model=leg_model)
    back = vw.virtual_work_inverse_dynamics(pset, poses, twists, acc, wrench, leg_model=leg_model)
    assert _rel(back, tau) <= 1e-10
    d = vw.virtual_work_dynamics(pset, poses[0], twists[0], leg_model)
    lhs = d.M @ acc[0] + d.Cxd + d.G
    np.testing.assert_allclose(lhs, d.J_p.T @ tau[0] + wrench[0], rtol=1e-10, atol=1e-9)
    one = vw.virtual_work_forward_dynamics(pset, poses[0], twists[0], tau[0], leg_model=leg_model)
    assert one.shape == (6,)
    hold = vw.virtual_work_inverse_dynamics(pset, pset.home_pose, np.zeros(6), np.zeros(6), leg_model=leg_model)
    assert np.all(hold > 0)  # legs push the platform up against gravity
    np.testing.assert_allclose(hold, hold[0], rtol=1e-12)  # symmetric home pose


def test_input_validation(params):
    home = params.home_pose
    with pytest.raises(ShapeError):
        vw.virtual_work_dynamics(params, home[:5], np.zeros(6))
    with pytest.raises(ShapeError):
        vw.virtual_work_dynamics(params, np.tile(home, (3, 1)), np.zeros((2, 6)))
    with pytest.raises(ShapeError):
        vw.virtual_work_dynamics(params, home, np.zeros((3, 6)))
    with pytest.raises(ShapeError):
        vw.virtual_work_dynamics(params, np.zeros((2, 3, 6)), np.zeros(6))
    bad = home.copy()
    bad[3] = np.nan
    with pytest.raises(ShapeError):
        vw.virtual_work_dynamics(params, bad, np.zeros(6))
    with pytest.raises(ShapeError):
        vw.virtual_work_forward_dynamics(params, home, np.zeros(6), np.full(6, np.inf))
    with pytest.raises(LegModelError) as err:
        vw.virtual_work_dynamics(params, home, np.zeros(6), leg_model="spin")
    assert isinstance(err.value, StewartL1Error) and err.value.leg_model == "spin"
    collapsed = np.zeros(6)  # platform anchor 0 on base anchor 0
    collapsed[:3] = params.base_anchors_world()[0] - params.platform_anchors_platform()[0]
    with pytest.raises(PoseError):
        vw.virtual_work_dynamics(params, collapsed, np.zeros(6))
    # (6,) twist broadcasts over a batch of poses
    d = vw.virtual_work_dynamics(params, np.tile(home, (3, 1)), np.zeros(6))
    assert d.M.shape == (3, 6, 6) and d.leg_lengths.shape == (3, 6)


@pytest.mark.parametrize("leg_model", MODELS)
def test_compiled_kernel_equals_the_readable_reference(pset, rng, leg_model):
    """The compiled single-pose kernel (closed-form leg sums) against the NumPy
    reference built only from the body-by-body generalized force (8
    evaluations per state): different algorithms, equal to 1e-12 relative
    (rounding of sums of ~50 terms of mixed sign), error paths included."""
    poses, twists = _states(pset, rng, 300)
    fast = vw.virtual_work_dynamics(pset, poses, twists, leg_model, compiled=True)
    slow = vw.virtual_work_dynamics(pset, poses, twists, leg_model, compiled=False)
    assert slow.backend.startswith("virtual-work reference") and fast.backend == "virtual-work"
    for key in ("M", "Cxd", "G", "J_p", "leg_lengths"):
        assert _rel(getattr(fast, key), getattr(slow, key)) <= 1e-12, key
    one = vw.virtual_work_dynamics(pset, poses[0], twists[0], leg_model, compiled=False)
    np.testing.assert_allclose(one.M, slow.M[0], rtol=0, atol=0)
    tau = vw.virtual_work_inverse_dynamics(pset, poses, twists, np.ones(6), leg_model=leg_model, compiled=False)
    assert _rel(tau, vw.virtual_work_inverse_dynamics(pset, poses, twists, np.ones(6), leg_model=leg_model)) <= 1e-10
    collapsed = np.zeros(6)
    collapsed[:3] = pset.base_anchors_world()[0] - pset.platform_anchors_platform()[0]
    with pytest.raises(PoseError):
        vw.virtual_work_dynamics(pset, collapsed, np.zeros(6), leg_model, compiled=True)
    with pytest.raises(OptionError):
        vw.virtual_work_dynamics(pset, poses, twists, leg_model, compiled="fortran")


@pytest.mark.parametrize("which", ["pose", "twist"])
def test_batch_rejects_a_non_finite_row_by_name_and_row(params, which):
    """The compiled batch leaves the finiteness test of its inputs to the kernel
    (every row, reported by status); the error is still as_batch's, naming the
    input and the first bad row, and it comes before a pose error of another row."""
    rng = np.random.default_rng(5)
    n = 40  # (above PARALLEL_MIN_BATCH: the parallel driver)
    poses = params.home_pose + rng.uniform(-1, 1, (n, 6)) * 0.02
    twists = rng.normal(size=(n, 6)) * 0.1
    (poses if which == "pose" else twists)[17, 4] = np.inf
    poses[3, :3] = params.base_anchors_world()[0] - params.platform_anchors_platform()[0]  # a zero leg
    poses[3, 3:] = 0.0
    with pytest.raises(ShapeError) as err:
        vw.virtual_work_dynamics(params, poses, twists)
    assert which in str(err.value) and "row 17" in str(err.value)
    (poses if which == "pose" else twists)[17, 4] = 0.0
    with pytest.raises(PoseError):
        vw.virtual_work_dynamics(params, poses, twists)
