"""Round-off check (the brief: nothing may pass or fail by it): the paper pot packed with its radius one ulp
up (seed 1) and with another seed (4), the 350 mm drop at the paper's optimum on the perturbed pot, and the
own-pot test's coarse packing (tests/test_own_pot.py) at its radius and one ulp either side, with the
quantities that test asserts.

    .venv/bin/python benchmarks/roundoff_packing.py        # about 1.5 min
"""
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
