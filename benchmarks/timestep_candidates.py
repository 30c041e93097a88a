"""The chosen time step re-checked on the models it now serves: the fitted default model and each physical
candidate of the DEM discrepancy stage at both ends of its stated range (issue 36; the convergence study,
benchmarks/dem/timestep_convergence.py, measured the model before its numbers were fitted and without the
candidates' mechanisms).

Each model is dropped on one packing of a finished default study at the lowest and the calibration height, at
the chosen fraction of the Rayleigh step and at a quarter of it; the observables of the convergence rule
(stored peak, restitution, contact duration) are compared, with the rule's tolerance (0.5 %).

    .venv/bin/python benchmarks/timestep_candidates.py [RESULTS (default results)] [--quarter 4]
        [--json benchmarks/results/timestep_candidates.json]

Needs a finished default study in RESULTS (its packings, fits and verification run). About 2.5 minutes on
2 cores (28 drops, a quarter of them at the finer step).
"""
from __future__ import annotations

import argparse
import glob
import json
import math
import os
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OBSERVABLES = ("peak_force_stored_N", "restitution", "contact_duration_s")
TOLERANCE = 0.005        # the convergence rule's largest tolerance (potcal.timestep.MAX_TOLERANCE)


def _drop(job):
    import numba
    numba.set_num_threads(1)
    from potcal.dem_stage import model_conventions
    from potcal.model.drop import run_drop
    s = job["settings"]
    r = run_drop(job["packing"], job["params"], job["height_mm"] * 1e-3, rayleigh_fraction=job["fraction"],
                 start_gap=float(s["start_gap_mm"]) * 1e-3, threads=1, **model_conventions(s))
    return {k: r.summary[k] for k in OBSERVABLES + ("steps", "wall_seconds", "bonds_broken")}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("results", nargs="?", default="results")
    ap.add_argument("--quarter", type=float, default=4.0, help="the finer step is the chosen one over this")
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "results" / "timestep_candidates.json"))
    a = ap.parse_args(argv)

    from potcal.calibration import with_fits
    from potcal.config_files import read_config_file
    from potcal.discrepancy.dem_candidates import CANDIDATES
    from potcal.timestep import resolve

    res = Path(a.results) / "dem"
    fits = [json.loads(Path(p).read_text()) for p in sorted(glob.glob(str(res / "fits" / "*.json")))]
    cfg = read_config_file(ROOT / "config" / "config.yaml")
    settings = with_fits(cfg["dem"], fits)
    fraction, _ = resolve(cfg["dem"], cfg["factors"], ROOT / cfg["dem"]["time_step_study"])
    verification = None
    for path in sorted(glob.glob(str(res / "runs" / "*-s1" / "summary.json"))):
        rec = json.loads(Path(path).read_text())
        if rec.get("stage") == "val" and rec.get("drop_height_mm") == cfg["target"]["drop_height_mm"] \
                and not rec.get("added_mass_g"):
            verification = rec
            break
    if verification is None:
        sys.exit(f"{res}/runs: no verification run of seed 1 (run the default study first)")
    params = verification["parameters_paper_units"]
    packing = str(next(Path(res / "packings").glob("*/seed1")))
    heights = [float(min(cfg["validation"]["drop_heights_mm"] or [50.0])), float(cfg["target"]["drop_height_mm"])]

    models = [("fitted default model", None, None)]
    for c in CANDIDATES:
        if c.kind == "physical":
            models += [(c.name, c.parameter, c.lower), (c.name, c.parameter, c.upper)]
    jobs, keys = [], []
    for name, key, value in models:
        p = dict(params, **({key: value} if key else {}))
        for h in heights:
            for f in (fraction, fraction / a.quarter):
                jobs.append({"packing": packing, "params": p, "height_mm": h, "fraction": f, "settings": settings})
                keys.append((name, value, h, f))
    t0 = time.perf_counter()
    with ProcessPoolExecutor(2) as ex:
        out = list(ex.map(_drop, jobs))
    got = dict(zip(keys, out))
    rows, worst = [], 0.0
    for name, key, value in models:
        for h in heights:
            coarse, fine = got[(name, value, h, fraction)], got[(name, value, h, fraction / a.quarter)]
            diff = {}
            for k in OBSERVABLES:
                x, y = coarse[k], fine[k]
                diff[k] = None if x is None or y is None or y == 0 else (x - y) / abs(y)
            largest = max(abs(d) for d in diff.values() if d is not None)
            worst = max(worst, largest)
            rows.append({"model": name, "parameter": key, "value": value, "height_mm": h,
                         "chosen": coarse, "finer": fine, "relative_difference": diff,
                         "within_tolerance": largest <= TOLERANCE})
            print(f"{name:24s} {'' if value is None else f'{value:g}':>8s} {h:5g} mm: "
                  + ", ".join(f"{k} {100 * d:+.3f} %" for k, d in diff.items() if d is not None), flush=True)
    report = {"fraction": fraction, "finer_fraction": fraction / a.quarter, "tolerance": TOLERANCE,
              "packing": os.path.relpath(packing, ROOT) if packing.startswith(str(ROOT)) else packing,
              "parameters": params, "fits": {r["key"]: r["value"] for r in fits}, "heights_mm": heights,
              "largest_relative_difference": worst, "all_within_tolerance": all(r["within_tolerance"] for r in rows),
              "rows": rows, "seconds": time.perf_counter() - t0,
              "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.processor() or platform.platform()}"}
    Path(a.json).parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(a.json).with_suffix(".tmp")
    tmp.write_text(json.dumps(report, indent=1) + "\n")
    os.replace(tmp, a.json)
    print(f"largest difference {100 * worst:.3f} % (tolerance {100 * TOLERANCE:g} %); "
          f"{'all within' if report['all_within_tolerance'] else 'NOT all within'}; {report['seconds']:.0f} s")
    return 0 if report["all_within_tolerance"] else 1


if __name__ == "__main__":
    sys.exit(main())
