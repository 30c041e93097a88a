"""Time-step convergence of the 350 mm pot drop (issue 4): peak plate force at 1, 5, 10, 20, 40 %
of the Rayleigh step, the paper's optimum parameters, one packing.  The default step is the largest
whose peak force (instantaneous, and the 1e-4 s stored one) is within 1 % of the 1 % result.

    .venv/bin/python benchmarks/dem/bench_timestep.py [--pot DIR] [--seed 0] [--n-particles 2587]
        [--fractions 0.01,0.05,0.1,0.2,0.4] [--out benchmarks/dem/results/timestep.json]

Writes the JSON atomically and prints each row.  This is the touching-sphere pot's study (the paper's 1 %
kept for that model); the default model's step comes from benchmarks/dem/timestep_convergence.py, whose
benchmarks/results/timestep_convergence.json the workflow reads (docs/timestep.md).
"""
import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

from dem import __version__
from potcal.model.drop import PAPER_OPTIMUM, run_drop
from dem.errors import BlowUpError, ScenarioError
from potcal.model.pot import build_pot, read_pot

HERE = Path(__file__).resolve().parent


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pot", default=None, help="pot folder (default: pack one with --seed)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--n-particles", type=int, default=2587)
    ap.add_argument("--height-mm", type=float, default=350.0)
    ap.add_argument("--fractions", default="0.01,0.05,0.1,0.2,0.4")
    ap.add_argument("--tolerance", type=float, default=0.01)
    ap.add_argument("--reference", type=float, default=0.01, help="reference fraction (the paper's 1 %%)")
    ap.add_argument("--out", default=str(HERE / "results" / "timestep.json"))
    args = ap.parse_args()
    potdir = args.pot
    if potdir is None:
        potdir = tempfile.mkdtemp(prefix="pot-")
        build_pot(potdir, n_particles=args.n_particles, seed=args.seed)
    pot = read_pot(potdir)
    fractions = sorted(float(f) for f in args.fractions.split(","))
    rows = []
    for f in fractions:
        t0 = time.perf_counter()
        try:
            r = run_drop(pot, dict(PAPER_OPTIMUM), args.height_mm * 1e-3, rayleigh_fraction=f,
                         scale_bond_radius=pot[1] != 1.3e-3)
            s = r.summary
            row = {"rayleigh_fraction": f, "time_step_s": s["time_step_s"], "status": "ok",
                   "peak_force_N": s["peak_force_N"], "peak_force_stored_N": s["peak_force_stored_N"],
                   "contact_duration_s": s["contact_duration_s"], "restitution": s["restitution"],
                   "steps": s["steps"], "wall_seconds": s["wall_seconds"],
                   "particle_steps_per_second": s["particle_steps_per_second"]}
        except (ScenarioError, BlowUpError) as exc:
            row = {"rayleigh_fraction": f, "status": f"refused: {exc}" if isinstance(exc, ScenarioError)
                   else f"unstable: {exc}", "wall_seconds": time.perf_counter() - t0}
        rows.append(row)
        print(json.dumps(row), flush=True)
    ref = next((r for r in rows if r["status"] == "ok" and r["rayleigh_fraction"] == args.reference),
               next(r for r in rows if r["status"] == "ok"))
    ok = []
    for r in rows:
        if r["status"] != "ok":
            continue
        r["rel_diff_peak"] = r["peak_force_N"] / ref["peak_force_N"] - 1.0
        r["rel_diff_peak_stored"] = r["peak_force_stored_N"] / ref["peak_force_stored_N"] - 1.0
        if abs(r["rel_diff_peak"]) <= args.tolerance and abs(r["rel_diff_peak_stored"]) <= args.tolerance:
            ok.append(r["rayleigh_fraction"])
    # the largest fraction >= the reference such that it and every fraction between are within tolerance
    default = ref["rayleigh_fraction"]
    for r in rows:
        if r["rayleigh_fraction"] < ref["rayleigh_fraction"]:
            continue
        if r["status"] == "ok" and r["rayleigh_fraction"] in ok:
            default = r["rayleigh_fraction"]
        else:
            break
    out = {"engine_version": __version__, "drop_height_mm": args.height_mm,
           "n_particles": len(pot[0]), "seed": pot[2].get("seed"), "parameters": PAPER_OPTIMUM,
           "reference_fraction": ref["rayleigh_fraction"], "tolerance": args.tolerance,
           "default_rayleigh_fraction": default, "rows": rows,
           "command": "python " + " ".join(sys.argv)}
    path = Path(args.out)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(json.dumps(out, indent=2) + "\n")
    os.replace(tmp, path)
    print(json.dumps({"default_rayleigh_fraction": default, "written": str(path)}))


if __name__ == "__main__":
    main()
