"""Mutation testing of the engine's numba kernels (issue 17), which mutmut cannot do: its trampolines
replace functions by Python wrappers that numba cannot compile, and with the compiler off the tests run
too slowly.  Here each mutant is one small change to the source of an ``@njit`` function (an arithmetic
operator swapped, a comparison loosened or tightened, a number changed by one, a minus sign dropped),
written into a copy of the repository, and the kernel's tests run against it with a fresh numba cache (a
cache shared between mutants could serve a caller compiled against the original callee: numba does not
invalidate across files).  A mutant is killed when a test fails, survives when they all pass, and is
"invalid" when numba refuses to compile it (a typing error: not a program, left out of the score).

    .venv/bin/python benchmarks/mutation/kernels.py [bonds ...] [--sample N] [--seed S] [--timeout S]
                                                    [--only I ...] [--jobs J] [--more] [--list] [--keep DIR]

Each mutant recompiles what its change can reach, so ``--sample N`` tests N mutants drawn at random
(seeded) and reports the score with its 95 % (Wilson) interval.  Only what can reach it: each mutant's
cache starts as a copy of the unmutated baseline's, less the kernels of the mutated file and of every
module that imports it, directly or through others (an inlined callee is compiled into its caller's cache
entry, so those must go; a module that cannot import the mutated one cannot contain its code).
``--jobs J`` tests J mutants at a time, each in its own copy of the repository.  ``--more`` draws the sample
from the mutants the module's results file has not tested yet and adds them to it (the two draws together
are one simple random sample), so a score can be tightened run by run.  Writes
benchmarks/mutation/results/kernels_<module>.json with every mutant tested and its outcome.
"""
from __future__ import annotations

import argparse
import ast
import hashlib
import json
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from run import RESULTS, ROOT, copy_tree, wilson  # noqa: E402

# module -> (the kernel file mutated, the tests meant for it)
KERNELS = {
    "bonds": ("src/dem/bonds.py", ["tests/dem/test_bonds.py", "tests/dem/test_bond_block.py",
                                   "tests/dem/test_chunks.py"]),
    "contact_laws": ("src/dem/contact_laws.py", ["tests/dem/test_mindlin_stiffness.py",
                                                 "tests/dem/test_contact_laws_tangential_limit.py",
                                                 "tests/dem/test_rolling_friction.py",
                                                 "tests/dem/test_plastic_viscous.py", "tests/dem/test_chung_ooi.py"]),
    "integrator": ("src/dem/integrator.py", ["tests/dem/test_integrator.py", "tests/dem/test_dynamics.py"]),
    # the step kernel and its grouped state (issue 37): the chunked sums, the Verlet check, the wall peak, a drop
    "engine": ("src/dem/engine.py", ["tests/dem/test_chunks.py", "tests/dem/test_neighbour_shift.py",
                                     "tests/dem/test_dynamics.py", "tests/dem/test_run_loop.py",
                                     "tests/dem/test_save_grid.py"]),
    # the plane walls' contacts and motion: an oblique impact's rotation and Galilean invariance (a tilted,
    # sliding plane), drops and rebounds on a plate, Thornton's limit and Kuwabara-Kono damping at the wall
    "walls": ("src/dem/walls.py", ["tests/dem/test_wall_invariance.py", "tests/dem/test_dynamics.py",
                                   "tests/dem/test_plastic_viscous.py", "tests/dem/test_run_loop.py"]),
    # the neighbour search: Verlet lists against brute force, the shift check, the cell grid
    "neighbours": ("src/dem/neighbours.py", ["tests/dem/test_carry_history.py", "tests/dem/test_dynamics.py",
                                             "tests/dem/test_neighbour_shift.py", "tests/dem/test_chunks.py"]),
    # the pair contact's dispatch over the laws (Hertz-Mindlin, Thornton, Kuwabara-Kono, rolling friction)
    "contact_model": ("src/dem/contact_model.py", ["tests/dem/test_contact_laws_tangential_limit.py",
                                                   "tests/dem/test_rolling_friction.py",
                                                   "tests/dem/test_plastic_viscous.py", "tests/dem/test_chung_ooi.py",
                                                   "tests/dem/test_dynamics.py"]),
    # the pair forces and their scatter / gather into particle sums: a skew, spinning collision's rotation,
    # Galilean and label invariance and its momenta, chunked against unchunked sums, head-on and oblique
    # sphere-sphere impacts (Chung-Ooi), rolling friction, momentum in collisions
    "contacts": ("src/dem/contacts.py", ["tests/dem/test_pair_invariance.py", "tests/dem/test_chunks.py",
                                         "tests/dem/test_chung_ooi.py",
                                         "tests/dem/test_chung_ooi_oblique.py", "tests/dem/test_rolling_friction.py",
                                         "tests/dem/test_dynamics.py"]),
}

SWAP_BINOP = {ast.Add: ("+", "-"), ast.Sub: ("-", "+"), ast.Mult: ("*", "/"), ast.Div: ("/", "*")}
SWAP_COMPARE = {ast.Lt: ("<", "<="), ast.LtE: ("<=", "<"), ast.Gt: (">", ">="), ast.GtE: (">=", ">"),
                ast.Eq: ("==", "!="), ast.NotEq: ("!=", "==")}


def _is_njit(dec) -> bool:
    f = dec.func if isinstance(dec, ast.Call) else dec
    return (isinstance(f, ast.Name) and f.id == "njit") or (isinstance(f, ast.Attribute) and f.attr == "njit")


def _offsets(source: str):
    """Absolute offset of each line's start (ast positions are (line, column); the kernels are ASCII)."""
    starts, pos = [0], 0
    for line in source.splitlines(keepends=True):
        pos += len(line)
        starts.append(pos)
    return starts


def mutation_points(source: str) -> list[dict]:
    """Every mutant of the ``@njit`` functions in ``source``: {function, line, start, end, original,
    replacement}, where [start, end) is the span of the source replaced."""
    if not source.isascii():
        raise ValueError("kernel source must be ASCII (ast columns are bytes)")
    tree = ast.parse(source)
    starts = _offsets(source)

    def at(line, col):
        return starts[line - 1] + col

    lines = source.splitlines()
    out = []
    for fn in ast.walk(tree):
        if not (isinstance(fn, ast.FunctionDef) and any(_is_njit(d) for d in fn.decorator_list)):
            continue
        for node in ast.walk(fn):
            spans = []
            if isinstance(node, ast.BinOp) and type(node.op) in SWAP_BINOP:
                old, new = SWAP_BINOP[type(node.op)]
                gap_lo, gap_hi = at(node.left.end_lineno, node.left.end_col_offset), at(node.right.lineno,
                                                                                         node.right.col_offset)
                gap = source[gap_lo:gap_hi]
                i = gap.find(old)
                if i >= 0 and gap.count(old) == 1:
                    spans.append((gap_lo + i, gap_lo + i + len(old), new))
            elif isinstance(node, ast.Compare) and len(node.ops) == 1 and type(node.ops[0]) in SWAP_COMPARE:
                old, new = SWAP_COMPARE[type(node.ops[0])]
                gap_lo, gap_hi = at(node.left.end_lineno, node.left.end_col_offset), at(
                    node.comparators[0].lineno, node.comparators[0].col_offset)
                gap = source[gap_lo:gap_hi]
                i = gap.find(old)
                if i >= 0 and gap.strip("() \n\\") == old:
                    spans.append((gap_lo + i, gap_lo + i + len(old), new))
            elif (isinstance(node, ast.Constant) and type(node.value) in (int, float)
                  and not isinstance(node.value, bool)):
                lo, hi = at(node.lineno, node.col_offset), at(node.end_lineno, node.end_col_offset)
                spans.append((lo, hi, repr(node.value + 1)))
            elif isinstance(node, ast.UnaryOp) and isinstance(node.op, ast.USub):
                lo = at(node.lineno, node.col_offset)
                op_lo = at(node.operand.lineno, node.operand.col_offset)
                if source[lo] == "-":
                    spans.append((lo, op_lo, ""))
            for lo, hi, new in spans:
                line = source.count("\n", 0, lo) + 1
                out.append({"function": fn.name, "line": line, "start": lo, "end": hi,
                            "original": source[lo:hi], "replacement": new, "source": lines[line - 1].strip()})
    out.sort(key=lambda m: (m["start"], m["replacement"]))
    return out


def apply(source: str, mutant: dict) -> str:
    return source[:mutant["start"]] + mutant["replacement"] + source[mutant["end"]:]


def module_name(path: Path, src: Path) -> str:
    """The dotted module name of a file below ``src`` (src/dem/bonds.py -> dem.bonds)."""
    parts = list(path.relative_to(src).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imported_modules(path: Path, src: Path) -> set[str]:
    """The modules below ``src`` that the file imports (absolute or relative; ``from . import x`` counts
    as importing the submodule x where one exists)."""
    here = module_name(path, src)
    package = here if path.name == "__init__.py" else here.rpartition(".")[0]
    known = {module_name(f, src) for f in src.rglob("*.py")}
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")
                anchor = anchor[:len(anchor) - (node.level - 1)]
                base = ".".join(anchor + ([base] if base else []))
            names = [base] + [f"{base}.{a.name}" for a in node.names]
        else:
            continue
        out.update(n for n in names if n in known)
    return out


def dependents(mutated: Path, src: Path) -> set[Path]:
    """The mutated file and every file below ``src`` that imports it, directly or through other modules:
    the files whose compiled kernels may contain the mutated code."""
    files = {module_name(f, src): f for f in src.rglob("*.py")}
    imports = {name: imported_modules(f, src) for name, f in files.items()}
    reach = {module_name(mutated, src)}
    grew = True
    while grew:
        grew = False
        for name, deps in imports.items():
            if name not in reach and deps & reach:
                reach.add(name)
                grew = True
    return {files[n] for n in reach}


def cache_entries(cache: Path, source: Path) -> list[Path]:
    """numba's cache files for the kernels of one source file under ``NUMBA_CACHE_DIR=cache``: they lie in
    ``<parent dir>_<sha1 of the dir>/`` and are named ``<file stem>.<function>-<line>.py<ver>...``."""
    folder = source.resolve().parent
    sub = cache / f"{folder.name}_{hashlib.sha1(str(folder).encode()).hexdigest()}"
    return sorted(sub.glob(f"{source.stem}.*")) if sub.is_dir() else []


def seed_cache(baseline: Path, cache: Path, stale: set[Path]):
    """``cache`` as a copy of the baseline's, less the entries of the ``stale`` source files."""
    shutil.rmtree(cache, ignore_errors=True)
    shutil.copytree(baseline, cache)
    for f in stale:
        for entry in cache_entries(cache, f):
            entry.unlink()


def run_tests(work: Path, tests, timeout, cache: Path, keep_cache: bool = False):
    """(outcome, seconds): 'passed', 'failed', 'invalid' (numba could not compile it) or 'timeout'."""
    env = dict(os.environ, PYTHONPATH=str(work / "src"), NUMBA_CACHE_DIR=str(cache))
    cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-n", "0", "-p", "no:cacheprovider", *tests]
    t0 = time.perf_counter()
    try:
        res = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return "timeout", time.perf_counter() - t0
    finally:
        if not keep_cache:
            shutil.rmtree(cache, ignore_errors=True)
    seconds = time.perf_counter() - t0
    if res.returncode == 0:
        return "passed", seconds
    text = res.stdout + res.stderr
    if "TypingError" in text or "numba.core.errors" in text or "UnsupportedError" in text:
        return "invalid", seconds
    return "failed", seconds


def earlier_run(name, points) -> dict | None:
    """The record of an earlier run (results/kernels_<name>.json), its mutants checked against today's
    mutation points (a kernel edited since would make its indices name other mutants)."""
    f = RESULTS / f"kernels_{name}.json"
    if not f.exists():
        return None
    old = json.loads(f.read_text())
    for r in old["mutants"]:
        i = r["index"]
        if not (0 <= i < len(points) and all(points[i][k] == r[k] for k in ("function", "line", "original",
                                                                             "replacement"))):
            raise SystemExit(f"{f}: mutant {i} ({r['function']}:{r['line']}) is not today's mutant {i}; "
                             f"the kernel changed since that run: run without --more")
        r.setdefault("source", points[i]["source"])   # rows of a run before the line was recorded
    return old


def equivalents(name) -> list[dict]:
    """Survivors judged equivalent, from benchmarks/mutation/equivalent.json under ``kernels_<name>``: each
    {function, source (the mutated line, stripped), original, replacement, reason}."""
    path = Path(__file__).resolve().parent / "equivalent.json"
    return json.loads(path.read_text()).get(f"kernels_{name}", []) if path.exists() else []


def triage(rows, known):
    """Mark each survivor with the reason of the equivalent.json entry it matches (or None)."""
    for r in rows:
        if r["status"] == "survived":
            r["equivalent"] = next((e["reason"] for e in known if all(
                e[k] == r.get(k) for k in ("function", "source", "original", "replacement"))), None)
    return rows


def score(rows):
    killed = sum(r["status"] == "killed" for r in rows)
    timeouts = sum(r["status"] == "timeout" for r in rows)
    valid = sum(r["status"] in ("killed", "survived", "timeout") for r in rows)
    caught = killed + timeouts   # a mutant that hangs the tests is caught (their timeout), as mutmut counts it
    lo, hi = wilson(caught, valid)
    equivalent = sum(bool(r.get("equivalent")) for r in rows if r["status"] == "survived")
    lo2, hi2 = wilson(caught, valid - equivalent)
    return {"killed": killed, "timeout": timeouts, "survived": sum(r["status"] == "survived" for r in rows),
            "invalid": sum(r["status"] == "invalid" for r in rows), "equivalent": equivalent,
            "score": caught / valid if valid else None, "score_ci95": [lo, hi],
            # caught / (valid - survivors triaged as equivalent): the usual mutation score
            "score_without_equivalent": caught / (valid - equivalent) if valid > equivalent else None,
            "score_without_equivalent_ci95": [lo2, hi2]}


def run_module(name, work: Path, sample, seed, timeout, only=None, jobs=1, more=False, survivors=False):
    """Test the picked mutants of one kernel file.  With ``more``, the ``sample`` is drawn from the mutants an
    earlier run (its results file) did not test, and the result holds both runs' mutants: together a simple
    random sample of the mutation points, drawn in two steps without replacement.  With ``survivors``, the
    earlier run's survivors are tested again (after tests were added) and their rows replaced."""
    path, tests = KERNELS[name]
    original = (ROOT / path).read_text()
    points = mutation_points(original)
    earlier = earlier_run(name, points) if (more or survivors) else None
    before = earlier["mutants"] if earlier else []
    if survivors:
        only = [r["index"] for r in before if r["status"] == "survived"]
        before = [r for r in before if r["status"] != "survived"]
        if not only:
            raise SystemExit(f"{name}: the results file has no survivors to test again")
    untested = sorted(set(range(len(points))) - {r["index"] for r in before})
    if only:
        picked = sorted(only)
    elif sample and sample < len(untested):
        picked = sorted(random.Random(seed).sample(untested, sample))
    else:
        picked = untested
    slots = [work / f"slot{j}" for j in range(max(1, min(jobs, len(picked))))]

    def baseline(slot):
        copy_tree(slot)
        return run_tests(slot, tests, timeout, slot / ".nc-baseline", keep_cache=True)

    with ThreadPoolExecutor(len(slots)) as pool:
        bases = list(pool.map(baseline, slots))
    if any(b != "passed" for b, _ in bases):
        raise RuntimeError(f"{name}: the tests fail on the unmutated copy ({[b for b, _ in bases]})")
    base_s = max(s for _, s in bases)
    stale_rel = sorted(str(f.relative_to(ROOT)) for f in dependents(ROOT / path, ROOT / "src"))
    free = list(slots)
    rows = [None] * len(picked)
    done = [0]

    def one(k):
        slot = free.pop()
        i = picked[k]
        m = points[i]
        target = slot / path
        try:
            target.write_text(apply(original, m))
            cache = slot / f".nc-{i}"
            seed_cache(slot / ".nc-baseline", cache, {slot / f for f in stale_rel})
            outcome, s = run_tests(slot, tests, timeout, cache)
        finally:
            target.write_text(original)
            free.append(slot)
        status = {"passed": "survived", "failed": "killed"}.get(outcome, outcome)
        rows[k] = {**{k2: m[k2] for k2 in ("function", "line", "original", "replacement", "source")},
                   "index": i, "status": status, "seconds": round(s, 1)}
        done[0] += 1
        print(f"[{done[0]}/{len(picked)}] {name}:{m['line']} {m['function']}: {m['original']!r} -> "
              f"{m['replacement']!r}: {status} ({s:.0f} s)", flush=True)

    with ThreadPoolExecutor(len(slots)) as pool:
        list(pool.map(one, range(len(picked))))
    seeds = (earlier.get("sample_seeds", [earlier.get("sample_seed")]) if earlier else []) + [
        seed if (len(picked) < len(untested) and not only) else None]
    for r in rows:
        r["run"] = len(seeds) - 1          # which of the runs (0, 1, ...) tested it last
    rows = triage(sorted(before + rows, key=lambda r: r["index"]), equivalents(name))
    return {"module": name, "mutated": path, "tests": tests, "mutation_points": len(points),
            "tested": len(rows), "sample_seeds": seeds, **score(rows),
            "baseline_seconds": round(base_s, 1), "recompiled": stale_rel, "jobs": len(slots),
            "mutants": rows}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("modules", nargs="*", default=["bonds"], help=f"of {', '.join(KERNELS)}")
    ap.add_argument("--sample", type=int, default=None, help="test this many mutants, drawn at random")
    ap.add_argument("--seed", type=int, default=0, help="the sample's seed")
    ap.add_argument("--timeout", type=float, default=600.0, help="seconds per mutant's test run")
    ap.add_argument("--list", action="store_true", help="print the mutation points and stop")
    ap.add_argument("--only", type=int, nargs="+", default=None, help="test these mutants (--list's numbers)")
    ap.add_argument("--jobs", type=int, default=1, help="mutants tested at a time, each in its own copy")
    ap.add_argument("--more", action="store_true",
                    help="draw the sample from the mutants the results file has not tested, and add them to it")
    ap.add_argument("--survivors", action="store_true",
                    help="test the results file's survivors again (after adding tests) and replace their rows")
    ap.add_argument("--rescore", action="store_true",
                    help="only score the results file again (after editing equivalent.json)")
    ap.add_argument("--keep", default=None, help="work in DIR/<module> and keep it")
    args = ap.parse_args(argv)
    for name in args.modules:
        if name not in KERNELS:
            ap.error(f"unknown module {name!r}; expected one of {', '.join(KERNELS)}")
        if args.list:
            for i, m in enumerate(mutation_points((ROOT / KERNELS[name][0]).read_text())):
                print(f"{i:4d} {name}:{m['line']} {m['function']}: {m['original']!r} -> {m['replacement']!r}")
            continue
        if args.rescore:
            row = earlier_run(name, mutation_points((ROOT / KERNELS[name][0]).read_text()))
            if row is None:
                raise SystemExit(f"{name}: no results file to score again")
            row.update(score(triage(row["mutants"], equivalents(name))))
        else:
            work = Path(args.keep) / name if args.keep else Path(tempfile.mkdtemp(prefix=f"kernels-{name}-"))
            work.mkdir(parents=True, exist_ok=True)
            try:
                row = run_module(name, work, args.sample, args.seed, args.timeout, args.only, args.jobs,
                                 args.more, args.survivors)
            finally:
                if not args.keep:
                    shutil.rmtree(work, ignore_errors=True)
        RESULTS.mkdir(parents=True, exist_ok=True)
        (RESULTS / f"kernels_{name}.json").write_text(json.dumps(row, indent=1) + "\n")
        print(json.dumps({k: row[k] for k in ("module", "mutation_points", "tested", "killed", "timeout",
                                              "survived", "invalid", "equivalent", "score",
                                              "score_without_equivalent")}), flush=True)
        if row["score"] is not None:
            valid = row["tested"] - row["invalid"]
            lo, hi = row["score_ci95"]
            print(f"{name}: score {100 * row['score']:.1f} % of {valid} valid mutants "
                  f"(95 % interval {100 * lo:.0f}-{100 * hi:.0f} %)")
            if row["equivalent"] and row["score_without_equivalent"] is not None:
                lo, hi = row["score_without_equivalent_ci95"]
                print(f"{name}: without the {row['equivalent']} equivalent, "
                      f"{100 * row['score_without_equivalent']:.1f} % (95 % interval {100 * lo:.0f}-{100 * hi:.0f} %)")


if __name__ == "__main__":
    main()
