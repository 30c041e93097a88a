"""The time loop's own cost: how much of a drop's loop is spent outside the engine's kernels (the probes'
Python: history rows, the storage grid, stop rules, plate contacts).  Issue 15 moved the drop onto the
shared run_loop; run this on the commit before and after to compare.

    .venv/bin/python benchmarks/dem/bench_loop_overhead.py --pot DIR [--repeat 2]

Prints, per drop at 350 mm (paper's optimum, default step), the loop's seconds, the seconds inside
``Simulation.run_steps`` and the difference, with the number of run_steps calls.
"""
import argparse
import time

import dem.engine as engine


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--pot", required=True, help="a pot folder (potcal pot -o DIR)")
    ap.add_argument("--repeat", type=int, default=2)
    args = ap.parse_args()
    original = engine.Simulation.run_steps
    spent = [0.0, 0]

    def timed(self, n):
        t = time.perf_counter()
        out = original(self, n)
        spent[0] += time.perf_counter() - t
        spent[1] += 1
        return out

    engine.Simulation.run_steps = timed
    from potcal.model.drop import PAPER_OPTIMUM, run_drop
    run_drop(args.pot, dict(PAPER_OPTIMUM), 0.35)   # load the numba cache
    for _ in range(args.repeat):
        spent[:] = [0.0, 0]
        s = run_drop(args.pot, dict(PAPER_OPTIMUM), 0.35).summary
        print(f"loop {s['loop_seconds']:.2f} s, in run_steps {spent[0]:.2f} s, outside "
              f"{s['loop_seconds'] - spent[0]:.3f} s over {spent[1]} calls", flush=True)


if __name__ == "__main__":
    main()
