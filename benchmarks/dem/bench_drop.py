"""One 350 mm pot drop at the converged default step, one and two threads (issue 4).

    .venv/bin/python benchmarks/dem/bench_drop.py [--pot DIR] [--threads 1,2] [--height-mm 350]

Packs the paper's pot (seed 0) unless --pot is given, then runs the drop once per thread count
(the first run also loads the numba cache), printing wall time, loop throughput, peak RSS and the
peak force (bitwise equal across thread counts).
"""
import argparse
import json
import tempfile
import time

from potcal.model.drop import PAPER_OPTIMUM, run_drop
from potcal.model.pot import build_pot, read_pot


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pot", default=None)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--height-mm", type=float, default=350.0)
    args = ap.parse_args()
    potdir = args.pot
    if potdir is None:
        potdir = tempfile.mkdtemp(prefix="pot-")
        t0 = time.perf_counter()
        info = build_pot(potdir, seed=0)
        print(json.dumps({"packing_seconds": round(time.perf_counter() - t0, 2),
                          "fill_height_mm": round(info["fill_height_mm"], 3)}))
    pot = read_pot(potdir)
    base = None
    for th in (int(t) for t in args.threads.split(",")):
        r = run_drop(pot, dict(PAPER_OPTIMUM), args.height_mm * 1e-3, threads=th)
        s = r.summary
        base = base or s["loop_seconds"]
        print(json.dumps({"threads": s["threads"], "wall_seconds": round(s["wall_seconds"], 2),
                          "setup_seconds": round(s["setup_seconds"], 2), "loop_seconds": round(s["loop_seconds"], 2),
                          "speed_up_vs_first": round(base / s["loop_seconds"], 2), "steps": s["steps"],
                          "particle_steps_per_second": float(f"{s['particle_steps_per_second']:.3g}"),
                          "peak_rss_mb": round(s["peak_rss_mb"], 1), "peak_force_N": s["peak_force_N"],
                          "bonds": s["bonds_formed"]}), flush=True)


if __name__ == "__main__":
    main()
