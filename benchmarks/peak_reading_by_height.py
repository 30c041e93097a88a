"""How each reading of the plate force scales with the drop height, against the measured pots (issue 13).

    .venv/bin/python benchmarks/peak_reading_by_height.py [--pot DIR] [--params FILE] [--workdir DIR]
        [--edem-like | --ours] [--label NAME]

Drops one packing (``--pot``; default: packs the paper's pot at seed 1 with the bulk density for
``--edem-like``, the mass-matched density for ``--ours``) at the four measured heights (50, 150, 250,
350 mm) with the parameter set ``--params`` (paper units; default: the EDEM-like study's optimum, X9 0.464
MN/m^3, X11 1.805 mm, the rest at the paper's optimum) under the EDEM-like conventions of
config/edem_like.yaml (``--edem-like``, the default) or today's (``--ours``), two drops at a time.  Prints per
height the instantaneous peak, the stored peak on the drop's own 1e-4 s grid, the stored peak's mean, min
and max over 64 phases of the grid (``potcal.model.drop.stored_peak_over_phases``), and the measured pot
force (data/raw/paper/table2); then, for each reading, the exponent b of F ~ v^b fitted over the heights
(v = sqrt(2 g h)): a linear spring gives 1, Hertz 1.2, the measurement about 0.56.  Writes
benchmarks/results/peak_reading_by_height_<conventions>[_<label>].json (``--label``: a name for a
--params other than the default, e.g. ``plate_yield_0.1MPa``; its drops go to a folder of that name).
Drops already in --workdir are reused.
"""
import argparse
import json
import math
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from potcal.model.drop import PAPER_OPTIMUM, stored_peak_over_phases

ROOT = Path(__file__).resolve().parents[1]
HEIGHTS_MM = (50, 150, 250, 350)
CONVENTIONS = {"edem-like": ["--model", "edem_like", "--bond-formation-distance-mm", "5.12"], "ours": ["--model", "touching_spheres"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--pot", help="packed pot folder (default: pack the paper's pot, seed 1)")
    ap.add_argument("--params", help="parameter file, paper units (default: the EDEM-like optimum)")
    ap.add_argument("--workdir", default="/tmp/peak_reading_by_height", help="where the drops go")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("--edem-like", dest="conventions", action="store_const", const="edem-like")
    g.add_argument("--ours", dest="conventions", action="store_const", const="ours")
    ap.set_defaults(conventions="edem-like")
    ap.add_argument("--label", help="name of this parameter set in the output file and drop folder")
    a = ap.parse_args()
    if a.label is not None and not a.label.replace("_", "").replace(".", "").isalnum():
        ap.error(f"--label {a.label!r}: expected letters, digits, '_' and '.' only")
    work = Path(a.workdir) / a.conventions
    work.mkdir(parents=True, exist_ok=True)
    drops = work / a.label if a.label else work
    drops.mkdir(exist_ok=True)
    py = sys.executable
    pot = a.pot
    if pot is None:
        pot = work / "pot"
        if not (pot / "pot.json").exists():
            subprocess.run([py, "-m", "potcal", "pot", "--seed", "1", "-o", str(pot)]
                           + (["--bulk-density"] if a.conventions == "edem-like" else []), check=True)
    params = a.params
    if params is None:
        params = work / "params.json"
        params.write_text(json.dumps(dict(PAPER_OPTIMUM, bond_stiffness_MN_per_m3=0.464, bond_radius_mm=1.805)))

    def drop(h):
        out = drops / f"drop_{h}mm"
        if not (out / "summary.json").exists():
            subprocess.run([py, "-m", "potcal", "drop", "--pot", str(pot), "--params", str(params),
                            "--drop-height-mm", str(h), "-o", str(out)] + CONVENTIONS[a.conventions],
                           check=True, stdout=subprocess.DEVNULL)
        return out

    with ThreadPoolExecutor(2) as ex:
        outs = list(ex.map(drop, HEIGHTS_MM))
    measured = pd.read_csv(ROOT / "data/raw/paper/table2_impact_force_by_height.csv")
    measured = measured[measured.specimen == "pot"].set_index("drop_height_mm").impact_force_N
    rows = []
    for h, out in zip(HEIGHTS_MM, outs):
        s = json.loads((out / "summary.json").read_text())
        hist = pd.read_csv(out / "force_history.csv")
        mean, lo, hi = stored_peak_over_phases(hist.t_fall.to_numpy(), hist.plate_force.to_numpy())
        rows.append({"drop_height_mm": h, "instantaneous_N": s["peak_force_N"], "stored_N": s["peak_force_stored_N"],
                     "stored_phase_mean_N": mean, "stored_phase_min_N": lo, "stored_phase_max_N": hi,
                     "measured_N": float(measured[h]), "restitution": s["restitution"],
                     "contact_duration_ms": 1e3 * (s["contact_duration_s"] or float("nan")),
                     "steps": s["steps"], "wall_seconds": s["wall_seconds"]})
    df = pd.DataFrame(rows)
    lnv = np.log(np.sqrt(2 * 9.81 * df.drop_height_mm.to_numpy() * 1e-3))
    exponents = {c: float(np.polyfit(lnv, np.log(df[c].to_numpy()), 1)[0])
                 for c in ("instantaneous_N", "stored_N", "stored_phase_mean_N", "stored_phase_min_N", "measured_N")}
    pd.set_option("display.width", 200)
    print(df.round(3).to_string(index=False))
    print("F ~ v^b over the heights:", {k: round(v, 2) for k, v in exponents.items()})
    res = {"conventions": a.conventions, "pot": str(pot), "parameters": json.loads(Path(params).read_text())
           if str(params).endswith(".json") else str(params), "rows": rows, "velocity_exponents": exponents}
    name = a.conventions.replace('-', '_') + (f"_{a.label}" if a.label else "")
    dest = ROOT / "benchmarks/results" / f"peak_reading_by_height_{name}.json"
    dest.write_text(json.dumps(res, indent=1) + "\n")
    print("wrote", dest)


if __name__ == "__main__":
    main()
