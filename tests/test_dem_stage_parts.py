"""potcal/dem_stage.py's parts that need no drop (issue 38), on hand-made configurations, rows and records: the
factor entries' drop-test keys, the conventions and extras config ``dem`` hands a drop (mm and MPa converted
once), a row's drop height and added mass, what tells two drops apart, and the per-point means of the runs."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from potcal import dem_stage as ds
from potcal.errors import InputError


def test_a_factor_entrys_drop_test_key():
    assert ds.dem_parameter_name({"symbol": "X11", "name": "bond_radius", "unit": "mm"}) == "bond_radius_mm"
    with pytest.raises(InputError) as exc:
        ds.dem_parameter_name({"symbol": "X11", "name": "bond_radius", "unit": "m"})
    assert str(exc.value) == ("config, config key 'factors.X11.name': expected a parameter of the pot model "
                              "(potcal/model/params.py), got \"bond_radius is given in 'mm', not 'm'\"")
    with pytest.raises(InputError, match="factors.X2.name.*did you mean 'bond_radius'"):
        ds.dem_parameter_name({"symbol": "X2", "name": "bond_radiu", "unit": "mm"})
    row = pd.Series({"X11": 1.97, "X5": "0.37", "other": 9.0})
    entries = [{"symbol": "X11", "name": "bond_radius", "unit": "mm"},
               {"symbol": "X5", "name": "restitution_pot_pot"}]
    assert ds.point_parameters(row, entries) == {"bond_radius_mm": 1.97, "restitution_pot_pot": 0.37}


def test_the_conventions_config_dem_hands_a_drop():
    full = {"bond_formation_distance_mm": 3.5, "bond_count": None, "contact_while_bonded": False,
            "rolling_friction_torque": "implicit",
            "plate": {"density_kg_m3": "7850", "shear_modulus_MPa": 79000, "poisson_ratio": 0.3}}
    got = ds.model_conventions(full)
    assert got == {"bond_formation_distance": pytest.approx(3.5e-3, rel=1e-12), "scale_formation_distance": True,
                   "contact_while_bonded": False, "rolling_torque": "implicit",
                   "plate_material": {"density": 7850.0, "shear_modulus": pytest.approx(7.9e10, rel=1e-12),
                                      "poisson": 0.3}}
    # a distance fitted to a bond count was measured on the packing: not scaled again
    assert ds.model_conventions({"bond_count": 40000, "bond_formation_distance_mm": 3.5})[
        "scale_formation_distance"] is False
    # a partial dict: run_drop's own defaults
    assert ds.model_conventions({}) == {"bond_formation_distance": None, "scale_formation_distance": True,
                                        "contact_while_bonded": True, "rolling_torque": "capped",
                                        "plate_material": None}
    assert ds.plate_material({"plate": None}) is None


def test_the_extras_are_only_those_set():
    assert ds.model_extras({}) == {}
    assert ds.model_extras({"bond_compressive_strength_MPa": None, "yield_pressure_pot_steel_MPa": "2.5",
                            "bond_unloading_stiffness_ratio": 3, "n_particles": 100}) == {
        "yield_pressure_pot_steel_MPa": 2.5, "bond_unloading_stiffness_ratio": 3.0}
    assert ds.EXTRA_PARAMETERS == ("bond_compressive_strength_MPa", "bond_unloading_stiffness_ratio",
                                   "yield_pressure_pot_steel_MPa")


def test_a_rows_drop_height_and_added_mass():
    assert ds.drop_height_mm(pd.Series({"X1": 1.0}), 350) == 350.0
    assert ds.drop_height_mm(pd.Series({"drop_height_mm": np.nan}), 350) == 350.0
    assert ds.drop_height_mm(pd.Series({"drop_height_mm": 150}), 350) == 150.0
    assert ds.added_mass_g(pd.Series({"X1": 1.0})) == 0.0
    assert ds.added_mass_g(pd.Series({"added_mass_g": np.nan})) == 0.0
    assert ds.added_mass_g(pd.Series({"added_mass_g": "1.25"})) == 1.25
    assert ds.added_mass_g(pd.Series({"added_mass_g": 0.0})) == 0.0
    for bad in (-0.5, math.inf):
        with pytest.raises(ValueError) as exc:
            ds.added_mass_g(pd.Series({"added_mass_g": bad, "run_id": "val04-abc"}))
        assert str(exc.value) == f"added_mass_g of design point val04-abc: expected a mass >= 0 g, got {bad!r}"


def test_what_tells_two_drops_apart():
    entries = [{"symbol": "X9"}, {"symbol": "X5"}]
    a = pd.Series({"X9": 0.4, "X5": 0.3})
    b = pd.Series({"X9": 0.4000000000000001, "X5": 0.3, "drop_height_mm": 350.0, "added_mass_g": 0.0})
    assert ds.drop_key(a, entries, 350) == ds.drop_key(b, entries, 350)       # 12 significant digits
    assert json.loads(ds.drop_key(a, entries, 350)) == {"X5": 0.3, "X9": 0.4, "added_mass_g": 0.0,
                                                        "drop_height_mm": 350.0}
    assert ds.drop_key(a, entries, 350) != ds.drop_key(pd.Series({"X9": 0.400000000001, "X5": 0.3}), entries, 350)
    assert ds.drop_key(a, entries, 350) != ds.drop_key(a, entries, 150)
    assert ds.drop_key(a, entries, 350) != ds.drop_key(pd.Series({"X9": 0.4, "X5": 0.3, "added_mass_g": 1.0}),
                                                       entries, 350)


def test_the_shoot_masses_per_height():
    assert ds.seedling_shoot_masses({}) == {}
    props = {"seedling_shoot_mass_g": [{"drop_height_mm": 50, "mean": "1.5", "n": 5},
                                       {"drop_height_mm": 350.0, "mean": 2.0}]}
    assert ds.seedling_shoot_masses(props) == {50.0: 1.5, 350.0: 2.0}


def test_the_runs_of_a_point_are_averaged(tmp_path):
    design = tmp_path / "design.csv"
    pd.DataFrame({"run_id": ["pb01-aaa", "pb02-bbb"], "X1": [1.0, 2.0]}).to_csv(design, index=False)
    recs = [{"run_id": "pb01-aaa-s1", "point_id": "pb01-aaa", "seed": 1, "impact_force_N": 4.0, "restitution": 0.2,
             "contact_duration_s": 0.007},
            {"run_id": "pb01-aaa-s2", "point_id": "pb01-aaa", "seed": 2, "impact_force_N": 6.0, "restitution": 0.3,
             "bonds_broken": 3},
            {"run_id": "pb02-bbb", "impact_force_N": 9.0, "source": "paper"}]
    paths = []
    for k, r in enumerate(recs):
        p = tmp_path / f"r{k}.json"
        p.write_text(json.dumps(r))
        paths.append(p)
    out, full = ds.gather(design, paths, tmp_path / "responses.csv", tmp_path / "observations.csv")
    assert out.run_id.tolist() == ["pb01-aaa", "pb02-bbb"] and out.X1.tolist() == [1.0, 2.0]
    assert out.impact_force_N.tolist() == [5.0, 9.0] and out.n_replicates.tolist() == [2, 1]
    assert out.impact_force_sd.iloc[0] == pytest.approx(math.sqrt(2.0)) and math.isnan(out.impact_force_sd.iloc[1])
    assert out.restitution.iloc[0] == pytest.approx(0.25) and out.source.tolist() == ["dem", "paper"]
    assert full.dem_run_id.tolist() == ["pb01-aaa-s1", "pb01-aaa-s2", "pb02-bbb"]
    assert full.run_id.tolist() == ["pb01-aaa", "pb01-aaa", "pb02-bbb"] and full.X1.tolist() == [1.0, 1.0, 2.0]
    assert full.bonds_broken.iloc[1] == 3 and full.seed.iloc[0] == 1 and full.contact_duration_s.iloc[0] == 0.007
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "responses.csv"), out, check_dtype=False)
    with pytest.raises(ValueError) as exc:
        ds.gather(design, paths[:2], tmp_path / "r.csv", tmp_path / "o.csv")
    assert str(exc.value) == "no response for design points ['pb02-bbb']"


def test_a_reused_drop_keeps_its_sources_inputs(tmp_path):
    from potcal import provenance as pv
    factors = [{"symbol": "X9", "name": "bond_stiffness", "unit": "MN/m3", "low": 0.2, "high": 1.2}]
    dem = {"seeds": [1], "n_particles": 300}
    src = tmp_path / "sa02-22222222-s1"
    src.mkdir()
    (src / "force_history.csv").write_text("t,plate_force\n0,0\n")
    rec = {"run_id": src.name, "point_id": "sa02-22222222", "stage": "sa", "seed": 1, "impact_force_N": 7.25,
           "impact_force_definition": "peak_force_N", "steps": 10,
           "provenance": dict(pv.provenance(factors, dem, 350.0), inputs_sha256={"particles.csv": "abc"})}
    (src / "summary.json").write_text(json.dumps(rec))
    pv.seal(src)
    out = tmp_path / "bbd01-aaaaaaaa-s1"
    got = ds.reuse_drop(src, out.name, factors, dem, 350.0, out)
    # the same drop on the same packing: the packing's hashes are the source's, the configuration's this run's
    assert got["provenance"]["inputs_sha256"] == {"particles.csv": "abc"}
    assert got["provenance"]["config_sha256"] == pv.provenance(factors, dem, 350.0)["config_sha256"]
    assert pv.record_seal_ok(got) and got["record_sha256"] != json.loads((src / "summary.json").read_text())[
        "record_sha256"]
    del rec["provenance"]["inputs_sha256"]
    (src / "summary.json").write_text(json.dumps(rec))
    again = ds.reuse_drop(src, "bbd02-bbbbbbbb-s1", factors, dem, 350.0, tmp_path / "bbd02-bbbbbbbb-s1")
    assert "inputs_sha256" not in again["provenance"]


def test_the_runs_table_has_one_row_per_run_with_its_figures(tmp_path):
    keys = ("run_id", "point_id", "stage", "seed", "drop_height_mm", "impact_force_N", "peak_force_N",
            "peak_force_stored_N", "contact_duration_s", "rebound_height_mm", "restitution", "bonds_broken",
            "wall_seconds", "engine_version", "computed_as")
    rec = {k: f"v-{k}" for k in keys}
    rec["parameters_paper_units"] = {"bond_radius_mm": 1.97}
    p = tmp_path / "s.json"
    p.write_text(json.dumps(rec))
    df = ds.runs_table([p], tmp_path / "runs.csv")
    assert list(df.columns) == list(keys) + ["bond_radius_mm"]
    assert df.iloc[0].tolist() == [f"v-{k}" for k in keys] + [1.97]
