"""Where the bonds' kernel's time goes, phase by phase (issue 13): a copy of bonds.bond_block's three loops
cut after each phase, timed on the default study's pot after 3000 steps of the 350 mm drop, one thread:
(1) the gather of each bond's particle data and the copy of its state into the block's scratch rows,
(2) with the per-bond arithmetic (bond_update, series forms, and the stress bounds), (3) with the scatter
of each bond's force and torques into the particles' sums.  The differences are each phase's share.

    .venv/bin/python benchmarks/dem/bench_bond_phases.py --pot DIR --params FILE

DIR, FILE as for bench_kernels_pot.py.  Prints ns per bond after each phase (best of 5 runs of 30 calls).
"""
import argparse
import sys
import time
from pathlib import Path

import numba
import numpy as np
from numba import njit

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_kernels_pot import default_pot_into_the_drop  # noqa: E402

from dem.bonds import bond_block_count, bond_constants, bond_update, edge_stresses  # noqa: E402


@njit(error_model="numpy")
def blocks(phase, x, v, w, radius, bond_i, bond_j, state, kn, kt, k_twist, k_bend, inv_area, edge_bend, edge_twist, ns, ss, yf, u, dt, out):
    n_bonds = bond_i.shape[0]
    acc = 0.0
    for block in range(bond_block_count(n_bonds)):
        b0 = 64 * block
        m = min(64, n_bonds - b0)
        s = np.empty((32, 64))
        for k in range(m):
            b = b0 + k
            i = bond_i[b]; j = bond_j[b]
            for c in range(3):
                s[c, k] = x[j, c] - x[i, c]
                s[5 + c, k] = v[j, c] - v[i, c]
                s[8 + c, k] = w[i, c]
                s[11 + c, k] = w[j, c]
            s[3, k] = radius[i]; s[4, k] = radius[j]
        for k in range(m, 64):
            for f in range(14):
                s[f, k] = 0.0
            s[0, k] = 1.0
        for f in range(9):
            for k in range(64):
                s[14 + f, k] = state[block, f, k]
        if phase == 1:
            acc += s[3, 5] + s[20, 7]
            continue
        for k in range(64):
            (fn, fsx, fsy, fsz, mn, mbx, mby, mbz, plastic, fjx, fjy, fjz, tix, tiy, tiz, tjx, tjy, tjz,
             series_ok) = bond_update(s[0, k], s[1, k], s[2, k], s[3, k], s[4, k], s[5, k], s[6, k],
                                  s[7, k], s[8, k], s[9, k], s[10, k], s[11, k], s[12, k], s[13, k],
                                  s[14, k], s[15, k], s[16, k], s[17, k], s[18, k], s[19, k],
                                  s[20, k], s[21, k], s[22, k], kn, kt, k_twist, k_bend, (yf, u), dt, False)
            sb, tb = edge_stresses(fn, abs(fsx) + abs(fsy) + abs(fsz), abs(mn), abs(mbx) + abs(mby) + abs(mbz), inv_area, edge_bend, edge_twist)
            exact = sb > ns or tb > ss or not series_ok
            s[0, k] = 1.0 if exact else 0.0
            s[1, k] = fn; s[2, k] = fsx; s[3, k] = fsy; s[4, k] = fsz; s[5, k] = mn
            s[6, k] = mbx; s[7, k] = mby; s[8, k] = mbz; s[9, k] = plastic
            s[23, k] = fjx; s[24, k] = fjy; s[25, k] = fjz; s[26, k] = tix; s[27, k] = tiy
            s[28, k] = tiz; s[29, k] = tjx; s[30, k] = tjy; s[31, k] = tjz
        if phase == 2:
            acc += s[3, 5] + s[20, 7]
            continue
        nx = 0
        for k in range(m):
            nx += s[0, k] != 0.0
            b = b0 + k
            i = bond_i[b]; j = bond_j[b]
            out[i, 6] -= s[23, k]; out[i, 7] -= s[24, k]; out[i, 8] -= s[25, k]
            out[i, 9] += s[26, k]; out[i, 10] += s[27, k]; out[i, 11] += s[28, k]
            out[j, 6] += s[23, k]; out[j, 7] += s[24, k]; out[j, 8] += s[25, k]
            out[j, 9] += s[29, k]; out[j, 10] += s[30, k]; out[j, 11] += s[31, k]
        acc += nx
    return acc


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pot", required=True)
    ap.add_argument("--params", required=True)
    a = ap.parse_args()
    numba.set_num_threads(1)
    sim = default_pot_into_the_drop(a.pot, a.params)
    bp = sim.bond_law._asdict()
    kn, kt, ktw, kb, ia, eb, et = bond_constants(bp["normal_stiffness"], bp["shear_stiffness"], bp["radius"], sim.dt)
    out = np.zeros((sim.n, 12))
    nb = sim.bond_i.size
    for phase, what in ((1, "gather and state copy"), (2, "+ arithmetic"), (3, "+ scatter into the sums")):
        args = (phase, sim.x, sim.v, sim.w, sim.radius, sim.bond_i, sim.bond_j, sim.bond_state, kn, kt, ktw, kb,
                ia, eb, et, float(bp["normal_strength"]), float(bp["shear_strength"]),
                float(bp["compressive_strength"]), float(bp["unloading_stiffness_ratio"]), sim.dt, out)
        blocks(*args)
        best = np.inf
        for _ in range(5):
            t = time.perf_counter()
            for _ in range(30):
                blocks(*args)
            best = min(best, (time.perf_counter() - t) / 30)
        print(f"phase {phase} ({what}): {best / nb * 1e9:.1f} ns per bond, {nb} bonds", flush=True)


if __name__ == "__main__":
    sys.exit(main())
