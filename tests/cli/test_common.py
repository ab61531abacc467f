"""The CLI's shared argument helpers (stewart_l1.cli._common)."""

from __future__ import annotations

import argparse

import pytest

from stewart_l1.cli import main
from stewart_l1.cli._common import comma_list


def test_comma_list_drops_blanks_and_refuses_an_empty_list():
    assert comma_list("l1,mrac") == ("l1", "mrac")
    assert comma_list(" l1 , ,mrac, ") == ("l1", "mrac")
    assert comma_list("q-q") == ("q-q",)
    for text in ("", ",", " , ,"):
        with pytest.raises(argparse.ArgumentTypeError, match="comma-separated list"):
            comma_list(text)


@pytest.mark.parametrize("argv", [["omct", "--tests", ","], ["robustness", "--controllers", " , "]])
def test_both_commands_refuse_an_empty_list_in_one_line(tmp_path, capsys, argv):
    """`omct --tests` and `robustness --controllers` parse their lists alike (argparse's exit 2)."""
    with pytest.raises(SystemExit) as exc:
        main([*argv, "--out", str(tmp_path / "o")])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert "comma-separated list" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()
