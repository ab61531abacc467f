"""Monte Carlo robustness studies of the controllers: paired runs of L1 and
MRAC on plants sampled from an uncertainty description, on a dask cluster.

Data flow: ``uncertainty`` (TOML -> distributions) -> ``perturbations`` (a
sample's plant, actuators, sensor, design error, initial state) -> ``runner``
(the paired runs of one sample, on any worker) -> ``study`` (dask.distributed:
local cluster or scheduler address) -> ``table`` / ``summary`` / ``figures``
-> ``result`` (:class:`~stewart_l1.robustness.result.RobustnessStudy`, the
output directory).

The public API is importable from here (on first use, so that a worker
importing :mod:`.runner` does not import dask): :class:`StudySpec`,
:func:`run_study`, :func:`load_uncertainty`, ... (``__all__``).
"""

from __future__ import annotations

from .._lazy import lazy_names

__all__ = [
    "RobustnessStudy",
    "StudyBatch",
    "StudySpec",
    "Summary",
    "Uncertainty",
    "build_table",
    "dask_cluster",
    "load_study",
    "load_uncertainty",
    "paired_reductions",
    "read_table",
    "run_chunk",
    "run_sample",
    "run_studies",
    "run_study",
    "summarize",
    "write_table",
]

_LAZY = {  # imported on first use: the study module imports dask
    "StudySpec": "stewart_l1.robustness.runner",
    "run_chunk": "stewart_l1.robustness.runner",
    "run_sample": "stewart_l1.robustness.runner",
    "run_study": "stewart_l1.robustness.study",
    "run_studies": "stewart_l1.robustness.study",
    "StudyBatch": "stewart_l1.robustness.study",
    "dask_cluster": "stewart_l1.robustness.study",
    "Uncertainty": "stewart_l1.robustness.uncertainty",
    "load_uncertainty": "stewart_l1.robustness.uncertainty",
    "RobustnessStudy": "stewart_l1.robustness.result",
    "load_study": "stewart_l1.robustness.result",
    "Summary": "stewart_l1.robustness.summary",
    "summarize": "stewart_l1.robustness.summary",
    "paired_reductions": "stewart_l1.robustness.summary",
    "build_table": "stewart_l1.robustness.table",
    "read_table": "stewart_l1.robustness.table",
    "write_table": "stewart_l1.robustness.table",
}

__getattr__, __dir__ = lazy_names(__name__, _LAZY, __all__)
