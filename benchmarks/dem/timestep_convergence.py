"""The time step by measured convergence (issue 35): the default model's drop at every measured height and at
the centre and corners of the design, from a small fraction of the Rayleigh step up to the stability limit;
each observable's Richardson-extrapolated reference, its observed order, the error of each step against it,
and the largest step whose every observable everywhere is within tolerance of it.

    .venv/bin/python benchmarks/dem/timestep_convergence.py [--configfile config/config.yaml]
        [--packings results/dem/packings/nfill-r1.3mm-bulk] [--sweep-seeds 1 2] [--spread-seeds 1 2 3]
        [--jobs 2] [--cache benchmarks/dem/results/timestep_convergence_runs]
        [--out benchmarks/results/timestep_convergence.json]

The packings are the workflow's (``snakemake --cores 2 results/dem/packings/<tag>/seed<k>/particles.csv``).
Every drop is one job with its own JSON in ``--cache`` (kept: a rerun computes only what is missing, and a
change of the code or of the model's settings is another cache entry); two run at a time by default.

The rule (``potcal.timestep.analyse``): an observable's tolerance is a third of its seed-to-seed spread (the relative
standard deviation over the ``--spread-seeds`` packings at the paper's 1 % step, pooled as the root mean square
over the points and heights), and never more than 0.5 %; the default step is the largest tested fraction of
the Rayleigh step at which, and at every smaller one, every observable of every point, height and packing is
within its tolerance of its reference.  The workflow reads ``default_rayleigh_fraction`` from the output when
``dem.rayleigh_fraction`` is null (potcal.timestep).

Observables: the peak plate force on the paper's 1e-4 s save grid (the study's impact force) and the
instantaneous one, the whole pot's restitution, the contact's duration.  References: from the three smallest
fractions f, 2f, 4f, y0 = y(f) - (y(2f) - y(f)) / (2^p - 1) with the order p = log2((y(4f) - y(2f)) / (y(2f) -
y(f))) when that is a clean order (0.5 <= p <= 4), else y(f) with |y(2f) - y(f)| as its uncertainty.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import platform
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "src"))

from potcal.dem_stage import PEAK_FORCE_KEYS  # noqa: E402
from potcal.timestep import OBSERVABLES, PAPER_FRACTION, analyse  # noqa: E402

SWEEP = (0.0025, 0.005, 0.01, 0.02, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4)
# the points: coded levels (-1 low, 0 centre, +1 high) of the factors; unlisted factors at 0
POINTS = {
    "centre": {},
    "all_low": "low",
    "all_high": "high",
    # the stiffest bonds and contacts with the least damping, friction and strength, and the reverse
    "stiff_bonds_low_rest": {"X2": 1, "X9": 1, "X11": 1, "X1": -1, "X3": -1, "X4": -1, "X5": -1, "X6": -1, "X7": -1,
                             "X8": -1, "X10": -1},
    "soft_bonds_high_rest": {"X2": -1, "X9": -1, "X11": -1, "X1": 1, "X3": 1, "X4": 1, "X5": 1, "X6": 1, "X7": 1,
                             "X8": 1, "X10": 1},
}
# and the study's calibrated model near its optimum: the configuration's first named point (the paper's optimum:
# its factors as named, the rest at the centre), at every height, as the validation drops it
OPTIMUM = "optimum"
# the reference fractions are swept at the centre only down to SWEEP[0]; elsewhere from CORNER_SMALLEST
CORNER_SMALLEST = 0.005
CORNERS = ("all_low", "all_high", "stiff_bonds_low_rest", "soft_bonds_high_rest")


def coded_levels(point, factors, named=None):
    if point == OPTIMUM:
        return {f["symbol"]: (0.0 if f["symbol"] not in (named or {}) else
                              (named[f["symbol"]] - 0.5 * (f["low"] + f["high"])) / (0.5 * (f["high"] - f["low"])))
                for f in factors}
    spec = POINTS[point]
    if spec == "low":
        return {f["symbol"]: -1.0 for f in factors}
    if spec == "high":
        return {f["symbol"]: 1.0 for f in factors}
    return {f["symbol"]: float(spec.get(f["symbol"], 0.0)) for f in factors}


def physical_values(point, factors, named=None):
    levels = coded_levels(point, factors, named)
    return {f["symbol"]: 0.5 * (f["low"] + f["high"]) + levels[f["symbol"]] * 0.5 * (f["high"] - f["low"])
            for f in factors}


def drop_job(job):
    """One drop in a worker process: the observables of the run's summary, or why it did not run."""
    import numba
    numba.set_num_threads(1)
    from dem.errors import BlowUpError, ScenarioError
    from potcal import dem_stage
    from potcal.model.drop import run_drop

    settings, factors = job["settings"], job["factors"]
    values = physical_values(job["point"], factors, job.get("named"))
    params = {**{dem_stage.dem_parameter_name(f): values[f["symbol"]] for f in factors},
              **dem_stage.model_extras(settings)}
    t0 = time.perf_counter()
    try:
        res = run_drop(job["packing"], params, job["height_mm"] * 1e-3, rayleigh_fraction=job["fraction"],
                       start_gap=float(settings["start_gap_mm"]) * 1e-3, threads=1,
                       scale_bond_radius=bool(settings.get("scale_bond_radius", False)),
                       label=f"{job['point']} {job['height_mm']:g} mm s{job['seed']} f{job['fraction']:g}",
                       **dem_stage.model_conventions(settings))
    except (ScenarioError, BlowUpError) as exc:
        return {**_public(job), "status": f"{type(exc).__name__}: {exc}", "wall_seconds": time.perf_counter() - t0}
    s = res.summary
    return {**_public(job), "status": "ok", **{k: s[k] for k in OBSERVABLES},
            "steps": s["steps"], "time_step_s": s["time_step_s"], "stability_limit_s": s["stability_limit_s"],
            "rayleigh_time_step_s": s["rayleigh_time_step_s"], "bonds_broken": s["bonds_broken"],
            "wall_seconds": s["wall_seconds"]}


def _public(job):
    return {k: job[k] for k in ("point", "height_mm", "seed", "fraction")}


def drop_code_sha256():
    """The hash of the code that computes a drop (the engine and the pot model, their syntax trees without
    docstrings: provenance.source_digest), the cache's key: the workflow's glue may change meanwhile."""
    from potcal.provenance import source_digest
    h = hashlib.sha256()
    for top in ("src/dem", "src/potcal/model"):
        for f in sorted((ROOT / top).rglob("*.py")):
            h.update(str(f.relative_to(ROOT)).encode() + b"\0" + source_digest(f.read_bytes()) + b"\0")
    return h.hexdigest()


def job_key(job, code_hash):
    """The cache key of a drop: what it reads of the settings (the model's conventions and extras, the start
    gap, the bond radius's scaling), its point, height, packing and fraction, the factors and the code."""
    from potcal import dem_stage
    st = job["settings"]
    used = {"conventions": {k: v for k, v in dem_stage.model_conventions(st).items()}, "extras": dem_stage.model_extras(st),
            "start_gap_mm": st["start_gap_mm"], "scale_bond_radius": bool(st.get("scale_bond_radius", False))}
    key = {**_public(job), "packing": job["packing"], "settings": used, "factors": job["factors"], "code": code_hash}
    if "named" in job:
        key["named"] = job["named"]
    blob = json.dumps(key, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:20]


def model_settings(cfg):
    """The ``dem`` settings the drops use (the configuration's, as the workflow passes them)."""
    return dict(cfg["dem"])


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--configfile", default=str(ROOT / "config" / "config.yaml"))
    ap.add_argument("--packings", default=None, help="folder with seed<k>/ packings (default: the workflow's)")
    ap.add_argument("--sweep-seeds", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--spread-seeds", type=int, nargs="+", default=[1, 2, 3])
    ap.add_argument("--heights-mm", type=float, nargs="+", default=None, help="default: every height of impacts.csv")
    ap.add_argument("--points", nargs="+", default=list(POINTS) + [OPTIMUM], choices=list(POINTS) + [OPTIMUM])
    ap.add_argument("--fractions", type=float, nargs="+", default=list(SWEEP))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--cache", default=str(ROOT / "benchmarks" / "dem" / "results" / "timestep_convergence_runs"))
    ap.add_argument("--out", default=str(ROOT / "benchmarks" / "results" / "timestep_convergence.json"))
    args = ap.parse_args(argv)

    from dem.atomic import write_text
    from potcal.layout import packing_tag
    from potcal.sheets import read_raw_dir

    cfg = yaml.safe_load(Path(args.configfile).read_text())
    settings = model_settings(cfg)
    factors = cfg["factors"]
    packings = Path(args.packings) if args.packings else ROOT / "results" / "dem" / "packings" / packing_tag(settings)
    seeds = sorted(set(args.sweep_seeds) | set(args.spread_seeds))
    for s in seeds:
        if not (packings / f"seed{s}" / "particles.csv").exists():
            sys.exit(f"{packings}/seed{s}/particles.csv is missing: pack it first (snakemake --cores 2 "
                     f"{packings}/seed{s}/particles.csv)")
    heights = args.heights_mm or sorted(float(h) for h in read_raw_dir(str(ROOT / cfg["raw_dir"]))["impacts"]
                                        .drop_height_mm.unique())
    target_h = float(cfg["target"]["drop_height_mm"])
    named = (cfg.get("optimisation", {}).get("named_points") or [{}])[0].get("values", {})
    code_hash = drop_code_sha256()
    jobs = []
    for point in args.points:
        for h in heights:
            for seed in seeds:
                fr = [f for f in args.fractions if seed in args.sweep_seeds and
                      (point == "centre" or f >= CORNER_SMALLEST)]
                if seed in args.spread_seeds and PAPER_FRACTION not in fr:
                    fr.append(PAPER_FRACTION)
                for f in fr:
                    job = {"point": point, "height_mm": float(h), "seed": seed, "fraction": f,
                           "packing": str(packings / f"seed{seed}"), "settings": settings, "factors": factors}
                    if point == OPTIMUM:
                        job["named"] = named
                    jobs.append(job)
    cache = Path(args.cache)
    cache.mkdir(parents=True, exist_ok=True)
    rows, todo = [], []
    for job in jobs:
        path = cache / f"{job_key(job, code_hash)}.json"
        if path.exists():
            rows.append(json.loads(path.read_text()))
        else:
            todo.append((job, path))
    todo.sort(key=lambda jp: jp[0]["fraction"], reverse=True)   # the cheap ones first
    print(f"{len(rows)} drops cached, {len(todo)} to run, {args.jobs} at a time", flush=True)
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        futures = {pool.submit(drop_job, job): path for job, path in todo}
        for k, fut in enumerate(as_completed(futures), start=1):
            row = fut.result()
            write_text(futures[fut], json.dumps(row) + "\n")
            rows.append(row)
            print(f"[{k}/{len(todo)} {time.perf_counter() - t0:.0f} s] {json.dumps(row)}", flush=True)
    # the rule: the drops the study makes, each where it makes them: the design's corners and centre at the
    # calibration's height, the centre and the optimum at every measured height; its observables: the impact
    # force as dem.peak_force defines it, the restitution and the contact duration
    force = PEAK_FORCE_KEYS[settings["peak_force"]]
    rule_observables = tuple(o for o in OBSERVABLES if o in (force, "restitution", "contact_duration_s"))
    rule_cases = {(p, target_h) for p in args.points} | {(p, float(h)) for p in ("centre", OPTIMUM) for h in heights}
    out = analyse(rows, set(args.spread_seeds), rule_cases=rule_cases, rule_observables=rule_observables)
    out.update({"model": {k: settings[k] for k in sorted(settings) if k not in ("seeds", "rayleigh_fraction")},
                "factors": [{k: f[k] for k in ("symbol", "name", "unit", "low", "high")} for f in factors],
                "points": {p: coded_levels(p, factors, named) for p in args.points}, "heights_mm": heights,
                "target_drop_height_mm": target_h,
                "sweep_seeds": args.sweep_seeds, "spread_seeds": args.spread_seeds, "code_sha256": code_hash,
                "machine": {"node": platform.node(), "processor": platform.processor() or platform.machine(),
                            "cpus": os.cpu_count(), "python": platform.python_version()},
                "drops": len(rows), "drop_seconds": float(sum(r["wall_seconds"] for r in rows))})
    write_text(args.out, json.dumps(out, indent=1, allow_nan=True) + "\n")
    print(json.dumps({k: out[k] for k in ("default_rayleigh_fraction", "tolerance", "paper_step_error",
                                          "observed_order_median")}, indent=1))


if __name__ == "__main__":
    main()
