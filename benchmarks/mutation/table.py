"""The per-module table of mutation scores (issue 38): every module of src/potcal and src/dem (an
``__init__.py`` only where it holds logic), the results files that score it, and "not scored" where none does.

    .venv/bin/python benchmarks/mutation/table.py      # writes benchmarks/mutation/results/TABLE.md

A results file scores the files named by its ``mutated`` field (run.py: a list, globs allowed; kernels.py: one
path).  Per results file: the mutants tested; killed; equivalent (the survivors that match an entry of
equivalent.json *now*, matched as run.py and kernels.py match them, so an entry added after the run counts);
and the score killed / (tested - equivalent).  Not counted as tested: the mutants numba refused to compile
(kernels.py's "invalid": not programs), and the "no tests" mutants of functions that another results file
of the same source file scores by name (its ``functions``, e.g. selection.py's analyse()).  Every other
mutant that is not killed (survived, no tests, timeout, suspicious) counts against the score; a survivor
that an equivalent.json entry with ``killed_by`` (a test's node id) names instead of a ``reason`` is
classified as killed by a test added after the run, and still counts against the score as run; so does a
survivor no entry names whose line the module no longer has ("its line since removed": the mutant is gone).  Where the
mutants were a random draw from a larger population the score comes with its 95 % (Wilson) interval.  A row
is marked where its result may be out of date (git): the results file is not committed, or the module changed
after it (a later commit, or uncommitted changes).
"""
from __future__ import annotations

import argparse
import ast
import fnmatch
import importlib.util
import json
import re
import subprocess
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
PACKAGES = ("src/potcal", "src/dem")
TARGET = 0.90


def _wilson():
    spec = importlib.util.spec_from_file_location("mutation_run", HERE / "run.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod.wilson


wilson = _wilson()


def has_logic(path: Path) -> bool:
    """Whether a module holds more than a docstring, imports and plain assignments (``__all__``, a version)."""
    for node in ast.parse(path.read_text()).body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            continue
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            continue
        if isinstance(node, (ast.Assign, ast.AnnAssign)) and all(
                isinstance(n, (ast.Constant, ast.List, ast.Tuple, ast.Name, ast.Load, ast.Store))
                for n in ast.walk(node.value)):
            continue
        return True
    return False


def modules(root: Path, packages=PACKAGES) -> list[str]:
    """Every .py file under the packages (their subpackages too), as paths relative to ``root``; an
    ``__init__.py`` only where it holds logic."""
    out = []
    for pkg in packages:
        for path in sorted((root / pkg).rglob("*.py")):
            if path.name == "__init__.py" and not has_logic(path):
                continue
            out.append(path.relative_to(root).as_posix())
    return out


def _function(name: str) -> str:
    """run.py's mutant name ``pkg.module.x_<function>__mutmut_<k>`` (or ``xǁClassǁmethod__mutmut_k``)."""
    return re.sub(r"__mutmut_\d+$", "", name.split(".")[-1]).removeprefix("x_")


def _matches_run(entry, survivor):
    return all(entry.get(k) == survivor.get(k) for k in ("function", "removed", "added"))


def _matches_kernel(entry, mutant):
    return all(entry.get(k) == mutant.get(k) for k in ("function", "source", "original", "replacement"))


def score_result(name: str, r: dict, triage: dict, judged_elsewhere=frozenset(), source: str | None = None) -> dict:
    """One results file's row: tested, killed, equivalent, score, its interval where sampled.  ``source``: the
    mutated files' text now; a run.py survivor that no entry classifies and whose line is no longer in it is
    counted as "its line since removed" (the mutant no longer exists; it still counts against the score)."""
    if isinstance(r.get("mutants"), list):   # kernels.py: one row per mutant
        rows = r["mutants"]
        known = triage.get(f"kernels_{r['module']}", [])
        valid = [m for m in rows if m["status"] != "invalid"]
        tested = len(valid)
        killed = sum(m["status"] == "killed" for m in valid)
        equivalent = sum(1 for m in valid if m["status"] == "survived" and any(_matches_kernel(e, m) for e in known))
        population, drawn = r.get("mutation_points"), len(rows)
        other = {s: sum(m["status"] == s for m in valid) for s in ("survived", "timeout")}
        other["survived"] -= equivalent
        excluded = len(rows) - tested
        excluded_why = "numba refused to compile" if excluded else ""
    else:                                    # run.py: counts, and the survivors by name
        known = triage.get(r["module"], [])
        not_covered = r.get("not_covered", [])
        elsewhere = [n for n in not_covered if _function(n) in judged_elsewhere]
        tested = r["mutants"] - len(elsewhere)
        killed = r["killed"]
        # each survivor once: equivalent (an entry with a reason); killed by a test added after the run (an
        # entry with "killed_by": still counted against the score as run); its line gone from the module (no
        # entry, and the mutated files no longer hold its removed line); else unclassified
        equivalent = killed_after = gone = 0
        for sv in r.get("survivors", []):
            entries = [e for e in known if _matches_run(e, sv)]
            if entries:
                if any("killed_by" not in e for e in entries):
                    equivalent += 1
                else:
                    killed_after += 1
            elif source is not None and sv.get("removed", "").strip() and sv["removed"].strip() not in source:
                gone += 1
        population, drawn = r.get("population"), r["mutants"]
        other = {s: r.get(s, 0) or 0 for s in ("survived", "no tests", "timeout", "suspicious")}
        other["no tests"] -= len(elsewhere)
        other["survived"] -= equivalent + killed_after + gone
        other["killed by a test added after"] = killed_after
        other["its line since removed"] = gone
        excluded = len(elsewhere)
        excluded_why = f"no tests here, their functions ({', '.join(sorted(judged_elsewhere))}) scored elsewhere" \
            if elsewhere else ""
    denominator = tested - equivalent
    sampled = population is not None and population > drawn
    other = {("survived, not equivalent" if k == "survived" else k): v for k, v in other.items()}
    return {"result": name, "kernels": isinstance(r.get("mutants"), list), "tested": tested, "killed": killed, "equivalent": equivalent,
            "score": killed / denominator if denominator > 0 else None,
            "ci95": wilson(killed, denominator) if sampled and denominator > 0 else None,
            "population": population if sampled else None, "drawn": drawn, "functions": r.get("functions"),
            "excluded": excluded, "excluded_why": excluded_why,
            "other": {k: v for k, v in other.items() if v}}


def _git(root: Path, *args) -> str | None:
    try:
        res = subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return res.stdout.strip() if res.returncode == 0 else None


def _has_function(path: Path) -> bool:
    """Whether a module defines a function or a method (mutmut has nothing to mutate otherwise)."""
    tree = ast.parse(path.read_text())
    return any(isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)) for n in ast.walk(tree))


def staleness(root: Path, module: str, result: Path) -> str:
    """Whether a results file may be out of date: it is not committed, or the module changed (a commit after
    the result's last one, or uncommitted changes).  Empty where neither (or outside a git checkout)."""
    if _git(root, "rev-parse", "--is-inside-work-tree") != "true":
        return ""
    rel = result.resolve().relative_to(root.resolve()).as_posix() if result.resolve().is_relative_to(
        root.resolve()) else None
    result_time = _git(root, "log", "-1", "--format=%ct", "--", rel) if rel else None
    if not result_time:
        return "result not committed"
    if _git(root, "status", "--porcelain", "--", module):
        return "module has uncommitted changes since"
    module_time = _git(root, "log", "-1", "--format=%ct", "--", module)
    if module_time and int(module_time) > int(result_time):
        return "module changed in a commit after this result"
    return ""


def _covers(mutated, path: str) -> bool:
    return any(fnmatch.fnmatch(path, pattern) for pattern in ([mutated] if isinstance(mutated, str) else mutated))


def build(root: Path = ROOT, results: Path = HERE / "results", equivalent: Path = HERE / "equivalent.json",
          packages=PACKAGES) -> list[dict]:
    """Per module (path), the rows of the results files that score it (empty: not scored)."""
    triage = json.loads(equivalent.read_text()) if equivalent.exists() else {}
    files = {p.stem: json.loads(p.read_text()) for p in sorted(results.glob("*.json"))}
    sources = sorted(root.glob("src/**/*.py"))
    # each results file's mutated files as they are now, read once (a glob scores several modules)
    source_text = {n: "\n".join(q.read_text() for q in sources
                                if _covers(r.get("mutated", []), q.relative_to(root).as_posix()))
                   for n, r in files.items()}
    table = []
    for path in modules(root, packages):
        scoring = {n: r for n, r in files.items() if _covers(r.get("mutated", []), path)}
        rows = []
        for n, r in scoring.items():
            # functions another results file of this path scores by name: their "no tests" mutants are its
            elsewhere = frozenset(f for m, o in scoring.items() if m != n and o.get("functions")
                                  and not r.get("functions") for f in o["functions"])
            row = score_result(n, r, triage, elsewhere, source_text[n])
            row["stale"] = staleness(root, path, results / f"{n}.json")
            rows.append(row)
        table.append({"module": path, "rows": rows, "has_function": _has_function(root / path)})
    return table


def _pct(x):
    return "" if x is None else f"{100 * x:.1f} %"


def render(table, command="benchmarks/mutation/table.py") -> str:
    scored = [t for t in table if t["rows"]]
    meets = [t for t in scored if all(r["score"] is not None and r["score"] >= TARGET for r in t["rows"])]
    out = ["<!-- Generated by `.venv/bin/python " + command + "`; do not edit by hand. -->", "",
           "# Mutation scores per module", "",
           f"Generated by `.venv/bin/python {command}` from `benchmarks/mutation/results/*.json` and "
           "`benchmarks/mutation/equivalent.json` (see that script's docstring for the rules). "
           "Score = killed / (tested − equivalent); survivors, mutants no test ran, timeouts and suspicious "
           "ones count against it. The interval is the 95 % Wilson interval of a sampled score.", "",
           f"{len(table)} modules; {len(scored)} scored, {len(meets)} of them at or above "
           f"{100 * TARGET:.0f} % in every results file; {len(table) - len(scored)} not scored.", "",
           "| module | results file | tested | killed | equivalent | score without equivalent | 95 % interval | notes |",
           "|---|---|---|---|---|---|---|---|"]
    for t in table:
        if not t["rows"]:
            why = "" if t.get("has_function", True) else "no function: mutmut mutates only functions' bodies"
            out.append(f"| `{t['module']}` | — | | | | not scored | | {why} |")
            continue
        for r in t["rows"]:
            notes = ["its @njit kernels (kernels.py)"] if r["kernels"] else []
            if r["population"] is not None:
                notes.append(f"a random {r['drawn']} of {r['population']}")
            if r["functions"]:
                notes.append(f"functions: {', '.join(r['functions'])}" if len(r["functions"]) <= 3
                             else f"{len(r['functions'])} named functions")
            if r["excluded"]:
                notes.append(f"{r['excluded']} not counted ({r['excluded_why']})")
            if r["other"]:
                notes.append(", ".join(f"{v} {k}" for k, v in r["other"].items()))
            if r.get("stale"):
                notes.append(f"**{r['stale']}**")
            ci = "" if r["ci95"] is None else f"{100 * r['ci95'][0]:.0f}–{100 * r['ci95'][1]:.0f} %"
            out.append(f"| `{t['module']}` | {r['result']}.json | {r['tested']} | {r['killed']} | {r['equivalent']} "
                       f"| {_pct(r['score'])} | {ci} | {'; '.join(notes)} |")
    return "\n".join(out) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--results", default=str(HERE / "results"))
    ap.add_argument("--out", default=None, help="default: RESULTS/TABLE.md")
    args = ap.parse_args(argv)
    results = Path(args.results)
    text = render(build(ROOT, results, HERE / "equivalent.json"))
    out = Path(args.out) if args.out else results / "TABLE.md"
    out.write_text(text)
    print(text)


if __name__ == "__main__":
    main()
