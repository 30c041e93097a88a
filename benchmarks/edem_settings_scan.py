"""Identify the settings EDEM leaves unstated from the paper's Table 4 alone, then judge them held out
(issue 13, item 3).

    .venv/bin/python benchmarks/edem_settings_scan.py --pot results/dem/packings/n2587-r1.3mm/seed1 \
        [--tables table4] [--jobs 2] [--settings all] [--out benchmarks/results/edem_settings]

A setting is one choice of each convention (the config keys of ``dem``):

* ``formation``: ``2RB`` (bonds below 2 R_B, our default: the count follows X11) or ``paper_count`` (one
  fixed centre distance, found on this packing, that forms the paper's 42 027 bonds at every X11);
* ``contact_while_bonded``: ``hertz`` (bonded spheres also push through Hertz-Mindlin) or ``bond_only``;
* ``density``: ``mass`` (pot mass / sphere volume, our default) or ``bulk`` (Table 1's bulk density);
* ``rolling``: ``capped`` (the rolling-friction torque capped at I |w| / dt per contact, ours) or
  ``uncapped`` (EDEM's constant torque as documented);
* ``peak``: ``instantaneous`` or ``stored`` (the 1e-4 s save grid) - both read from the same drop.

Each setting runs our DEM at the points of the chosen tables (Table 4: the 12 Plackett-Burman runs, at
350 mm) on one packing, and is scored by the RMS of ln(ours / EDEM).  Writes ``<out>_runs.csv`` (one row
per drop) and ``<out>.csv`` (one row per setting and peak: RMS log ratio, the X5, X9, X11 effects of
ours and EDEM's on Table 4, Lenth p-values), and prints the table.  On 2 cores with 2 jobs: about 12 drops
per setting, 10 to 40 s each.
"""
from __future__ import annotations

import argparse
import itertools
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "src"))

SETTINGS = {"formation": ("2RB", "paper_count"), "contact": ("hertz", "bond_only"),
            "density": ("mass", "bulk"), "rolling": ("capped", "uncapped")}


def paper_count_distance(x, radius, target=None):
    """The centre distance (m) below which this packing forms the paper's bond count (bisection)."""
    from potcal.model.pot import PAPER_BONDS, count_bonds
    target = PAPER_BONDS if target is None else target
    lo, hi = 2.0 * radius, 6.0 * radius
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if count_bonds(x, radius, mid, mid) < target else (lo, mid)
    return hi


def _one(job):
    from potcal.dem_stage import dem_parameter_name
    from potcal.model.drop import run_drop
    from potcal.model.pot import read_pot
    pot, factors, values, setting, fd, density = job
    x, radius, info = read_pot(pot)
    info = dict(info, particle_density_kg_m3=density)
    params = {dem_parameter_name(e): float(values[e["symbol"]]) for e in factors}
    t0 = time.perf_counter()
    res = run_drop((x, radius, info), params, 0.35, threads=1, bond_formation_distance=fd,
                   contact_while_bonded=setting["contact"] == "hertz",
                   rolling_torque=setting.get("rolling", "capped"))
    s = res.summary
    return {**setting, "peak_force_N": s["peak_force_N"], "peak_force_stored_N": s["peak_force_stored_N"],
            "restitution": s["restitution"], "bonds_formed": s["bonds_formed"], "steps": s["steps"],
            "seconds": round(time.perf_counter() - t0, 1)}


def main():
    from potcal import edem_reproduction as er
    from potcal.model.pot import Frustum, particle_density, read_pot
    from potcal.screening import main_effects
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pot", required=True, help="a packing folder of the paper pot (particles.csv, pot.json)")
    ap.add_argument("--tables", default="table4", help="comma-separated: table4, table6, table8")
    ap.add_argument("--settings", default="all",
                    help="'all', or ';'-separated formation,contact,density[,rolling] choices, e.g. "
                         "2RB,hertz,mass;paper_count,bond_only,bulk,uncapped (rolling default: capped)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "edem_settings"))
    a = ap.parse_args()
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    factors = cfg["factors"]
    pts = er.published_points(ROOT / "data" / "raw" / "paper", factors)
    pts = pts[pts.table.isin(a.tables.split(","))].reset_index(drop=True)
    x, radius, info = read_pot(a.pot)
    n = len(x)
    fd_count = paper_count_distance(x, radius)
    dens = {"mass": float(info["particle_density_kg_m3"]),
            "bulk": particle_density(n, radius, float(info["mass_kg"]), Frustum(), True)}
    if a.settings == "all":
        combos = list(itertools.product(*SETTINGS.values()))
    else:
        combos = [tuple(t.split(",")) + (("capped",) if len(t.split(",")) == 3 else ())
                  for t in a.settings.split(";")]
    jobs = []
    for combo in combos:
        setting = dict(zip(SETTINGS, combo))
        fd = fd_count if setting["formation"] == "paper_count" else None
        for _, p in pts.iterrows():
            values = {f["symbol"]: float(p[f["symbol"]]) for f in factors}
            jobs.append((a.pot, factors, values, dict(setting, table=p.table, run=int(p.table_run)), fd,
                         dens[setting["density"]]))
    print(json.dumps({"points": len(pts), "settings": len(combos), "drops": len(jobs),
                      "paper_count_distance_mm": round(fd_count * 1e3, 4), "densities_kg_m3": dens}), flush=True)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(a.jobs) as pool:
        rows = list(pool.map(_one, jobs))
    runs = pd.DataFrame(rows).merge(pts[["table", "table_run", "edem_N"]].rename(columns={"table_run": "run"}),
                                    on=["table", "run"])
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    runs.to_csv(f"{out}_runs.csv", index=False)
    score_rows = []
    t4 = pts[pts.table == "table4"]
    coded = t4[[f"{s}_coded" for s in (f["symbol"] for f in factors)]].rename(columns=lambda c: c[:-6])
    edem_eff = main_effects(coded, t4.edem_N.to_numpy()).set_index("factor") if len(t4) == 12 else None
    for combo, g in runs.groupby(list(SETTINGS), sort=False):
        for peak in ("peak_force_N", "peak_force_stored_N"):
            lr = np.log(g[peak] / g.edem_N)
            row = dict(zip(SETTINGS, combo), peak="stored" if "stored" in peak else "instantaneous",
                       rms_log_ratio=float(np.sqrt(np.mean(lr ** 2))), mean_log_ratio=float(lr.mean()),
                       restitution=float(g.restitution.mean()), bonds_min=int(g.bonds_formed.min()),
                       bonds_max=int(g.bonds_formed.max()))
            if edem_eff is not None:
                gg = g[g.table == "table4"].set_index("run").loc[t4.table_run]
                ours = main_effects(coded, gg[peak].to_numpy()).set_index("factor")
                for f in ("X5", "X9", "X11"):
                    row[f"{f}_ours"] = float(ours.loc[f, "effect"])
                    row[f"{f}_ours_p"] = float(ours.loc[f, "lenth_p"])
                    row[f"{f}_edem"] = float(edem_eff.loc[f, "effect"])
            score_rows.append(row)
    scores = pd.DataFrame(score_rows).sort_values("rms_log_ratio")
    scores.to_csv(f"{out}.csv", index=False)
    with pd.option_context("display.width", 200, "display.max_columns", 30):
        print(scores.round(3).to_string(index=False))
    print(json.dumps({"wall_seconds": round(time.perf_counter() - t0, 1)}))


if __name__ == "__main__":
    main()
