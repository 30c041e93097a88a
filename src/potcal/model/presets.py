"""The drop test's named models, and the study's model as ``potcal drop`` runs it.

A model is the conventions and mechanisms of config ``dem`` beyond the paper's eleven factors (its keys and
values exactly as config ``dem`` names them).  Three are named:

* ``study``: the default study's model (``config/config.yaml``, and the schema's defaults): the bond-carried
  pot, its formation distance fitted to the paper's bond count, hysteretic bonds whose unloading ratio u is
  fitted to the measured rebound, Thornton's limit on the pot-plate contacts at the pot's ultimate stress,
  at the time step the convergence study chose;
* ``edem_like``: the same pot with EDEM's documented bonds (linear elastic, Hertz on the plate;
  ``config/edem_like.yaml``);
* ``touching_spheres``: the project's first pot, whose touching spheres push through Hertz-Mindlin
  (``config/touching_spheres.yaml``).

``tests/test_presets.py`` keeps these in step with the configuration files and the schema, so the command
line and the workflow drop the same models.  :func:`cli_settings` turns a preset, the command line's own
settings and a drop's parameter file into config ``dem``'s settings, with every number the study fits
supplied (from the workflow's fit records, the parameter file, an option, or fitted here on the pot for the
formation distance) or refused with what to pass; :func:`potcal.dem_stage.model_conventions` and
:func:`~potcal.dem_stage.model_extras` then make the drop's keywords from them, as they do in the workflow.
"""
from __future__ import annotations

import json
from pathlib import Path

from dem.errors import ScenarioError

REPO = Path(__file__).resolve().parents[3]
#: the convergence study the study's model takes its step from (config ``dem.time_step_study``'s default)
TIME_STEP_STUDY = REPO / "benchmarks" / "results" / "timestep_convergence.json"

FITTED = "fit"                          # config dem.bond_unloading_stiffness_ratio: fitted to the rebound
AT_ULTIMATE_STRESS = "ultimate_stress"  # config dem.yield_pressure_pot_steel_MPa: the pot's ultimate stress

_STUDY = {
    "bond_count": 42027,                 # the paper's bond count; the formation distance is fitted to it
    "bond_formation_distance_mm": None,
    "contact_while_bonded": False,
    "rolling_friction_torque": "implicit",
    "bond_compressive_strength_MPa": None,
    "bond_unloading_stiffness_ratio": FITTED,
    "yield_pressure_pot_steel_MPa": AT_ULTIMATE_STRESS,
    "rayleigh_fraction": None,           # the convergence study's choice
    "peak_force": "stored",
    "use_bulk_density": True,
    "scale_bond_radius": False,
    "plate": {"density_kg_m3": 7850, "shear_modulus_MPa": 70000, "poisson_ratio": 0.3},   # the paper's steel
}
#: preset name -> config ``dem``'s model keys
PRESETS = {
    "study": dict(_STUDY),
    "edem_like": dict(_STUDY, rolling_friction_torque="capped", bond_unloading_stiffness_ratio=None,
                      yield_pressure_pot_steel_MPa=None, rayleigh_fraction=0.01),
    "touching_spheres": dict(_STUDY, bond_count=None, contact_while_bonded=True, rolling_friction_torque="capped",
                             bond_unloading_stiffness_ratio=None, yield_pressure_pot_steel_MPa=None,
                             rayleigh_fraction=0.01, peak_force="instantaneous", use_bulk_density=False),
}
MODEL_KEYS = tuple(_STUDY)
#: the fit records of the workflow (results/dem/fits/) and the config key each sets
FIT_RECORDS = {"bond_formation.json": "bond_formation_distance_mm",
               "unloading_ratio.json": "bond_unloading_stiffness_ratio"}


def preset(name: str) -> dict:
    """A copy of the named model's config ``dem`` keys."""
    if name not in PRESETS:
        raise ScenarioError(f"--model: expected one of {', '.join(PRESETS)}, got {name!r}")
    return {k: dict(v) if isinstance(v, dict) else v for k, v in PRESETS[name].items()}


def pot_settings(pot_dir, start_gap_mm: float) -> dict:
    """Config ``dem``'s packing keys as a packed pot (``potcal pot``'s folder) has them: its sphere radius
    (mm), its count (None where it is the fill of its frustum at the paper's solid fraction, as config's
    null count packs), its density basis, and the drop's start gap: what the time-step study's model is
    compared on (:func:`potcal.timestep.check_model`)."""
    from .pot import Frustum, particle_count, read_pot
    _, radius, info = read_pot(pot_dir)
    frustum = info.get("frustum") or {}
    try:
        shape = Frustum(top_side=float(frustum["top_side_mm"]) * 1e-3,
                        bottom_side=float(frustum["bottom_side_mm"]) * 1e-3, height=float(frustum["height_mm"]) * 1e-3)
        filled = particle_count(radius, shape) == int(info["n_particles"])
    except (KeyError, TypeError, ValueError):
        filled = False
    return {"particle_radius_mm": round(radius * 1e3, 9), "n_particles": None if filled else int(info["n_particles"]),
            "use_bulk_density": str(info.get("density_basis", "")).startswith("bulk density"),
            "start_gap_mm": float(start_gap_mm)}


def read_fits(folder) -> dict:
    """{config key: value} of the workflow's fit records in ``folder`` (``results/dem/fits``), those present."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ScenarioError(f"--fits: {folder} is not a folder (expected the workflow's results/dem/fits)")
    out = {}
    for name, key in FIT_RECORDS.items():
        path = folder / name
        if not path.exists():
            continue
        try:
            rec = json.loads(path.read_text())
            value = float(rec["value"])
            if rec.get("key") != key:
                raise KeyError(key)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise ScenarioError(f"--fits: {path}: expected the workflow's fit record of {key} (a JSON object "
                                f"with key {key!r} and a numeric value), got {type(exc).__name__}: {exc}") from None
        out[key] = value
    if not out:
        raise ScenarioError(f"--fits: {folder} holds no fit record (expected {' or '.join(FIT_RECORDS)})")
    return out


def fitted_formation_distance_mm(pot_dir, bond_count: int) -> float:
    """The formation distance (mm) below which this one packing holds ``bond_count`` bonds (the workflow fits
    it over its replicate packings: :func:`potcal.calibration.bond_formation_fit`)."""
    from ..calibration import bond_formation_fit
    try:
        record, _ = bond_formation_fit({0: pot_dir}, int(bond_count))
    except ValueError as exc:
        raise ScenarioError(f"--bond-count {bond_count}: {exc}; pass a smaller --bond-count, a "
                            "--bond-formation-distance-mm, or --fits with the workflow's fit records") from None
    return float(record["value"])


def cli_settings(model: str, overrides: dict, paper_params: dict, pot_dir=None, fits_dir=None) -> dict:
    """Config ``dem``'s model settings for one drop of ``potcal drop``: the preset ``model``, then the
    workflow's fit records in ``fits_dir``, then ``overrides`` (the options given, config key -> value; None
    entries ignored).  What the model still has to fit is then supplied or refused:

    * the formation distance, where a bond count is asked for, fitted on ``pot_dir`` alone;
    * u (``fit``): the parameter file's ``bond_unloading_stiffness_ratio``, or refused with what to pass;
    * the plate's limit at ``ultimate_stress``: the parameter file's ``ultimate_stress_MPa`` (the workflow takes
      X10's mid-range, which is X10's value at every point but the screening's).

    A value the parameter file gives for an extra (u, the plate's limit, the bonds' compressive strength)
    is the drop's: the settings then leave it to the file."""
    settings = preset(model)
    if fits_dir is not None:
        # a fitted distance keeps bond_count set: it was measured on packings, so it is not scaled again
        settings.update(read_fits(fits_dir))
    for key, value in overrides.items():
        if value is not None:
            settings[key] = value
            if key == "bond_formation_distance_mm":
                settings["bond_count"] = None
            if key == "bond_count":
                settings["bond_formation_distance_mm"] = None
    if settings["bond_count"] is not None and settings["bond_formation_distance_mm"] is None:
        settings["bond_formation_distance_mm"] = fitted_formation_distance_mm(pot_dir, settings["bond_count"])
    for key in ("bond_unloading_stiffness_ratio", "yield_pressure_pot_steel_MPa", "bond_compressive_strength_MPa"):
        if key in paper_params:
            settings[key] = None        # the parameter file's value is the drop's (model_extras adds none)
    if settings["bond_unloading_stiffness_ratio"] == FITTED:
        raise ScenarioError(
            f"--model {model}: the bonds' unloading ratio u is fitted to the measured rebound by the workflow; "
            "pass --fits results/dem/fits (the workflow's fit records), --bond-unloading-ratio U, or "
            "bond_unloading_stiffness_ratio in the parameter file (a run's summary.json has it in "
            "parameters_paper_units), or --model edem_like for EDEM's elastic bonds")
    if settings["yield_pressure_pot_steel_MPa"] == AT_ULTIMATE_STRESS:
        settings["yield_pressure_pot_steel_MPa"] = float(paper_params["ultimate_stress_MPa"])
    return settings
