"""Bitwise check of a refactoring step: the 350 mm peak force at the paper's resolution and the quick
study's tables, before and after (issue 15: a restructuring must leave the results bitwise unchanged).

    python benchmarks/bitwise_check.py --record     # on the commit before: writes the reference
    python benchmarks/bitwise_check.py              # on the commit after: compares, exit 1 on a difference

What is compared: the paper pot of seed 0 (sha1 of the sphere centres, bonds at R_B = 1.97 mm) and its
350 mm drop at the paper's optimum with the 1 % step (the peak force to the last bit, steps, rebound);
the quick study (`--configfile config/quick.yaml`, run from the repo's Snakefile in a temporary folder):
sha1 of every table, response table and the verdict, less the fields that hold wall-clock times (and
with the checkout's path written as <repo>).
The reference is machine-specific (see docs/dem.md, "Results on another machine"): record and compare
on the same machine.  About 4 minutes.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "benchmarks" / "results" / "bitwise_reference.json"
TIMING = ("seconds", "wall", "peak_rss", "per_second")


def _untimed(obj):
    if isinstance(obj, dict):
        return {k: _untimed(v) for k, v in obj.items() if not any(t in k for t in TIMING)}
    if isinstance(obj, list):
        return [_untimed(v) for v in obj]
    return obj


def paper_drop():
    import numpy as np

    from potcal.model.drop import PAPER_OPTIMUM, run_drop
    from potcal.model.pot import build_pot, count_bonds, read_pot
    with tempfile.TemporaryDirectory() as tmp:
        build_pot(tmp, seed=0, bond_table=False)
        x, r, _ = read_pot(tmp)
        res = run_drop(tmp, dict(PAPER_OPTIMUM), 0.35)
    s = res.summary
    return {"pot_sha1": hashlib.sha1(np.ascontiguousarray(x).tobytes()).hexdigest(),
            "bonds_197": count_bonds(x, r, 1.97e-3), "peak_force_N": repr(s["peak_force_N"]),
            "steps": s["steps"], "restitution": repr(s["restitution"])}


def quick_study():
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [sys.executable, "-m", "snakemake", "--cores", "2", "-s", str(ROOT / "Snakefile"), "--directory", tmp,
               "--configfile", str(ROOT / "config" / "quick.yaml")]
        run = subprocess.run(cmd, capture_output=True, text=True)
        if run.returncode != 0:
            sys.exit(f"quick study failed:\n{run.stderr[-3000:]}")
        res = Path(tmp) / "results_quick"
        out = {}
        for p in sorted(list((res / "dem" / "tables").glob("*")) + list((res / "dem" / "responses").glob("*.csv"))
                        + [res / "discrepancy" / "verdict.json"]):
            data = p.read_bytes()
            if p.suffix == ".json":   # the repo's own path (raw_dir) differs between two checkouts
                data = json.dumps(_untimed(json.loads(data)), sort_keys=True).replace(str(ROOT), "<repo>").encode()
            out[str(p.relative_to(res))] = hashlib.sha1(data).hexdigest()
        return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--record", action="store_true", help="write the reference instead of comparing")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    now = {"paper_drop": paper_drop(), "quick_study": quick_study()}
    print(f"computed in {time.perf_counter() - t0:.0f} s")
    if args.record:
        REFERENCE.write_text(json.dumps(now, indent=2) + "\n")
        print(f"reference written: {REFERENCE}")
        return 0
    ref = json.loads(REFERENCE.read_text())
    diff = [f"{part}.{k}: {ref[part].get(k)} -> {v}" for part in now for k, v in now[part].items()
            if ref[part].get(k) != v]
    diff += [f"{part}.{k}: missing now" for part in ref for k in ref[part] if k not in now.get(part, {})]
    print("bitwise unchanged" if not diff else "DIFFERENT:\n  " + "\n  ".join(diff))
    return 1 if diff else 0


if __name__ == "__main__":
    sys.exit(main())
