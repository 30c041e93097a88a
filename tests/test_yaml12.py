"""dem.yaml12: YAML 1.2 numbers and booleans, source lines, its errors (issue 38: its mutation run)."""
import math

import pytest

from dem.errors import ScenarioError
from dem.yaml12 import LineDict, LineList, load_yaml


def test_yaml_12_scalars():
    d = load_yaml("a: 0o17\nb: 0x1F\nc: -12\nd: +7\ne: 010\nf: .nan\ng: -.inf\nh: .Inf\ni: 1.5E3\n"
                  "j: true\nk: False\nl: TRUE\nm: yes\nn: 0x1f\n")
    assert d == {"a": 15, "b": 31, "c": -12, "d": 7, "e": 10, "f": d["f"], "g": -math.inf, "h": math.inf,
                 "i": 1500.0, "j": True, "k": False, "l": True, "m": "yes", "n": 31}
    assert math.isnan(d["f"]) and type(d["e"]) is int and type(d["i"]) is float
    assert load_yaml("x: +.inf")["x"] == math.inf and load_yaml("x: -.NaN") != {"x": 0}


def test_lines_of_keys_and_items():
    d = load_yaml("# a comment\na: 1\nb:\n  - 1\n  - x: 2\n    y: 3\nc: {p: 1}\n")
    assert isinstance(d, LineDict) and d.line == 2 and d.lines == {"a": 2, "b": 3, "c": 7}
    assert isinstance(d["b"], LineList) and d["b"].lines == [4, 5] and d["b"].line == 4
    assert d["b"][1].line == 5 and d["b"][1].lines == {"x": 5, "y": 6}
    assert d["c"].line == 7 and d["c"].lines == {"p": 7}
    assert LineDict(a=1) == {"a": 1} and LineDict({"b": 2}, c=3) == {"b": 2, "c": 3} and LineDict(a=1).lines == {} and LineDict().line is None and LineList([1]).lines == [] and \
        LineList().line is None


def test_errors_name_the_source_and_line():
    with pytest.raises(ScenarioError) as err:
        load_yaml("a: 1\nb: 2\na: 3\n", "s.yaml")
    assert str(err.value) == "s.yaml: line 3: duplicate key 'a'"
    with pytest.raises(ScenarioError) as err:
        load_yaml("a: [1, 2\nb: 3\n", "t.yaml")
    assert str(err.value).startswith("t.yaml line 2: YAML syntax error: ") and "expected ',' or ']'" in str(err.value)
    with pytest.raises(ScenarioError, match=r"^<string> line 1: YAML syntax error"):
        load_yaml("a: b: c\n")
    with pytest.raises(ScenarioError, match=r"^u.yaml line 1: YAML syntax error: could not determine a constructor"):
        load_yaml("!!python/object:os.system x\n", "u.yaml")
    # an error without a mark or a problem (the reader's, on a control character): its own text
    with pytest.raises(ScenarioError, match=r"^r.yaml: YAML syntax error: unacceptable character #x0007"):
        load_yaml("a: \x07\n", "r.yaml")
