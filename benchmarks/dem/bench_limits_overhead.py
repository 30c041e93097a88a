"""The declared-limits watchdog's cost inside a drop (README, command 1): the coarse pot's 350 mm drop,
alternately without and with potcal.limits.declared_limits, three times each; prints the wall times.

    .venv/bin/python benchmarks/dem/bench_limits_overhead.py [--repeats 3]
"""
import argparse
import tempfile
import time

from potcal.limits import declared_limits
from potcal.model.drop import PAPER_OPTIMUM, run_drop
from potcal.model.pot import build_pot


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="pairs of drops")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        build_pot(d, n_particles=300, radius=None, seed=1, mass=15e-3)
        run_drop(d, PAPER_OPTIMUM, 0.35, scale_bond_radius=True)            # load the compiled kernels
        for _ in range(args.repeats):
            for watched in (False, True):
                t = time.perf_counter()
                if watched:
                    with declared_limits("drop", runtime_min=30, mem_mb=1000):
                        run_drop(d, PAPER_OPTIMUM, 0.35, scale_bond_radius=True)
                else:
                    run_drop(d, PAPER_OPTIMUM, 0.35, scale_bond_radius=True)
                print(f"{'with' if watched else 'without'} watchdog: {time.perf_counter() - t:.2f} s", flush=True)


if __name__ == "__main__":
    main()
