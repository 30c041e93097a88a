"""Where a step's time goes: the engine's kernels timed one by one on the peers' cluster, one thread.

    .venv/bin/python benchmarks/dem/bench_kernels.py [--repeats 500]

Runs the bonded impact and the settling scenario of bench_cluster.py for 2000 steps, then times,
on that state: the bond kernel with per-bond outputs (vectorised blocks, and the bond-by-bond
reference kernel it must equal) and their per-particle gather, one neighbour-list build, the pair
kernel with per-pair outputs (per candidate pair and per pair in contact), the engine's force pass
as it runs (pairs and bonds added to the particle sums as they are done, one chunk) and the
per-particle pass (the sums, wall contacts, kicks).  The kernels are called repeatedly on a copy
of the state (the state drifts a little; the timings do not depend on it).  Prints one JSON line per
figure; docs/dem.md quotes them.
"""
import argparse
import copy
import json
import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_cluster import scenario  # noqa: E402

from dem.bonds import bond_constants, bond_forces, bond_forces_reference, bond_yield_force  # noqa: E402
from dem.contacts import gather_pair_forces, sphere_contact_forces  # noqa: E402
from dem.engine import finish_and_start, pair_and_bond_forces  # noqa: E402
from dem.neighbours import build_pair_list  # noqa: E402
from dem.runner import build_simulation  # noqa: E402
from dem.scenario import parse_scenario  # noqa: E402


def seconds_per_call(f, args, repeats):
    f(*args)
    best = np.inf
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(repeats):
            f(*args)
        best = min(best, (time.perf_counter() - t0) / repeats)
    return best


def state(variant):
    sim = build_simulation(parse_scenario(scenario(variant == "bonded", 5000, 1,
                                                   settle=variant == "settle")))
    sim.run_steps(2000)
    return sim


def bond_figures(sim, repeats):
    bp = sim.bond_law._asdict()
    out = {}
    for name, kernel in (("block", bond_forces), ("bond_by_bond", bond_forces_reference)):
        s = copy.deepcopy(sim)
        args = (s.x, s.v, s.w, s.radius, s.bond_i, s.bond_j, s.intact, s.bond_state,
                bp["normal_stiffness"], bp["shear_stiffness"], bp["radius"], float(bp["normal_strength"]),
                float(bp["shear_strength"]), float(bp["compressive_strength"]),
                float(bp["unloading_stiffness_ratio"]), s.dt, 1, s.broken_at,
                s.bond_f, s.bond_ti, s.bond_tj)
        out[f"bond_kernel_{name}_ns_per_bond"] = seconds_per_call(kernel, args, repeats) / s.bond_i.size * 1e9
    f, t = np.zeros_like(sim.force), np.zeros_like(sim.torque)
    g = (sim.bond_start, sim.bond_index, None, sim.bond_f, sim.bond_ti, sim.bond_tj, f, t)
    out["bond_gather_ns_per_bond"] = seconds_per_call(gather_pair_forces, g, repeats) / sim.bond_i.size * 1e9
    return out


def pair_figures(sim, repeats):
    s = copy.deepcopy(sim)
    args = (s.x, s.v, s.w, s.vp, s.wp, s.radius, s.mass, s.inv_mass, s.inertia, s.material, s.pair_i,
            s.pair_j, s.pair_bond, s.intact, s.history, s.laws, s.spring_limit, s.dt, s.pair_f, s.pair_ti,
            s.pair_tj, s.pair_overlap, s.pair_normal)
    sec = seconds_per_call(sphere_contact_forces, args, repeats)
    in_contact = int(np.count_nonzero(s.pair_overlap > 0))
    build = seconds_per_call(build_pair_list, (sim.x, sim.radius, 1.0, sim.skin), max(1, repeats // 10))
    return {"candidate_pairs": int(s.pair_i.size), "pairs_in_contact": in_contact,
            "pair_kernel_us_per_step": sec * 1e6,
            "pair_kernel_ns_per_candidate": sec / s.pair_i.size * 1e9,
            "neighbour_build_ms": build * 1e3}


def particle_pass_figures(sim, repeats):
    s = copy.deepcopy(sim)
    args = (True, True, s.dt, s.gravity, s.x, s.v, s.w, s.vp, s.wp, s.force, s.torque, s.radius, s.mass,
            s.inv_mass, s.inertia, s.inv_inertia, s.material, s.x_ref, s.reference_shift, 1e300,
            s.particle_sums,
            s.wall_point, s.wall_normal, s.wall_velocity, s.wall_material, s.wall_history,
            s.laws, s.spring_limit, s.dt, s.wall_force, s.wall_overlap, s.wall_fn, 0.0)
    sec = seconds_per_call(finish_and_start, args, repeats)
    return {"particle_pass_us_per_step": sec * 1e6, "particle_pass_ns_per_particle": sec / s.n * 1e9}


def step_forces_figures(sim, repeats):
    """The engine's force pass as it runs (one chunk: pairs and bonds each added to the particle
    sums as they are done, engine.pair_and_bond_forces)."""
    s = copy.deepcopy(sim)
    s._split()
    bp = s.bond_law._asdict()
    consts = bond_constants(float(bp["normal_stiffness"]), float(bp["shear_stiffness"]),
                            float(bp["radius"]), s.dt)
    args = (s.x, s.v, s.w, s.vp, s.wp, False, s.radius, s.mass, s.inv_mass, s.inertia, s.material,
            s.pair_i, s.pair_j, s.pair_bond, s.pair_start, s.pair_index, s.pair_chunks, s.pair_cross,
            s.pair_todo, s.history, s.laws, s.spring_limit, s.dt, s.pair_f, s.pair_ti, s.pair_tj,
            s.pair_overlap, s.pair_normal, s.bond_i, s.bond_j, s.bond_start, s.bond_index,
            s.bond_chunks, s.bond_cross, s.intact, s.bond_state, *consts,
            float(bp["normal_strength"]), float(bp["shear_strength"]),
            bond_yield_force(float(bp["compressive_strength"]), consts[4]),
            float(bp["unloading_stiffness_ratio"]), 1, s.broken_at, s.bond_f,
            s.bond_ti, s.bond_tj, s.particle_sums)
    sec = seconds_per_call(pair_and_bond_forces, args, repeats)
    return {"force_pass_us_per_step": sec * 1e6}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=500)
    args = ap.parse_args()
    numba.set_num_threads(1)
    for variant in ("bonded", "settle"):
        sim = state(variant)
        row = {"variant": variant, "particles": sim.n, "bonds": int(sim.bond_i.size)}
        if sim.bond_i.size:
            row.update(bond_figures(sim, args.repeats))
        row.update(pair_figures(sim, args.repeats))
        row.update(step_forces_figures(sim, args.repeats))
        row.update(particle_pass_figures(sim, args.repeats))
        print(json.dumps({k: (round(v, 2) if isinstance(v, float) else v) for k, v in row.items()}),
              flush=True)


if __name__ == "__main__":
    main()
