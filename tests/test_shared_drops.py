"""A drop that two design rows share is computed once (issue 13's cost): a Box-Behnken design's repeated
centre points, and a steepest-ascent step that the Box-Behnken design takes up again, are one drop per
seed; the other rows reuse its outputs (dem_stage.same_drop, dem_stage.reuse_drop)."""
import json

import pandas as pd
import pytest

from potcal import dem_stage
from potcal import provenance as pv

FACTORS = [{"symbol": "X9", "name": "bond_stiffness", "unit": "MN/m3", "low": 0.2, "high": 1.2},
           {"symbol": "X11", "name": "bond_radius", "unit": "mm", "low": 1.56, "high": 2.6}]
DEM = {"seeds": [1, 2], "n_particles": 300, "peak_force": "instantaneous"}
TARGET_MM = 350.0


def designs(tmp_path):
    """A steepest ascent and a Box-Behnken design built on its second step, as the workflow writes them:
    the BBD's first row is that step with X9 one ulp off (0.4000000000000001: the coded level decoded),
    its rows 5, 6 and 7 the same centre point."""
    sa = pd.DataFrame({"run_id": ["sa01-11111111", "sa02-22222222", "sa03-33333333"], "run": [1, 2, 3],
                       "X9": [0.2, 0.4, 0.6], "X11": [1.56, 1.77, 1.98]})
    bbd = pd.DataFrame({"run_id": [f"bbd{i:02d}-{h}" for i, h in
                                   zip(range(1, 8), ["aaaaaaaa", "bbbbbbbb", "cccccccc", "dddddddd", "eeeeeeee",
                                                     "eeeeeeee", "eeeeeeee"])],
                        "run": range(1, 8),
                        "X9": [0.4000000000000001, 0.6, 0.4, 0.6, 0.5, 0.5, 0.5],
                        "X11": [1.77, 1.77, 1.98, 1.98, 1.875, 1.875, 1.875]})
    paths = {}
    for name, d in (("sa", sa), ("bbd", bbd)):
        paths[name] = tmp_path / f"{name}_design.csv"
        d.to_csv(paths[name], index=False)
    return paths


@pytest.mark.parametrize("run_id, expected", [
    ("bbd01-aaaaaaaa-s1", "sa02-22222222-s1"),    # the step taken up again (equal to 12 digits)
    ("bbd01-aaaaaaaa-s2", "sa02-22222222-s2"),    # ... on each seed its own
    ("bbd05-eeeeeeee-s1", None),                  # the first centre point computes it
    ("bbd06-eeeeeeee-s1", "bbd05-eeeeeeee-s1"),   # the repeats reuse it
    ("bbd07-eeeeeeee-s2", "bbd05-eeeeeeee-s2"),
    ("bbd02-bbbbbbbb-s1", None),                  # X11 differs from sa03's: a drop of its own
    ("bbd03-cccccccc-s1", None),                  # X9 0.4 but X11 1.98: not sa02's
    ("sa02-22222222-s1", None),                   # an earlier stage never reuses a later one
])
def test_a_repeated_point_reuses_the_first_run_of_its_drop(tmp_path, run_id, expected):
    d = designs(tmp_path)
    stage_designs = [d["sa"]] if run_id.startswith("sa") else [d["sa"], d["bbd"]]
    assert dem_stage.same_drop(run_id, stage_designs, FACTORS, TARGET_MM) == expected


def test_height_and_added_mass_tell_drops_apart(tmp_path):
    """Validation-like rows: the same factors at another height, or with a seedling's mass, are other drops;
    a row without a height drops from the target height."""
    d = pd.DataFrame({"run_id": ["val01-11111111", "val02-22222222", "val03-33333333", "val04-44444444"],
                      "X9": [0.5] * 4, "X11": [1.9] * 4, "drop_height_mm": [350.0, 150.0, 350.0, float("nan")],
                      "added_mass_g": [0.0, 0.0, 2.0, 0.0]})
    p = tmp_path / "val_design.csv"
    d.to_csv(p, index=False)
    assert dem_stage.same_drop("val02-22222222-s1", [p], FACTORS, TARGET_MM) is None
    assert dem_stage.same_drop("val03-33333333-s1", [p], FACTORS, TARGET_MM) is None
    assert dem_stage.same_drop("val04-44444444-s1", [p], FACTORS, TARGET_MM) == "val01-11111111-s1"
    assert dem_stage.same_drop("val04-44444444-s1", [p], FACTORS, 150.0) == "val02-22222222-s1"
    with pytest.raises(KeyError, match="val09-99999999 is not in"):
        dem_stage.same_drop("val09-99999999-s1", [p], FACTORS, TARGET_MM)


def source_run(d, seed=1):
    """A sealed run folder as simulate_point leaves it (the files' content does not matter here)."""
    d.mkdir(parents=True)
    (d / "force_history.csv").write_text("t,plate_force\n0,0\n1e-5,7.25\n")
    (d / "plate_contacts.npz").write_bytes(b"npz bytes")
    (d / "final_particles.csv").write_text("x,y,z\n0,0,0\n")
    rec = {"run_id": d.name, "point_id": d.name.rsplit("-", 1)[0], "stage": "sa", "seed": seed, "mode": "dem",
           "impact_force_N": 7.25, "impact_force_definition": "peak_force_N", "steps": 11298,
           "wall_seconds": 24.2, "parameters_paper_units": {"bond_stiffness_MN_per_m3": 0.4, "bond_radius_mm": 1.77},
           "provenance": pv.provenance(FACTORS, DEM, TARGET_MM)}
    (d / "summary.json").write_text(json.dumps(rec, indent=2))
    return pv.seal(d)


def test_a_reused_drop_is_the_source_under_its_own_ids(tmp_path):
    src = tmp_path / "runs" / "sa02-22222222-s1"
    source_run(src)
    out = tmp_path / "runs" / "bbd01-aaaaaaaa-s1"
    rec = dem_stage.reuse_drop(src, out.name, FACTORS, DEM, TARGET_MM, out)
    for name in ("force_history.csv", "plate_contacts.npz", "final_particles.csv"):
        assert (out / name).read_bytes() == (src / name).read_bytes(), name
    assert (rec["run_id"], rec["point_id"], rec["stage"], rec["seed"]) == ("bbd01-aaaaaaaa-s1", "bbd01-aaaaaaaa",
                                                                         "bbd", 1)
    assert rec["computed_as"] == "sa02-22222222-s1"
    src_rec = json.loads((src / "summary.json").read_text())
    for key in ("impact_force_N", "steps", "wall_seconds", "parameters_paper_units"):
        assert rec[key] == src_rec[key], key
    # sealed: the workflow's stale-run check reuses it under this configuration and code, and not otherwise
    assert pv.check_run(out, pv.config_sha256(FACTORS, DEM, TARGET_MM), pv.code_sha256()) is None
    assert "another configuration" in pv.check_run(out, pv.config_sha256(FACTORS, DEM, 150.0))
    assert not list(out.glob(".tmp-*"))
    # the runs table names the source, so the drop's wall time is counted once
    runs = dem_stage.runs_table([src / "summary.json", out / "summary.json"], tmp_path / "runs.csv")
    assert runs.computed_as.isna().tolist() == [True, False]
    assert runs.computed_as.iloc[1] == "sa02-22222222-s1"


def test_a_source_on_another_seed_is_refused(tmp_path):
    src = tmp_path / "runs" / "sa02-22222222-s2"
    source_run(src, seed=2)
    out = tmp_path / "runs" / "bbd01-aaaaaaaa-s1"
    with pytest.raises(ValueError, match="seed 2, not on seed 1"):
        dem_stage.reuse_drop(src, out.name, FACTORS, DEM, TARGET_MM, out)
    assert not out.exists() or not (out / "summary.json").exists()
