"""Where the 350 mm pot drop's time goes, per thread count: the neighbour rebuilds (count and
serial seconds), the stepping (``Simulation._advance``), the rest of the loop (samples, Python),
and the stepping's cost per step in 1000-step windows (the first ones have the most contacts).

    .venv/bin/python benchmarks/dem/bench_drop_profile.py --pot DIR [--threads 1,2,1,2]

Times by wrapping the Simulation's methods (one extra Python call per rebuild and per stepping
call); each thread count runs once beforehand to load the cache.  Prints one JSON line per run.
"""
import argparse
import json
import time

import numpy as np

from dem import engine
from potcal.model.drop import PAPER_OPTIMUM, run_drop
from potcal.model.pot import read_pot


def profiled_drop(pot, threads, height):
    log = {"rebuild_seconds": 0.0, "rebuilds": 0, "windows": []}
    rebuild, advance = engine.Simulation.rebuild, engine.Simulation._advance

    def timed_rebuild(sim):
        t0 = time.perf_counter()
        rebuild(sim)
        log["rebuild_seconds"] += time.perf_counter() - t0
        log["rebuilds"] += 1

    def timed_advance(sim, *args, **kw):
        t0 = time.perf_counter()
        out = advance(sim, *args, **kw)
        log["windows"].append((sim.step, out[0], time.perf_counter() - t0))
        return out

    engine.Simulation.rebuild, engine.Simulation._advance = timed_rebuild, timed_advance
    try:
        summary = run_drop(pot, dict(PAPER_OPTIMUM), height, threads=threads).summary
    finally:
        engine.Simulation.rebuild, engine.Simulation._advance = rebuild, advance
    calls = np.array(log["windows"])
    per_window = []
    for lo in range(0, int(calls[:, 0].max()) + 1, 1000):
        sel = (calls[:, 0] >= lo) & (calls[:, 0] < lo + 1000)
        if calls[sel, 1].sum() > 0:
            per_window.append(round(calls[sel, 2].sum() / calls[sel, 1].sum() * 1e6, 1))
    stepping = float(calls[:, 2].sum())
    return {"threads": summary["threads"], "loop_seconds": round(summary["loop_seconds"], 3),
            "stepping_seconds": round(stepping, 3),
            "rebuilds": log["rebuilds"], "rebuild_seconds": round(log["rebuild_seconds"], 3),
            "rest_seconds": round(summary["loop_seconds"] - stepping - log["rebuild_seconds"], 3),
            "stepping_us_per_step_per_1000_steps": per_window,
            "peak_force_N": summary["peak_force_N"]}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pot", required=True, help="a pot folder (potcal pot -o DIR)")
    ap.add_argument("--threads", default="1,2,1,2")
    ap.add_argument("--height-mm", type=float, default=350.0)
    args = ap.parse_args()
    pot = read_pot(args.pot)
    threads = [int(t) for t in args.threads.split(",")]
    for th in sorted(set(threads)):
        run_drop(pot, dict(PAPER_OPTIMUM), 0.01, threads=th)   # load the cache
    for th in threads:
        print(json.dumps(profiled_drop(pot, th, args.height_mm * 1e-3)), flush=True)


if __name__ == "__main__":
    main()
