"""Replicate spread (issue 4): the 350 mm drop with the paper's optimum on pots packed from
different seeds (a replicate is a packing seed), at the converged default step.

    .venv/bin/python benchmarks/dem/bench_replicates.py [--seeds 0,1,2,3,4] [--n-particles 2587]
        [--out benchmarks/dem/results/replicates.json]

Prints one row per seed (packing time, bonds, peak forces, wall time, peak RSS) and the spread.
"""
import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from dem import __version__
from potcal.model.drop import DEFAULT_RAYLEIGH_FRACTION, PAPER_OPTIMUM, run_drop
from potcal.model.pot import build_pot, read_pot

HERE = Path(__file__).resolve().parent


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--seeds", default="0,1,2,3,4")
    ap.add_argument("--n-particles", type=int, default=2587)
    ap.add_argument("--height-mm", type=float, default=350.0)
    ap.add_argument("--rayleigh-fraction", type=float, default=DEFAULT_RAYLEIGH_FRACTION)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", default=str(HERE / "results" / "replicates.json"))
    args = ap.parse_args()
    rows = []
    for seed in (int(s) for s in args.seeds.split(",")):
        d = tempfile.mkdtemp(prefix=f"pot{seed}-")
        t0 = time.perf_counter()
        info = build_pot(d, n_particles=args.n_particles, seed=seed)
        t_pack = time.perf_counter() - t0
        pot = read_pot(d)
        r = run_drop(pot, dict(PAPER_OPTIMUM), args.height_mm * 1e-3, rayleigh_fraction=args.rayleigh_fraction,
                     threads=args.threads, scale_bond_radius=pot[1] != 1.3e-3)
        s = r.summary
        row = {"seed": seed, "packing_seconds": t_pack, "fill_height_mm": info["fill_height_mm"],
               "bonds": s["bonds_formed"], "bonds_broken": s["bonds_broken"],
               "peak_force_N": s["peak_force_N"], "peak_force_stored_N": s["peak_force_stored_N"],
               "contact_duration_s": s["contact_duration_s"], "restitution": s["restitution"],
               "drop_wall_seconds": s["wall_seconds"], "steps": s["steps"], "peak_rss_mb": s["peak_rss_mb"]}
        rows.append(row)
        print(json.dumps(row), flush=True)
    f = np.array([r["peak_force_N"] for r in rows])
    fs = np.array([r["peak_force_stored_N"] for r in rows])
    out = {"engine_version": __version__, "parameters": PAPER_OPTIMUM, "drop_height_mm": args.height_mm,
           "n_particles": args.n_particles, "rayleigh_fraction": args.rayleigh_fraction, "rows": rows,
           "peak_force_mean_N": float(f.mean()), "peak_force_sd_N": float(f.std(ddof=1)),
           "peak_force_cv": float(f.std(ddof=1) / f.mean()),
           "peak_force_stored_mean_N": float(fs.mean()), "peak_force_stored_sd_N": float(fs.std(ddof=1)),
           "command": "python " + " ".join(sys.argv)}
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(json.dumps(out, indent=2) + "\n")
    os.replace(tmp, path)
    print(json.dumps({k: out[k] for k in ("peak_force_mean_N", "peak_force_sd_N", "peak_force_cv")}))


if __name__ == "__main__":
    main()
