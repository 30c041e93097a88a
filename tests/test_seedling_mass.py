"""Seedlings with their shoot mass in the validation (optional impacts.csv column ``shoot_mass_g``).

Without the column the validation is the paper's (a seedling simulated as its pot, the same design rows
and run ids as before); with it, each height with seedling trials gets a seedling point (the pot plus the
mean shoot mass as added mass) and the seedling rows of validation.csv use those runs.  No DEM is run:
the drop is replaced by a stub and the responses are fake summaries.
"""

import json
import shutil

import numpy as np
import pandas as pd
import pytest

from potcal import dem_stage
from potcal.errors import InputError
from potcal.io import write_csv
from potcal.properties import derive_all
from potcal.sheets import read_raw_dir

from support import RAW

FACTORS = [{"symbol": "X5", "name": "rolling_friction_pot_pot", "unit": "-"},
           {"symbol": "X9", "name": "bond_stiffness", "unit": "MN/m3"},
           {"symbol": "X11", "name": "bond_radius", "unit": "mm"}]
FIXED = {"X1": 0.3, "X3": 0.21, "X5": 0.25, "X9": 1.0, "X11": 1.0}
HEIGHTS = [350, 50, 250, 150]
# the ids the validation design had before shoot masses existed (pinned: a changed hash reruns every DEM job)
POT_IDS = ["val01-6f7899a9", "val02-011496d4", "val03-3cf47c1b", "val04-9d3abcf6"]
POT_CSV = """run_id,run,X1,X3,X5,X9,X11,drop_height_mm
val01-6f7899a9,1,0.3,0.21,0.31,2.5,1.2,50.0
val02-011496d4,2,0.3,0.21,0.31,2.5,1.2,150.0
val03-3cf47c1b,3,0.3,0.21,0.31,2.5,1.2,250.0
val04-9d3abcf6,4,0.3,0.21,0.31,2.5,1.2,350.0
"""


@pytest.fixture
def optimum(tmp_path):
    p = tmp_path / "optimum.csv"
    pd.DataFrame([{"X5": 0.31, "X9": 2.5, "X11": 1.2}]).to_csv(p, index=False)
    return p


def design(tmp_path, optimum, shoot=None, name="val_design.csv"):
    """The validation design; shoot None: called as the workflow script calls it today."""
    out = tmp_path / name
    if shoot is None:
        df = dem_stage.design_validation(optimum, FACTORS, FIXED, HEIGHTS, out)
    else:
        df = dem_stage.design_validation(optimum, FACTORS, FIXED, HEIGHTS, out, shoot_mass_g=shoot)
    return df, out


def with_shoot_column(raw_dir, seedling_mass=lambda i, h: 3.0 + h / 100.0 + 0.1 * (i % 3)):
    """impacts.csv with a shoot_mass_g column: 0 on pot rows, seedling_mass(row, height) on seedling rows."""
    p = raw_dir / "impacts.csv"
    df = pd.read_csv(p, dtype=str, keep_default_na=False)
    h = df.drop_height_mm.astype(float)
    df["shoot_mass_g"] = [f"{seedling_mass(i, hh):.2f}" if s == "seedling" else "0"
                          for i, (s, hh) in enumerate(zip(df.specimen, h))]
    df.to_csv(p, index=False)
    return p


@pytest.fixture
def raw(tmp_path):
    d = tmp_path / "raw"
    shutil.copytree(RAW, d, ignore=shutil.ignore_patterns("paper", "README.md"))
    return d


# ------------------------------------------------------------------ the design

def test_without_shoot_masses_the_design_is_unchanged(tmp_path, optimum):
    for shoot in (None, {}, {50.0: 0.0, 350.0: 0.0}):
        df, out = design(tmp_path, optimum, shoot, name="d.csv")
        assert df.run_id.tolist() == POT_IDS
        assert out.read_text() == POT_CSV, shoot
        assert "specimen" not in df.columns and "added_mass_g" not in df.columns


def test_shoot_masses_add_one_seedling_point_per_height(tmp_path, optimum):
    shoot = {350.0: 4.5, 50.0: 3.25, 999.0: 7.0}  # 999 mm is not a validation height: no point
    df, out = design(tmp_path, optimum, shoot)
    assert len(df) == 6
    pot, seed = df[df.specimen == "pot"], df[df.specimen == "seedling"]
    assert pot.run_id.tolist() == POT_IDS  # the pot points keep their ids (zero mass is not hashed)
    assert (pot.added_mass_g == 0).all()
    assert seed.drop_height_mm.tolist() == [50.0, 350.0]
    assert seed.added_mass_g.tolist() == [3.25, 4.5]
    assert seed.run.tolist() == [5, 6]
    assert seed.run_id.str.match(r"^val0[56]-[0-9a-f]{8}$").all()
    assert not set(seed.run_id.str[-8:]) & set(pot.run_id.str[-8:])
    for col in ("X1", "X3", "X5", "X9", "X11"):
        assert (seed[col] == pot[col].iloc[0]).all()
    again, _ = design(tmp_path, optimum, shoot, name="again.csv")
    assert again.run_id.tolist() == df.run_id.tolist()  # stable
    other, _ = design(tmp_path, optimum, {350.0: 4.6, 50.0: 3.25}, name="other.csv")
    assert other.run_id.iloc[5] != df.run_id.iloc[5] and other.run_id.iloc[4] == df.run_id.iloc[4]
    back = pd.read_csv(out)
    assert back.run_id.tolist() == df.run_id.tolist() and back.specimen.tolist() == ["pot"] * 4 + ["seedling"] * 2


def test_negative_shoot_mass_refused_by_the_design(tmp_path, optimum):
    with pytest.raises(ValueError, match="shoot mass at 50 mm"):
        design(tmp_path, optimum, {50.0: -1.0})


def test_properties_record_carries_the_mean_shoot_mass_per_height(raw):
    _, plain = derive_all(read_raw_dir(raw))
    assert "seedling_shoot_mass_g" not in plain and dem_stage.seedling_shoot_masses(plain) == {}
    with_shoot_column(raw)
    sheets = read_raw_dir(raw)
    _, record = derive_all(sheets)
    imp = sheets["impacts"]
    expected = imp[imp.specimen == "seedling"].groupby("drop_height_mm").shoot_mass_g.mean()
    got = dem_stage.seedling_shoot_masses(record)
    assert sorted(got) == [50.0, 150.0, 250.0, 350.0]
    for h, m in expected.items():
        assert got[float(h)] == pytest.approx(m, rel=1e-12)
    assert {k for k in record if k != "seedling_shoot_mass_g"} == set(plain)
    assert all(r["n"] == 5 for r in record["seedling_shoot_mass_g"])


# ------------------------------------------------------------------ one drop

@pytest.fixture
def stub_drop(monkeypatch):
    """potcal.model.drop.run_drop replaced by a stub that records its added_mass and writes a summary only."""
    import potcal.model.drop

    calls = []

    class Result:
        def __init__(self, summary):
            self.summary = summary

    def run_drop(pot, params, drop_height, **kw):
        calls.append(dict(kw, params=dict(params)))
        m = kw.get("added_mass", 0.0)
        return Result({"peak_force_N": 5.0 + 100 * m, "peak_force_stored_N": 4.9 + 100 * m,
                       "peak_force_stored_phase_mean_N": 4.7 + 100 * m, "restitution": 0.2,
                       "added_mass_kg": float(m), "pot_mass_kg": 0.015, "steps": 1000, "wall_seconds": 0.1})

    def write_drop(result, outdir):
        outdir.mkdir(parents=True, exist_ok=True)
        (outdir / "summary.json").write_text(json.dumps(result.summary))

    monkeypatch.setattr(potcal.model.drop, "run_drop", run_drop)
    monkeypatch.setattr(potcal.model.drop, "write_drop", write_drop)
    return calls


SETTINGS = {"rayleigh_fraction": 0.2, "start_gap_mm": 1.0, "peak_force": "instantaneous"}


def test_seedling_point_drops_with_its_shoot_mass_in_kg(tmp_path, optimum, stub_drop):
    df, out = design(tmp_path, optimum, {350.0: 4.5})
    pot_run, seed_run = f"{POT_IDS[3]}-s1", f"{df.run_id.iloc[4]}-s1"
    s_pot = dem_stage.simulate_point(out, pot_run, tmp_path, FACTORS, SETTINGS, 350.0, tmp_path / "a")
    s_seed = dem_stage.simulate_point(out, seed_run, tmp_path, FACTORS, SETTINGS, 350.0, tmp_path / "b")
    assert stub_drop[0]["added_mass"] == 0.0
    assert stub_drop[1]["added_mass"] == pytest.approx(4.5e-3, rel=1e-12)
    assert s_pot["added_mass_kg"] == 0.0 and "specimen" not in s_pot and "added_mass_g" not in s_pot
    assert s_seed["added_mass_kg"] == pytest.approx(4.5e-3) and s_seed["specimen"] == "seedling"
    assert s_seed["added_mass_g"] == 4.5 and s_seed["drop_height_mm"] == 350.0
    assert json.loads((tmp_path / "b" / "summary.json").read_text())["added_mass_kg"] == pytest.approx(4.5e-3)
    # a pot-only design (no added_mass_g column) drops with no added mass, as before
    _, plain = design(tmp_path, optimum, name="plain.csv")
    s = dem_stage.simulate_point(plain, pot_run, tmp_path, FACTORS, SETTINGS, 350.0, tmp_path / "c")
    assert stub_drop[2]["added_mass"] == 0.0 and s["added_mass_kg"] == 0.0 and "specimen" not in s


@pytest.mark.parametrize("reading, key, force", [("instantaneous", "peak_force_N", 5.0),
                                                 ("stored", "peak_force_stored_N", 4.9),
                                                 ("stored_phase_mean", "peak_force_stored_phase_mean_N", 4.7)])
def test_the_peak_force_setting_picks_the_run_s_impact_force(tmp_path, optimum, stub_drop, reading, key, force):
    """config dem.peak_force names which of the drop's peaks is the run's impact force, and the summary says which."""
    _, out = design(tmp_path, optimum)
    s = dem_stage.simulate_point(out, f"{POT_IDS[3]}-s1", tmp_path, FACTORS, dict(SETTINGS, peak_force=reading),
                                 350.0, tmp_path / "a")
    assert s["impact_force_N"] == force and s["impact_force_definition"] == key


@pytest.mark.parametrize("key, value", [("bond_compressive_strength_MPa", 1e-4),
                                        ("bond_unloading_stiffness_ratio", 36.16),
                                        ("yield_pressure_pot_steel_MPa", 0.1)])
def test_a_model_setting_beyond_the_paper_reaches_the_drop_only_when_set(tmp_path, optimum, stub_drop, key, value):
    """config dem.<key> joins the point's parameters (paper units, as the drop's parameter table names it);
    null or absent leaves the paper's eleven alone (the bonds stay elastic, the plate contact Hertzian)."""
    _, out = design(tmp_path, optimum)
    run = f"{POT_IDS[3]}-s1"
    dem_stage.simulate_point(out, run, tmp_path, FACTORS, dict(SETTINGS, **{key: value}), 350.0, tmp_path / "a")
    dem_stage.simulate_point(out, run, tmp_path, FACTORS, dict(SETTINGS, **{key: None}), 350.0, tmp_path / "b")
    dem_stage.simulate_point(out, run, tmp_path, FACTORS, SETTINGS, 350.0, tmp_path / "c")
    with_it, null, absent = (c["params"] for c in stub_drop)
    from potcal.model.drop import PAPER_OPTIMUM
    from potcal.model.params import to_si
    # a parameter the drop's table knows (an unknown name is refused), the rest at the paper's optimum
    assert len(to_si({**PAPER_OPTIMUM, **with_it})) == len(to_si({**PAPER_OPTIMUM, **absent})) + 1
    assert with_it.pop(key) == value
    assert with_it == null == absent and key not in absent
    assert len(absent) == len(FACTORS)


# ------------------------------------------------------------------ the validation table

def fake_force(h, seed, added_g):
    return 3.5 + h / 100.0 + 0.01 * seed + 0.2 * added_g


def fake_validation(tmp_path, design_csv, raw_dir, seeds=(1, 2)):
    """val responses/observations from fake summaries (one per point and seed), plus the force and
    restitution summaries of the sheets in raw_dir."""
    d = pd.read_csv(design_csv)
    paths = []
    for r in d.itertuples():
        added = float(getattr(r, "added_mass_g", 0.0))
        for s in seeds:
            rid = f"{r.run_id}-s{s}"
            p = tmp_path / "runs" / rid / "summary.json"
            p.parent.mkdir(parents=True, exist_ok=True)
            p.write_text(json.dumps({"run_id": rid, "point_id": r.run_id, "seed": s, "source": "dem",
                                     "impact_force_N": fake_force(r.drop_height_mm, s, added),
                                     "restitution": 0.2 + 0.001 * s + 0.01 * added,
                                     "contact_duration_s": 1e-3, "bonds_broken": 0,
                                     "added_mass_kg": added * 1e-3}))
            paths.append(p)
    resp, runs = tmp_path / "val.csv", tmp_path / "val_runs.csv"
    dem_stage.gather(design_csv, paths, resp, runs)
    tables, _ = derive_all(read_raw_dir(raw_dir))
    fs, rs = tmp_path / "impact_force_summary.csv", tmp_path / "restitution_summary.csv"
    write_csv(tables["impact_force_summary"], fs)
    write_csv(tables["restitution_summary"], rs)
    out = tmp_path / "validation.csv"
    return dem_stage.validation_table(resp, runs, fs, rs, out), out, paths


def test_validation_without_shoot_masses_simulates_seedlings_as_pots(tmp_path, optimum, raw):
    _, out = design(tmp_path, optimum)
    val, _, _ = fake_validation(tmp_path, out, raw)
    assert (val.simulated_as == "pot").all()
    force = val[val.observable == "impact_force_N"]
    assert sorted(force.specimen.unique()) == ["pot", "seedling"] and len(force) == 8
    for r in force.itertuples():
        assert r.simulated == pytest.approx(np.mean([fake_force(r.drop_height_mm, s, 0.0) for s in (1, 2)]))
        assert r.simulated_n == 2
    assert list(val.columns) == ["observable", "specimen", "drop_height_mm", "measured", "measured_sd",
                                 "measured_n", "simulated", "simulated_sd", "simulated_n", "relative_error_pct",
                                 "simulated_as", "verification"]
    assert val.verification.sum() == 1


def test_validation_seedling_rows_use_the_seedling_runs(tmp_path, optimum, raw):
    with_shoot_column(raw)
    _, record = derive_all(read_raw_dir(raw))
    shoot = dem_stage.seedling_shoot_masses(record)
    df, out = design(tmp_path, optimum, shoot)
    assert len(df) == 8
    val, path, _ = fake_validation(tmp_path, out, raw)
    force = val[val.observable == "impact_force_N"]
    assert len(force) == 8  # one row per specimen and height, as without the column
    for r in force.itertuples():
        added = shoot[r.drop_height_mm] if r.specimen == "seedling" else 0.0
        assert r.simulated == pytest.approx(np.mean([fake_force(r.drop_height_mm, s, added) for s in (1, 2)]))
        assert r.simulated_n == 2
        if r.specimen == "seedling":
            assert r.simulated_as == f"seedling (pot + shoot mass {round(added, 2):g} g)"
            assert r.relative_error_pct == pytest.approx((r.simulated - r.measured) / r.measured * 100)
        else:
            assert r.simulated_as == "pot"
    rest = val[val.observable == "restitution"]
    assert len(rest) >= 1 and (rest.simulated_as == "pot").all()
    for r in rest.itertuples():  # the pot runs' rebound only
        assert r.simulated == pytest.approx(0.2015) and r.simulated_n == 2
    v = val[val.verification]
    assert len(v) == 1 and v.specimen.iloc[0] == "pot" and v.drop_height_mm.iloc[0] == 350.0
    assert "seedling (pot + shoot mass" in path.read_text()


def test_runs_table_gets_added_mass_only_with_seedling_runs(tmp_path, optimum, raw):
    _, out = design(tmp_path, optimum)
    (tmp_path / "a").mkdir()
    _, _, paths = fake_validation(tmp_path / "a", out, raw)
    plain = dem_stage.runs_table(paths, tmp_path / "runs_plain.csv")
    assert "added_mass_kg" not in plain.columns
    df, out2 = design(tmp_path, optimum, {150.0: 2.0}, name="seed.csv")
    (tmp_path / "b").mkdir()
    _, _, paths2 = fake_validation(tmp_path / "b", out2, raw)
    runs = dem_stage.runs_table(paths2, tmp_path / "runs.csv").set_index("run_id")
    assert runs.loc[f"{df.run_id.iloc[4]}-s1", "added_mass_kg"] == pytest.approx(2e-3)
    assert runs.loc[f"{POT_IDS[0]}-s1", "added_mass_kg"] == 0.0


# ------------------------------------------------------------------ bad values in the sheet

@pytest.mark.parametrize("specimen, value, expected", [
    ("seedling", "-2.5", "expected a number >= 0 and < 1000 (in g)"),
    ("seedling", "abc", "expected a number >= 0 and < 1000 (in g)"),
    ("seedling", "", "expected a number >= 0 and < 1000 (in g)"),
    ("seedling", "1e12", "expected a number >= 0 and < 1000 (in g)"),      # ran as a 2.28 MN impact
    ("seedling", "0", "expected a shoot mass > 0 (in g) on a seedling row"),
    ("pot", "1.5", "expected 0 on a pot row"),
    ("pot", "-1", "expected a number >= 0 and < 1000 (in g)"),
])
def test_bad_shoot_mass_names_file_line_column(raw, specimen, value, expected):
    p = with_shoot_column(raw)
    df = pd.read_csv(p, dtype=str, keep_default_na=False)
    i = int(np.flatnonzero(df.specimen == specimen)[2])
    df.loc[i, "shoot_mass_g"] = value
    df.to_csv(p, index=False)
    with pytest.raises(InputError) as exc:
        read_raw_dir(raw)
    msg = str(exc.value)
    assert str(p) in msg and f"line {i + 2} (trial {df.trial[i]})" in msg and "column 'shoot_mass_g'" in msg
    assert expected in msg


def test_shipped_sheets_have_no_shoot_mass():
    assert "shoot_mass_g" not in read_raw_dir(RAW)["impacts"].columns
