"""The DEM side of the workflow: packings per replicate seed, one drop per design point and seed,
and the validation of the calibrated model against every measured height.

Design rows carry the factors in the paper's units under their symbols (X1..X11); the factor entries of
the config give each symbol its DEM parameter name and unit, which together are the names the DEM's
drop test takes (``bond_radius`` in ``mm`` -> ``bond_radius_mm``). Conversion to SI happens once, in
:mod:`potcal.model.drop`; the one exception is a validation point's ``added_mass_g`` (a seedling's mean shoot
mass), converted to kg where :func:`simulate_point` hands it to ``run_drop``.
"""

from __future__ import annotations

import json
import logging
import math
import os
import shutil
from pathlib import Path

import numpy as np
import pandas as pd

from .errors import InputError
from .io import read_json, write_csv
from .layout import dem_run_id, point_id, split_run_id

# config dem.peak_force -> the drop summary's key that is the run's impact force
PEAK_FORCE_KEYS = {"instantaneous": "peak_force_N", "stored": "peak_force_stored_N",
                   "stored_phase_mean": "peak_force_stored_phase_mean_N"}


def dem_parameter_name(entry: dict) -> str:
    """The drop-test key of a config factor entry (name and unit: ``bond_radius``, ``mm`` ->
    ``bond_radius_mm``), from the model's parameter table (potcal/model/params.py)."""
    from .model.params import parameter_key
    try:
        return parameter_key(entry["name"], entry.get("unit", "-"))
    except ValueError as exc:
        raise InputError("config", "a parameter of the pot model (potcal/model/params.py)",
                         key=f"factors.{entry['symbol']}.name", got=str(exc)) from None


def point_parameters(row: pd.Series, factor_entries) -> dict:
    """The drop test's parameter set (paper names and units) of one design row."""
    return {dem_parameter_name(e): float(row[e["symbol"]]) for e in factor_entries}


def model_conventions(settings: dict) -> dict:
    """``run_drop``'s keywords for the conventions EDEM leaves unstated (config ``dem``; mm -> m here, once).

    A key absent from ``settings`` takes ``run_drop``'s own default (the touching-sphere conventions: bonds
    below 2 R_B, Hertz between bonded spheres, the capped rolling torque), not the configuration's: the
    workflow always passes the schema-filled ``dem`` section, so this only matters to a caller with a
    partial dict."""
    fd = settings.get("bond_formation_distance_mm")
    return {"bond_formation_distance": None if fd is None else float(fd) * 1e-3,
            # a distance fitted to dem.bond_count was measured on the packing itself: not scaled again
            "scale_formation_distance": settings.get("bond_count") is None,
            "contact_while_bonded": bool(settings.get("contact_while_bonded", True)),
            "rolling_torque": settings.get("rolling_friction_torque", "capped"),
            "plate_material": plate_material(settings)}


# the parameters beyond the paper's eleven that config ``dem`` may set for every run (paper units)
EXTRA_PARAMETERS = ("bond_compressive_strength_MPa", "bond_unloading_stiffness_ratio", "yield_pressure_pot_steel_MPa")


def model_extras(settings: dict) -> dict:
    """The parameters beyond the paper's eleven that config ``dem`` sets for every run (paper units, as the
    drop test's parameter set names them): the bonds' compressive strength, their unloading stiffness
    ratio and the pot-plate contact's limiting pressure, each absent when null (off)."""
    extras = {}
    for key in EXTRA_PARAMETERS:
        if settings.get(key) is not None:
            extras[key] = float(settings[key])
    return extras


def plate_material(settings: dict):
    """The plate's material in SI from config ``dem.plate`` (MPa -> Pa here, once); None: the paper's steel."""
    plate = settings.get("plate")
    if plate is None:
        return None
    return {"density": float(plate["density_kg_m3"]), "shear_modulus": float(plate["shear_modulus_MPa"]) * 1e6,
            "poisson": float(plate["poisson_ratio"])}


# the keys of config ``dem`` that :func:`pack` reads (the workflow passes these alone, so that a change of any
# other, the time step or a bond law, does not repack)
PACKING_KEYS = ("n_particles", "particle_radius_mm", "use_bulk_density")


def pack(seed: int, props_json, settings: dict, outdir):
    """One replicate pot in the measured pot's shape and mass (properties.json, from pots.csv); the
    sphere count and radius from config ``dem`` (a null count: the pot filled at the paper's solid
    fraction; mm -> m here, once)."""
    from .model.pot import build_pot, frustum_from_properties

    props = read_json(props_json)
    mass = props["pot"]["mass_kg"]
    radius = settings.get("particle_radius_mm")
    n = settings.get("n_particles")
    info = build_pot(outdir, n_particles=None if n is None else int(n),
                     radius=None if radius is None else float(radius) * 1e-3, seed=int(seed), mass=mass,
                     use_bulk_density=bool(settings.get("use_bulk_density", False)),
                     frustum=frustum_from_properties(props["pot"]))
    logging.getLogger(__name__).info(
        "packing seed %s: %d spheres of %.4g mm, solid fraction %.4f, %.1f s wall", seed, info["n_particles"],
        info["radius_mm"], info["packing_fraction"], info["packing_seconds"])
    return info


def added_mass_g(row) -> float:
    """The added mass (g) of a design row: its ``added_mass_g``, 0 where the column is absent or empty."""
    if "added_mass_g" not in row.index or pd.isna(row["added_mass_g"]):
        return 0.0
    m = float(row["added_mass_g"])
    if not (math.isfinite(m) and m >= 0.0):
        raise ValueError(f"added_mass_g of design point {row.get('run_id')}: expected a mass >= 0 g, got {m!r}")
    return m


def drop_height_mm(row, target_drop_height_mm) -> float:
    """The drop height (mm) of a design row: its ``drop_height_mm``, else the target's (the calibration's)."""
    if "drop_height_mm" in row.index and not pd.isna(row.get("drop_height_mm")):
        return float(row["drop_height_mm"])
    return float(target_drop_height_mm)


def drop_key(row, factor_entries, target_drop_height_mm) -> str:
    """What tells one drop from another within one configuration, apart from the packing seed: the design
    row's factor values, its drop height and its added mass, each to 12 significant digits (as the point
    ids' hashes: a design that reaches a point by a different route, 0.4 against 0.4000000000000001 MN/m^3,
    is the same point)."""
    values = {e["symbol"]: float(row[e["symbol"]]) for e in factor_entries}
    values["drop_height_mm"] = drop_height_mm(row, target_drop_height_mm)
    values["added_mass_g"] = added_mass_g(row)
    return json.dumps({k: float(f"{v:.12g}") for k, v in sorted(values.items())}, sort_keys=True)


def shared_drops(design_csvs, factor_entries, target_drop_height_mm) -> dict:
    """{point id: the point id whose run computes its drop} for every point of ``design_csvs``, in order
    (see :func:`same_drop`); a point that computes its own drop maps to itself."""
    first, source = {}, {}
    for path in design_csvs:
        for _, row in pd.read_csv(path).iterrows():
            key = drop_key(row, factor_entries, target_drop_height_mm)
            source[row["run_id"]] = first.setdefault(key, row["run_id"])
    return source


def same_drop(run_id, design_csvs, factor_entries, target_drop_height_mm, shared=None):
    """The run that computes the same drop as ``run_id`` before it, or None when ``run_id`` is the first.

    ``design_csvs``: the designs ``run_id``'s stage may share drops with, its own last (see the workflow's
    ``simulate_point`` rule: a stage shares with the stages before it whose designs it was built from).  The
    first run, in that order and by row, whose row has ``run_id``'s :func:`drop_key` and whose seed is its
    seed is the one that computes the drop: a Box-Behnken design's repeated centre points and a steepest
    ascent step that the Box-Behnken design takes up again are one drop each, not five or two.  A drop is
    deterministic (one thread, the same code, packing and settings), so the copies are what a rerun would
    give; the one difference a shared drop can make is the 13th digit of a factor value.  ``shared``: the
    designs' :func:`shared_drops`, where the caller already has it."""
    point, stage, seed = split_run_id(run_id)
    if shared is None:
        shared = shared_drops(design_csvs, factor_entries, target_drop_height_mm)
    if point not in shared:
        raise KeyError(f"design point {point} is not in {design_csvs[-1]}")
    source = shared[point]
    return None if source == point else dem_run_id(source, seed)


def reuse_drop(source_dir, run_id, factor_entries, settings: dict, target_drop_height_mm, outdir):
    """Record ``run_id`` as the drop already computed in ``source_dir`` (see :func:`same_drop`): its files
    copied and its summary with this run's ids, ``computed_as`` (the run that computed it), this
    configuration's provenance, sealed.  The drop's own figures, ``parameters_paper_units`` (the values
    simulated), ``wall_seconds`` and ``steps`` included, are the source's; written atomically."""
    from dem.atomic import publish
    from .model.drop import DROP_FILES
    from .provenance import provenance, seal

    source_dir, outdir = Path(source_dir), Path(outdir)
    point, stage, seed = split_run_id(run_id)
    rec = read_json(source_dir / "summary.json")
    if rec.get("seed") != seed:
        raise ValueError(f"{source_dir} is the drop on seed {rec.get('seed')}, not on seed {seed} of {run_id}")
    for key in ("record_sha256", "files_sha256"):
        rec.pop(key, None)
    inputs_sha256 = (rec.get("provenance") or {}).get("inputs_sha256")   # the same drop: the same inputs
    rec.update({"run_id": run_id, "point_id": point, "stage": stage, "computed_as": rec["run_id"],
                "provenance": provenance(factor_entries, settings, target_drop_height_mm)})
    if inputs_sha256:
        rec["provenance"]["inputs_sha256"] = inputs_sha256
    outdir.mkdir(parents=True, exist_ok=True)
    tmp = outdir / f".tmp-reuse-{os.getpid()}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir()
    try:
        names = [n for n in DROP_FILES if n != "summary.json" and (source_dir / n).exists()]
        for name in names:
            shutil.copyfile(source_dir / name, tmp / name)
        (tmp / "summary.json").write_text(json.dumps(rec, indent=2) + "\n")
        for name in names + ["summary.json"]:   # summary.json last: its presence marks a complete run
            publish(tmp / name, outdir / name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    logging.getLogger(__name__).info(
        "%s: the same drop as %s (the same factor values to 12 significant digits, height, added mass and "
        "seed): its outputs reused, impact force %.4g N (%s), %d steps", run_id, rec["computed_as"],
        rec["impact_force_N"], rec["impact_force_definition"], rec["steps"])
    return seal(outdir)


def simulate_point(design_csv, run_id, pot_dir, factor_entries, settings: dict, target_drop_height_mm, outdir,
                   vtk_frame_interval_ms=None, fits=()):
    """One drop of one design point on one packing; the outputs of potcal.model.drop plus our run record
    (and, with ``vtk_frame_interval_ms``, its ParaView frames in OUTDIR/vtk/, ms -> s here, once).

    A design row with a non-zero ``added_mass_g`` (a seedling point of the validation design, see
    :func:`design_validation`) drops the pot with that mass added to its top layer
    (``run_drop(..., added_mass=kg)``; g -> kg here, once); its summary then also records ``specimen``
    and ``added_mass_g``.  Every summary carries ``added_mass_kg`` (0 for a pot), written by the drop."""
    from dem import __version__ as engine_version
    from .model.drop import run_drop, write_drop
    from .provenance import provenance, seal

    from .calibration import with_fits

    point, stage, seed = split_run_id(run_id)
    fit_records = [read_json(p) for p in fits]
    config_settings, settings = settings, with_fits(settings, fit_records)
    design = pd.read_csv(design_csv)
    rows = design[design.run_id == point]
    if len(rows) != 1:
        raise KeyError(f"design point {point} is not in {design_csv}")
    row = rows.iloc[0]
    params = {**point_parameters(row, factor_entries), **model_extras(settings)}
    h_mm = drop_height_mm(row, target_drop_height_mm)
    added_g = added_mass_g(row)
    result = run_drop(pot_dir, params, h_mm * 1e-3, rayleigh_fraction=float(settings["rayleigh_fraction"]),
                      start_gap=float(settings["start_gap_mm"]) * 1e-3, threads=1,
                      scale_bond_radius=bool(settings.get("scale_bond_radius", False)),
                      added_mass=added_g * 1e-3, label=run_id,
                      vtk_interval=None if vtk_frame_interval_ms is None else float(vtk_frame_interval_ms) * 1e-3,
                      **model_conventions(settings))
    which = PEAK_FORCE_KEYS[settings["peak_force"]]
    s = result.summary
    s.update({
        "run_id": run_id, "point_id": point, "stage": stage, "seed": seed, "mode": "dem",
        "drop_height_mm": h_mm, "parameters_paper_units": params,
        "impact_force_N": float(s[which]), "impact_force_definition": which,
        "engine_version": engine_version,
    })
    if added_g:  # a seedling point; a pot run's summary is as before the added mass existed
        s.update({"specimen": str(row.get("specimen", "seedling")), "added_mass_g": added_g})
    if fit_records:   # the fitted numbers this run used (results/dem/fits)
        s["fits"] = {r["key"]: r["value"] for r in fit_records}
    # the configuration's hash, as the workflow finds it when it plans ("fit" where a number is fitted: a refit
    # reruns the runs through their inputs, the fit records)
    s["provenance"] = provenance(factor_entries, config_settings, target_drop_height_mm,
                                 inputs={"particles.csv": Path(pot_dir) / "particles.csv",
                                         **{Path(p).name: p for p in fits}})
    write_drop(result, outdir)
    e = s["restitution"]   # None where the pot did not leave the plate
    logging.getLogger(__name__).info(
        "%s: impact force %.4g N (%s), restitution %s, %d steps, %.1f s wall", run_id, s["impact_force_N"], which,
        "n/a" if e is None else f"{e:.3f}", s["steps"], s["wall_seconds"])
    return seal(outdir)


def gather(design_csv, summaries, responses_csv, observations_csv):
    """Per point: mean, sd and n over replicates (``responses``); per run: one row (``observations``).  A
    sealed record (``record_sha256``: every DEM run, every replayed point) that was edited or damaged since
    is refused by name, never used."""
    from .provenance import record_seal_ok

    design = pd.read_csv(design_csv)
    recs = [read_json(p) for p in summaries]
    for path, rec in zip(summaries, recs):
        if not record_seal_ok(rec):
            raise ValueError(f"{path}: the record was edited or damaged since it was written (its record_sha256 "
                             "does not match): delete its folder and rerun the same command to redo it")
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


def seedling_shoot_masses(props: dict) -> dict:
    """{drop height (mm): mean shoot mass (g) of that height's seedling trials} from the properties
    record (``seedling_shoot_mass_g``, present only when impacts.csv has the column); {} without it."""
    return {float(r["drop_height_mm"]): float(r["mean"]) for r in props.get("seedling_shoot_mass_g", [])}


def design_validation(optimum_csv, factor_entries, fixed: dict, drop_heights_mm, out_csv, shoot_mass_g=None):
    """The calibrated model (our optimum, the rest at its average values) at every measured height.

    One pot point per height, ``val01``.. in ascending height (columns run_id, run, the factors,
    drop_height_mm).  ``shoot_mass_g`` (optional, {height mm: mean shoot mass g}, e.g.
    :func:`seedling_shoot_masses` of properties.json): each of those heights that is in the design and
    has a mass > 0 also gets a seedling point, numbered after the pot points in ascending height: the
    pot with the seedlings' mean shoot mass as added mass (column ``added_mass_g``; simulated by
    :func:`simulate_point` with ``run_drop(..., added_mass=kg)``).  The design then has the columns
    ``specimen`` ("pot"/"seedling") and ``added_mass_g`` (0 for the pot points).  The run id hashes the
    added mass only where it is non-zero, so the pot points keep their ids, and without shoot masses
    (None, {} or all zero) the design is exactly the pot-only one.
    """

    opt = pd.read_csv(optimum_csv).iloc[0]
    params = dict(fixed)
    for e in factor_entries:
        if e["symbol"] in opt.index and not pd.isna(opt[e["symbol"]]):
            params[e["symbol"]] = float(opt[e["symbol"]])
    heights = sorted(float(v) for v in drop_heights_mm)
    rows = []
    for i, h in enumerate(heights, start=1):
        vals = dict(params, drop_height_mm=h)
        rows.append({"run_id": point_id("val", i, vals), "run": i, **vals})
    masses = {}
    for h, m in (shoot_mass_g or {}).items():
        m = float(m)
        if not (math.isfinite(m) and m >= 0.0):
            raise ValueError(f"shoot mass at {float(h):g} mm: expected a mass >= 0 g, got {m!r}")
        if m > 0.0:
            masses[float(h)] = m
    seedlings = []
    for h in heights:
        hit = [m for hm, m in masses.items() if math.isclose(hm, h, rel_tol=0.0, abs_tol=1e-9)]
        if hit:
            seedlings.append((h, hit[0]))
    if seedlings:
        for r in rows:
            r.update(added_mass_g=0.0, specimen="pot")
        for j, (h, m) in enumerate(seedlings, start=len(rows) + 1):
            vals = dict(params, drop_height_mm=h, added_mass_g=m)
            rows.append({"run_id": point_id("val", j, vals), "run": j, **vals, "specimen": "seedling"})
    df = pd.DataFrame(rows)
    write_csv(df, out_csv)
    return df


def validation_table(val_responses_csv, val_observations_csv, force_summary_csv, restitution_summary_csv, out_csv):
    """Measured against simulated, per observable, specimen and height (the 350 mm pot row is the verification).

    A seedling is simulated as its pot (the paper's premise, ``simulated_as`` = "pot") unless the
    validation design has a seedling point at that height (impacts.csv gave ``shoot_mass_g``, see
    :func:`design_validation`): its force row then uses the seedling runs, the pot plus the mean shoot
    mass, and says so (``simulated_as`` = "seedling (pot + shoot mass X g)").  Pot rows and restitution
    use the pot runs only.  Restitution: the whole-pot rebound of the DEM against the measured
    pot-steel restitution per height.
    """
    val = pd.read_csv(val_responses_csv)
    obs = pd.read_csv(val_observations_csv)
    forces = pd.read_csv(force_summary_csv)
    rest = pd.read_csv(restitution_summary_csv)
    seedling_obs = obs[obs.specimen == "seedling"] if "specimen" in obs.columns else obs.iloc[:0]
    if "specimen" in obs.columns:
        obs = obs[obs.specimen != "seedling"]
    rows = []
    for r in forces.itertuples():
        sims = obs[np.isclose(obs.drop_height_mm, r.drop_height_mm)]
        simulated_as = "pot"
        if r.specimen == "seedling":
            seed_sims = seedling_obs[np.isclose(seedling_obs.drop_height_mm, r.drop_height_mm)]
            if not seed_sims.empty:
                sims = seed_sims
                simulated_as = f"seedling (pot + shoot mass {round(float(seed_sims.added_mass_g.iloc[0]), 2):g} g)"
        if sims.empty:
            continue
        sim, sim_sd = float(sims.impact_force_N.mean()), float(sims.impact_force_N.std()) if len(sims) > 1 else math.nan
        rows.append({"observable": "impact_force_N", "specimen": r.specimen, "drop_height_mm": r.drop_height_mm,
                     "measured": r.mean, "measured_sd": r.sd, "measured_n": r.n, "simulated": sim,
                     "simulated_sd": sim_sd, "simulated_n": len(sims),
                     "relative_error_pct": (sim - r.mean) / r.mean * 100.0,
                     "simulated_as": simulated_as})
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
    """results/dem/runs.csv: one row per DEM run; ``computed_as`` names the run whose drop a run reuses
    (:func:`same_drop`; empty where the run computed its drop), so that its ``wall_seconds`` are not
    counted twice; with an ``added_mass_kg`` column where any run had one (the seedling points of the
    validation), else exactly as before that existed."""
    rows = []
    recs = [read_json(p) for p in summaries]
    with_mass = any(r.get("added_mass_kg") for r in recs)
    for r in recs:
        row = {k: r.get(k) for k in ("run_id", "point_id", "stage", "seed", "drop_height_mm", "impact_force_N",
                                     "peak_force_N", "peak_force_stored_N", "contact_duration_s",
                                     "rebound_height_mm", "restitution", "bonds_broken", "wall_seconds",
                                     "engine_version", "computed_as")}
        if with_mass:
            row["added_mass_kg"] = float(r.get("added_mass_kg") or 0.0)
        row.update(r.get("parameters_paper_units", {}))
        rows.append(row)
    df = pd.DataFrame(rows)
    write_csv(df, out_csv)
    return df
