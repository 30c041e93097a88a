"""potcal.compare: the paper's printed cells against ours at printed precision (issue 38: its mutation run)."""
import math

import numpy as np
import pandas as pd
import pytest

from potcal.compare import compare_cell, compare_frame, parse_printed, printed_decimals, read_paper_text


@pytest.mark.parametrize("text, decimals", [("12", 0), ("12.0", 1), ("0.0002", 4), ("<0.0001", 4), (">5.25", 2),
                                            (" 3.140 ", 3), ("1.5e-3", 6), ("2E4", 6), ("-0.75", 2), ("1E+2", 6),
                                            ("120", 0)])
def test_printed_decimals(text, decimals):
    assert printed_decimals(text) == decimals


def test_parse_printed():
    assert parse_printed("0.0002") == (0.0002, 4, "=")
    assert parse_printed("<0.0001") == (0.0001, 4, "<")
    assert parse_printed(" >12.5 ") == (12.5, 1, ">")
    assert parse_printed("-3.18") == (-3.18, 2, "=")
    for empty in (None, float("nan"), "", "   "):
        assert parse_printed(empty) is None
    assert parse_printed(7) == (7.0, 0, "=")


def test_compare_cell_at_printed_precision():
    r = compare_cell("Table 5", "X5", "effect", " -3.18 ", -3.1849)
    assert r == {"table": "Table 5", "row": "X5", "column": "effect", "paper": "-3.18", "ours": -3.1849,
                 "ours_rounded": -3.18, "difference": pytest.approx(-0.0049), "printed_decimals": 2,
                 "agrees_at_printed_precision": True}
    assert compare_cell("T", 1, "c", "-3.18", -3.1951)["agrees_at_printed_precision"] is False   # rounds to -3.20
    # rounded to the printed decimals: half a last digit either way agrees, a whole one does not
    assert compare_cell("T", 1, "c", "2.5", 2.54)["agrees_at_printed_precision"] is True
    assert compare_cell("T", 1, "c", "2.5", 2.46)["agrees_at_printed_precision"] is True
    assert compare_cell("T", 1, "c", "2.5", 2.56)["agrees_at_printed_precision"] is False
    assert compare_cell("T", 1, "c", "2.5", 2.44)["agrees_at_printed_precision"] is False
    assert compare_cell("T", 1, "c", "10", 10.4)["agrees_at_printed_precision"] is True
    assert compare_cell("T", 1, "c", "10", 11.2)["agrees_at_printed_precision"] is False
    assert compare_cell("T", 1, "c", "10", 10.6)["ours_rounded"] == 11.0
    # a bound: strictly below or above
    assert compare_cell("T", 1, "p", "<0.0001", 0.00005)["agrees_at_printed_precision"] is True
    assert compare_cell("T", 1, "p", "<0.0001", 0.0001)["agrees_at_printed_precision"] is False
    assert compare_cell("T", 1, "p", "<0.0001", 0.0002)["agrees_at_printed_precision"] is False
    assert compare_cell("T", 1, "p", ">0.5", 0.6)["agrees_at_printed_precision"] is True
    assert compare_cell("T", 1, "p", ">0.5", 0.5)["agrees_at_printed_precision"] is False
    assert compare_cell("T", 1, "p", ">0.5", 0.4)["agrees_at_printed_precision"] is False
    r = compare_cell("T", 1, "p", "<0.0001", "0.00005")       # ours as text: a float
    assert r["ours"] == 0.00005 and r["difference"] == pytest.approx(-0.00005) and r["printed_decimals"] == 4
    assert compare_cell("T", 1, "c", "", 1.0) is None


def test_compare_frame_joins_on_the_key(tmp_path):
    (tmp_path / "paper.csv").write_text("factor,effect,p\nX1,1.50,<0.001\nX5,-3.18,0.020\nX9,,0.5\nX12,2.0,0.1\n")
    paper = read_paper_text(tmp_path / "paper.csv")
    assert paper.effect.tolist() == ["1.50", "-3.18", "", "2.0"]              # text as printed, no NaN
    ours = pd.DataFrame({"factor": ["X9", "X5", "X1"], "effect": [0.2, -3.2, 1.504], "p": [0.5, 0.0201, 0.0004],
                         "other": [1, 2, 3]})
    out = compare_frame("Table 5", paper, ours, "factor", ["effect", "p", "missing"])
    # X12 is not ours, 'missing' not a column of ours, X9's empty effect not printed: left out
    assert list(zip(out.row, out.column)) == [("X1", "effect"), ("X1", "p"), ("X5", "effect"), ("X5", "p"),
                                              ("X9", "p")]
    assert out.agrees_at_printed_precision.tolist() == [True, True, False, True, True]
    assert (out.table == "Table 5").all()
    assert out.ours.tolist() == [1.504, 0.0004, -3.2, 0.0201, 0.5]
    assert compare_frame("T", paper, ours, "factor", ["missing"]).empty


def test_a_column_of_numbers_is_read_as_printed(tmp_path):
    """The printed zeros are the precision: a column that pandas would read as floats stays text."""
    (tmp_path / "t.csv").write_text("step,value\n1,1.50\n2,0.020\n")
    t = read_paper_text(tmp_path / "t.csv")
    assert t.value.tolist() == ["1.50", "0.020"] and t.step.tolist() == ["1", "2"]
    out = compare_frame("T", t, pd.DataFrame({"step": ["1", "2"], "value": [1.504, 0.0204]}), "step", ["value"])
    assert out.printed_decimals.tolist() == [2, 3] and out.agrees_at_printed_precision.tolist() == [True, True]
