"""The cueing TOML validator."""

from __future__ import annotations

import pytest

from stewart_l1.cueing.config import Field, cueing_file_kind, load_toml, validate
from stewart_l1.exceptions import CueingError, CueingParameterError, ParameterError

SCHEMA = {
    "a": {"x": Field("float", lo=0.0, hi=1.0, default=0.5), "v": Field("vec3", positive=True, default=(1.0, 1.0, 1.0))}
}


def test_defaults_sources_and_scalars_as_vectors():
    d = validate({"a": {"v": 2.0}, "sources": {"x": "a paper"}}, SCHEMA)
    assert d["a"] == {"x": 0.5, "v": (2.0, 2.0, 2.0)} and d["sources"] == {"x": "a paper"}


@pytest.mark.parametrize(
    ("data", "match"),
    [
        ({"a": {"y": 1}}, "unknown key a.y"),
        ({"b": {}}, "unknown table"),
        ({"a": {"x": 2.0}}, "outside its range"),
        ({"a": {"x": True}}, "must be a number"),
        ({"a": {"x": float("nan")}}, "finite"),
        ({"a": {"v": [1, 2]}}, "list of 3"),
        ({"a": {"v": [1, 2, 0]}}, "> 0"),
        ({"a": 3}, "must be a table"),
    ],
)
def test_bad_values_are_typed_errors(data, match):
    with pytest.raises(CueingParameterError, match=match) as info:
        validate(data, SCHEMA)
    assert isinstance(info.value, ParameterError)


def test_a_cueing_files_kind_is_told_by_its_tables():
    """The shipped sets are of their kind; one table of a kind is enough; a file
    with none of them is refused, its name (truncated) in the message."""
    assert cueing_file_kind(load_toml(None, {"c": "cueing_classical.toml"}, "x"), "c") == "classical"
    assert cueing_file_kind(load_toml(None, {"m": "cueing_mpc.toml"}, "x"), "m") == "predictive"
    for table in ("horizon", "target"):
        assert cueing_file_kind({"meta": {}, table: {}}, "f") == "predictive"
    for table in ("translation", "tilt", "scaling"):
        assert cueing_file_kind({table: {}}, "f") == "classical"
    for data in ({}, {"meta": {"name": "x"}}, {"sources": {}, "algorithm": {"rate_hz": 100.0}}):
        with pytest.raises(CueingError, match="neither a classical") as err:
            cueing_file_kind(data, "f" * 300 + ".toml")
        assert "f" * 200 in str(err.value) and "f" * 201 not in str(err.value)
