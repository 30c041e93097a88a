"""The packing held to the drop's rule (issue 35): does the pot's packing (gravity deposition, pressed and
settled: potcal.model.pot.pack_pot) change what the study measures when its time step or its settling
criterion changes, beyond a third of the seed-to-seed spread?

    .venv/bin/python benchmarks/dem/packing_convergence.py [--seeds 1 2 3] [--jobs 2]
        [--out benchmarks/results/packing_convergence.json]

Each variant packs the default pot (config/config.yaml: its shape from data/raw/pots.csv, 1.3 mm spheres at the
paper's solid fraction, bulk density) on every seed, counts its bonds at the default formation distance, and
drops it at the centre of the design at 350 and 50 mm at the study's step.  A packing is a random process: one
seed packed with another step is another packing, not the same one more accurately, so a variant is compared by
the mean over its seeds against the default's, in units of the default's seed-to-seed SD; with n seeds a shift
below about sqrt(2/n) SD cannot be told from chance, which the output states with each comparison.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "src"))

VARIANTS = {
    "default": {"dt_fraction": 0.3, "settle_rms_speed": 2.0e-3},
    "half_step": {"dt_fraction": 0.15, "settle_rms_speed": 2.0e-3},
    "larger_step": {"dt_fraction": 0.5, "settle_rms_speed": 2.0e-3},
    "looser_settling": {"dt_fraction": 0.3, "settle_rms_speed": 4.0e-3},
}
HEIGHTS_MM = (350.0, 50.0)


def one(job):
    import numba
    numba.set_num_threads(1)
    from potcal import dem_stage
    from potcal.model.drop import run_drop
    from potcal.model.pot import count_bonds, frustum_from_properties, pack_pot, particle_density
    from potcal.timestep import resolve

    cfg = job["cfg"]
    settings, factors = cfg["dem"], cfg["factors"]
    props = json.loads(Path(job["properties"]).read_text())
    frustum = frustum_from_properties(props["pot"])
    from potcal.model.pot import particle_count
    radius = float(settings["particle_radius_mm"]) * 1e-3
    n = particle_count(radius, frustum)
    t0 = time.perf_counter()
    x, info = pack_pot(n, radius, job["seed"], frustum=frustum, **VARIANTS[job["variant"]])
    pack_s = time.perf_counter() - t0
    info["particle_density_kg_m3"] = particle_density(n, radius, props["pot"]["mass_kg"], frustum,
                                                      bool(settings["use_bulk_density"]))
    fd = float(settings["bond_formation_distance_mm"]) * 1e-3
    bonds = int(count_bonds(x, radius, 0.5 * fd, fd))
    fraction, _ = resolve(settings, factors, ROOT / settings["time_step_study"])
    params = {**{dem_stage.dem_parameter_name(f): 0.5 * (f["low"] + f["high"]) for f in factors},
              **dem_stage.model_extras(settings)}
    drops = {}
    for h in HEIGHTS_MM:
        s = run_drop((x, radius, info), params, h * 1e-3, rayleigh_fraction=fraction, threads=1,
                     start_gap=float(settings["start_gap_mm"]) * 1e-3, **dem_stage.model_conventions(settings)).summary
        drops[f"{h:g}"] = {k: s[k] for k in ("peak_force_stored_N", "restitution", "contact_duration_s")}
    return {"variant": job["variant"], "seed": job["seed"], "packing_fraction": info["packing_fraction"],
            "settled": info["settled"], "press_cycles": info["press_cycles"], "steps": info["deposition_steps"],
            "packing_seconds": pack_s, "bonds": bonds, "drops": drops}


def compare(rows):
    """Per variant and observable: its mean over seeds, the shift from the default's mean in units of the
    default's seed SD, and the shift below which n seeds cannot tell (sqrt(2/n) SD)."""
    def observables(r):
        out = {"packing_fraction": r["packing_fraction"], "bonds": r["bonds"]}
        for h, d in r["drops"].items():
            for k, v in d.items():
                if v is not None:
                    out[f"{k}@{h}mm"] = v
        return out
    table = {}
    base = [observables(r) for r in rows if r["variant"] == "default"]
    for variant in VARIANTS:
        mine = [observables(r) for r in rows if r["variant"] == variant]
        if not mine:
            continue
        entry = {"seconds_per_packing": float(np.mean([r["packing_seconds"] for r in rows if r["variant"] == variant])),
                 "steps_per_packing": float(np.mean([r["steps"] for r in rows if r["variant"] == variant])),
                 "observables": {}}
        for key in base[0]:
            b = np.array([o[key] for o in base if key in o], float)
            m = np.array([o[key] for o in mine if key in o], float)
            sd = float(np.std(b, ddof=1)) if b.size > 1 else math.nan
            entry["observables"][key] = {
                "mean": float(np.mean(m)), "default_mean": float(np.mean(b)), "default_sd": sd,
                "relative_sd": sd / abs(float(np.mean(b))) if b.size > 1 else math.nan,
                "relative_shift": float(np.mean(m) / np.mean(b) - 1.0),
                "shift_in_sd": float((np.mean(m) - np.mean(b)) / sd) if sd > 0 else math.nan,
                "resolvable_shift_in_sd": math.sqrt(2.0 / max(len(m), 1))}
        table[variant] = entry
    return table


def pooled_spread():
    """The seed-to-seed relative SD the time-step study pooled over its points and heights (more packings and
    cases than three seeds here give), where its result file is present."""
    path = ROOT / "benchmarks" / "results" / "timestep_convergence.json"
    if not path.exists():
        return None
    study = json.loads(path.read_text())
    return {k: v["pooled_relative_sd"] for k, v in study["seed_spread"].items()}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--configfile", default=str(ROOT / "config" / "config.yaml"))
    ap.add_argument("--properties", default=str(ROOT / "results" / "properties" / "properties.json"))
    ap.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "packing_convergence.json"))
    args = ap.parse_args(argv)
    from dem.atomic import write_text
    cfg = yaml.safe_load(Path(args.configfile).read_text())
    jobs = [{"cfg": cfg, "properties": args.properties, "seed": s, "variant": v} for v in args.variants
            for s in args.seeds]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        rows = list(pool.map(one, jobs))
    for r in rows:
        print(json.dumps(r), flush=True)
    out = {"variants": {v: VARIANTS[v] for v in args.variants}, "seeds": args.seeds, "runs": rows,
           "comparison": compare(rows), "pooled_seed_spread": pooled_spread()}
    write_text(args.out, json.dumps(out, indent=1, allow_nan=True) + "\n")
    for v, e in out["comparison"].items():
        print(v, f"{e['seconds_per_packing']:.0f} s", {k: round(o["shift_in_sd"], 2) for k, o in e["observables"].items()})


if __name__ == "__main__":
    main()
