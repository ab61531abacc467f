"""The paper's actuator-peak claim (Sec. 4.4: leg 2 438 -> 263, a 39.95 %
reduction under L1) as a distribution: over the initial state, the
adaptation gain and the paper platform's uncertainty (``load_uncertainty("paper")``).

Stage of the data flow: robustness studies (:mod:`stewart_l1.robustness`) ->
**the claim's numbers** -> the reproduction's report and claims ledger
(:mod:`.pipeline`).

The sign of the leg-2 result depends on the initial state, not on the
controller: from Table 2's moving start (``x0_dot = [0, 1, 0]`` m/s, the
project's default) L1's leg-2 peak is *higher* than MRAC's, from rest it is
lower, while the largest leg force is lower under L1 from both. So every
number here says which start it comes from (:data:`STARTS`).

* :func:`nominal_peak_claim`: the nominal plant, each scenario x start x
  Gamma, one deterministic pair of runs each;
* :func:`distribution_peak_claim`: the paper platform's uncertainty (every parameter
  but the initial velocity, which the start fixes), ``n`` plants per start x
  Gamma, the same plants for every start and Gamma (the same seed), on a dask
  cluster.

Reductions are ``100 (peak_MRAC - peak_L1) / peak_MRAC`` [%]: positive when
L1's peak is lower (the paper's 39.95 %), negative when it is higher.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from ..model import PlatformParams, load_params
from ..robustness import (
    StudyBatch,
    StudySpec,
    Uncertainty,
    load_uncertainty,
    paired_reductions,
    run_chunk,
    run_studies,
)

__all__ = [
    "STARTS",
    "START_TEXT",
    "PeakClaim",
    "PeakClaimRuns",
    "distribution_peak_claim",
    "nominal_peak_claim",
    "peak_claim",
]

#: The initial velocities [m/s] compared (angular rates zero).
STARTS = {"moving": (0.0, 1.0, 0.0), "rest": (0.0, 0.0, 0.0)}
#: How each start is named in text.
START_TEXT = {"moving": "Table 2's moving start (x0_dot = [0, 1, 0] m/s)", "rest": "rest (x0_dot = 0)"}


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{x:+.1f} %"


@dataclass
class PeakClaim:
    """The claim's numbers (module docstring).

    Attributes:
        nominal: One row per scenario, start and Gamma: the leg-2 and largest
            leg-force peaks [N] of both controllers and their reductions [%].
        distribution: One row per start and Gamma: p5 / p50 / p95 of the two
            reductions [%] over the sampled plants, the fraction where L1 is
            lower, the 95 % bootstrap interval of the median, the divergences.
        settings: How it was computed (scenarios, duration, n, seed, uncertainty).
    """

    nominal: list[dict[str, Any]] = field(default_factory=list)
    distribution: list[dict[str, Any]] = field(default_factory=list)
    settings: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        return {
            "definition": "reduction = 100 (peak_MRAC - peak_L1) / peak_MRAC [%]: > 0 when L1's peak is lower",
            "starts": {k: {"initial_velocity": list(v), "text": START_TEXT[k]} for k, v in STARTS.items()},
            "settings": self.settings,
            "nominal": self.nominal,
            "distribution": self.distribution,
        }

    def nominal_row(self, scenario: str, start: str, gamma: float) -> dict[str, Any] | None:
        """The nominal row of ``scenario`` from ``start`` at ``gamma``, if computed."""
        for r in self.nominal:
            if r["scenario"] == scenario and r["start"] == start and r["gamma"] == gamma:
                return r
        return None

    def nominal_table(self) -> tuple[list[str], list[list[Any]]]:
        header = [
            "scenario",
            "start",
            "Gamma",
            "leg 2 MRAC -> L1 [N]",
            "leg 2 reduction",
            "largest MRAC -> L1 [N]",
            "largest reduction",
        ]
        rows = [
            [
                r["scenario"],
                r["start"],
                f"{r['gamma']:g}",
                f"{r['leg2_mrac']:.0f} -> {r['leg2_l1']:.0f}",
                _pct(r["leg2_reduction"]),
                f"{r['largest_mrac']:.0f} -> {r['largest_l1']:.0f}",
                _pct(r["largest_reduction"]),
            ]
            for r in self.nominal
        ]
        return header, rows

    def distribution_table(self) -> tuple[list[str], list[list[Any]]]:
        header = [
            "start",
            "Gamma",
            "pairs",
            "leg 2 p5 / p50 / p95",
            "leg 2: L1 lower",
            "largest p5 / p50 / p95",
            "largest: L1 lower",
            "diverged MRAC / L1",
        ]
        rows = []
        for r in self.distribution:
            rows.append(
                [
                    r["start"],
                    f"{r['gamma']:g}",
                    r["pairs"],
                    " / ".join(_pct(r["leg2"][q]) for q in ("p5", "p50", "p95")),
                    _frac(r["leg2"]["l1_better"]),
                    " / ".join(_pct(r["largest"][q]) for q in ("p5", "p50", "p95")),
                    _frac(r["largest"]["l1_better"]),
                    f"{r['diverged']['mrac']} / {r['diverged']['l1']}",
                ]
            )
        return header, rows

    def ledger_text(self, scenario: str = "step-pi", gamma: float = 1000.0) -> str:
        """The ledger's model column: every number with its start (module docstring)."""
        parts = []
        for start in STARTS:
            r = self.nominal_row(scenario, start, gamma)
            if r is None:
                continue
            parts.append(
                f"from {START_TEXT[start]}: leg 2 {r['leg2_mrac']:.0f} -> {r['leg2_l1']:.0f} N "
                f"(reduction {_pct(r['leg2_reduction'])}), largest leg force {r['largest_mrac']:.0f} -> "
                f"{r['largest_l1']:.0f} N ({_pct(r['largest_reduction'])})"
            )
        text = f"Scenario '{scenario}', Gamma {gamma:g}, nominal plant: " + "; ".join(parts) + "."
        dist = [r for r in self.distribution if r["gamma"] == gamma]
        if dist:
            n = self.settings.get("n")
            text += (
                f" Over {n} plants of the paper platform's uncertainty ('{self.settings.get('scenario')}'): "
                + "; ".join(
                    f"from {START_TEXT[r['start']]} leg 2 p5/p50/p95 "
                    + "/".join(_pct(r["leg2"][q]) for q in ("p5", "p50", "p95"))
                    + f", largest {'/'.join(_pct(r['largest'][q]) for q in ('p5', 'p50', 'p95'))}"
                    for r in dist
                )
            )
            text += "."
        return text


def _frac(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.0f} %"


def _row_peaks(rows: list[dict[str, Any]]) -> dict[str, float]:
    by = {r["controller"]: r for r in rows}
    out: dict[str, Any] = {}
    for key, col in (("leg2", "peak_leg_force.2"), ("largest", "peak_leg_force.max")):
        a, b = by["mrac"][col], by["l1"][col]
        out[f"{key}_mrac"], out[f"{key}_l1"] = a, b
        out[f"{key}_reduction"] = 100.0 * (a - b) / a
    out["diverged"] = {name: bool(by[name]["diverged"]) for name in ("mrac", "l1")}
    return out


def _nominal_specs(
    params: PlatformParams | None, scenarios: Sequence[str], gammas: Sequence[float], duration: float
) -> tuple[list[dict[str, Any]], list[StudySpec]]:
    """The nominal rows' keys and their one-sample studies (the nominal plant from each start)."""
    params_dict = (params or load_params()).to_dict()
    keys, specs = [], []
    for scenario in scenarios:
        for start, velocity in STARTS.items():
            uncertainty = Uncertainty("nominal", f"nominal plant from {start}").replace(
                initial_state__velocity=list(velocity)
            )
            for gamma in gammas:
                keys.append({"scenario": scenario, "start": start, "gamma": float(gamma)})
                specs.append(
                    StudySpec(uncertainty, 1, scenario=scenario, duration=duration, gamma=gamma, params=params_dict)
                )
    return keys, specs


def nominal_peak_claim(
    params: PlatformParams | None = None,
    scenarios: Sequence[str] = ("step", "step-pi"),
    gammas: Sequence[float] = (1e2, 3e2, 1e3, 3e3, 1e4),
    duration: float = 3.0,
) -> list[dict[str, Any]]:
    """The nominal rows of :class:`PeakClaim` (in this process: one pair of runs each)."""
    keys, specs = _nominal_specs(params, scenarios, gammas, duration)
    return [{**key, **_row_peaks(run_chunk(spec, [0]))} for key, spec in zip(keys, specs)]


def _distribution_specs(
    params: PlatformParams | None,
    uncertainty: Uncertainty | None,
    n: int,
    gammas: Sequence[float],
    scenario: str,
    duration: float,
    seed: int,
) -> tuple[list[tuple[str, float]], list[StudySpec]]:
    """The distribution rows' keys ``(start, gamma)`` and their studies (the same plants for every row)."""
    base = uncertainty or load_uncertainty("paper")
    params_dict = (params or load_params()).to_dict()
    keys, specs = [], []
    for start, velocity in STARTS.items():
        u = base.replace(initial_state__velocity=list(velocity))
        for gamma in gammas:
            keys.append((start, float(gamma)))
            specs.append(StudySpec(u, n, seed, scenario, duration, gamma=gamma, params=params_dict, label=start))
    return keys, specs


def _distribution_rows(keys: list[tuple[str, float]], studies: Sequence[Any]) -> list[dict[str, Any]]:
    rows = []
    for (start, gamma), study in zip(keys, studies):
        s = study.summary().to_dict()
        red = paired_reductions(study.table)
        rows.append(
            {
                "start": start,
                "gamma": gamma,
                "pairs": int(len(red)),
                "leg2": s["paired"]["reduction_percent"]["leg 2"],
                "largest": s["paired"]["reduction_percent"]["largest"],
                "diverged": {c: s["controllers"][c]["diverged"] for c in ("mrac", "l1")},
            }
        )
    return rows


def distribution_peak_claim(
    params: PlatformParams | None = None,
    uncertainty: Uncertainty | None = None,
    n: int = 50,
    gammas: Sequence[float] = (1e2, 1e3, 1e4),
    scenario: str = "step",
    duration: float = 3.0,
    seed: int = 1,
    **cluster: Any,
) -> list[dict[str, Any]]:
    """The distribution rows of :class:`PeakClaim` (``cluster``: options of
    :func:`~stewart_l1.robustness.run_studies`, e.g. ``workers=2``)."""
    keys, specs = _distribution_specs(params, uncertainty, n, gammas, scenario, duration, seed)
    return _distribution_rows(keys, run_studies(specs, **cluster))


def _settings(
    u: Uncertainty,
    n: int,
    nominal_gammas: Sequence[float],
    distribution_gammas: Sequence[float],
    scenarios: Sequence[str],
    duration: float,
    seed: int,
) -> dict[str, Any]:
    return {
        "scenarios": list(scenarios),
        "scenario": scenarios[0],
        "duration": duration,
        "n": n,
        "seed": seed,
        "nominal_gammas": [float(g) for g in nominal_gammas],
        "distribution_gammas": [float(g) for g in distribution_gammas],
        "uncertainty": u.name,
        "uncertainty_source": u.source,
        "plant": "virtual-work",
    }


def peak_claim(
    params: PlatformParams | None = None,
    *,
    n: int = 50,
    nominal_gammas: Sequence[float] = (1e2, 3e2, 1e3, 3e3, 1e4),
    distribution_gammas: Sequence[float] = (1e2, 1e3, 1e4),
    scenarios: Sequence[str] = ("step", "step-pi"),
    duration: float = 3.0,
    seed: int = 1,
    uncertainty: Uncertainty | None = None,
    **cluster: Any,
) -> PeakClaim:
    """Both parts of the claim (module docstring); the distribution on the
    caption's step (``scenarios[0]``)."""
    u = uncertainty or load_uncertainty("paper")
    return PeakClaim(
        nominal_peak_claim(params, scenarios, nominal_gammas, duration),
        distribution_peak_claim(params, u, n, distribution_gammas, scenarios[0], duration, seed, **cluster),
        _settings(u, n, nominal_gammas, distribution_gammas, scenarios, duration, seed),
    )


class PeakClaimRuns:
    """:func:`peak_claim`'s runs, every one (the nominal pairs too) submitted
    now to a cluster (:func:`~stewart_l1.robustness.dask_cluster`), the claim
    collected later (:meth:`result`): the caller works meanwhile (the
    reproduction runs its own stages while the cluster's workers run these).
    Same arguments as :func:`peak_claim` but ``conn``; same numbers (a
    sample's rows depend only on its spec and index, wherever it runs)."""

    def __init__(
        self,
        conn: Any,
        params: PlatformParams | None = None,
        *,
        n: int = 50,
        nominal_gammas: Sequence[float] = (1e2, 3e2, 1e3, 3e3, 1e4),
        distribution_gammas: Sequence[float] = (1e2, 1e3, 1e4),
        scenarios: Sequence[str] = ("step", "step-pi"),
        duration: float = 3.0,
        seed: int = 1,
        uncertainty: Uncertainty | None = None,
    ) -> None:
        u = uncertainty or load_uncertainty("paper")
        self._settings = _settings(u, n, nominal_gammas, distribution_gammas, scenarios, duration, seed)
        self._nominal, nominal = _nominal_specs(params, scenarios, nominal_gammas, duration)
        self._keys, dist = _distribution_specs(params, u, n, distribution_gammas, scenarios[0], duration, seed)
        self._batch = StudyBatch(conn, [*dist, *nominal])  # (the long studies first)
        self.info: dict[str, Any] = {}

    def result(self, patience: float = 30.0) -> PeakClaim:
        """Wait for the runs (``patience``: seconds without a worker before a
        :class:`~stewart_l1.exceptions.StudyError`) and assemble the claim."""
        studies = self._batch.studies(progress=False, patience=patience)
        self.info = dict(studies[0].info)  # (the cluster's: wall time, the workers' compute time [s], ...)
        k = len(self._keys)
        nominal = [{**key, **_row_peaks(rows)} for key, rows in zip(self._nominal, self._batch.tables[k:])]
        return PeakClaim(nominal, _distribution_rows(self._keys, studies[:k]), dict(self._settings))
