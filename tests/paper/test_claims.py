"""The paper's peak claim as a distribution: the nominal numbers from both
initial states (measured on this model, docs/robustness.md's nominal table),
the ledger text naming the start of every number, and the distribution rows."""

from __future__ import annotations

import pytest

from stewart_l1.paper.claims import STARTS, PeakClaim, distribution_peak_claim, nominal_peak_claim


@pytest.fixture(scope="module")
def nominal():
    return nominal_peak_claim(scenarios=("step",), gammas=(1e3,), duration=3.0)


def test_nominal_numbers_of_both_starts(nominal):
    by = {r["start"]: r for r in nominal}
    assert set(by) == set(STARTS)
    # docs/robustness.md (caption's step, Gamma 1e3, 3 s): moving start leg 2 333 -> 376 N (12.7 % worse under L1),
    # from rest 486 -> 419 N (13.8 % better); the largest leg force drops 21-24 % from both. Printed to 1 N and 0.1 %.
    assert by["moving"]["leg2_mrac"] == pytest.approx(333, abs=0.5)
    assert by["moving"]["leg2_l1"] == pytest.approx(376, abs=0.5)
    assert by["moving"]["leg2_reduction"] == pytest.approx(-12.7, abs=0.05)
    assert by["rest"]["leg2_mrac"] == pytest.approx(486, abs=0.5)
    assert by["rest"]["leg2_l1"] == pytest.approx(419, abs=0.5)
    assert by["rest"]["leg2_reduction"] == pytest.approx(13.8, abs=0.05)
    for start in STARTS:
        assert 21.0 <= by[start]["largest_reduction"] <= 24.0
        assert by[start]["largest_reduction"] == pytest.approx(
            100 * (by[start]["largest_mrac"] - by[start]["largest_l1"]) / by[start]["largest_mrac"], rel=1e-12
        )


def test_ledger_text_names_the_start_and_sign_of_every_number(nominal):
    text = PeakClaim(nominal, [], {"n": 0}).ledger_text("step", 1000.0)
    assert "from Table 2's moving start (x0_dot = [0, 1, 0] m/s): leg 2 333 -> 376 N (reduction -12.7 %)" in text
    assert "from rest (x0_dot = 0): leg 2 486 -> 419 N (reduction +13.8 %)" in text
    header, rows = PeakClaim(nominal).nominal_table()
    assert len(rows) == 2 and "leg 2 reduction" in header


def test_distribution_rows():
    rows = distribution_peak_claim(n=3, gammas=(1e3,), duration=0.2, workers=1, progress=False)
    assert [r["start"] for r in rows] == ["moving", "rest"]
    for r in rows:
        assert r["pairs"] + r["diverged"]["mrac"] + r["diverged"]["l1"] >= 3
        assert r["leg2"]["p5"] <= r["leg2"]["p50"] <= r["leg2"]["p95"]
        assert 0.0 <= r["largest"]["l1_better"] <= 1.0
    header, table = PeakClaim([], rows).distribution_table()
    assert len(table) == 2 and len(table[0]) == len(header)


def test_claim_runs_on_a_cluster_started_without_waiting_equal_the_claim_in_process():
    # The reproduction submits the claim's runs to one worker spawned, not waited for, and collects them
    # later: a sample's rows depend only on its spec and index, so every number equals the claim computed
    # in this process (each study's samples run here in order); compared exactly.
    from stewart_l1.paper import claims
    from stewart_l1.robustness import RobustnessStudy, dask_cluster, run_chunk

    options = {"n": 2, "nominal_gammas": (1e3,), "distribution_gammas": (1e3,), "scenarios": ("step",)}
    with dask_cluster(1, wait=False) as conn:
        late = claims.PeakClaimRuns(conn, duration=0.2, **options).result()
    keys, specs = claims._distribution_specs(None, None, 2, (1e3,), "step", 0.2, 1)
    here = [RobustnessStudy.from_rows(s, run_chunk(s, range(s.n)), {}) for s in specs]
    assert late.distribution == claims._distribution_rows(keys, here)
    assert late.nominal == claims.nominal_peak_claim(None, ("step",), (1e3,), 0.2)
    assert len(late.nominal) == 2 and len(late.distribution) == 2
    assert late.settings["n"] == 2 and late.settings["duration"] == 0.2
