"""All eleven Table 4 effects of each scanned setting beside EDEM's (README, "Beside EDEM"): reads the
scan's per-drop table and prints mean(+1) - mean(-1) per factor, ours and EDEM's.

    .venv/bin/python benchmarks/edem_settings_effects.py [benchmarks/results/edem_settings_table4_runs.csv]
"""
import sys
from pathlib import Path

import numpy as np
import pandas as pd

ROOT = Path(__file__).resolve().parents[1]


def effects(design, y):
    y = np.asarray(y, float)
    return {c: y[design[c].to_numpy() == 1].mean() - y[design[c].to_numpy() == -1].mean() for c in design.columns}


def main(argv):
    runs = pd.read_csv(argv[0] if argv else ROOT / "benchmarks" / "results" / "edem_settings_table4_runs.csv")
    t4 = pd.read_csv(ROOT / "data" / "raw" / "paper" / "table4_pb_design_results.csv").set_index("run")
    design = t4[[f"X{i}" for i in range(1, 12)]]
    rows = [{"setting": "EDEM", **effects(design, t4.impact_force_N)}]
    keys = [k for k in ("formation", "contact", "density", "rolling") if k in runs.columns]
    for setting, g in runs.groupby(keys):
        g = g.set_index("run").loc[t4.index]
        for peak, name in (("peak_force_N", "instantaneous"), ("peak_force_stored_N", "stored")):
            rows.append({"setting": "/".join(map(str, setting)) + f"/{name}", **effects(design, g[peak])})
    print(pd.DataFrame(rows).set_index("setting").round(2).to_string())


if __name__ == "__main__":
    main(sys.argv[1:])
