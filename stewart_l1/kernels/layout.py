"""Named memory layouts of the compiled kernels: the constants of a plant and
the scratch of its integrator, as NumPy structured dtypes.

A kernel receives one record array of length 1 per struct (``c = consts[0]``
inside the kernel) and reads fields by name (``c.base_anchors[i, 0]``,
``c.rod_mass``): one argument each (numba's call overhead grows with the
argument count), no hand-kept integer offsets.

Units: SI, the frames of :mod:`stewart_l1.conventions`; per-leg rows are in
leg order 1..6. Arrays in, arrays out: the :data:`CONSTANTS` record of a
parameter set is filled by :func:`stewart_l1.model.kernel_constants.constants_record`.
"""

from __future__ import annotations

from functools import cache

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "CONSTANTS",
    "SAMPLE",
    "SCRATCH",
    "chain",
    "chain_dtype",
    "pinocchio_plant",
    "pinocchio_plant_dtype",
    "sample",
    "scratch",
]

_F8 = np.float64

#: The constants of one platform model (and of the simulation that runs it).
CONSTANTS = np.dtype(
    [
        # geometry, per leg
        ("base_anchors", _F8, (6, 3)),  # A_i in world [m]
        ("platform_anchors", _F8, (6, 3)),  # B_i in the platform frame [m]
        ("ujoint_axes", _F8, (6, 3)),  # first universal-joint axis a1_i in world (unit)
        ("anchor_radius_sq", _F8, (6,)),  # |B_i|^2 [m^2]
        ("home_directions", _F8, (6, 3)),  # unit leg direction s0_i at the home pose
        # inertia (see stewart_l1.dynamics.virtual_work)
        ("platform_mass", _F8),  # m_p [kg]: the platform with its payloads
        ("platform_cog", _F8, (3,)),  # its c.o.g. in the platform frame [m]
        ("platform_inertia", _F8, (3, 3)),  # its inertia tensor about that c.o.g., platform axes [kg m^2]
        ("reflected_mass", _F8, (6,)),  # actuator reflected mass m_r per prismatic joint [kg]
        ("rod_mass", _F8),  # m2 [kg]
        ("rod_cog_offset", _F8),  # e2 [m]
        ("axial_inertia", _F8),  # Ia1 + Ia2 [kg m^2]
        ("k_alpha", _F8),  # m1 e1^2 + m2 e2^2 + It1 + It2 [kg m^2]
        ("mu", _F8),  # m1 e1 - m2 e2 [kg m]
        ("gravity", _F8, (3,)),  # [m/s^2] in world
        # leg friction F_f = viscous l_dot + coulomb tanh(l_dot / v_s) [N] (stewart_l1.model.bodies)
        ("friction_on", np.bool_),  # False: no friction (the terms are skipped)
        ("friction_viscous", _F8, (6,)),  # [N s/m]
        ("friction_coulomb", _F8, (6,)),  # [N]
        ("friction_velocity", _F8, (6,)),  # v_s [m/s]
        ("exact_legs", np.bool_),  # True: universal-joint spin (exact); False: Tsai legs
        # workspace criteria (stewart_l1.kernels.limits; Kinematics.check_workspace)
        ("z_min", _F8),  # the c.o.g. must lie above this height [m]
        ("leg_length_min", _F8),  # [m] (0: none)
        ("leg_length_max", _F8),  # [m] (inf: none)
        ("cos_tilt_min", _F8),  # cos of the largest universal-joint tilt (-2: none)
        ("condition_max", _F8),  # largest cond(J_p)
        # disturbance wrench [f; n] at the c.o.g. in world [N, N m], on for wrench_on <= t < wrench_off
        ("wrench_on", _F8),
        ("wrench_off", _F8),
        ("wrench", _F8, (6,)),
        # leg actuators (stewart_l1.sim.actuator): applied = response of gain / (T s + 1) to the command
        ("actuator_on", np.bool_),  # False: the command is applied exactly
        ("actuator_gain", _F8, (6,)),  # force gain per leg [-]
        ("actuator_time_constant", _F8, (6,)),  # first-order lag per leg [s] (0: none)
        # actuator limits (stewart_l1.sim.actuator, kernels.plant.limit_leg_forces)
        ("leg_force_min", _F8, (6,)),  # smallest applied leg force [N] (-inf: none)
        ("leg_force_max", _F8, (6,)),  # largest applied leg force [N] (inf: none)
        ("leg_speed_max", _F8),  # |leg extension rate| above which no force drives the leg faster [m/s] (inf: none)
    ],
    align=True,
)

#: The scratch of one integrator (one per plant: a plant is not thread-safe).
SCRATCH = np.dtype(
    [
        ("M", _F8, (6, 6)),  # mass matrix of the current stage
        ("J_p", _F8, (6, 6)),  # actuator Jacobian of the current stage
        ("L", _F8, (6, 6)),  # Cholesky factor of M
        ("Cxd", _F8, (6,)),
        ("G", _F8, (6,)),
        ("lengths", _F8, (6,)),
        ("twist", _F8, (6,)),  # world twist of the current stage
        ("cs", _F8, (6,)),  # cosines and sines of the current stage's angles
        ("R", _F8, (3, 3)),  # rotation of the current stage
        ("rows", _F8, (2, 6)),  # Pluecker rows of the virtual-work kernel
        ("k", _F8, (4, 6)),  # the four RK4 stage accelerations
        ("v", _F8, (3, 6)),  # the RK4 stage rates 2-4
        ("stage_pose", _F8, (6,)),
        ("tau", _F8, (6,)),  # leg forces held over the period
        ("state", _F8, (2, 6)),  # the state being stepped: pose, rates
        ("out", _F8, (2, 6)),  # the RK4 result: pose, rates
        ("lu", _F8, (6, 6)),  # LU factors (leg-force map, workspace screen)
        ("perm", np.int64, (6,)),  # their row permutation
        ("x6", _F8, (6,)),  # a solve's vector
        ("tau_command", _F8, (6,)),  # commanded leg forces of the period (before the actuators)
        ("actuator_state", _F8, (6,)),  # the actuator lags' force at the start of the period
        ("limit_stats", _F8, (5, 6)),  # per leg, the run so far (kernels.plant.LIMIT_STATS rows)
    ],
    align=True,
)


#: What the closed loop keeps of a sample (the state at a controller tick).
SAMPLE = np.dtype(
    [
        ("M", _F8, (6, 6)),  # task-space mass matrix (world twist coordinates)
        ("J_p", _F8, (6, 6)),  # actuator Jacobian
        ("Cxd", _F8, (6,)),  # C(X, V) V [N, N m]
        ("G", _F8, (6,)),  # gravity vector [N, N m]
        ("lengths", _F8, (6,)),  # leg lengths [m]
        ("twist", _F8, (6,)),  # world twist [m/s, rad/s]
        ("inside", np.bool_),  # the workspace screen passed
        ("det", _F8),  # det(J_p)
    ],
    align=True,
)


def scratch() -> NDArray:
    """A fresh (1,) :data:`SCRATCH` record array."""
    return np.zeros(1, dtype=SCRATCH)


def sample() -> NDArray:
    """A fresh (1,) :data:`SAMPLE` record array."""
    return np.zeros(1, dtype=SAMPLE)


def _chain_fields(nq: int, nv: int, n_pairs: int) -> list[tuple]:
    return [
        # constants
        ("base_anchors", _F8, (6, 3)),  # A_i in world [m]
        ("platform_anchors", _F8, (6, 3)),  # B_i in the platform frame [m]
        ("ujoint_rotations", _F8, (6, 3, 3)),  # R_U,i: world from universal-joint frame
        ("idx_q", np.int64, (19,)),  # q index of [u1 x6, u2 x6, actuator x6, free flyer]
        ("idx_v", np.int64, (19,)),  # v index of the same
        ("mass_pairs", np.int64, (n_pairs, 2)),  # (i, j), i <= j: entries crba may make nonzero
        # the state of the last evaluation
        ("pose", _F8, (6,)),  # the pose of the state [m, rad]
        ("twist", _F8, (6,)),  # its world twist [m/s, rad/s]
        ("q", _F8, (nq,)),  # closed configuration
        ("S", _F8, (nv, 6)),  # velocity map, v = S twist
        ("drift", _F8, (nv,)),  # S_dot twist
        ("v", _F8, (nv,)),  # S twist
        ("J_p", _F8, (6, 6)),  # actuator Jacobian
        ("lengths", _F8, (6,)),  # leg lengths [m]
        ("R", _F8, (3, 3)),  # R_world_from_platform
        ("cs", _F8, (6,)),  # cosines and sines of the pose's angles
        # scratch of the projection
        ("W", _F8, (nv, 6)),  # M_f S
        ("M", _F8, (6, 6)),  # S^T M_f S
        ("L", _F8, (6, 6)),  # its Cholesky factor
    ]


@cache
def chain_dtype(nq: int, nv: int, n_pairs: int) -> np.dtype:
    """The layout ``CHAIN`` of the Pinocchio path (:mod:`stewart_l1.kernels.chain_state`,
    :mod:`stewart_l1.kernels.projection`) for an open tree with ``nq``
    configuration and ``nv`` velocity entries and ``n_pairs`` structurally
    nonzero upper-triangle entries of its mass matrix.

    One record holds the constants of the closed chain (anchors,
    universal-joint frames, the index maps of the tree, the mass-matrix
    pattern: written once) and the closed-chain state at one pose and twist
    with the scratch of the projection (overwritten by every evaluation): one
    kernel argument instead of two (each record argument adds to the call
    overhead of numba). One record per :class:`~stewart_l1.model.kinematics.Kinematics`:
    not thread-safe.
    """
    return np.dtype(_chain_fields(nq, nv, n_pairs), align=True)


@cache
def pinocchio_plant_dtype() -> np.dtype:
    """The layout ``PINOCCHIO_PLANT`` of :mod:`stewart_l1.kernels.pinocchio_plant`:
    the workspace-screen limits, the disturbance, the actuators and their
    limits of :data:`CONSTANTS`, and the RK4 scratch. One record per plant,
    beside a ``CHAIN`` record of its own (:func:`chain_dtype`: the
    closed-chain state of the current RK4 stage; the same record type as the
    kinematics', so the chain kernels are compiled once for both)."""
    plant = [
        # workspace screen and disturbance (as CONSTANTS)
        ("home_directions", _F8, (6, 3)),
        ("z_min", _F8),
        ("leg_length_min", _F8),
        ("leg_length_max", _F8),
        ("cos_tilt_min", _F8),
        ("condition_max", _F8),
        ("wrench_on", _F8),
        ("wrench_off", _F8),
        ("wrench", _F8, (6,)),
        ("friction_on", np.bool_),  # leg friction (as CONSTANTS)
        ("friction_viscous", _F8, (6,)),
        ("friction_coulomb", _F8, (6,)),
        ("friction_velocity", _F8, (6,)),
        ("actuator_on", np.bool_),  # leg actuators (as CONSTANTS)
        ("actuator_gain", _F8, (6,)),
        ("actuator_time_constant", _F8, (6,)),
        ("tau_command", _F8, (6,)),  # commanded leg forces of the period (before the actuators)
        ("actuator_state", _F8, (6,)),  # the actuator lags' force at the start of the period
        ("leg_force_min", _F8, (6,)),  # actuator limits (as CONSTANTS)
        ("leg_force_max", _F8, (6,)),
        ("leg_speed_max", _F8),
        ("limit_stats", _F8, (5, 6)),  # per leg, the run so far (kernels.plant.LIMIT_STATS rows)
        # RK4
        ("state", _F8, (2, 6)),  # pose and rates at the start of the step
        ("x", _F8, (12,)),  # the same, flat: the sampled state a controller tick reads
        ("stage_rates", _F8, (4, 6)),  # the rates of stages 1-4 (stage 1: the state's)
        ("k", _F8, (4, 6)),  # the stage accelerations d/dt Xdot_e
        ("stage_pose", _F8, (6,)),
        ("stage_twist", _F8, (6,)),
        ("cs", _F8, (6,)),  # cosines and sines of the stage's (the sample's) angles
        ("rhs", _F8, (6,)),  # J_p^T tau + F - S^T b0, then the world-twist acceleration
        ("tau", _F8, (6,)),  # leg forces held over the period [N]
        ("out", _F8, (2, 6)),  # the RK4 result: pose, rates
        ("lu", _F8, (6, 6)),  # LU factors (leg-force map, workspace screen)
        ("L", _F8, (6, 6)),  # scratch of the leg-force map
        ("perm", np.int64, (6,)),  # their row permutation
        ("x6", _F8, (6,)),  # a solve's vector
        # the sample (the state at the start of the step)
        ("inside", np.bool_),  # the workspace screen passed
        ("det", _F8),  # det(J_p)
    ]
    return np.dtype(plant, align=True)


def pinocchio_plant(consts: NDArray) -> NDArray:
    """A fresh (1,) ``PINOCCHIO_PLANT`` record with the screen limits,
    disturbance and actuators of the :data:`CONSTANTS` record ``consts``."""
    out = np.zeros(1, dtype=pinocchio_plant_dtype())
    r = out[0]
    for name in ("home_directions", "z_min", "leg_length_min", "leg_length_max", "cos_tilt_min", "condition_max"):
        r[name] = consts[0][name]
    for name in ("wrench_on", "wrench_off", "wrench", "actuator_on", "actuator_gain", "actuator_time_constant"):
        r[name] = consts[0][name]
    for name in ("leg_force_min", "leg_force_max", "leg_speed_max"):
        r[name] = consts[0][name]
    for name in ("friction_on", "friction_viscous", "friction_coulomb", "friction_velocity"):
        r[name] = consts[0][name]
    return out


def chain(
    nq: int,
    nv: int,
    base_anchors: ArrayLike,
    platform_anchors: ArrayLike,
    ujoint_rotations: ArrayLike,
    idx_q: ArrayLike,
    idx_v: ArrayLike,
    mass_pairs: ArrayLike,
) -> NDArray:
    """A fresh (1,) ``CHAIN`` record array (:func:`chain_dtype`) with its constants set."""
    pairs = np.asarray(mass_pairs, dtype=np.int64)
    c = np.zeros(1, dtype=chain_dtype(nq, nv, pairs.shape[0]))
    r = c[0]
    r["base_anchors"] = base_anchors
    r["platform_anchors"] = platform_anchors
    r["ujoint_rotations"] = ujoint_rotations
    r["idx_q"] = idx_q
    r["idx_v"] = idx_v
    r["mass_pairs"] = pairs
    return c
