"""Neighbour-search scaling: build time and distance checks per particle against N (fixed density).

    .venv/bin/python benchmarks/dem/bench_neighbours.py
"""
import time

import numpy as np

from dem.neighbours import build_pair_list


def main():
    build_pair_list(np.random.rand(10, 3), np.full(10, 0.1), 1.0, 0.01)  # compile
    print(f"{'N':>8} {'pairs':>9} {'checks/N':>9} {'build ms':>9} {'ns/particle':>11}")
    for side in (10, 16, 25, 40):
        g = np.stack(np.meshgrid(*[np.arange(side)] * 3, indexing="ij"), -1).reshape(-1, 3) * 2.2e-3
        x = g + np.random.default_rng(side).uniform(-1e-4, 1e-4, g.shape)
        r = np.full(len(x), 1e-3)
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            pi, _, checks = build_pair_list(x, r, 1.0, 2e-4)
            best = min(best, time.perf_counter() - t0)
        print(f"{len(x):>8} {len(pi):>9} {checks / len(x):>9.1f} {1e3 * best:>9.2f} {1e9 * best / len(x):>11.0f}")


if __name__ == "__main__":
    main()
