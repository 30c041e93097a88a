"""benchmarks/mutation/table.py: the per-module table's arithmetic, on a hand-made tree and results folder."""
import importlib.util
import json
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def table():
    spec = importlib.util.spec_from_file_location("mutation_table", ROOT / "benchmarks/mutation/table.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _tree(tmp_path):
    src = tmp_path / "src"
    (src / "potcal/sub").mkdir(parents=True)
    (src / "dem").mkdir(parents=True)
    (src / "potcal/__init__.py").write_text('"""doc"""\n__version__ = "0.1"\nfrom .a import f\n__all__ = ["f"]\n')
    (src / "potcal/sub/__init__.py").write_text("")
    (src / "dem/__init__.py").write_text("def g():\n    return 1\n")   # logic: listed
    for f in ("potcal/a.py", "potcal/sub/b.py", "potcal/sub/c.py", "potcal/unscored.py", "dem/k.py"):
        (src / f).write_text("x = 1\n")
    (src / "potcal/unscored.py").write_text("def h():\n    return 2\n")   # a function no results file scores
    (src / "potcal/a.py").write_text("def f():\n    return a\n")   # the survivors' line "a"
    res = tmp_path / "results"
    res.mkdir()
    # run.py, every mutant: 20, 15 killed, 4 survived (2 of them equivalent now, one judged at run time only),
    # 1 no tests
    # 1 no tests; then 1 more survivor whose line a.py no longer has (21 mutants)
    survivors = [{"name": f"potcal.a.x_f__mutmut_{i}", "function": "f", "removed": "a", "added": f"b{i}"}
                 for i in range(4)] + [{"name": "potcal.a.x_f__mutmut_5", "function": "f",
                                        "removed": "  return gone  ", "added": "return None"}]
    (res / "a.json").write_text(json.dumps({
        "module": "a", "mutated": ["src/potcal/a.py"], "mutants": 21, "killed": 15, "survived": 5, "no tests": 1,
        "timeout": 0, "equivalent": 3, "survivors": survivors, "not_covered": ["potcal.a.x_f__mutmut_9"]}))
    # run.py, a glob over a subpackage, 10 drawn of 200: 9 killed, 1 timeout
    (res / "sub.json").write_text(json.dumps({
        "module": "sub", "mutated": ["src/potcal/sub/*"], "mutants": 10, "killed": 9, "survived": 0, "timeout": 1,
        "equivalent": 0, "survivors": [], "not_covered": [], "population": 200, "sample_seed": 1,
        "functions": None}))
    # run.py on c.py with 5 "no tests" mutants of h(), which h.json scores by name (all 4 of its mutants)
    (res / "c_rest.json").write_text(json.dumps({
        "module": "c_rest", "mutated": ["src/potcal/sub/c.py"], "mutants": 12, "killed": 6, "survived": 0,
        "no tests": 6, "equivalent": 0, "survivors": [],
        "not_covered": [f"potcal.sub.c.x_h__mutmut_{i}" for i in range(5)] + ["potcal.sub.c.x_other__mutmut_1"]}))
    (res / "h.json").write_text(json.dumps({
        "module": "h", "mutated": ["src/potcal/sub/c.py"], "mutants": 4, "killed": 4, "survived": 0,
        "equivalent": 0, "survivors": [], "not_covered": [], "functions": ["h"], "population": 4}))
    # kernels.py: 6 drawn of 50: 3 killed, 1 invalid, 2 survived (1 equivalent)
    ks = [{"function": "k", "source": f"s{i}", "original": "+", "replacement": "-", "status": st}
          for i, st in enumerate(["killed", "killed", "killed", "invalid", "survived", "survived"])]
    (res / "kernels_k.json").write_text(json.dumps({
        "module": "k", "mutated": "src/dem/k.py", "mutants": ks, "tested": 6, "mutation_points": 50}))
    eq = tmp_path / "equivalent.json"
    eq.write_text(json.dumps({
        "a": [dict(function="f", removed="a", added="b0", reason="r"), dict(function="f", removed="a", added="b2",
                                                                             reason="r"),
              dict(function="f", removed="a", added="b3", killed_by="tests/test_a.py::test_b3")],
        "kernels_k": [dict(function="k", source="s5", original="+", replacement="-", reason="r")],
        "sub": [dict(function="f", removed="a", added="b1", reason="another module's entry: no match")]}))
    return res, eq


def test_table_arithmetic(table, tmp_path):
    res, eq = _tree(tmp_path)
    built = table.build(tmp_path, res, eq, packages=("src/potcal", "src/dem"))
    by = {t["module"]: {r["result"]: r for r in t["rows"]} for t in built}
    # in order, the __init__ files without logic left out
    assert list(by) == ["src/potcal/a.py", "src/potcal/sub/b.py", "src/potcal/sub/c.py", "src/potcal/unscored.py",
                        "src/dem/__init__.py", "src/dem/k.py"]
    a = by["src/potcal/a.py"]["a"]
    assert (a["tested"], a["killed"], a["equivalent"]) == (21, 15, 2)   # equivalent.json now, not the file's 3
    assert a["score"] == pytest.approx(15 / 19) and a["ci95"] is None
    # b3, killed by a test added after the run: classified, not equivalent, still against the score as run;
    # so is the survivor whose line is gone; b1 (no entry for a, its line still there) is unclassified
    assert a["other"] == {"survived, not equivalent": 1, "killed by a test added after": 1,
                          "its line since removed": 1, "no tests": 1}
    b = by["src/potcal/sub/b.py"]["sub"]
    assert by["src/potcal/sub/c.py"]["sub"] == b     # a glob scores every file it matches
    assert (b["tested"], b["killed"], b["equivalent"]) == (10, 9, 0)   # the timeout not killed
    assert b["score"] == pytest.approx(0.9)
    assert b["ci95"] == pytest.approx(table.wilson(9, 10)) and b["population"] == 200
    c = by["src/potcal/sub/c.py"]["c_rest"]
    assert (c["tested"], c["killed"], c["excluded"]) == (7, 6, 5)   # h's 5 judged by h.json, other's 1 counts
    assert c["score"] == pytest.approx(6 / 7)
    h = by["src/potcal/sub/c.py"]["h"]
    assert h["score"] == 1 and h["ci95"] is None and h["excluded"] == 0   # all 4 of 4: not a sample
    k = by["src/dem/k.py"]["kernels_k"]
    assert (k["tested"], k["killed"], k["equivalent"], k["excluded"]) == (5, 3, 1, 1)
    assert k["score"] == pytest.approx(3 / 4) and k["ci95"] == pytest.approx(table.wilson(3, 4))
    assert by["src/potcal/unscored.py"] == {} and by["src/dem/__init__.py"] == {}

    text = table.render(built)
    assert text.startswith("<!-- Generated by")
    assert "| `src/potcal/unscored.py` | — | | | | not scored | |  |" in text
    # a module with no function: not scored, and why (mutmut mutates only functions)
    assert "| `src/dem/__init__.py` | — | | | | not scored | | no function: mutmut mutates only functions' bodies |" \
        not in text    # dem/__init__.py has one
    flags = {t["module"]: t["has_function"] for t in built}
    assert flags["src/potcal/unscored.py"] and flags["src/dem/__init__.py"] and not flags["src/potcal/sub/b.py"]
    bare = [dict(t, has_function=False) if t["module"] == "src/potcal/unscored.py" else t for t in built]
    assert ("| `src/potcal/unscored.py` | — | | | | not scored | | no function: mutmut mutates only functions' bodies |"
            in table.render(bare))
    assert "| `src/potcal/a.py` | a.json | 21 | 15 | 2 | 78.9 % |  |" in text
    assert "1 survived, not equivalent, 1 no tests, 1 killed by a test added after, 1 its line since removed" in text
    assert "| `src/dem/k.py` | kernels_k.json | 5 | 3 | 1 | 75.0 % |" in text
    assert "6 modules; 4 scored, 1 of them at or above 90 % in every results file; 2 not scored." in text


def test_wilson_interval(table):
    lo, hi = table.wilson(9, 10)
    assert lo == pytest.approx(0.5958, abs=1e-4) and hi == pytest.approx(0.9821, abs=1e-4)
    assert table.wilson(0, 0) == (None, None)
