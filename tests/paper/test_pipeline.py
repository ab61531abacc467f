"""End to end: `stewart-l1 reproduce --quick` writes every promised file, well formed."""

from __future__ import annotations

import json

import numpy as np
import pytest
import yaml

from stewart_l1.cli import main
from stewart_l1.paper.pipeline import PROMISED_FILES


@pytest.fixture(scope="module")
def reproduction(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduction")
    assert main(["reproduce", "--quick", "--out", str(out)]) == 0
    return out


def test_every_promised_file_is_there(reproduction):
    missing = [f for f in PROMISED_FILES if not (reproduction / f).is_file()]
    assert not missing
    assert all((reproduction / f).stat().st_size > 0 for f in PROMISED_FILES)


def test_files_are_well_formed(reproduction):
    for f in PROMISED_FILES:
        path = reproduction / f
        if f.endswith(".json"):
            json.loads(path.read_text())
        elif f.endswith(".png"):
            assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", f
        elif f.endswith(".npz"):
            with np.load(path, allow_pickle=False) as data:
                assert {"t", "pose", "reference", "leg_forces", "u"} <= set(data.files)
                assert np.all(np.isfinite(data["pose"]))
        elif f.endswith(".yaml"):
            assert "closed_loop" in yaml.safe_load(path.read_text())
        elif f.endswith(".html"):
            text = path.read_text()
            assert text.lstrip().lower().startswith("<!doctype html") and "</html>" in text.lower()


def test_report_leads_with_the_ledger(reproduction):
    md = (reproduction / "report.md").read_text()
    first_section = md.split("\n## ", 2)[1]
    assert first_section.startswith("Claims ledger")
    for key in ("M0", "C0", "G0", "lambda", "39.95"):
        assert key in md
    html = (reproduction / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 4  # figures embedded, self-contained
    summary = json.loads((reproduction / "reproduce.json").read_text())
    statuses = {row["key"]: row["status"] for row in summary["ledger"]}
    assert statuses["G0"] == "reproduced"
    assert statuses["l1_stability"] == "not reproduced"


def test_peak_claim_states_the_initial_state_of_every_number(reproduction):
    summary = json.loads((reproduction / "reproduce.json").read_text())
    row = next(r for r in summary["ledger"] if r["key"] == "actuator_peak_reduction")
    assert "Table 2's moving start" in row["model"] and "from rest" in row["model"]
    assert "> 0 when L1's peak is lower" in row["note"]
    claim = json.loads((reproduction / "peak_claim.json").read_text())
    assert {r["start"] for r in claim["nominal"]} == {"moving", "rest"}
    assert {r["start"] for r in claim["distribution"]} == {"moving", "rest"}
    assert "The peak claim as a distribution" in (reproduction / "report.md").read_text()


def test_the_report_says_where_the_full_sine_leaves_the_workspace(reproduction):
    """The full-amplitude sine crosses a singularity (README): the report names
    the first rejected sample, from the path check's own numbers."""
    md = (reproduction / "report.md").read_text()
    path = json.loads((reproduction / "reproduce.json").read_text())["runs"]["sine_full_amplitude_path"]
    t, kind, _ = path["first_failure"]
    assert f"the first at t = {t:.4g} s ({kind}:" in md and "; )" not in md


def test_the_peak_row_flags_actuator_limits_that_acted():
    """Issue 24: a saturating run is flagged in the ledger's peak row; none says nothing."""
    from stewart_l1.paper.pipeline import _limits_note

    assert _limits_note({"actuator_limit_flags": {"mrac": [], "l1": []}}) == ""
    note = _limits_note({"actuator_limit_flags": {"l1": ["leg 2: force saturated 0.1 s (peak demand 1.2e+04 N)"]}})
    assert note.startswith(" ACTUATOR LIMITS acted") and "l1: leg 2: force saturated" in note


def test_the_benchmark_is_compiled_while_the_claim_runs(reproduction):
    """The CLI's ``meanwhile`` (the benchmark's kernels, on a first run) comes
    before the wait for the peak claim's worker, not after it with the benchmark."""
    timings = list(json.loads((reproduction / "reproduce.json").read_text())["timings_s"])
    assert timings.index("meanwhile") < timings.index("peak claim (waited for)") < timings.index("benchmark")
