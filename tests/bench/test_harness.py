"""Benchmark harness: interleaved timing, target verdicts, the table, the CLI.
No timing is asserted here (performance targets live in the benchmark
output, not in tests): tiny settings, hand-made results."""

from __future__ import annotations

import json
import math

import pytest

from stewart_l1.bench.cases import Case, build_cases, mujoco_forward_case
from stewart_l1.bench.harness import (
    README_END,
    README_START,
    TARGETS,
    CaseResult,
    Settings,
    check_targets,
    format_table,
    load_probe,
    load_verdict,
    machine_info,
    run_suite,
    splice_readme,
    time_cases,
)
from stewart_l1.cli import main
from stewart_l1.exceptions import OutputError
from stewart_l1.io.rundir import verify_run_directory
from stewart_l1.model.params import load_params

TINY = Settings(rounds=3, block=1e-4, warmup=1e-4)


def _result(key, median, per="call", **extra):
    return CaseResult(key, key, "g", median, median, median, median, 1, 1, per, None, extra)


def _by_name(verdicts):
    return {t["target"]: t for t in verdicts}


def test_target_verdicts_on_hand_made_results():
    results = [
        _result("floor", 10e-6),
        _result("tsd_documented", 31e-6),  # 3.1x: fails <= 3
        _result("tsd", 25e-6),  # 2.5x: meets <= 2.5 (the limit itself)
        _result("fd", 8e-6),
        _result("mj_forward", 10e-6),  # 0.8x: meets
        _result("plant_fd", 3e-6),
        _result("plant_fd_kernel", 1e-6),  # 3x: fails <= 2
        _result("vw_batch_10000", 0.25e-6, "pose"),  # 0.025x floor per pose: meets <= 0.05
        _result("vw_batch_100000", 0.3e-6, "pose", peak_memory_MB=1200.0),
        _result("loop_compiled", 1e-2, "simulated s"),  # 1e3x floor: meets <= 1.2e3
        _result("loop_pinocchio", 6e-2, "simulated s"),  # 6e3x floor: fails <= 5e3
        _result("l1_step", 4e-6),  # 0.4x floor: fails <= 0.3
        _result("constraint_dynamics", 9e-6),
    ]
    v = _by_name(check_targets(results))
    assert [t.name for t in TARGETS] == list(v)  # every target reported, in order
    assert v["Platform.task_space_dynamics(pose, twist) as documented <= 3x floor"]["met"] is False
    assert math.isclose(v["Platform.task_space_dynamics(pose, twist) as documented <= 3x floor"]["margin"], 3.1 / 3)
    assert v["task-space M, Cxd, G <= 2.5x floor"]["met"] is True
    assert v["task-space forward dynamics (Pinocchio) <= 0.8x mujoco.mj_forward"]["met"] is True
    assert v["compiled plant forward dynamics through its public method <= 2x its kernel"]["met"] is False
    assert v["batched virtual work <= 0.05x floor per pose at N = 1e4"]["met"] is True
    assert v["closed loop L1 1 kHz RK4 <= 1.2e3x floor per simulated second (compiled plant)"]["met"] is True
    pin = v["closed loop L1 1 kHz RK4 <= 5e3x floor per simulated second (Pinocchio plant)"]
    assert pin["met"] is False and math.isclose(pin["value"], 6e3) and math.isclose(pin["margin"], 1.2)
    step = v["L1 controller step (compiled, public step) <= 0.3x floor"]
    assert step["met"] is False and math.isclose(step["value"], 0.4)
    assert v["virtual work memory at N = 1e5 < 1 GB"]["met"] is False
    assert v["stewart-l1 reproduce (full, warm) <= 3.3e6x floor"]["met"] is None  # not timed
    assert "reproduce" in v["stewart-l1 reproduce (full, warm) <= 3.3e6x floor"]["note"]
    for t in TARGETS:  # every speed target is a ratio to a row timed in the same run
        assert t.unit.startswith("x ") or t.unit == "MB", t.name


def test_a_target_without_its_context_row_is_not_run():
    v = _by_name(check_targets([_result("floor", 1e-6), _result("fd", 1e-6)]))
    assert v["task-space forward dynamics (Pinocchio) <= 0.8x mujoco.mj_forward"]["met"] is None


def test_time_cases_interleaves_rounds_after_a_warm_up():
    log = []
    cases = [Case(k, k, "g", (lambda k=k: log.append(k)), divisor=2.0) for k in "abc"]
    results = time_cases(cases, TINY, progress=lambda line: log.append("round" if line.startswith("round") else "warm"))
    assert [r.key for r in results] == ["a", "b", "c"]
    first_round = log.index("round")
    warm = [k for k in log[:first_round] if k != "warm"]
    assert all(warm.count(k) >= 3 for k in "abc")  # every case warmed up before any is timed
    rounds = "".join(k if k != "round" else "|" for k in log[first_round:]).split("|")[1:]
    assert len(rounds) == TINY.rounds
    for block in rounds:  # one block of every case in every round, in a shuffled order
        runs = [k for i, k in enumerate(block) if i == 0 or block[i - 1] != k]
        assert sorted(runs) == ["a", "b", "c"]
    for r in results:
        assert r.rounds == TINY.rounds and r.loops >= 1
        assert 0 < r.minimum <= r.q25 <= r.median <= r.q75
        assert block.count(r.key) == r.loops  # (the last round: loops calls of each)


def test_max_rounds_limits_a_long_case():
    calls = []
    case = Case("slow", "slow", "g", lambda: calls.append(1), max_rounds=1)
    (r,) = time_cases([case], TINY)
    assert r.rounds == 1


def test_load_verdict():
    assert load_verdict(0.1, 1.2)["busy"] is False
    assert load_verdict(0.9, 1.2)["busy"] is True  # something ran before the suite
    assert load_verdict(0.1, 2.5)["busy"] is True  # something ran with it
    assert load_verdict(None, 1.0)["busy"] is None


def test_load_verdict_counts_other_processes_not_the_suites_own_work():
    """With CPU seconds the suite's own load (its workers, its parallel batch) does not count."""
    own_two_cores = load_verdict(0.1, 2.5, (0.0, 0.0), (200.0, 199.0), 100.0)  # 2 cores busy, all ours
    assert own_two_cores["busy"] is False and own_two_cores["other_cores"] == pytest.approx(0.01)
    shared = load_verdict(0.1, 1.2, (0.0, 0.0), (150.0, 100.0), 100.0)  # half a core of something else
    assert shared["busy"] is True and shared["other_cores"] == pytest.approx(0.5)
    _, (machine, own), wall = load_probe()
    assert machine > 0 and own > 0 and wall > 0


def test_machine_info_records_versions_and_threads():
    info = machine_info()
    assert info["cores"] and info["usable_cores"] and info["versions"]["pin"] and info["versions"]["numba"]
    assert {"numpy", "scipy", "mujoco", "stewart-l1"} <= set(info["versions"])
    assert info["numba_threads"] >= 1


def test_cases_are_built_for_the_given_platform():
    params = load_params("paper-literal")
    cases, skipped = build_cases(params, tiny=True)
    keys = {c.key for c in cases}
    assert {"floor", "tsd_documented", "tsd", "fd", "plant_fd", "plant_fd_kernel", "vw_batch_10000"} <= keys
    assert {"loop_compiled", "loop_pinocchio"} <= keys
    assert all(isinstance(s["reason"], str) and s["reason"] for s in skipped)


def test_mujoco_context_row_is_a_callable_or_a_reason():
    fn, reason = mujoco_forward_case(load_params())
    assert (fn is None) != (reason == "")
    if fn is not None:
        fn()


def test_tiny_suite_runs_and_reports_machine_load_and_targets():
    report = run_suite(tiny=True, rounds=2)
    keys = [c["key"] for c in report["cases"]]
    assert keys[0] == "floor" and "fd" in keys
    assert all(c["median"] > 0 and c["rounds"] == 2 for c in report["cases"])
    assert {t["target"] for t in report["targets"]} == {t.name for t in TARGETS}
    assert set(report["load_average_1min"]) == {"start", "end", "other_cores", "busy"}
    table = format_table(report)
    assert "| target |" in table and "x floor" in table and "interleaved rounds" in table
    assert "Load average" in table
    json.dumps(report)  # the report is JSON as it is


@pytest.mark.slow
def test_cli_bench_quick_with_params(tmp_path, capsys):
    rc = main(["bench", "--quick", "--rounds", "2", "--params", "paper-literal", "--out", str(tmp_path)])
    assert rc == 0
    assert "| target |" in capsys.readouterr().out
    report = json.loads((tmp_path / "bench.json").read_text())
    assert report["platform"] == load_params("paper-literal").name
    assert set(verify_run_directory(tmp_path).files) == {"bench.json", "bench.md"}
    assert report["studies"] is None  # (--quick: the study benchmark is not run)


def test_the_table_carries_the_study_benchmark_and_its_verdicts(study_benchmark):
    report = run_suite(tiny=True, rounds=1)
    report["studies"] = study_benchmark  # (robustness_benchmark(n=4, duration=0.05): tests/bench/conftest.py)
    report["targets"] += report["studies"]["targets"]
    table = format_table(report)
    assert "| robustness study | workers |" in table and "4 samples x 2 controllers, 0.05 s step | 1 |" in table
    assert "parallel efficiency 1 -> 2 workers" in table and "THE TABLES" not in table


def test_cli_bench_rejects_a_missing_parameter_file(tmp_path, capsys):
    assert main(["bench", "--params", str(tmp_path / "missing.toml")]) == 2
    assert "missing.toml" in capsys.readouterr().err


def test_splice_readme_replaces_only_the_marked_block():
    text = f"# Title\n\nintro\n\n{README_START}\nold table\n{README_END}\n\nafter\n"
    out = splice_readme(text, "| new | table |\n")
    assert out.startswith("# Title\n\nintro\n\n" + README_START) and out.endswith(README_END + "\n\nafter\n")
    assert "old table" not in out and "| new | table |" in out
    assert splice_readme(out, "| new | table |\n") == out  # idempotent
    for bad in ("no markers", f"{README_END}\n{README_START}", f"{README_START}\n{README_START}\n{README_END}"):
        with pytest.raises(OutputError):
            splice_readme(bad, "x")


def test_cli_bench_readme_without_markers_is_refused_before_timing(tmp_path, capsys):
    readme = tmp_path / "README.md"
    readme.write_text("# no markers\n")
    assert main(["bench", "--quick", "--readme", str(readme)]) == 2  # (fails fast: no case is built)
    assert "stewart-l1 bench: start" in capsys.readouterr().err
    assert readme.read_text() == "# no markers\n"
