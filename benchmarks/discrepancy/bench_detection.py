"""Detection rate per planted effect and magnitude, and the false-positive rate on nulls.

    python benchmarks/discrepancy/bench_detection.py [--datasets 20] [--cases effect:M ...] [--out FILE]

Each data set is written by the synthesizer (``potcal synthesize``'s function) with its own
seed, analysed by the discrepancy stage (potcal.discrepancy.analyse) with the reference emulator,
and scored: detected = the verdict names the planted cause; or lists it in ambiguous_with
(counted separately); false positive (nulls) = any verdict but none.  Prints a table and writes
JSON (default benchmarks/discrepancy/results/detection.json).  About 5-10 s per data set on one core.
"""
import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "src"))

from potcal.discrepancy import CANDIDATES, Emulator, analyse, observations  # noqa: E402
from potcal.sheets import read_raw_dir  # noqa: E402
from potcal.synthesize import REFERENCE_EMULATOR, STATED_DETECTION, synthesize  # noqa: E402

# the stated detection limits (near-limit magnitude) and a clear magnitude, per effect
DEFAULT_CASES = (["none:0", "force_offset:-0.25", "force_offset:0.25"]
                 + [f"{effect}:{m}" for effect, ms in STATED_DETECTION.items() for m in ms])


def _case(args):
    case, seeds, emulator_path, noise_cv = args
    effect, m = case.split(":")
    return effect, float(m), run_case(effect, float(m), seeds, Emulator.read(emulator_path), noise_cv)


def run_case(effect, magnitude, seeds, emulator, noise_cv):
    rows = []
    for seed in seeds:
        with tempfile.TemporaryDirectory() as d:
            truth = synthesize(effect, magnitude, seed, noise_cv, d + "/raw", d + "/truth.json", emulator)
            verdict, _, _ = analyse(observations(read_raw_dir(d + "/raw"), d + "/raw"), emulator)
        rows.append({"seed": seed, "cause": verdict["cause"], "ambiguous_with": verdict["ambiguous_with"],
                     "extended_rmse_over_irreducible": verdict["extended_heldout_rmse_N"] / truth["irreducible_rmse_N"],
                     "gain": verdict["gain"]})
    return rows


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--datasets", type=int, default=20)
    ap.add_argument("--first-seed", type=int, default=1000)
    ap.add_argument("--noise-cv", type=float, default=0.05)
    ap.add_argument("--cases", nargs="+", default=DEFAULT_CASES)
    ap.add_argument("--emulator", default=str(REFERENCE_EMULATOR))
    ap.add_argument("--out", default=str(ROOT / "benchmarks/discrepancy/results/detection.json"))
    ap.add_argument("--jobs", type=int, default=1, help="worker processes (one case each)")
    a = ap.parse_args(argv)
    seeds = list(range(a.first_seed, a.first_seed + a.datasets))
    results = []
    t0 = time.perf_counter()
    print(f"{'effect':24s} {'M':>6s} {'named':>6s} {'ambig':>6s} {'none':>5s} {'unexpl':>6s} {'wrong':>5s}  rmse/irr(max)")
    work = [(c, seeds, a.emulator, a.noise_cv) for c in a.cases]
    if a.jobs > 1:
        from multiprocessing import Pool
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
        pool = Pool(a.jobs)
        outcomes = pool.imap(_case, work)
    else:
        outcomes = map(_case, work)
    for effect, m, rows in outcomes:
        n = len(rows)
        named = sum(r["cause"] == effect for r in rows) if effect in CANDIDATES else 0
        amb = sum(r["cause"] != effect and effect in r["ambiguous_with"] for r in rows)
        none = sum(r["cause"] == "none" for r in rows)
        unex = sum(r["cause"] == "unexplained" for r in rows)
        wrong = n - named - amb - (none if effect != "none" else 0) - (unex if effect != "force_offset" else 0)
        if effect in ("none", "force_offset"):
            wrong = n - (none if effect == "none" else unex)
        worst = max(r["extended_rmse_over_irreducible"] for r in rows)
        summary = {"effect": effect, "magnitude": float(m), "n": n, "named": named, "ambiguous": amb,
                   "none": none, "unexplained": unex, "other": wrong, "rate_named": named / n,
                   "rate_named_or_ambiguous": (named + amb) / n, "max_rmse_over_irreducible": worst, "runs": rows}
        results.append(summary)
        print(f"{effect:24s} {float(m):6.2f} {named:6d} {amb:6d} {none:5d} {unex:6d} {wrong:5d}  {worst:.2f}", flush=True)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps({"datasets_per_case": a.datasets, "noise_cv": a.noise_cv, "emulator": a.emulator,
                               "seconds": time.perf_counter() - t0, "cases": results}, indent=1))
    print(f"{time.perf_counter() - t0:.0f} s; written {out}")


if __name__ == "__main__":
    main()
