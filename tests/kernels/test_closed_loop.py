"""The compiled closed-loop driver (stewart_l1.kernels.closed_loop) against the Python loop.

The driver calls the same kernels as the Python loop of ``simulate`` (the
controller's step kernel, the plant's period), in the same order, on the same
buffers, so a run through it equals the Python loop's run to the bit on the
same machine: the tests compare every recorded array exactly, the metadata
that is not timing, the divergences, and that a controller of one's own keeps
the Python loop.
"""

from __future__ import annotations

import numpy as np
import pytest

from stewart_l1.control.l1 import L1AdaptiveController
from stewart_l1.control.mrac import MRACController
from stewart_l1.exceptions import ShapeError, SimulationDivergenceError
from stewart_l1.sim import loop
from stewart_l1.sim.actuator import Actuator
from stewart_l1.sim.design import design_data, make_controller
from stewart_l1.sim.loop import LOOP_DRIVERS, run_pair, simulate
from stewart_l1.sim.plant import PLANTS
from stewart_l1.sim.plant_pinocchio import PinocchioPlant
from stewart_l1.sim.records import TIMING_KEYS
from stewart_l1.sim.scenarios import Disturbance, Payload, make_scenario

ARRAYS = ("t", "pose", "pose_rates", "twist", "reference", "reference_rate", "u", "leg_forces", "leg_lengths")
DURATION = {"virtual-work": 0.08, "pinocchio": 0.025}


def assert_same_run(a, b):
    """Every recorded array and estimate equal, the metadata equal but for timing and the driver."""
    for key in ARRAYS:
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key), err_msg=key)
    assert a.estimates.keys() == b.estimates.keys()
    for key, value in a.estimates.items():
        np.testing.assert_array_equal(value, b.estimates[key], err_msg=key)
    skip = {*TIMING_KEYS, "loop_driver"}
    meta_a = {k: v for k, v in a.metadata.items() if k not in skip}
    meta_b = {k: v for k, v in b.metadata.items() if k not in skip}
    assert meta_a == meta_b


@pytest.fixture(scope="module")
def scenario():
    return make_scenario(
        "step",
        initial_velocity=[0.05, 0.2, -0.1, 0.3, -0.2, 0.4],
        payload=Payload(3.0, [0.05, 0.05, 0.1]),
        disturbance=Disturbance([40.0, -30.0, 20.0, 2.0, -1.0, 3.0], start=0.0105, stop=0.02),
    )


@pytest.fixture(scope="module")
def design(platform, scenario):
    return design_data(platform, scenario)


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize("controller", ["l1", "mrac"])
def test_the_driver_equals_the_python_loop(platform, scenario, design, plant, controller, monkeypatch):
    """Actuator gains and lags, a payload, a disturbance switching on and off, 2 RK4
    steps per period, the official check every 7 samples and chunks of 5 periods
    (every way the driver hands back to Python, crossed in one run)."""
    monkeypatch.setattr(loop, "DRIVER_CHUNK", 5)
    act = Actuator(gain=[1.05, 0.95, 1.0, 1.02, 0.97, 1.0], time_constant=[0.004, 0.002, 0.0, 0.01, 0.004, 0.003])
    runs, ctrls = {}, {}
    for fused in (True, False):
        ctrls[fused] = make_controller(controller, design)
        runs[fused] = simulate(
            platform, ctrls[fused], scenario, DURATION[plant], 1e-3, 2,
            plant=plant, actuator=act, workspace_check_every=7, progress=False, fused=fused,
        )  # fmt: skip
    assert runs[True].metadata["loop_driver"] == LOOP_DRIVERS[True]
    assert runs[False].metadata["loop_driver"] == LOOP_DRIVERS[False]
    assert_same_run(runs[True], runs[False])
    # the controller's clock followed the driver's ticks: its next step is one period after the last sample
    assert ctrls[True].t == pytest.approx(DURATION[plant], abs=1e-12) and ctrls[True].t == ctrls[False].t
    np.testing.assert_array_equal(ctrls[True].estimate_buffer()[0], ctrls[False].estimate_buffer()[0])
    last = runs[True]
    u = ctrls[True].step(ctrls[True].t + 1e-3, np.concatenate([last.pose[-1], last.pose_rates[-1]]), last.reference[-1])
    assert np.all(np.isfinite(u))


@pytest.fixture(scope="module")
def limited_flight_sim(tmp_path_factory):
    """Issue 24's flight-simulator-scale platform with a 10 kN force limit and a 0.5 m/s top speed."""
    from stewart_l1 import load_platform
    from tests.flight_sim import write_flight_sim

    limits = "leg_force_min = -10000\nleg_force_max = 10000\nleg_velocity_max = 0.5\n"
    return load_platform(str(write_flight_sim(tmp_path_factory.mktemp("fs"), limits)))


@pytest.mark.parametrize("plant", PLANTS)
def test_actuator_limits_and_estimates_off(limited_flight_sim, plant):
    """The limits act (saturated periods) and their report is the Python loop's; without
    recorded estimates the driver runs too."""
    plat = limited_flight_sim
    sc = make_scenario("step", home=plat.params.home_pose, scale=0.5)
    runs = {
        f: run_pair(plat, sc, 0.04, controllers=("l1",), plant=plant, progress=False, record_estimates=False, fused=f)
        for f in (True, False)
    }
    assert runs[True]["l1"].metadata["actuator_limits"]["acted"]
    assert runs[True]["l1"].metadata["loop_driver"] == LOOP_DRIVERS[True] and not runs[True]["l1"].estimates
    assert_same_run(runs[True]["l1"], runs[False]["l1"])


@pytest.mark.parametrize("plant", PLANTS)
@pytest.mark.parametrize(
    ("wrench", "reason"),
    [
        # Python's checks of a sample raise (the official check after a failed screen, or a det(J_p) sign change)
        (1e7, ("left workspace", "crossed a singularity")),
        (1e300, ("dynamics evaluation failed",)),  # an RK4 stage of the period fails inside the driver
    ],
)
def test_divergences_are_the_python_loops(platform, plant, wrench, reason):
    sc = make_scenario("step", disturbance=Disturbance([0, 0, wrench, 0, 0, 0], start=0.0105))
    dd = design_data(platform, sc)
    errors = {}
    for fused in (True, False):
        with pytest.raises(SimulationDivergenceError) as info:
            simulate(platform, make_controller("l1", dd), sc, DURATION[plant], plant=plant, progress=False, fused=fused)
        errors[fused] = info.value
    a, b = errors[True], errors[False]
    assert a.reason == b.reason and a.reason in reason and str(a) == str(b) and a.time == b.time
    np.testing.assert_array_equal(a.state, b.state)
    assert a.partial_result.t.size == b.partial_result.t.size > 10
    assert_same_run(a.partial_result, b.partial_result)


def test_singularity_crossing_on_the_driver_of_the_pinocchio_plant(platform, monkeypatch):
    """A sign change of det(J_p) (faked) between two samples stops the driver; the loop raises it."""
    sc = make_scenario("step", initial_velocity=[0.0] * 6)
    signs = iter([1.0, 1.0, -1.0, -1.0])  # relative to the true det(J_p) (that of sample 0)
    real = PinocchioPlant.steps

    def fake(self, *args):
        out = real(self, *args)
        self.record["det"] *= next(signs)  # the next sample's det(J_p)
        return out

    monkeypatch.setattr(PinocchioPlant, "steps", fake)
    with pytest.raises(SimulationDivergenceError, match="singular") as info:
        simulate(platform, make_controller("l1", design_data(platform, sc)), sc, 0.004, progress=False)
    assert info.value.reason == "crossed a singularity" and info.value.time == pytest.approx(0.003)
    assert info.value.partial_result.t.size == 3


def test_a_controller_of_ones_own_keeps_the_python_loop(platform, design, scenario):
    """No compiled tick (a plain object, a readable controller): the Python loop runs."""

    class Hold:
        def reset(self):
            pass

        def step(self, t, x, r):
            return design.G0.copy()

    class Scaled(L1AdaptiveController):  # a step of its own (on the compiled L1's)
        def step(self, t, x, r):
            return 0.5 * super().step(t, x, r)

    class Clipped(MRACController):  # a compiled law of its own
        def _control_compiled(self, t, x, r, first):
            return np.clip(super()._control_compiled(t, x, r, first), -1e3, 1e3)

    l1, mrac = make_controller("l1", design), make_controller("mrac", design)
    l1.__class__, mrac.__class__ = Scaled, Clipped
    readable = make_controller("l1", design, compiled=False)
    for ctrl in (Hold(), readable, l1, mrac):
        res = simulate(platform, ctrl, scenario, 0.01, plant="virtual-work", progress=False)
        assert res.metadata["loop_driver"] == LOOP_DRIVERS[False]
    assert mrac.compiled_tick() is None and l1.compiled is True
    assert readable.compiled_tick() is None and make_controller("l1", design).compiled_tick() is None  # (not stepped)


def test_a_tick_the_kernel_refuses_raises_the_steps_error(platform, design, scenario, monkeypatch):
    """A non-finite reference row mid-run: the controller kernel refuses it inside the
    driver, which hands the tick back; the controller's step raises the Python loop's error."""
    real = type(scenario).reference

    def reference(self, t):
        out = real(self, t)
        out[7:] = np.nan  # (rows 7 on: the driver has run ticks 1-6)
        return out

    monkeypatch.setattr(type(scenario), "reference", reference)
    errors, ctrls = {}, {}
    for fused in (True, False):
        ctrls[fused] = make_controller("l1", design)
        with pytest.raises(ShapeError, match="^r: expected finite values") as info:
            simulate(platform, ctrls[fused], scenario, 0.02, plant="virtual-work", progress=False, fused=fused)
        errors[fused] = info.value
    assert str(errors[True]) == str(errors[False])
    assert ctrls[True].t == ctrls[False].t == pytest.approx(0.006)  # (the last tick that ran)
    np.testing.assert_array_equal(ctrls[True].estimate_buffer()[0], ctrls[False].estimate_buffer()[0])
