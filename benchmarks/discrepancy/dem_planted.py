"""Planted in the DEM at the paper's resolution (issue 36, item 6), on demand: the DEM candidate stage run blind on
sheets written from DEM drops of the study's pot with an effect switched on, and on sheets with nothing planted.

A case plants a physical candidate (a setting of the drop) and/or a measurement one (the virtual sensor read off
the planted pot's stored plate contacts) into the study's calibrated model on packing seed 2; its "measured"
mean forces are those drops with the shipped sheets' standard errors as noise (one seeded draw per data set),
and its measured rebound is the planted pot's at the calibration height.  The stage, as the workflow runs it
on packing seed 1 (recalibrated to the data set's force and rebound, every candidate of the catalogue dropped
over its range, scored on held-out heights), must name what was planted; a null data set plants nothing (the
model on packing seed 2) and must name nothing.

Before any stage runs, each candidate's largest effect over its range is read off a finished study's candidate
design (results/discrepancy/dem/design.csv): a candidate whose effect nowhere reaches three standard errors of
the data cannot be planted at a detectable magnitude (the issue's condition), and is reported so, not run.

    .venv/bin/python benchmarks/discrepancy/dem_planted.py [RESULTS] [--datasets 10] [--cases plate,scan,pair,null]
        [--json benchmarks/discrepancy/results/dem_planted.json] [--first K]

``--first K`` extends a run: it keeps each case's data sets 0 to K-1 from the JSON and runs K onwards (the
data sets' noise is seeded by their number, so five and then five more are the ten of one run).

Needs a finished default study in RESULTS (default results/). Cost: about 70 drops per data set and up to 6
rounds of refinement drops (5-6 min with 2 workers on the 2-core machine, beside other jobs), so the issue's 10
data sets per case take about an hour a case. The JSON is written after every data set.
"""
from __future__ import annotations

import argparse
import glob
import json
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

# the truth and the recalibration drop in this process before the stage forks its workers: numba's OpenMP layer
# does not survive a fork (the child is killed), its workqueue layer does; one thread a drop either way
os.environ.setdefault("NUMBA_THREADING_LAYER", "workqueue")
ROOT = Path(__file__).resolve().parents[2]
DETECTABLE_SE = 3.0      # a planted effect must move ln F by this many standard errors at some height
# the planted values: inside each range (a value at its edge is reported implausible, not named) where the effect is
# clear on the default study (design.csv: a 1 MPa plate limit moves the 150 mm force by 11 standard errors)
CASES = {
    "plate": {"physical": ("plate_yield_pressure", 0.5)},
    "scan": {"measurement": ("sensor_scan_rate", 20.0)},
    "pair": {"physical": ("plate_yield_pressure", 0.5), "measurement": ("sensor_scan_rate", 20.0)},
    "null": {},
}


def study_inputs(results: Path):
    from potcal.calibration import resolve_yield_pressure, with_fits
    from potcal.config_files import read_config_file
    from potcal.timestep import resolve
    cfg = read_config_file(ROOT / "config" / "config.yaml")
    fits = [json.loads(Path(p).read_text()) for p in sorted(glob.glob(str(results / "dem" / "fits" / "*.json")))]
    settings = with_fits(resolve_yield_pressure(cfg["dem"], cfg["factors"]), fits)
    settings["rayleigh_fraction"] = resolve(cfg["dem"], cfg["factors"], ROOT / cfg["dem"]["time_step_study"])[0]
    verification = None
    for path in sorted(glob.glob(str(results / "dem" / "runs" / "*-s1" / "summary.json"))):
        rec = json.loads(Path(path).read_text())
        if rec.get("stage") == "val" and rec.get("drop_height_mm") == cfg["target"]["drop_height_mm"] \
                and not rec.get("added_mass_g"):
            verification = rec
    if verification is None:
        sys.exit(f"{results}/dem/runs: no verification run of seed 1 (run the default study first)")
    packings = {int(Path(p).name[4:]): str(p) for p in sorted((results / "dem" / "packings").glob("*/seed*"))}
    return cfg, settings, verification["parameters_paper_units"], packings


def largest_effects(results: Path, se_by_height):
    """{candidate: its largest |ln F - ln F_baseline| over its design and the heights, in standard errors}, from a
    finished study's candidate design (the baseline: the design's points that equal the calibrated model)."""
    import pandas as pd
    design = pd.read_csv(results / "discrepancy" / "dem" / "design.csv")
    verdict = json.loads((results / "discrepancy" / "dem" / "verdict.json").read_text())
    base = np.log(verdict["baseline_force_N"])
    s = np.asarray(verdict["log_standard_error"])
    out = {}
    for name, g in design.groupby("candidate"):
        if "+" in name:          # a pair's design (the measurement read off a physical point's contacts)
            continue
        cols = [f"force_{h:g}mm_N" for h in verdict["heights_mm"]]
        dev = np.abs(np.log(g[cols].to_numpy(float)) - base) / s
        out[name] = float(dev.max())
    return out


def truth(model_params, settings, packing, heights, cal, case):
    """The planted pot's mean force per height (as the mat would read it) and its rebound at the calibration
    height (:func:`potcal.discrepancy.dem_candidates.planted_truth`)."""
    from potcal.discrepancy import dem_candidates as dc
    physical = (dc.BY_NAME[case["physical"][0]], case["physical"][1]) if "physical" in case else None
    measurement = (dc.BY_NAME[case["measurement"][0]], case["measurement"][1]) if "measurement" in case else None
    return dc.planted_truth(model_params, settings, packing, heights, cal, physical, measurement)


def blind_stage(model_params, settings, packing, heights, cal, y, e_target, s, workers, n_grid=3,
                n_grid_measurement=17, refinement_rounds=3):
    """The stage as the workflow runs it, told only the data set's means and rebound."""
    from potcal.discrepancy import dem_candidates as dc
    model = dc.Model(dict(model_params), settings, packing, heights, heights[cal], float(y[cal]), float(e_target))
    jac = dc.baseline_jacobian(model)
    calibrated, _, _, _ = dc.recalibrate(model, dict(model_params), jac)
    model = dc.Model(calibrated, settings, packing, heights, heights[cal], float(y[cal]), float(e_target))
    base, contacts = [], {}
    for h in heights:
        f, _, c, _ = dc._drop(model, calibrated, h)
        base.append(f)
        contacts[h] = c
    d = dc.design_and_score(model, contacts, y, s, cal, np.log(base), dc.CANDIDATES, n_grid=n_grid,
                            n_grid_measurement=n_grid_measurement, refinement_rounds=refinement_rounds,
                            workers=workers)
    return dict(dc.name_cause(d["rows"], d["baseline"]), refinement_rounds=d["rounds"]), d["rows"]


def expected(case):
    names = sorted(v[0] for k, v in case.items() if k in ("physical", "measurement"))
    return "+".join(names) if names else None


def write(report, path: Path):
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(report, indent=1, default=float) + "\n")
    os.replace(tmp, path)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("results", nargs="?", default="results")
    ap.add_argument("--datasets", type=int, default=10)
    ap.add_argument("--first", type=int, default=0,
                    help="start at this data set, keeping the earlier ones of each case from --json (extends a run)")
    ap.add_argument("--cases", default=",".join(CASES))
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--design-points", type=int, default=None,
                    help="design points per candidate (default: config discrepancy.dem_design_points)")
    ap.add_argument("--json", default=str(ROOT / "benchmarks" / "discrepancy" / "results" / "dem_planted.json"))
    a = ap.parse_args(argv)
    from potcal.discrepancy import dem_candidates as dc

    results = Path(a.results)
    cfg, settings, params, packings = study_inputs(results)
    heights, _, se, _ = dc.measured_means(ROOT / cfg["raw_dir"], "pot", cfg["discrepancy"]["assumed_trial_cv"])
    cal = int(np.argmin([abs(h - cfg["target"]["drop_height_mm"]) for h in heights]))
    effects = largest_effects(results, se)
    n_grid = a.design_points or int(cfg["discrepancy"]["dem_design_points"])
    n_meas = int(cfg["discrepancy"]["dem_measurement_design_points"])
    rounds = int(cfg["discrepancy"]["dem_refinement_rounds"])
    report = {"design_points": n_grid, "measurement_design_points": n_meas, "refinement_rounds": rounds, "heights_mm": heights, "log_standard_error": se.tolist(), "detectable_in_se": DETECTABLE_SE,
              "largest_effect_in_se": effects,
              "not_plantable": sorted(n for n, v in effects.items() if v < DETECTABLE_SE),
              "cases": {}, "machine": f"{platform.machine()}, {os.cpu_count()} cores"}
    old = json.loads(Path(a.json).read_text()) if a.first and Path(a.json).exists() else {}
    earlier, earlier_s = old.get("cases", {}), float(old.get("seconds", 0.0))
    report["cases"] = dict(earlier)
    t0 = time.perf_counter()
    for name in a.cases.split(","):
        case = CASES[name]
        print(f"{name}: the planted pot's drops", flush=True)
        y_true, e_true = truth(params, settings, packings[2], heights, cal, case)
        runs = [r for r in earlier.get(name, {}).get("runs", []) if r["dataset"] < a.first]
        if len(runs) != a.first and a.first:
            sys.exit(f"{a.json}: case {name} has {len(runs)} data sets below --first {a.first}, expected {a.first}")
        for k in range(a.first, a.datasets):
            z = np.random.default_rng(1000 + k).standard_normal(len(heights))
            y = y_true * np.exp(se * z)
            verdict, rows = blind_stage(params, settings, packings[1], heights, cal, y, e_true, se, a.workers,
                                        n_grid, n_meas, rounds)
            named = verdict.get("cause") if verdict["verdict"] == "named" else None
            ok = (named is None) if expected(case) is None else (named == expected(case))
            runs.append({"dataset": k, "verdict": verdict["verdict"], "named": named,
                         "theta": verdict.get("theta"), "theta_bound": verdict.get("theta_bound"),
                         "refinement_rounds": verdict["refinement_rounds"],
                         "evidence_nats": verdict.get("evidence_nats"),
                         "nearest": verdict.get("nearest"), "correct": ok,
                         "best": [{k: r.get(k) for k in ("candidate", "theta", "theta_at_range_edge", "theta_bound", "evidence_nats",
                                                          "chi2", "dof", "gof_p", "named_if_best")} for r in rows[:3]]})
            print(f"{name} #{k}: {verdict['verdict']} {named or ''} (nearest {verdict.get('nearest')}); "
                  f"{'correct' if ok else 'WRONG'}; {time.perf_counter() - t0:.0f} s", flush=True)
            # written after every data set, so that a run cut short keeps what it measured
            report["cases"][name] = {"planted": case, "expected": expected(case), "truth_force_N": y_true.tolist(),
                                     "truth_restitution": e_true, "datasets": len(runs),
                                     "correct": sum(r["correct"] for r in runs), "runs": runs}
            report["seconds"] = earlier_s + time.perf_counter() - t0
            write(report, Path(a.json))
    for name, c in report["cases"].items():
        print(f"{name}: {c['correct']} of {c['datasets']} correct")
    print("not plantable at a detectable magnitude:", ", ".join(report["not_plantable"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
