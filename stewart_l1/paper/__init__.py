"""The reference paper as a client of the toolkit: everything that only
concerns *Performance Evaluation of Stewart-Gough Flight Simulator Based on
L1 Adaptive Control* (its Tables 1-2, Eq. 31, its claims).

Stage of the data flow: the toolkit's public API -> **the paper** -> the
commands (``stewart-l1 reproduce``, the paper's part of ``stewart-l1
validate``). No module of the toolkit below imports this package.

* :mod:`.values`: the printed ``M0``, ``C0``, ``G0`` (Eq. 31) and Table 2's constants.
* :mod:`.precision`: comparison at the printed precision (half a unit of the 4th decimal).
* :mod:`.matrices`: the model at the paper's state, the printed matrices as fit data.
* :mod:`.frame`, :mod:`.cog_offsets`, :mod:`.parameters`, :mod:`.fit`: the
  paper's frame and symmetries, the leg c.o.g. offsets in closed form, the
  named inertial parameters, the least-squares fit to Eq. 31.
* :mod:`.findings`: the paper's inconsistencies, with numbers.
* :mod:`.ledger`: the claims ledger.
* :mod:`.comparison` and :mod:`.report`: the paper's part of the fidelity
  report (:func:`compare_with_paper`, :class:`PaperFidelityReport`).
* :mod:`.claims`: the actuator-peak claim as a distribution.
* :mod:`.pipeline`: :func:`reproduce`, the front door.

The names are imported on first use: ``import stewart_l1.paper`` loads none
of the toolkit, and :mod:`.values` stays importable on its own.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "values": (
        "PAPER_C0",
        "PAPER_FILTER_OMEGA",
        "PAPER_G0",
        "PAPER_G0_PRINTED",
        "PAPER_K",
        "PAPER_L",
        "PAPER_M0",
        "PAPER_OMEGA_BOUNDS",
        "PAPER_PEAK_L1",
        "PAPER_PEAK_LEG",
        "PAPER_PEAK_MRAC",
        "PAPER_PEAK_REDUCTION",
        "PAPER_SIGMA_MAX",
        "PAPER_THETA_MAX",
        "PAPER_WN",
        "PAPER_ZETA",
        "paper_peak_comparison",
    ),
    "precision": ("HALF_UNIT", "PRINTED_DECIMALS", "SIGMA_PRINTED", "UNIT", "MatrixComparison", "compare", "printed",
                  "within_printed"),
    "matrices": ("PAPER_POSE", "PAPER_POSE_RATES", "ROTATION_INVARIANT_C_ENTRIES", "PaperMatrices", "cached_platform",
                 "model_matrices", "verify_backend"),
    "frame": ("MIRROR_X", "MIRROR_Y", "PAPER_FRAME_ROTATION_DEG", "coriolis_columns", "coriolis_in_rotated_frame",
              "mirror_violation", "rotated_params"),
    "cog_offsets": ("cog_combinations", "home_leg_length"),
    "parameters": ("PARAMETERS", "TABLE1_PRINTED", "apply_parameters", "get_parameters"),
    "fit": ("PaperFit", "Solution", "evaluate_parameters", "fit_to_paper"),
    "findings": ("Inconsistency",),
    "ledger": ("STATUSES", "Claim", "Ledger", "check_l1_stability", "paper_ledger"),
    "comparison": ("compare_with_paper", "identification_skip_reason", "paper_applicability", "validate"),
    "report": ("HEATMAP_FILE", "PaperFidelityReport"),
    "claims": ("STARTS", "START_TEXT", "PeakClaim", "PeakClaimRuns", "distribution_peak_claim", "nominal_peak_claim",
               "peak_claim"),
    "pipeline": ("PROMISED_FILES", "Reproduction", "reproduce"),
}  # fmt: skip

_LAZY = {name: module for module, names in _EXPORTS.items() for name in names}

__all__ = sorted(_LAZY)


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'stewart_l1.paper' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
