"""The inertial parameters the fit to the paper can move, by name, and Table 1 as printed.

Stage of the data flow: parameters -> **named parameters** -> the fit of the
leg offsets (:mod:`.fit`).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..exceptions import IdentificationError
from ..model import PlatformParams

#: Table 1 values as printed (their last digit sets the prior width).
TABLE1_PRINTED: dict[str, str] = {
    "platform_mass": "28.7",
    "cylinder_mass": "2.77",
    "rod_mass": "0.54",
    "platform_inertia_xx": "1.13",
    "platform_inertia_zz": "2.23",
    "cylinder_inertia_transverse": "0.21",
    "rod_inertia_transverse": "0.0677",
}


def printed_unit(text: str) -> float:
    """One unit of the last printed digit of ``text`` (``"28.7"`` -> 0.1)."""
    decimals = len(text.split(".")[1]) if "." in text else 0
    return 10.0**-decimals


@dataclass(frozen=True)
class ParameterSpec:
    """One identifiable parameter.

    Attributes:
        name: Key, e.g. ``"cylinder_cog_offset"``.
        unit: SI unit.
        description: What it is.
        get: ``params -> value``.
        set: ``(params, value) -> params``.
        bounds: Search bounds ``(low, high)``.
    """

    name: str
    unit: str
    description: str
    get: Callable[[PlatformParams], float]
    set: Callable[[PlatformParams, float], PlatformParams]
    bounds: tuple[float, float]


def _leg(part: str, attr: str) -> tuple[Callable, Callable]:
    def get(p: PlatformParams) -> float:
        return float(getattr(getattr(p, part), attr))

    def put(p: PlatformParams, v: float) -> PlatformParams:
        return p.with_leg_parts(**{f"{part}_{attr}": float(v)})

    return get, put


def _platform_inertia(axes: tuple[int, ...]) -> tuple[Callable, Callable]:
    def get(p: PlatformParams) -> float:
        return float(p.platform_inertia[axes[0]])

    def put(p: PlatformParams, v: float) -> PlatformParams:
        inertia = np.array(p.platform_inertia, dtype=float)
        inertia[list(axes)] = float(v)
        return p.replace(platform_inertia=inertia)

    return get, put


def _spec(name: str, unit: str, description: str, getset: tuple[Callable, Callable], bounds) -> ParameterSpec:
    return ParameterSpec(name, unit, description, getset[0], getset[1], bounds)


#: Identifiable parameters by name.
PARAMETERS: dict[str, ParameterSpec] = {
    s.name: s
    for s in (
        _spec(
            "cylinder_cog_offset",
            "m",
            "cylinder c.o.g. distance from the universal joint",
            _leg("cylinder", "cog_offset"),
            (0.0, 1.0),
        ),
        _spec(
            "rod_cog_offset",
            "m",
            "rod c.o.g. distance from the spherical joint",
            _leg("rod", "cog_offset"),
            (0.0, 1.0),
        ),
        _spec("cylinder_mass", "kg", "cylinder mass m_i1", _leg("cylinder", "mass"), (1e-6, np.inf)),
        _spec("rod_mass", "kg", "rod mass m_i2", _leg("rod", "mass"), (1e-6, np.inf)),
        _spec(
            "platform_mass",
            "kg",
            "platform mass m_p",
            (lambda p: float(p.platform_mass), lambda p, v: p.replace(platform_mass=float(v))),
            (1e-6, np.inf),
        ),
        _spec(
            "cylinder_inertia_transverse",
            "kg m^2",
            "cylinder transverse inertia I_xx,c_i1 = I_yy,c_i1",
            _leg("cylinder", "inertia_transverse"),
            (1e-6, np.inf),
        ),
        _spec(
            "rod_inertia_transverse",
            "kg m^2",
            "rod transverse inertia I_xx,c_i2 = I_yy,c_i2",
            _leg("rod", "inertia_transverse"),
            (1e-6, np.inf),
        ),
        _spec(
            "platform_inertia_xx",
            "kg m^2",
            "platform inertia I_xx,p = I_yy,p",
            _platform_inertia((0, 1)),
            (1e-6, np.inf),
        ),
        _spec(
            "platform_inertia_zz",
            "kg m^2",
            "platform inertia I_zz,p",
            _platform_inertia((2,)),
            (1e-6, np.inf),
        ),
    )
}


COG_PARAMETERS = ("cylinder_cog_offset", "rod_cog_offset")


def check_names(names: Sequence[str]) -> list[str]:
    names = list(names)
    unknown = [n for n in names if n not in PARAMETERS]
    if unknown:
        raise IdentificationError(f"unknown parameters {unknown}; known: {sorted(PARAMETERS)}")
    if len(set(names)) != len(names):
        raise IdentificationError(f"parameter listed twice: {names}")
    if not names:
        raise IdentificationError("no parameter to identify")
    return names


def get_parameters(params: PlatformParams, names: Sequence[str]) -> dict[str, float]:
    """Current values of ``names`` in ``params``."""
    return {n: PARAMETERS[n].get(params) for n in check_names(names)}


def apply_parameters(params: PlatformParams, values: Mapping[str, float]) -> PlatformParams:
    """A copy of ``params`` with the named parameters set, validated once.

    The changes go into one :meth:`~stewart_l1.model.PlatformParams.replace`
    (the leg parts, the platform mass and inertia together): the set is checked
    once per call, not once per parameter (the fit calls this for every trial
    point). The values are the same as setting them one by one: every
    parameter names its own field or inertia entries."""
    check_names(list(values))
    parts: dict[str, dict[str, float]] = {"cylinder": {}, "rod": {}}
    changes: dict[str, object] = {}
    inertia = None
    for name, value in values.items():
        v = float(value)
        part, attr = name.split("_", 1)
        if part in parts:
            parts[part][attr] = v
        elif name == "platform_mass":
            changes[name] = v
        else:  # platform_inertia_xx (the xx and yy entries) or platform_inertia_zz
            inertia = np.array(params.platform_inertia, dtype=float) if inertia is None else inertia
            inertia[[0, 1] if name.endswith("_xx") else [2]] = v
    for part, attrs in parts.items():
        if attrs:
            changes[part] = dataclasses.replace(getattr(params, part), **attrs)
    if inertia is not None:
        changes["platform_inertia"] = inertia
    return params.replace(**changes) if changes else params
