"""Cueing parameter files: reading a shipped or user TOML and validating it
against a schema (unknown tables and keys, types, units in the key names,
ranges), the way :mod:`stewart_l1.model.params` validates a platform.

Stage of the data flow: parameters of every stage of :mod:`stewart_l1.cueing`
(the manoeuvre table, the classical washout, the predictive cueing, the
perception models, the platform limits for cueing).

A schema is a dict ``{table: {key: Field}}``; a table named ``"name.*"``
matches every sub-table of ``[name]`` (``[maneuver.cruise]``); the table
``sources`` (free text) is allowed in every file. Units are part of the key
names (``_deg``, ``_s``, ``_hz``, ``_rad_s``, ``_m_s2``) and are stated in each
shipped file's comments.
"""

from __future__ import annotations

import difflib
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from ..exceptions import CueingError, CueingParameterError

__all__ = ["Field", "MAX_TOML_BYTES", "cueing_file_kind", "load_toml", "validate", "validate_table"]

#: Largest cueing TOML read [bytes].
MAX_TOML_BYTES = 1024 * 1024


@dataclass(frozen=True)
class Field:
    """One key of a schema.

    Attributes:
        kind: ``"float"``, ``"int"``, ``"str"``, ``"bool"``, ``"vec3"`` (three
            floats, or one float for all three), ``"floats"`` (a list of floats)
            ``"table"`` (a sub-table checked against ``item``) or ``"tables"``
            (an array of tables, each checked against ``item``).
        lo, hi: Inclusive range of every number (``None``: unbounded).
        positive: The number must be > 0 (with ``lo`` unset).
        required: The key must be present (else ``default``).
        default: The value when absent.
        choices: Allowed strings.
        item: Schema of each table of a ``"tables"`` key.
    """

    kind: str
    lo: float | None = None
    hi: float | None = None
    positive: bool = False
    required: bool = False
    default: Any = None
    choices: tuple[str, ...] = ()
    item: Mapping[str, Field] | None = None


def _fail(message: str, key: str, value: Any = None) -> CueingParameterError:
    return CueingParameterError(message, key, value)


def _number(value: Any, key: str, f: Field, integer: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise _fail(f"{key} must be {'an integer' if integer else 'a number'}, got {value!r}", key, value)
    if integer and not isinstance(value, int):
        raise _fail(f"{key} must be an integer, got {value!r}", key, value)
    v = float(value)
    if not math.isfinite(v):
        raise _fail(f"{key} must be finite, got {value!r}", key, value)
    if f.positive and not v > 0:
        raise _fail(f"{key} must be > 0, got {value!r}", key, value)
    if (f.lo is not None and v < f.lo) or (f.hi is not None and v > f.hi):
        raise _fail(f"{key} = {value!r} is outside its range [{f.lo}, {f.hi}]", key, value)
    return int(value) if integer else v


def _value(value: Any, key: str, f: Field) -> Any:
    if f.kind == "float":
        return _number(value, key, f)
    if f.kind == "int":
        return _number(value, key, f, integer=True)
    if f.kind == "bool":
        if not isinstance(value, bool):
            raise _fail(f"{key} must be true or false, got {value!r}", key, value)
        return value
    if f.kind == "str":
        if not isinstance(value, str) or len(value) > 2000:
            raise _fail(f"{key} must be a string (at most 2000 characters)", key, value)
        if f.choices and value not in f.choices:
            raise _fail(f"{key} must be one of {', '.join(f.choices)}, got {value[:40]!r}", key, value)
        return value
    if f.kind == "vec3":
        items = [value] * 3 if not isinstance(value, list) else value
        if len(items) != 3:
            raise _fail(f"{key} must be one number or a list of 3, got {len(items)} entries", key, value)
        return tuple(_number(v, key, f) for v in items)
    if f.kind == "floats":
        if not isinstance(value, list) or not value or len(value) > 1000:
            raise _fail(f"{key} must be a list of 1-1000 numbers", key, value)
        return tuple(_number(v, key, f) for v in value)
    if f.kind == "table":
        return validate_table(value, f.item or {}, key)
    if f.kind == "tables":
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value) or len(value) > 100:
            raise _fail(f"{key} must be an array of at most 100 tables ([[{key}]])", key)
        return [validate_table(v, f.item or {}, f"{key}[{i}]") for i, v in enumerate(value)]
    raise AssertionError(f"unknown field kind {f.kind}")


def validate_table(table: Any, schema: Mapping[str, Field], where: str) -> dict[str, Any]:
    """``table`` checked against ``schema`` (unknown keys refused), with defaults filled in.

    Raises:
        CueingParameterError: an unknown key, a missing required key, a wrong type or range.
    """
    if not isinstance(table, dict):
        raise _fail(f"[{where}] must be a table", where)
    for key in table:
        if key not in schema:
            near = difflib.get_close_matches(key, list(schema), n=1)
            hint = f" (did you mean {near[0]}?)" if near else f" (keys: {', '.join(sorted(schema))})"
            raise _fail(f"unknown key {where}.{str(key)[:40]}{hint}", f"{where}.{key}")
    out: dict[str, Any] = {}
    for key, f in schema.items():
        dotted = f"{where}.{key}"
        if key in table:
            out[key] = _value(table[key], dotted, f)
        elif f.required:
            raise _fail(f"missing key {dotted}", dotted)
        else:
            out[key] = f.default
    return out


def validate(data: Mapping[str, Any], schema: Mapping[str, Mapping[str, Field]]) -> dict[str, Any]:
    """The whole file checked against ``schema`` (module docstring); returns
    ``{table: {key: value}}`` (a ``"name.*"`` table as ``{name: {sub: {...}}}``)."""
    out: dict[str, Any] = {}
    for table, value in data.items():
        if table == "sources":
            if not isinstance(value, dict):
                raise _fail("[sources] must be a table of strings", "sources")
            out["sources"] = {str(k): str(v) for k, v in value.items()}
            continue
        if f"{table}.*" in schema:
            if not isinstance(value, dict):
                raise _fail(f"[{table}] must hold tables [{table}.NAME]", table)
            out[table] = {sub: validate_table(t, schema[f"{table}.*"], f"{table}.{sub}") for sub, t in value.items()}
            continue
        if table not in schema:
            near = difflib.get_close_matches(table, [s.removesuffix(".*") for s in schema], n=1)
            hint = f" (did you mean [{near[0]}]?)" if near else ""
            raise _fail(f"unknown table [{str(table)[:40]}]{hint}", table)
        out[table] = validate_table(value, schema[table], table)
    for table, fields in schema.items():
        if table.endswith(".*"):
            out.setdefault(table[:-2], {})
        elif table not in out:
            out[table] = validate_table({}, fields, table)
    out.setdefault("sources", {})
    return out


def load_toml(source: str | Path | Mapping[str, Any] | None, shipped: Mapping[str, str], kind: str) -> dict[str, Any]:
    """The TOML data of a shipped file (by name; ``None`` is the first), a
    user file (a path), or a mapping already parsed.

    Raises:
        CueingParameterError: unknown name, missing or unreadable file, not a
            regular file, too large, malformed TOML.
    """
    if isinstance(source, Mapping):
        return dict(source)
    if source is None:
        source = next(iter(shipped))
    if isinstance(source, str) and source in shipped:
        text = resources.files("stewart_l1.data").joinpath(shipped[source]).read_text(encoding="utf-8")
        origin = f"shipped {kind} '{source}'"
    else:
        path = Path(source)
        if not path.is_file():
            raise _fail(f"{kind} file not found: {path} (shipped: {', '.join(shipped)})", None, str(path))
        try:
            with open(path, "rb") as fh:
                raw = fh.read(MAX_TOML_BYTES + 1)
            if len(raw) > MAX_TOML_BYTES:
                raise _fail(f"{kind} file {path} is larger than {MAX_TOML_BYTES} bytes", None, str(path))
            text = raw.decode("utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise _fail(f"cannot read {kind} file {path}: {exc}", None, str(path)) from None
        origin = str(path)
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise _fail(f"malformed TOML in {origin}: {exc}", None) from None


#: The tables that tell a cueing parameter file's kind apart (each kind's own; see
#: :mod:`stewart_l1.cueing.classical` and :mod:`stewart_l1.cueing.mpc`).
PREDICTIVE_TABLES = ("horizon", "target")
CLASSICAL_TABLES = ("translation", "tilt", "scaling")


def cueing_file_kind(data: Mapping[str, Any], origin: str) -> str:
    """``"predictive"`` or ``"classical"``: the kind of a cueing parameter file's
    parsed TOML ``data`` (read from ``origin``, named in the error), told apart by
    its tables: ``[horizon]`` / ``[target]`` predictive, else ``[translation]`` /
    ``[tilt]`` / ``[scaling]`` classical. The file's own loader then validates it
    (a stray table of the other kind is refused there).

    Raises:
        CueingError: a file with none of these tables (neither kind).
    """
    if any(t in data for t in PREDICTIVE_TABLES):
        return "predictive"
    if any(t in data for t in CLASSICAL_TABLES):
        return "classical"
    raise CueingError(
        f"{str(origin)[:200]}: neither a classical ([translation], [tilt]) nor a predictive "
        "([horizon], [target]) cueing file"
    )
