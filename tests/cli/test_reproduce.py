"""`stewart-l1 reproduce`'s first-run work (stewart_l1.cli.reproduce.compile_benchmark)."""

from __future__ import annotations

import pytest

import stewart_l1.bench.cases as bench_cases
import stewart_l1.cli.reproduce as reproduce_cli
import stewart_l1.kernels._jit as jit
from stewart_l1.bench.cases import Case
from stewart_l1.kernels.plant import forward as plant_forward


def _refuse(*args, **kwargs):
    raise AssertionError("the benchmark's cases were built on a warm cache")


def test_nothing_on_a_warm_cache(monkeypatch):
    """A cache that lists the benchmark's kernel: no case built (the warm run pays nothing)."""
    monkeypatch.setattr(jit, "cache_enabled", lambda: True)
    monkeypatch.setattr(jit, "cache_lists", lambda *names: names == reproduce_cli.BENCHMARK_KERNELS)
    monkeypatch.setattr(bench_cases, "build_cases", _refuse)
    reproduce_cli.compile_benchmark()


@pytest.mark.parametrize("enabled", [True, False], ids=["cold-cache", "no-cache"])
def test_every_case_called_once_on_a_cold_or_no_cache(monkeypatch, enabled):
    """A cold (or no) cache: every case of the tiny benchmark timed per call called once (a failing
    one left to the benchmark); not the batched and closed-loop ones (their kernels are compiled by then)."""
    calls: list[str] = []
    asked: list[tuple] = []

    def call(key):
        calls.append(key)
        if key == "bad":
            raise ValueError("left to the benchmark")

    def build(params=None, quick=False, tiny=False):
        asked.append((params, quick, tiny))
        batched = Case("batch", "batch", "virtual-work", lambda: call("batch"), "pose", 100.0)
        loop = Case("loop", "loop", "closed loop", lambda: call("loop"), "simulated s")
        return [
            *(Case(k, k, "floor", lambda k=k: call(k)) for k in ("a", "bad")),
            batched,
            loop,
            Case("c", "c", "x", lambda: call("c")),
        ], []

    monkeypatch.setattr(jit, "cache_enabled", lambda: enabled)
    monkeypatch.setattr(jit, "cache_lists", lambda *names: False)
    monkeypatch.setattr(bench_cases, "build_cases", build)
    reproduce_cli.compile_benchmark()
    assert calls == ["a", "bad", "c"]
    assert asked == [(None, True, True)]  # (tiny_benchmark's cases: run_suite(quick=True, tiny=True))


def test_the_probe_names_a_kernel_the_benchmark_calls():
    """The probe's kernel is the one the tiny benchmark's compiled-plant cases call
    (the cache's file names are ``<module below kernels>.<function>-...``)."""
    (name,) = reproduce_cli.BENCHMARK_KERNELS
    module, function = name.split(".")
    py_func = plant_forward.py_func
    assert (py_func.__module__, py_func.__name__) == (f"stewart_l1.kernels.{module}", function)
    assert bench_cases.plant_forward_kernel is plant_forward
