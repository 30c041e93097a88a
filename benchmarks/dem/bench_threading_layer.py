"""The per-particle pass (engine.finish_and_start) on two threads, called 1000 times per block,
under the threading layer numba was given, to compare the layers' cost over many calls:

    NUMBA_THREADING_LAYER=omp .venv/bin/python benchmarks/dem/bench_threading_layer.py
    NUMBA_THREADING_LAYER=tbb .venv/bin/python benchmarks/dem/bench_threading_layer.py

State: the peers' settling cluster (bench_cluster.py) after 10 steps.  Prints the layer and the
microseconds per call of each block.
"""
import argparse
import json
import sys
import time
from pathlib import Path

import numba

import dem  # noqa: F401  (sets the layer priority unless NUMBA_THREADING_LAYER is given)
from dem.engine import finish_and_start
from dem.runner import build_simulation
from dem.scenario import parse_scenario

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_cluster import scenario  # noqa: E402


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--blocks", type=int, default=16)
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    numba.set_num_threads(args.threads)
    s = build_simulation(parse_scenario(scenario(False, 5000, args.threads, settle=True)))
    s.run_steps(10)
    tb = s.tables
    call = (False, False, s.dt, s.gravity, s.x, s.v, s.w, s.vp, s.wp, s.force, s.torque, s.radius,
            s.mass, s.inv_mass, s.inertia, s.inv_inertia, s.material, s.x_ref, s.reference_shift,
            1e300, s.particle_sums, s.wall_point, s.wall_normal, s.wall_velocity, s.wall_material,
            s.wall_history, tb["youngs_star"], tb["shear_star"], tb["damping_ratio"],
            tb["static_friction"], s.spring_limit, tb["rolling_friction"], tb["yield_pressure"],
            tb["damping_time"], s.dt, s.wall_force, s.wall_overlap, s.wall_fn, 0.0)
    per_block = []
    for _ in range(args.blocks):
        t0 = time.perf_counter()
        for _ in range(1000):
            finish_and_start(*call)
        per_block.append(round((time.perf_counter() - t0) * 1e3, 1))   # us per call
    print(json.dumps({"layer": numba.threading_layer(), "threads": numba.get_num_threads(),
                      "us_per_call_per_block_of_1000": per_block}))


if __name__ == "__main__":
    main()
