"""Where a pot drop's step goes, today's bonds against the EDEM-like fixed formation distance (issue 13):
the kernels of bench_kernels.py timed on the paper's pot after 3000 steps of a 350 mm drop, one thread.

    .venv/bin/python benchmarks/dem/bench_kernels_pot.py --pot DIR --params FILE

DIR: a pot from `potcal pot --bulk-density` (the EDEM-like density); FILE: parameters in paper units
(benchmarks/peak_reading_by_height.py writes the EDEM-like optimum's).  Prints one JSON line per setting:
bonds, candidate pairs, bond kernel ns per bond (blocks and bond by bond), the force pass per step and the
per-particle pass.  The README's "4.6 ms per step, 85 % in the bonds' kernel at 62 ns per bond" is from it.
"""
import argparse
import json
import sys
from pathlib import Path

import numba

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_kernels import bond_figures, pair_figures, particle_pass_figures, step_forces_figures  # noqa: E402

from dem.runner import build_simulation  # noqa: E402
from potcal.model.drop import drop_scenario, load_params  # noqa: E402
from potcal.model.pot import read_pot  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pot", required=True)
    ap.add_argument("--params", required=True)
    ap.add_argument("--repeats", type=int, default=100)
    a = ap.parse_args()
    numba.set_num_threads(1)
    x, r, info = read_pot(a.pot)
    _, si = load_params(a.params)
    for name, fd, cwb in (("ours: bonds below 2 R_B", None, True), ("EDEM-like: below 5.12 mm", 5.12e-3, False)):
        sc, _, _ = drop_scenario(x, r, float(info["particle_density_kg_m3"]), si, 0.35, 5e-4, 0.01, duration=0.02,
                                 bond_formation_distance=fd, contact_while_bonded=cwb)
        sim = build_simulation(sc)
        sim.compute_initial_forces()
        sim.run_steps(3000)
        row = {"setting": name, "bonds": int(sim.bond_i.size), "pairs": int(sim.pair_i.size)}
        for f in (bond_figures, pair_figures, step_forces_figures, particle_pass_figures):
            row.update(f(sim, a.repeats))
        print(json.dumps({k: (round(v, 2) if isinstance(v, float) else v) for k, v in row.items()}), flush=True)


if __name__ == "__main__":
    main()
