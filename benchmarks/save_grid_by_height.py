"""The save grid against the instantaneous peak, per drop height, from a finished DEM study's validation runs
(README "Beside EDEM": the EDEM-like study's stored peak is not monotone in the height).

    .venv/bin/python benchmarks/save_grid_by_height.py [RESULTS_DIR]   # default results_edem_like

Prints, per specimen and height, the mean over seeds of the instantaneous peak (every step), the stored peak
(the 1e-4 s grid), steps, wall time and contact duration; then, for the first 350 mm pot run, the plate force
around its instantaneous peak (every history row) and the largest stored sample.  Reads files only.
"""
import collections
import glob
import json
import sys

import numpy as np
import pandas as pd

results = sys.argv[1] if len(sys.argv) > 1 else "results_edem_like"
rows = collections.defaultdict(list)
for f in sorted(glob.glob(f"{results}/dem/runs/val*/summary.json")):
    d = json.load(open(f))
    rows[(d.get("specimen", "pot"), d["drop_height_mm"])].append(
        (d["peak_force_N"], d["peak_force_stored_N"], d["steps"], d["wall_seconds"], d["contact_duration_s"] or np.nan, f))
for k in sorted(rows):
    a = np.array([r[:5] for r in rows[k]], float)
    print(f"{k[0]:8} {k[1]:5.0f} mm: instantaneous {a[:, 0].mean():.3f} N, stored {a[:, 1].mean():.3f} N, "
          f"steps {a[:, 2].mean():.0f}, wall {a[:, 3].mean():.0f} s, contact {1e3 * np.nanmean(a[:, 4]):.2f} ms ({len(a)} seeds)")
first = [r[5] for r in rows.get(("pot", 350.0), [])]
if first:
    h = pd.read_csv(first[0].replace("summary.json", "force_history.csv"))
    f, t = h.plate_force.to_numpy(), h.t.to_numpy()
    i = int(f.argmax())
    print(f"\n{first[0]}: peak {f[i]:.2f} N at t = {1e3 * t[i]:.3f} ms; stored maximum {h[h.stored == 1].plate_force.max():.2f} N")
    for k in range(max(0, i - 8), min(len(f), i + 9), 2):
        print(f"  t = {1e3 * t[k]:.3f} ms  {f[k]:.2f} N")
