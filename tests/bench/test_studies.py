"""The study benchmark (stewart_l1.bench.studies): verdicts, and a tiny study on 1 and 2 workers."""

from __future__ import annotations

import pytest

from stewart_l1.bench.studies import target_verdict


def test_bench_target_verdicts():
    assert target_verdict("wall", 100.0, 120.0, False, "s")["met"] is True
    assert target_verdict("wall", 130.0, 120.0, False, "s")["met"] is False
    eff = target_verdict("efficiency", 0.79, 0.8, True, "")
    assert eff["met"] is False and eff["margin"] == pytest.approx(0.79 / 0.8)


def test_benchmark_runs_and_tables_agree(study_benchmark):
    """Two local clusters (1 and 2 workers) give the same table; both targets get a verdict."""
    report = study_benchmark  # (robustness_benchmark(n=4, duration=0.05): tests/bench/conftest.py)
    assert report["tables_equal"] and [r["workers"] for r in report["runs"]] == [1, 2]
    assert {t["target"].split(" ")[0] for t in report["targets"]} == {"4", "parallel"}
