"""Where a pot drop's step goes (issue 13): the kernels of bench_kernels.py timed on the paper's pot after
3000 steps of a 350 mm drop, one thread, for the default study's model (config/config.yaml: bonds below
5.12 mm, no Hertz between bonded spheres, hysteretic bonds, the plate's limiting pressure), EDEM's elastic
bonds on the same conventions (config/edem_like.yaml), and bonds below 2 R_B with Hertz between bonded
spheres (the touching-sphere conventions).

    .venv/bin/python benchmarks/dem/bench_kernels_pot.py --pot DIR --params FILE

DIR: a pot from `potcal pot --bulk-density` (the default's density, e.g. results/dem/packings/<tag>-s1);
FILE: parameters in paper units (the eleven factors; e.g. a verification run's `parameters_paper_units`).
Prints one JSON line per setting: bonds, candidate pairs, bond kernel ns per bond (blocks and bond by
bond), the force pass per step and the per-particle pass.  The README's Performance figures are from it.
"""
import argparse
import json
import sys
from pathlib import Path

import numba

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_kernels import bond_figures, pair_figures, particle_pass_figures, step_forces_figures  # noqa: E402

import yaml  # noqa: E402

from dem.runner import build_simulation  # noqa: E402
from potcal.dem_stage import EXTRA_PARAMETERS, model_conventions, model_extras  # noqa: E402
from potcal.model.drop import drop_scenario, load_params  # noqa: E402
from potcal.model.pot import read_pot  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
STEPS_INTO_THE_DROP = 3000


def default_dem_settings():
    """config/config.yaml's ``dem`` section (the default study's model)."""
    return yaml.safe_load((ROOT / "config/config.yaml").read_text())["dem"]


def pot_into_the_drop(x, r, info, params, conventions, settings):
    """The pot (x, r, info from read_pot) STEPS_INTO_THE_DROP steps into the 350 mm drop with the paper-unit
    ``params`` and run_drop's ``conventions``, at the start gap and time step of config ``dem``
    ``settings``: a Simulation ready for the kernels to be timed on."""
    _, si = load_params(params)
    sc, _, _ = drop_scenario(x, r, float(info["particle_density_kg_m3"]), si, 0.35,
                             float(settings["start_gap_mm"]) * 1e-3, float(settings["rayleigh_fraction"]),
                             duration=0.02, **conventions)
    sim = build_simulation(sc)
    sim.compute_initial_forces()
    sim.run_steps(STEPS_INTO_THE_DROP)
    return sim


def default_pot_into_the_drop(pot_dir, params_file):
    """:func:`pot_into_the_drop` for the default study's model (config/config.yaml's ``dem``): the pot in pot_dir
    (read_pot) with the paper-unit parameters of params_file and the model's extra parameters."""
    x, r, info = read_pot(pot_dir)
    settings = default_dem_settings()
    paper, _ = load_params(params_file)
    return pot_into_the_drop(x, r, info, {**paper, **model_extras(settings)}, model_conventions(settings), settings)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pot", required=True)
    ap.add_argument("--params", required=True)
    ap.add_argument("--repeats", type=int, default=100)
    a = ap.parse_args()
    numba.set_num_threads(1)
    x, r, info = read_pot(a.pot)
    paper, _ = load_params(a.params)
    paper = {k: v for k, v in paper.items() if k not in EXTRA_PARAMETERS}
    default = default_dem_settings()
    settings = (("default: config/config.yaml", {**paper, **model_extras(default)}, model_conventions(default)),
                ("EDEM's elastic bonds: config/edem_like.yaml", paper, model_conventions(default)),
                ("bonds below 2 R_B, Hertz between bonded spheres", paper,
                 {"bond_formation_distance": None, "contact_while_bonded": True}))
    for name, params, conventions in settings:
        sim = pot_into_the_drop(x, r, info, params, conventions, default)
        row = {"setting": name, "bonds": int(sim.bond_i.size), "pairs": int(sim.pair_i.size)}
        for f in (bond_figures, pair_figures, step_forces_figures, particle_pass_figures):
            row.update(f(sim, a.repeats))
        print(json.dumps({k: (round(v, 2) if isinstance(v, float) else v) for k, v in row.items()}), flush=True)


if __name__ == "__main__":
    main()
