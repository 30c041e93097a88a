"""Reconstructed raw sheets: regeneration is byte-identical, and the shipped sheets
reproduce the paper's published summaries.

The target checks below deliberately use plain pandas/numpy on the shipped CSVs and
compare with data/raw/paper/ (Table 1, Table 2) rather than the generator's helpers.
"""

import filecmp
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

RAW = Path(__file__).resolve().parents[1] / "data" / "raw"
PAPER = RAW / "paper"
SHEETS = ["pots.csv", "bounce.csv", "tilt.csv", "impacts.csv"]
HEIGHTS = [50, 150, 250, 350]


def r2(x):
    """Round half up to 2 decimals, as the paper's tables are printed (float noise below 1e-9 removed)."""
    from decimal import ROUND_HALF_UP, Decimal

    return float(Decimal(repr(round(float(x), 9))).quantize(Decimal("0.01"), rounding=ROUND_HALF_UP))


@pytest.fixture(scope="module")
def sheets():
    return {name: pd.read_csv(RAW / name) for name in SHEETS}


@pytest.fixture(scope="module")
def table1():
    t = pd.read_csv(PAPER / "table1_pot_basic_properties.csv")
    return dict(zip(t["parameter"], t["value"].astype(float)))


@pytest.fixture(scope="module")
def table2():
    t = pd.read_csv(PAPER / "table2_impact_force_by_height.csv")
    return {(s, int(h)): float(f) for s, h, f in zip(t["specimen"], t["drop_height_mm"], t["impact_force_N"])}


def test_regeneration_is_byte_identical(tmp_path):
    subprocess.run([sys.executable, "-m", "potcal.reconstruct", "--out", str(tmp_path)],
                   check=True, capture_output=True)
    for name in SHEETS:
        assert filecmp.cmp(tmp_path / name, RAW / name, shallow=False), name


# SHA-256 of the paper's tables as transcribed (the shared originals, byte-identical to these copies
# when they were checked in); the repo's copy in data/raw/paper/ is what every test reads
PAPER_TABLES_SHA256 = {
    "table1_pot_basic_properties.csv": "a18935b6aa9b91b2a9c1625d51bfc99bf815198beea04d194b3e37e2ef5fcd1a",
    "table2_impact_force_by_height.csv": "aaa3db66ec6cbbe3216c9c4f21ee05ec0bf9565cee02c06669a470921ad5b555",
    "table3_pb_factor_levels.csv": "ade8f234f1deaf5379e836df82a09dcacb852c1d56f9f30cf20ac7cd3ecf8c34",
    "table4_pb_design_results.csv": "7636e50dcb9c894ac740b3c8bddfebb25f92f081421134ce5797881f3a081680",
    "table5_pb_significance.csv": "da952908c3c3fd91b7a73a01698c4bef17c490c8b3222d7667d9fb6ad6bc9d82",
    "table6_steepest_ascent.csv": "0c3770888a269117eddb275744d8892371ba38c93ecd1dba9c7f704a623c3d7b",
    "table7_bbd_levels.csv": "8d251f6584b648bbf9b1f504b219a8a1d07ea52e2df2d1bbf18ec2eac6607153",
    "table8_bbd_design_results.csv": "01612351d4ccdadc5f8cf8356d3f905b61cd52ae8a09c57d9d17465d70497dfc",
    "table9_bbd_anova.csv": "27fa8a5cd332f2642f596b92afc0dcc6261330e79dbe639e807979e7a6c61242",
}


def test_paper_tables_copied_unchanged():
    """The repo's copy of the paper's nine tables (data/raw/paper/) is the transcription, unchanged:
    no other file there, each file's SHA-256 as recorded.  Reads only the repo, so it runs in any clone."""
    import hashlib

    assert sorted(p.name for p in PAPER.glob("*.csv")) == sorted(PAPER_TABLES_SHA256)
    for name, digest in PAPER_TABLES_SHA256.items():
        assert hashlib.sha256((PAPER / name).read_bytes()).hexdigest() == digest, name


def test_columns(sheets):
    assert list(sheets["pots.csv"].columns) == [
        "pot_id", "top_side_mm", "bottom_side_mm", "height_mm", "wet_mass_g", "dry_mass_g"]
    assert list(sheets["bounce.csv"].columns) == ["trial", "pair", "drop_height_mm", "rebound_height_mm"]
    assert list(sheets["tilt.csv"].columns) == ["trial", "pair", "angle_deg"]
    assert list(sheets["impacts.csv"].columns) == [
        "trial", "specimen", "drop_height_mm", "mean_pressure_kPa", "contact_area_mm2",
        "pot_id", "water_content_pct", "order"]
    for name, df in sheets.items():
        if "trial" in df:
            assert df["trial"].is_unique, name


def test_table1(sheets, table1):
    pots = sheets["pots.csv"]
    a, b, h = pots["top_side_mm"].mean(), pots["bottom_side_mm"].mean(), pots["height_mm"].mean()
    assert (a, b, h) == (table1["top_side"], table1["bottom_side"], table1["height"])
    volume_mm3 = h / 3 * (a**2 + a * b + b**2)
    assert round(volume_mm3 / 1000) == table1["volume"]
    mass = pots["wet_mass_g"].mean()
    assert round(mass) == table1["mass"]
    assert r2(mass) == 15.00
    density = mass / 1000 / (volume_mm3 * 1e-9)  # kg/m3
    assert round(density) == table1["density"]
    assert 8 <= len(pots) <= 12


def test_water_content_range(sheets):
    pots = sheets["pots.csv"]
    w = (pots["wet_mass_g"] - pots["dry_mass_g"]) / pots["wet_mass_g"] * 100  # wet basis
    assert (r2(w.min()), r2(w.max())) == (58.78, 62.47)


@pytest.mark.parametrize("pair,lo,hi,mean", [("pot-pot", 0.26, 0.48, 0.37), ("pot-steel", 0.17, 0.24, 0.21)])
def test_restitution(sheets, pair, lo, hi, mean):
    b = sheets["bounce.csv"]
    b = b[b["pair"] == pair]
    assert 8 <= len(b) <= 10
    assert (b["drop_height_mm"] == 350).all()
    e = np.sqrt(b["rebound_height_mm"] / b["drop_height_mm"])
    assert (r2(e.min()), r2(e.max()), r2(e.mean())) == (lo, hi, mean)


@pytest.mark.parametrize("pair,lo,hi,mean", [("pot-pot", 0.75, 0.92, 0.84), ("pot-steel", 0.70, 0.88, 0.79)])
def test_static_friction(sheets, pair, lo, hi, mean):
    t = sheets["tilt.csv"]
    t = t[t["pair"] == pair]
    assert 8 <= len(t) <= 10
    mu = np.tan(np.deg2rad(t["angle_deg"]))
    assert (r2(mu.min()), r2(mu.max()), r2(mu.mean())) == (lo, hi, mean)


def test_table2_impact_force(sheets, table2):
    imp = sheets["impacts.csv"]
    force = imp["mean_pressure_kPa"] * imp["contact_area_mm2"] * 1e-3
    means = force.groupby([imp["specimen"], imp["drop_height_mm"]]).mean()
    assert {(s, int(h)) for s, h in means.index} == set(table2)
    for (s, h), f in table2.items():
        assert r2(means[(s, h)]) == f, (s, h, means[(s, h)])
    # relative error as defined in the paper: divided by the seedling force, unrounded means
    rel_printed = {50: 14.69, 150: 11.55, 250: 11.74, 350: 10.94}
    for h, r in rel_printed.items():
        rel = (means[("seedling", h)] - means[("pot", h)]) / means[("seedling", h)] * 100
        assert r2(rel) == r, (h, rel)
    counts = imp.groupby(["specimen", "drop_height_mm"]).size()
    assert (counts >= 3).all()


def test_impacts_plausible(sheets):
    imp, pots = sheets["impacts.csv"], sheets["pots.csv"]
    sensels = imp["contact_area_mm2"] / 31.25  # 3.2 sensels/cm2
    assert np.allclose(sensels, np.rint(sensels), atol=1e-9)
    assert imp["mean_pressure_kPa"].between(1, 150).all()  # well inside 0-179 kPa
    assert sorted(imp["order"]) == list(range(1, len(imp) + 1))
    assert not (imp["order"].diff().dropna() == 1).all()  # randomised, not row order
    # scatter of several percent per cell
    force = imp["mean_pressure_kPa"] * imp["contact_area_mm2"] * 1e-3
    cv = force.groupby([imp["specimen"], imp["drop_height_mm"]]).agg(lambda x: x.std() / x.mean())
    assert ((cv > 0.02) & (cv < 0.15)).all(), cv
    # contact area grows with drop height
    area = imp.groupby(["specimen", "drop_height_mm"])["contact_area_mm2"].mean()
    for s in ("seedling", "pot"):
        assert np.all(np.diff(area[s].loc[HEIGHTS].to_numpy()) > 0), area[s]
    # pot ids and their water content
    w = (pots["wet_mass_g"] - pots["dry_mass_g"]) / pots["wet_mass_g"] * 100
    w = pd.Series(w.to_numpy(), index=pots["pot_id"])
    assert imp["pot_id"].isin(w.index).all()
    assert np.allclose(imp["water_content_pct"], w.loc[imp["pot_id"]].to_numpy(), atol=0.005 + 1e-9)


def test_planted_effect_reuse():
    """The builders can also produce non-paper datasets (smoke test of the reuse API)."""
    from potcal import reconstruct as rc

    rng = np.random.default_rng(1)
    pots = rc.pots_sheet(rng, rc.PotSpec())
    cells = [rc.ImpactCell("pot", h, 5.0, 10.0, n=20) for h in HEIGHTS]
    imp = rc.impacts_sheet(rng, cells, pots, effects=rc.ImpactEffects(order_drift=0.01),
                           exact_means=False)
    f = imp["mean_pressure_kPa"] * imp["contact_area_mm2"] * 1e-3
    assert np.corrcoef(imp["order"], f)[0, 1] > 0.5


# --- issue 38: in-process, so that a mutation run reaches the generator ------------------------------------------

def test_regeneration_in_process_is_byte_identical(tmp_path, capsys):
    from potcal import reconstruct as rc
    assert rc.main(["--out", str(tmp_path / "a")]) == 0
    out = capsys.readouterr().out
    assert "wrote " in out and "h=350 mm: seedling" in out and "restitution pot-steel" in out
    # the preset built afresh gives the same sheets
    rc.write_sheets(rc.generate(rc._paper_preset()), tmp_path / "b")
    for name in SHEETS:
        assert filecmp.cmp(tmp_path / "a" / name, RAW / name, shallow=False), name
        assert filecmp.cmp(tmp_path / "b" / name, RAW / name, shallow=False), name
    # another seed: other sheets, still the paper's summaries
    assert rc.main(["--out", str(tmp_path / "c"), "--seed", "5"]) == 0
    assert not filecmp.cmp(tmp_path / "c" / "impacts.csv", RAW / "impacts.csv", shallow=False)


@pytest.mark.parametrize("sheet, column, change", [
    ("pots.csv", "top_side_mm", lambda v: v + 0.1),
    ("pots.csv", "wet_mass_g", lambda v: v + 0.05),
    ("pots.csv", "dry_mass_g", lambda v: v - 0.3),
    ("bounce.csv", "rebound_height_mm", lambda v: v * 1.05),
    ("tilt.csv", "angle_deg", lambda v: v + 0.5),
    ("impacts.csv", "mean_pressure_kPa", lambda v: v * 1.02),
    ("impacts.csv", "contact_area_mm2", lambda v: v + 1.0),
    ("impacts.csv", "order", lambda v: v + 1),
])
def test_the_checks_refuse_sheets_off_the_papers_summaries(sheets, sheet, column, change):
    """A column nudged off the data is caught by check_paper_targets (its asserts are the reconstruction's
    guarantee)."""
    from potcal import reconstruct as rc
    tampered = {k: v.copy() for k, v in sheets.items()}
    df = tampered[sheet]
    df[column] = df[column].astype(float)
    df.loc[:, column] = change(df[column])
    with pytest.raises(AssertionError):
        rc.check_paper_targets(tampered)
    assert rc.check_paper_targets({k: v.copy() for k, v in sheets.items()})["dims_mm"] == (40.0, 20.0, 45.0)
