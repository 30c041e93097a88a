"""Round-off check (the brief: nothing may pass or fail by it): the paper pot packed with its radius one ulp
up (seed 1) and with another seed (4), the 350 mm drop at the paper's optimum on the perturbed pot, and the
own-pot test's coarse packing (tests/test_own_pot.py) at its radius and one ulp either side, with the
quantities that test asserts; then the default study's pot (bulk density) packed with the radius one ulp
up (seed 1) and dropped from 350 mm with config/config.yaml's conventions at the verification point
(the optimum of a command-1 run, read from RESULTS/dem/runs/val04-*-s1/summary.json, with its peak
beside: the two packings differ, so the peaks may differ within the seeds' spread, not beyond it).

    .venv/bin/python benchmarks/roundoff_packing.py [RESULTS]   # about 2.5 min; RESULTS default results
"""
import glob
import json
import sys
import time

import numpy as np

from potcal.model.drop import PAPER_OPTIMUM, run_drop
from potcal.model.pot import PAPER_RADIUS, Frustum, build_pot, default_radius, read_pot, wall_distances

for k, (r, seed) in enumerate([(np.nextafter(PAPER_RADIUS, 1.0), 1), (PAPER_RADIUS, 4)]):
    t = time.time()
    info = build_pot(f"/tmp/roundoff_paper{k}", n_particles=None, radius=r, seed=seed, mass=0.015)
    print(f"paper pot, radius {r!r}, seed {seed}: {info['n_particles']} spheres, solid fraction "
          f"{info['packing_fraction']:.4f}, settled {info['settled']}, {time.time() - t:.0f} s", flush=True)
res = run_drop("/tmp/roundoff_paper0", dict(PAPER_OPTIMUM), 0.35)
s = res.summary
print(f"350 mm drop on the +1 ulp pot: peak {s['peak_force_N']:.3f} N, restitution {s['restitution']:.3f}, "
      f"{s['bonds_formed']} bonds", flush=True)

big = Frustum(0.050, 0.025, 0.056)
r0 = default_radius(150, frustum=big)
for k, r in enumerate((r0, np.nextafter(r0, 1.0), np.nextafter(r0, 0.0))):
    build_pot(f"/tmp/roundoff_own{k}", n_particles=150, radius=r, seed=1, mass=0.0293, frustum=big, bond_table=False)
    x, rr, info = read_pot(f"/tmp/roundoff_own{k}")
    inside = bool((wall_distances(x, big) >= rr * (1 - 0.011)).all())
    through = int((wall_distances(x, Frustum())[:, 1:] < rr * (1 - 0.011)).any(axis=1).sum())
    print(f"own pot, radius {r!r}: inside its frustum {inside}, {through} spheres through the paper pot's sides "
          f"(the test asks >= 10), fill {1e3 * (np.max(x[:, 2]) + rr):.2f} mm")


import yaml  # noqa: E402

from potcal.calibration import resolve_yield_pressure, with_fits  # noqa: E402
from potcal.dem_stage import model_conventions  # noqa: E402
from potcal.timestep import resolve as resolve_time_step  # noqa: E402

results = sys.argv[1] if len(sys.argv) > 1 else "results"
ref_files = sorted(glob.glob(f"{results}/dem/runs/val04-*-s1/summary.json"))
if not ref_files:
    sys.exit(f"{results}/dem/runs/val04-*-s1/summary.json: not found; run command 1 first")
ref = json.load(open(ref_files[0]))
config = yaml.safe_load(open("config/config.yaml"))
# the model as the workflow runs it: the plate's limit resolved, the run's fits applied, the chosen step
settings = resolve_yield_pressure(config["dem"], config["factors"])
settings = with_fits(settings, [json.load(open(p)) for p in sorted(glob.glob(f"{results}/dem/fits/*.json"))])
settings["rayleigh_fraction"], _ = resolve_time_step(settings, config["factors"], settings["time_step_study"])
build_pot("/tmp/roundoff_default", n_particles=None, radius=np.nextafter(PAPER_RADIUS, 1.0), seed=1, mass=0.015,
          use_bulk_density=True)
res = run_drop("/tmp/roundoff_default", ref["parameters_paper_units"], 0.35,
               rayleigh_fraction=float(settings["rayleigh_fraction"]), start_gap=float(settings["start_gap_mm"]) * 1e-3,
               **model_conventions(settings))
s = res.summary
print(f"default study, 350 mm at the verification point, +1 ulp pot: stored peak {s['peak_force_stored_N']:.3f} N, "
      f"restitution {s['restitution']:.4f}, {s['bonds_formed']} bonds; the run's seed 1: "
      f"{ref['peak_force_stored_N']:.3f} N, {ref['restitution']:.4f}, {ref['bonds_formed']} bonds", flush=True)
