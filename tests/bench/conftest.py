"""Shared fixtures of the benchmark tests: one small study benchmark (two local
dask clusters, 1 and 2 workers: most of its cost is starting them), run once
per session and read by the study tests and the table test alike."""

from __future__ import annotations

import copy

import pytest

from stewart_l1.bench.studies import robustness_benchmark


@pytest.fixture(scope="session")
def _study_benchmark() -> dict:
    # 4 samples: both workers of the 2-worker cluster get runs (the tables' equality across
    # worker counts means something); 0.05 s of the step: the property is determinism, not length.
    return robustness_benchmark(n=4, duration=0.05)


@pytest.fixture
def study_benchmark(_study_benchmark) -> dict:
    """The small study benchmark's report (a copy: a test may change it)."""
    return copy.deepcopy(_study_benchmark)
