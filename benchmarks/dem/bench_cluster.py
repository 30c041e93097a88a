"""Throughput benchmark: the peers' 2592-sphere FCC cluster (../shared/peers, copied here as numbers).

Same geometry and parameters as the peers' inputs (bench/gen_lattice.py, liggghts/in.cluster,
liggghts/in.rest, lammps/in.bonded): R = 1.3 mm, rho = 630 kg/m3, E = 3.836 MPa, nu = 0.37,
e = 0.3, mu = 0.8, dt = 2e-6 s, 5000 steps.  Variants:
  hertz   the cluster hitting a steel plane at 2.6 m/s (Hertz-Mindlin; in.cluster)
  settle  contact-dense: the cluster lowered 0.5 mm onto the plane, at rest, settling (in.rest)
  bonded  the impact with all pairs within 3.9 mm bonded (20 680 bonds; in.bonded)

    .venv/bin/python benchmarks/dem/bench_cluster.py [--threads N] [--steps 5000] [--variant all]

Prints particle-steps per second of the timed loop (compilation excluded: it is reported apart).
"""
import argparse
import json
import math
import time

import numpy as np

from dem import run_scenario


def lattice(nx=9, ny=9, nz=8, radius=1.3e-3, spacing=2.62e-3):
    a = spacing * math.sqrt(2.0)
    basis = [(0, 0, 0), (0.5, 0.5, 0), (0.5, 0, 0.5), (0, 0.5, 0.5)]
    z0 = radius + 0.5e-3
    pts = [((i + b[0]) * a - 0.5 * nx * a, (j + b[1]) * a - 0.5 * ny * a, (k + b[2]) * a + z0)
           for i in range(nx) for j in range(ny) for k in range(nz) for b in basis]
    return np.array(pts)


def scenario(bonded, steps, threads, settle=False):
    x = lattice()
    speed = 0.0 if settle else -2.6
    if settle:
        x[:, 2] -= 0.5e-3   # lowest layer on the plane
    dt = 2.0e-6
    sc = {
        "time_step": dt, "duration": steps * dt, "gravity": [0, 0, -9.81],
        "output_interval": 1000 * dt, "threads": threads,
        "materials": {"pot": {"density": 630.0, "youngs_modulus": 3.836e6, "poisson": 0.37},
                      "steel": {"density": 7850.0, "shear_modulus": 7.0e10, "poisson": 0.3}},
        "interactions": [
            {"materials": ["pot", "pot"], "restitution": 0.3, "static_friction": 0.8, "rolling_friction": 0.0},
            {"materials": ["pot", "steel"], "restitution": 0.3, "static_friction": 0.8, "rolling_friction": 0.0}],
        "particles": [{"position": p.tolist(), "radius": 1.3e-3, "material": "pot",
                       "velocity": [0.0, 0.0, speed]} for p in x],
        "walls": [{"name": "plate", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "steel"}],
        "neighbour_skin": 3.0e-4,
    }
    if bonded:
        sc["bonds"] = {"materials": ["pot", "pot"], "radius": 1.3e-3, "formation_distance": 3.9e-3,
                       "normal_stiffness": 1.46e9, "shear_stiffness": 1.46e9,
                       "normal_strength": 1e12, "shear_strength": 1e12}
    return sc


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--variant", choices=["hertz", "settle", "bonded", "all"], default="all")
    args = ap.parse_args()
    variants = ["hertz", "settle", "bonded"] if args.variant == "all" else [args.variant]
    for v in variants:
        t0 = time.perf_counter()
        res = run_scenario(scenario(v == "bonded", args.steps, args.threads, settle=v == "settle"))
        s = res.summary
        print(json.dumps({
            "variant": v, "threads": s["threads"], "particles": s["n_particles"], "steps": s["steps"],
            "bonds": s["bonds_formed"], "bonds_broken": s["bonds_broken"],
            "setup_seconds_incl_compile": round(s["setup_seconds"], 2),
            "loop_seconds": round(s["loop_seconds"], 2),
            "particle_steps_per_second": float(f"{s['particle_steps_per_second']:.3g}"),
            "peak_plate_force_N": round(s["peak_force"]["plate"]["peak_normal_force"], 3),
            "neighbour_rebuilds": s["neighbour_rebuilds"],
            "total_seconds": round(time.perf_counter() - t0, 2)}))


if __name__ == "__main__":
    main()
