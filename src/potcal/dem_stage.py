"""The DEM side of the workflow: packings per replicate seed, one drop per design point and seed,
and the validation of the calibrated model against every measured height.

Design rows carry the factors in the paper's units under their symbols (X1..X11); the factor entries of
the config give each symbol its DEM parameter name and unit, which together are the names the DEM's
drop test takes (``bond_radius`` in ``mm`` -> ``bond_radius_mm``). Conversion to SI happens once, in
:mod:`dem.drop`.
"""

from __future__ import annotations

import math
import re

import numpy as np
import pandas as pd

from .errors import InputError
from .io import read_json, write_csv

UNIT_SUFFIX = {"-": "", "": "", "MPa": "_MPa", "MN/m3": "_MN_per_m3", "mm": "_mm", "GPa": "_GPa", "kPa": "_kPa"}
RUN_ID = re.compile(r"^(?P<point>(?P<stage>[a-z]+)\d+-[0-9a-f]{8})-s(?P<seed>\d+)$")


def dem_parameter_name(entry: dict) -> str:
    unit = entry.get("unit", "-")
    if unit not in UNIT_SUFFIX:
        raise InputError("config", f"a unit among {sorted(UNIT_SUFFIX)}", key=f"factors.{entry['symbol']}.unit",
                         got=unit)
    return entry["name"] + UNIT_SUFFIX[unit]


def point_parameters(row: pd.Series, factor_entries) -> dict:
    """The drop test's parameter set (paper names and units) of one design row."""
    return {dem_parameter_name(e): float(row[e["symbol"]]) for e in factor_entries}


def split_run_id(run_id: str):
    m = RUN_ID.match(run_id)
    if not m:
        raise ValueError(f"not a DEM run id: {run_id}")
    return m["point"], m["stage"], int(m["seed"])


def dem_run_ids(point_ids, seeds):
    return [f"{p}-s{s}" for p in point_ids for s in seeds]


def pack(seed: int, props_json, settings: dict, outdir):
    from dem.pot import build_pot

    props = read_json(props_json)
    mass = props["pot"]["mass_kg"]
    radius = settings.get("particle_radius_mm")
    info = build_pot(outdir, n_particles=int(settings["n_particles"]),
                     radius=None if radius is None else float(radius) * 1e-3, seed=int(seed), mass=mass,
                     use_bulk_density=bool(settings.get("use_bulk_density", False)))
    return info


def simulate_point(design_csv, run_id, pot_dir, factor_entries, settings: dict, target_drop_height_mm, outdir):
    """One drop of one design point on one packing; the outputs of dem.drop plus our run record."""
    from dem import __version__ as engine_version
    from dem.drop import run_drop, write_drop

    point, stage, seed = split_run_id(run_id)
    design = pd.read_csv(design_csv)
    rows = design[design.run_id == point]
    if len(rows) != 1:
        raise KeyError(f"design point {point} is not in {design_csv}")
    row = rows.iloc[0]
    params = point_parameters(row, factor_entries)
    h_mm = float(row["drop_height_mm"]) if "drop_height_mm" in row and not pd.isna(row.get("drop_height_mm")) \
        else float(target_drop_height_mm)
    result = run_drop(pot_dir, params, h_mm * 1e-3, rayleigh_fraction=float(settings["rayleigh_fraction"]),
                      start_gap=float(settings["start_gap_mm"]) * 1e-3, threads=1,
                      scale_bond_radius=bool(settings.get("scale_bond_radius", False)))
    which = "peak_force_N" if settings["peak_force"] == "instantaneous" else "peak_force_stored_N"
    s = result.summary
    s.update({
        "run_id": run_id, "point_id": point, "stage": stage, "seed": seed, "mode": "dem",
        "drop_height_mm": h_mm, "parameters_paper_units": params,
        "impact_force_N": float(s[which]), "impact_force_definition": which,
        "engine_version": engine_version,
    })
    write_drop(result, outdir)
    return s


def gather(design_csv, summaries, responses_csv, observations_csv):
    """Per point: mean, sd and n over replicates (``responses``); per run: one row (``observations``)."""
    design = pd.read_csv(design_csv)
    recs = [read_json(p) for p in summaries]
    obs = pd.DataFrame([{
        "run_id": r["run_id"], "point_id": r.get("point_id", r["run_id"]), "seed": r.get("seed"),
        "impact_force_N": r["impact_force_N"], "restitution": r.get("restitution"),
        "contact_duration_s": r.get("contact_duration_s"), "bonds_broken": r.get("bonds_broken"),
        "source": r.get("source", "dem"),
    } for r in recs])
    missing = sorted(set(design.run_id) - set(obs.point_id))
    if missing:
        raise ValueError(f"no response for design points {missing}")
    agg = obs.groupby("point_id").agg(impact_force_N=("impact_force_N", "mean"),
                                      impact_force_sd=("impact_force_N", "std"),
                                      n_replicates=("impact_force_N", "size"),
                                      restitution=("restitution", "mean")).reset_index()
    src = obs.groupby("point_id").source.first()
    out = design.merge(agg, left_on="run_id", right_on="point_id", how="left").drop(columns=["point_id"])
    out["source"] = out.run_id.map(src)
    full = design.merge(obs, left_on="run_id", right_on="point_id", how="right", suffixes=("", "_run"))
    full = full.drop(columns=["point_id"]).rename(columns={"run_id_run": "dem_run_id"})
    write_csv(out, responses_csv)
    write_csv(full, observations_csv)
    return out, full


def design_validation(optimum_csv, factor_entries, fixed: dict, drop_heights_mm, out_csv):
    """The calibrated model (our optimum, the rest at its average values) at every measured height."""
    from .designs import run_id

    opt = pd.read_csv(optimum_csv).iloc[0]
    params = dict(fixed)
    for e in factor_entries:
        if e["symbol"] in opt.index and not pd.isna(opt[e["symbol"]]):
            params[e["symbol"]] = float(opt[e["symbol"]])
    rows = []
    for i, h in enumerate(sorted(float(v) for v in drop_heights_mm), start=1):
        vals = dict(params, drop_height_mm=h)
        rows.append({"run_id": run_id("val", i, vals), "run": i, **vals})
    df = pd.DataFrame(rows)
    write_csv(df, out_csv)
    return df


def validation_table(val_responses_csv, val_observations_csv, force_summary_csv, restitution_summary_csv, out_csv):
    """Measured against simulated, per observable, specimen and height (the 350 mm pot row is the verification).

    A seedling is simulated as its pot (the paper's premise) unless the sheets give ``shoot_mass_g``.
    Restitution: the whole-pot rebound of the DEM against the measured pot-steel restitution per height.
    """
    val = pd.read_csv(val_responses_csv)
    obs = pd.read_csv(val_observations_csv)
    forces = pd.read_csv(force_summary_csv)
    rest = pd.read_csv(restitution_summary_csv)
    rows = []
    for r in forces.itertuples():
        sims = obs[np.isclose(obs.drop_height_mm, r.drop_height_mm)]
        if sims.empty:
            continue
        sim, sim_sd = float(sims.impact_force_N.mean()), float(sims.impact_force_N.std()) if len(sims) > 1 else math.nan
        rows.append({"observable": "impact_force_N", "specimen": r.specimen, "drop_height_mm": r.drop_height_mm,
                     "measured": r.mean, "measured_sd": r.sd, "measured_n": r.n, "simulated": sim,
                     "simulated_sd": sim_sd, "simulated_n": len(sims),
                     "relative_error_pct": (sim - r.mean) / r.mean * 100.0,
                     # a seedling is simulated as its pot (the paper's premise); shoot_mass_g is not used yet
                     "simulated_as": "pot"})
    for r in rest[rest.pair == "pot-steel"].itertuples():
        sims = obs[np.isclose(obs.drop_height_mm, r.drop_height_mm)].restitution.dropna()
        if sims.empty:
            continue
        rows.append({"observable": "restitution", "specimen": "pot", "drop_height_mm": r.drop_height_mm,
                     "measured": r.mean, "measured_sd": r.sd, "measured_n": r.n, "simulated": float(sims.mean()),
                     "simulated_sd": float(sims.std()) if len(sims) > 1 else math.nan, "simulated_n": len(sims),
                     "relative_error_pct": (float(sims.mean()) - r.mean) / r.mean * 100.0, "simulated_as": "pot"})
    out = pd.DataFrame(rows)
    out["verification"] = (out.observable == "impact_force_N") & (out.specimen == "pot") & \
        np.isclose(out.drop_height_mm, val.drop_height_mm.max())
    write_csv(out, out_csv)
    return out


def runs_table(summaries, out_csv):
    """results/dem/runs.csv: one row per DEM run."""
    rows = []
    for p in summaries:
        r = read_json(p)
        row = {k: r.get(k) for k in ("run_id", "point_id", "stage", "seed", "drop_height_mm", "impact_force_N",
                                     "peak_force_N", "peak_force_stored_N", "contact_duration_s",
                                     "rebound_height_mm", "restitution", "bonds_broken", "wall_seconds",
                                     "engine_version")}
        row.update(r.get("parameters_paper_units", {}))
        rows.append(row)
    df = pd.DataFrame(rows)
    write_csv(df, out_csv)
    return df
