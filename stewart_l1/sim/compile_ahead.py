"""Compile ahead: the kernels a closed loop calls, compiled into the kernel cache before the loop.

Stage of the data flow: a side path of **loop** (:mod:`stewart_l1.sim.loop`),
for a first run on an empty kernel cache (docs/performance.md, "The first
run"). A background process (``stewart_l1.cli._background``) calls
:func:`compile_loop` while the command's own process checks the path and
designs the controllers; the loop then loads the kernels from the cache
(:func:`stewart_l1.kernels._jit.preload`) instead of compiling them.

Each job compiles exactly the specialisations (argument types) the command's
loop calls, because it *runs* the same code on the same platform and scenario
types, only briefly and with controllers designed from explicit constants
(the paper's printed Eq. 31 ``M0, C0, G0``, :func:`~stewart_l1.sim.design.design_data`
with ``source="paper"``: no model evaluation, so none of the design's
kernels). Its results are thrown away: nothing is written but the kernel cache.

* :func:`compile_loop`: a few controller periods of :func:`~stewart_l1.sim.loop.run_pair`
  (the plant's first sample, the first Python step, the compiled driver of
  the periods after it);
* :func:`compile_controllers`: the controllers' own first steps (the L1 and
  MRAC step kernels, the largest compilations of the loop). The command's
  own process runs it first, while the background process compiles the
  plant's first sample: that one reaches the compiled driver that calls them
  last, and loads them from the cache (each compiled once).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..platform import Platform
from .design import PAIR, design_data, make_controllers
from .loop import run_pair
from .scenarios import Scenario

__all__ = ["COMPILE_TICKS", "compile_controllers", "compile_loop"]

#: Controller periods of :func:`compile_loop`: the first (the Python step) and
#: two of the compiled driver (its first call compiles it).
COMPILE_TICKS = 3


def compile_loop(
    platform: Platform,
    scenario: Scenario,
    dt: float = 1e-3,
    controllers: Sequence[str] = PAIR,
    *,
    gamma: float | None = None,
    **options: Any,
) -> None:
    """Compile (or load) the kernels of the closed loop of ``controllers`` on
    ``platform`` along ``scenario``: :data:`COMPILE_TICKS` periods of
    :func:`~stewart_l1.sim.loop.run_pair` with the paper's printed design
    (a divergence of so short a run is kept, not raised: the kernels it
    reached are compiled all the same).

    Args:
        platform: The platform the loop runs on (its record types are the kernels').
        scenario: The loop's scenario (its payload and disturbance select the plant's calls).
        dt: Controller period [s].
        controllers: Controller names, as the loop's.
        gamma: Adaptation gain, as the loop's.
        **options: :func:`~stewart_l1.sim.loop.simulate`'s, as the loop's
            (``plant``, ``substeps``, ``actuator``, ...); ``progress`` is off.
    """
    options = {**options, "progress": False}
    run_pair(
        platform,
        scenario,
        COMPILE_TICKS * dt,
        dt,
        controllers=tuple(controllers),
        design="paper",
        gamma=gamma,
        keep_divergence=True,
        **options,
    )


def compile_controllers(
    platform: Platform,
    scenario: Scenario,
    dt: float = 1e-3,
    controllers: Sequence[str] = PAIR,
    *,
    gamma: float | None = None,
) -> None:
    """Compile (or load) the step kernels of ``controllers``: each one built
    from the paper's printed design and stepped once at the scenario's initial
    state and reference, with arguments of the types the loop passes
    (a fresh float64 state (12) and a row of a C-contiguous reference (n, 6)).

    Args:
        platform: The nominal platform (not evaluated: the design is the paper's).
        scenario: Its initial state and reference.
        dt: Controller period [s].
        controllers: Controller names.
        gamma: Adaptation gain.
    """
    built = make_controllers(design_data(platform, scenario, source="paper"), tuple(controllers), gamma, dt)
    x = np.concatenate([scenario.initial_pose, scenario.initial_rates]).astype(float)
    reference = np.ascontiguousarray(scenario.reference(np.arange(2) * dt), dtype=float)
    with np.errstate(all="ignore"):
        for controller in built.values():
            controller.reset()
            controller.step(0.0, x.copy(), reference[0])
