"""One set of model defaults (issue 37, item 6): the command line's named models are the configuration's, and
`potcal drop` with no model options drops what the workflow drops."""
import json
from pathlib import Path

import pytest
import yaml

from dem.errors import ScenarioError
from potcal.config_files import merge_config, read_config_file
from potcal.model.presets import MODEL_KEYS, PRESETS, cli_settings, pot_settings, preset, read_fits

ROOT = Path(__file__).resolve().parents[2]
OVERLAYS = {"study": None, "edem_like": "config/edem_like.yaml", "touching_spheres": "config/touching_spheres.yaml"}


def config_dem(overlay):
    cfg = read_config_file(ROOT / "config/config.yaml")
    if overlay:
        merge_config(cfg, read_config_file(ROOT / overlay))
    return cfg["dem"]


@pytest.mark.parametrize("name", list(OVERLAYS))
def test_each_preset_is_its_configuration(name):
    dem = config_dem(OVERLAYS[name])
    assert {k: dem[k] for k in MODEL_KEYS} == PRESETS[name]


def test_the_study_preset_is_the_schemas_default():
    schema = yaml.safe_load((ROOT / "workflow/schemas/config.schema.yaml").read_text())
    defaults = {k: v.get("default") for k, v in schema["properties"]["dem"]["properties"].items()}
    assert {k: defaults[k] for k in MODEL_KEYS} == PRESETS["study"]


def test_preset_is_a_copy_and_unknown_names_are_refused():
    p = preset("study")
    p["plate"]["density_kg_m3"] = 1.0
    p["contact_while_bonded"] = True
    assert PRESETS["study"]["plate"]["density_kg_m3"] == 7850 and PRESETS["study"]["contact_while_bonded"] is False
    with pytest.raises(ScenarioError, match="--model: expected one of study, edem_like, touching_spheres"):
        preset("edem")


PAPER = {"ultimate_stress_MPa": 0.13}


def test_the_study_model_asks_for_u_and_says_how():
    with pytest.raises(ScenarioError, match="--fits results/dem/fits.*--bond-unloading-ratio.*--model edem_like"):
        cli_settings("study", {"bond_formation_distance_mm": 5.0}, PAPER)


def test_cli_settings_order_preset_then_fits_then_options(tmp_path):
    fits = tmp_path / "fits"
    fits.mkdir()
    (fits / "bond_formation.json").write_text(json.dumps({"key": "bond_formation_distance_mm", "value": 5.2}))
    (fits / "unloading_ratio.json").write_text(json.dumps({"key": "bond_unloading_stiffness_ratio", "value": 30.0}))
    s = cli_settings("study", {}, PAPER, fits_dir=fits)
    # the fitted distance is used as fitted (bond_count kept: model_conventions does not scale it again)
    assert s["bond_formation_distance_mm"] == 5.2 and s["bond_count"] == 42027
    assert s["bond_unloading_stiffness_ratio"] == 30.0
    assert s["yield_pressure_pot_steel_MPa"] == 0.13          # the point's ultimate stress
    assert s["contact_while_bonded"] is False and s["rolling_friction_torque"] == "implicit"
    s = cli_settings("study", {"bond_unloading_stiffness_ratio": 12.0, "bond_formation_distance_mm": 4.0,
                               "rolling_friction_torque": "capped", "contact_while_bonded": None}, PAPER,
                     fits_dir=fits)
    assert s["bond_unloading_stiffness_ratio"] == 12.0 and s["bond_formation_distance_mm"] == 4.0
    assert s["bond_count"] is None          # a distance given: no count to fit it to (and scaled on a coarse pot)
    assert s["rolling_friction_torque"] == "capped" and s["contact_while_bonded"] is False   # None: the preset's
    # the parameter file's own extras are the drop's: the settings leave them to it
    s = cli_settings("study", {"bond_formation_distance_mm": 4.0},
                     dict(PAPER, bond_unloading_stiffness_ratio=20.0, yield_pressure_pot_steel_MPa=1.0))
    assert s["bond_unloading_stiffness_ratio"] is None and s["yield_pressure_pot_steel_MPa"] is None
    t = cli_settings("touching_spheres", {}, PAPER)
    assert t["bond_formation_distance_mm"] is None and t["bond_count"] is None and t["contact_while_bonded"]
    assert t["yield_pressure_pot_steel_MPa"] is None and t["rayleigh_fraction"] == 0.01


def test_fit_records_are_checked(tmp_path):
    with pytest.raises(ScenarioError, match="is not a folder"):
        read_fits(tmp_path / "none")
    with pytest.raises(ScenarioError, match="holds no fit record"):
        read_fits(tmp_path)
    (tmp_path / "unloading_ratio.json").write_text(json.dumps({"key": "bond_count", "value": 3}))
    with pytest.raises(ScenarioError, match="unloading_ratio.json: expected the workflow's fit record.*got KeyError"):
        read_fits(tmp_path)
    (tmp_path / "unloading_ratio.json").write_text(json.dumps({"key": "bond_unloading_stiffness_ratio",
                                                               "value": "x"}))
    with pytest.raises(ScenarioError, match="unloading_ratio.json"):
        read_fits(tmp_path)


def test_the_formation_distance_is_fitted_on_the_pot_to_the_count(tmp_path_factory):
    from pot_helpers import small_pot
    from potcal.model.pot import read_pot
    from potcal.calibration import pair_distances
    d, (x, radius, _) = small_pot(tmp_path_factory)
    s = cli_settings("edem_like", {"bond_count": 200}, PAPER, pot_dir=d)
    dist = pair_distances(x, radius, 201)
    assert dist[199] < s["bond_formation_distance_mm"] * 1e-3 < dist[200]      # exactly 200 pairs below it
    with pytest.raises(ScenarioError, match="--bond-count 42027: .*--bond-formation-distance-mm, or --fits with "
                                            "the workflow's fit records$"):
        cli_settings("edem_like", {}, PAPER, pot_dir=d)                       # a coarse pot has no 42027 pairs
    # a count given over the workflow's fitted distance: the distance is fitted again, on this pot, to the count
    fits = tmp_path_factory.mktemp("fits")
    (fits / "bond_formation.json").write_text(json.dumps({"key": "bond_formation_distance_mm", "value": 9.0}))
    again = cli_settings("edem_like", {"bond_count": 200}, PAPER, pot_dir=d, fits_dir=fits)
    assert again["bond_formation_distance_mm"] == s["bond_formation_distance_mm"] and again["bond_count"] == 200


def test_pot_settings_read_the_packing(tmp_path_factory, tmp_path):
    import shutil
    from pot_helpers import small_pot
    from potcal.model.pot import Frustum, particle_count
    d, (_, radius, info) = small_pot(tmp_path_factory)
    s = pot_settings(d, 0.5)
    assert s == {"particle_radius_mm": round(radius * 1e3, 9), "n_particles": 150, "use_bulk_density": False,
                 "start_gap_mm": 0.5}
    # a pot whose count is its frustum's fill at the paper's solid fraction reads as config's null count
    filled = tmp_path / "filled"
    shutil.copytree(d, filled)
    f = info["frustum"]
    n = particle_count(radius, Frustum(f["top_side_mm"] * 1e-3, f["bottom_side_mm"] * 1e-3, f["height_mm"] * 1e-3))
    assert n != 150
    (filled / "pot.json").write_text(json.dumps(dict(info, n_particles=n,
                                                     density_basis="bulk density (mass / pot volume)")))
    s = pot_settings(filled, 0.25)
    assert s["n_particles"] is None and s["use_bulk_density"] and s["start_gap_mm"] == 0.25


def test_the_step_of_the_study_model_is_the_studys_inside_its_region():
    from potcal.model.drop import PAPER_OPTIMUM
    from potcal.timestep import resolve_for_point
    from potcal.errors import InputError
    study_file = ROOT / "benchmarks/results/timestep_convergence.json"
    study = json.loads(study_file.read_text())
    model = {**PRESETS["study"], "particle_radius_mm": 1.3, "n_particles": None, "start_gap_mm": 0.5,
             "bond_formation_distance_mm": 5.0, "bond_unloading_stiffness_ratio": 30.0,
             "yield_pressure_pot_steel_MPa": 0.11}
    assert resolve_for_point(model, PAPER_OPTIMUM, study_file) == (study["default_rayleigh_fraction"],
                                                                   str(study_file))
    assert resolve_for_point(dict(model, rayleigh_fraction=0.02), PAPER_OPTIMUM, study_file)[0] == 0.02
    lo = next(f["low"] for f in study["factors"] if f["name"] == "bond_stiffness")
    with pytest.raises(InputError, match="bond_stiffness_MN_per_m3 inside the range"):
        resolve_for_point(model, dict(PAPER_OPTIMUM, bond_stiffness_MN_per_m3=lo * 0.99), study_file)
    with pytest.raises(InputError, match="dem.particle_radius_mm"):
        resolve_for_point(dict(model, particle_radius_mm=3.3), PAPER_OPTIMUM, study_file)
    with pytest.raises(InputError, match="dem.bond_unloading_stiffness_ratio on"):
        resolve_for_point(dict(model, bond_unloading_stiffness_ratio=None), PAPER_OPTIMUM, study_file)


def test_potcal_drop_drops_the_workflows_model(tmp_path_factory, tmp_path):
    """`potcal drop` with the workflow's fit records and no model option is, bitwise, the drop the workflow
    makes from config/config.yaml (dem_stage's model_conventions and model_extras on the config's dem section);
    the coarse pot needs a step of its own (the study's was measured on the paper's) and its bond radius scaled."""
    from pot_helpers import small_pot
    from potcal.calibration import resolve_yield_pressure, with_fits
    from potcal.cli import main
    from potcal.dem_stage import model_conventions, model_extras
    from potcal.model.drop import PAPER_OPTIMUM, run_drop
    d, pot = small_pot(tmp_path_factory)
    fits = tmp_path / "fits"
    fits.mkdir()
    records = [{"key": "bond_formation_distance_mm", "value": 7.1},
               {"key": "bond_unloading_stiffness_ratio", "value": 25.0}]
    for name, rec in zip(("bond_formation.json", "unloading_ratio.json"), records):
        (fits / name).write_text(json.dumps(rec))
    pfile = tmp_path / "p.json"
    pfile.write_text(json.dumps(PAPER_OPTIMUM))
    out = tmp_path / "out"
    assert main(["drop", "--pot", d, "--params", str(pfile), "--drop-height-mm", "50", "-o", str(out),
                 "--fits", str(fits), "--rayleigh-fraction", "0.05", "--after-contact-ms", "15",
                 "--scale-bond-radius"]) == 0
    cli = json.loads((out / "summary.json").read_text())

    cfg = read_config_file(ROOT / "config/config.yaml")
    # a coarse pot's configuration scales the bond radius (the fitted distance is not scaled again)
    dem = with_fits(resolve_yield_pressure(dict(cfg["dem"], scale_bond_radius=True), cfg["factors"]), records)
    ours = run_drop(d, {**PAPER_OPTIMUM, **model_extras(dem)}, 0.05, rayleigh_fraction=0.05, after_contact=0.015,
                    start_gap=float(dem["start_gap_mm"]) * 1e-3,
                    scale_bond_radius=bool(dem["scale_bond_radius"]), **model_conventions(dem)).summary
    for key in ("peak_force_N", "peak_force_stored_N", "restitution", "bonds_formed", "steps", "time_step_s",
                "contact_duration_s"):
        assert cli[key] == ours[key], key
    assert cli["parameters"] == {**PAPER_OPTIMUM, "bond_unloading_stiffness_ratio": 25.0,
                                 "yield_pressure_pot_steel_MPa": 0.11}
    assert cli["impact_force_N"] == cli["peak_force_stored_N"] and cli["model"]["preset"] == "study"
    assert cli["model"]["bond_formation_distance_mm"] == 7.1 and cli["model"]["rayleigh_fraction"] == 0.05


def test_potcal_drop_without_u_says_what_to_pass(tmp_path_factory, tmp_path, capsys):
    from pot_helpers import small_pot
    from potcal.cli import main
    from potcal.model.drop import PAPER_OPTIMUM
    d, _ = small_pot(tmp_path_factory)
    pfile = tmp_path / "p.json"
    pfile.write_text(json.dumps(PAPER_OPTIMUM))
    out = tmp_path / "out"
    assert main(["drop", "--pot", d, "--params", str(pfile), "--drop-height-mm", "50", "-o", str(out),
                 "--bond-formation-distance-mm", "7"]) == 2
    assert "--bond-unloading-ratio" in (out / "run_failed.txt").read_text()
    assert main(["drop", "--pot", d, "--params", str(pfile), "--drop-height-mm", "50", "-o", str(out),
                 "--bond-formation-distance-mm", "7", "--bond-unloading-ratio", "0.5"]) == 2
    assert "--bond-unloading-ratio: must be >= 1" in (out / "run_failed.txt").read_text()
    # the study's step holds for the paper's pot (bulk density, 1.3 mm spheres): this coarse pot is told to set
    # its own
    assert main(["drop", "--pot", d, "--params", str(pfile), "--drop-height-mm", "50", "-o", str(out),
                 "--bond-formation-distance-mm", "7", "--bond-unloading-ratio", "20"]) == 2
    text = (out / "run_failed.txt").read_text()
    assert "here dem.use_bulk_density is False" in text and "pass --rayleigh-fraction" in text
