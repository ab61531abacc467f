"""The named inertial parameters of the fit: set together, validated once, equal to setting them one by one."""

from __future__ import annotations

import numpy as np
import pytest

from stewart_l1.exceptions import ParameterError
from stewart_l1.model import load_params
from stewart_l1.paper.parameters import PARAMETERS, apply_parameters, get_parameters


def test_apply_sets_every_parameter_as_its_own_setter_does():
    params = load_params()
    rng = np.random.default_rng(3)
    values = {n: PARAMETERS[n].get(params) * rng.uniform(0.9, 1.1) for n in PARAMETERS}
    # (the shipped I_zz = 2.23 is within 1.5 % of I_xx + I_yy: scaled apart they keep the triangle inequality)
    values["platform_inertia_xx"] = 1.01 * PARAMETERS["platform_inertia_xx"].get(params)
    values["platform_inertia_zz"] = 0.99 * PARAMETERS["platform_inertia_zz"].get(params)
    together = apply_parameters(params, values)
    one_by_one = params
    for name, value in values.items():
        one_by_one = PARAMETERS[name].set(one_by_one, value)
    assert together.to_dict() == one_by_one.to_dict()  # (every field, as written to a parameter file)
    # round trip: every value read back exactly (floats stored as given)
    assert get_parameters(together, list(values)) == pytest.approx(values, rel=0, abs=0)
    # the other fields untouched
    assert together.base_radius == params.base_radius and np.array_equal(together.home_pose, params.home_pose)


def test_apply_refuses_an_unphysical_set():
    params = load_params()
    with pytest.raises(ParameterError):
        apply_parameters(params, {"platform_inertia_zz": 100.0})  # I_zz > I_xx + I_yy: no rigid body
