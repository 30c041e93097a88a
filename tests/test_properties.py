"""Bulk-property rules against closed forms and against the paper's published values."""

import numpy as np
import pandas as pd
import pytest

from potcal.properties import derive_all, frustum_volume_mm3, seedling_vs_pot
from potcal.sheets import read_raw_dir

from support import RAW, paper_table


def test_frustum_volume_limits():
    # a = b: a prism a^2 h; b = 0: a pyramid a^2 h / 3
    assert frustum_volume_mm3(10, 10, 7) == pytest.approx(700.0)
    assert frustum_volume_mm3(10, 0, 9) == pytest.approx(300.0)
    # the paper's pot: 40 x 20 x 45 mm -> 42 cm^3 (Table 1)
    assert frustum_volume_mm3(40, 20, 45) == pytest.approx(42000.0)


# function scope, not module: mutation testing (benchmarks/mutation) credits the code a fixture runs to the
# tests that ran it, and a module-scoped fixture runs once, in the first test only
@pytest.fixture
def derived():
    return derive_all(read_raw_dir(RAW))


def test_table1_reproduced(derived):
    _, rec = derived
    t1 = paper_table("table1_pot_basic_properties.csv").set_index("parameter").value
    pot = rec["pot"]
    assert round(pot["volume_cm3"]) == t1["volume"]
    assert round(pot["wet_mass_g"]) == t1["mass"]
    assert round(pot["density_kg_m3"]) == t1["density"]
    # density is mass over volume, in SI
    assert pot["density_kg_m3"] == pytest.approx(pot["mass_kg"] / (pot["volume_cm3"] * 1e-6))
    assert (round(pot["water_content_pct"]["min"], 2), round(pot["water_content_pct"]["max"], 2)) == (58.78, 62.47)


def test_restitution_and_friction_ranges(derived):
    tables, rec = derived
    r = rec["restitution"]
    assert (round(r["pot_pot"]["min"], 2), round(r["pot_pot"]["max"], 2)) == (0.26, 0.48)
    assert (round(r["pot_steel"]["min"], 2), round(r["pot_steel"]["max"], 2)) == (0.17, 0.24)
    f = rec["static_friction"]
    assert (round(f["pot_pot"]["min"], 2), round(f["pot_pot"]["max"], 2)) == (0.75, 0.92)
    assert (round(f["pot_steel"]["min"], 2), round(f["pot_steel"]["max"], 2)) == (0.70, 0.88)
    # the paper's "average values" (verification paragraph)
    assert round(r["pot_pot"]["mean"], 2) == 0.37 and round(r["pot_steel"]["mean"], 2) == 0.21
    assert round(f["pot_pot"]["mean"], 2) == 0.84 and round(f["pot_steel"]["mean"], 2) == 0.79
    # per-trial rules: e = sqrt(h2/h1), mu = tan(phi)
    b = tables["restitution"].iloc[0]
    assert b.restitution == pytest.approx(np.sqrt(b.rebound_height_mm / b.drop_height_mm))
    t = tables["static_friction"].iloc[0]
    assert t.static_friction == pytest.approx(np.tan(np.radians(t.angle_deg)))


def test_table2_forces_and_relative_error(derived):
    tables, rec = derived
    t2 = paper_table("table2_impact_force_by_height.csv")
    s = tables["impact_force_summary"].set_index(["specimen", "drop_height_mm"])["mean"]
    for r in t2.itertuples():
        assert round(s[(r.specimen, float(r.drop_height_mm))], 2) == pytest.approx(r.impact_force_N)
    svp = tables["seedling_vs_pot"].set_index("drop_height_mm").relative_error_pct
    for h, printed in {50: 14.69, 150: 11.55, 250: 11.74, 350: 10.94}.items():
        assert abs(svp[float(h)] - printed) <= 0.005 + 1e-9
    assert rec["target"]["impact_force_N"] == pytest.approx(6.84, abs=0.005)
    assert rec["target"]["n"] == 5 and rec["target"]["ci_half_width_N"] > 0


def test_force_is_pressure_times_area(derived):
    tables, _ = derived
    f = tables["impact_forces"]
    assert np.allclose(f.impact_force_N, f.mean_pressure_kPa * 1e3 * f.contact_area_mm2 * 1e-6)


def test_seedling_vs_pot_definition():
    s = pd.DataFrame({"specimen": ["pot", "seedling"], "drop_height_mm": [350.0, 350.0], "mean": [6.0, 8.0]})
    assert seedling_vs_pot(s).relative_error_pct.iloc[0] == pytest.approx(25.0)  # divided by the seedling force


def test_target_confidence_half_width_is_student_t(derived):
    """The target's 95 % half-width is t(0.975, n - 1) sd / sqrt(n) with the five 350 mm pot trials of
    the shipped sheet: t(0.975, 4) = 2.7764 (any t table: 2.776; the normal 1.96 would be 30 % narrower),
    sd with ddof = 1 of F = P A 1e-3 computed here from the CSV."""
    _, rec = derived
    imp = pd.read_csv(RAW / "impacts.csv")
    pot = imp[(imp.specimen == "pot") & (imp.drop_height_mm == 350)]
    f = (pot.mean_pressure_kPa * pot.contact_area_mm2 * 1e-3).to_numpy()
    assert len(f) == 5
    sd = np.sqrt(np.sum((f - f.mean()) ** 2) / (5 - 1))
    t_975_4 = 2.7764451051977934
    tgt = rec["target"]
    assert tgt["sd_N"] == pytest.approx(sd, rel=1e-12)
    assert tgt["ci_half_width_N"] == pytest.approx(t_975_4 * sd / np.sqrt(5), rel=1e-9)
    assert round(tgt["ci_half_width_N"] / (sd / np.sqrt(5)), 3) == 2.776


def test_a_target_with_one_trial_is_refused():
    """One trial at the target height has no scatter: its interval was NaN, read as 0, and an exact hit
    counted as no match.  Refused, naming the sheet and the config key."""
    import pytest
    from potcal.errors import InputError
    sheets = read_raw_dir(RAW)
    imp = sheets["impacts"]
    at = imp[(imp.specimen == "pot") & (imp.drop_height_mm == 350.0)]
    sheets["impacts"] = imp.drop(index=at.index[1:])
    with pytest.raises(InputError, match=r"impacts.csv: expected at least 2 trials of specimen 'pot' at 350 mm.*"
                                         r"config key 'target'.*got '1 trial'"):
        derive_all(sheets)


# ------------------------------------------------------------------ the record, by hand (mutation testing)


def _by_hand_stats(v):
    from scipy import stats
    v = np.asarray(v, float)
    n = v.size
    sd = np.sqrt(np.sum((v - v.mean()) ** 2) / (n - 1))
    sem = sd / np.sqrt(n)
    return {"n": n, "mean": v.mean(), "sd": sd, "min": v.min(), "max": v.max(), "sem": sem,
            "ci_half_width": stats.t.ppf(0.975, n - 1) * sem}


def test_properties_record_by_hand(derived):
    """Every field of properties.json from the raw sheets, computed here without the module's helpers."""
    tables, rec = derived
    pots = pd.read_csv(RAW / "pots.csv")
    bounce = pd.read_csv(RAW / "bounce.csv")
    tilt = pd.read_csv(RAW / "tilt.csv")
    impacts = pd.read_csv(RAW / "impacts.csv")
    a, b, h = pots.top_side_mm, pots.bottom_side_mm, pots.height_mm
    vol_cm3 = h / 3 * (a * a + a * b + b * b) / 1000
    p = rec["pot"]
    assert p["n_pots"] == len(pots)
    assert (p["top_side_mm"], p["bottom_side_mm"], p["height_mm"]) == pytest.approx((a.mean(), b.mean(), h.mean()),
                                                                                    rel=1e-12)
    assert (p["top_side_m"], p["bottom_side_m"], p["height_m"]) == pytest.approx(
        (a.mean() / 1000, b.mean() / 1000, h.mean() / 1000), rel=1e-12)
    assert p["volume_cm3"] == pytest.approx(vol_cm3.mean(), rel=1e-12)
    assert p["wet_mass_g"] == pytest.approx(pots.wet_mass_g.mean(), rel=1e-12)
    assert p["mass_kg"] == pytest.approx(pots.wet_mass_g.mean() / 1000, rel=1e-12)
    assert p["density_kg_m3"] == pytest.approx((pots.wet_mass_g / 1000 / (vol_cm3 * 1e-6)).mean(), rel=1e-12)
    w = (pots.wet_mass_g - pots.dry_mass_g) / pots.wet_mass_g * 100
    assert p["water_content_pct"] == pytest.approx({"mean": w.mean(), "min": w.min(), "max": w.max()}, rel=1e-12)
    for key, df, col, values in (("restitution", bounce, "pair", np.sqrt(bounce.rebound_height_mm / bounce.drop_height_mm)),
                                 ("static_friction", tilt, "pair", np.tan(np.radians(tilt.angle_deg)))):
        assert sorted(rec[key]) == sorted(pr.replace("-", "_") for pr in df[col].unique())
        for pair in df[col].unique():
            got = rec[key][pair.replace("-", "_")]
            want = _by_hand_stats(values[df[col] == pair])
            assert got == pytest.approx(want, rel=1e-12), (key, pair)
            assert isinstance(got["n"], int) and all(isinstance(got[k], float) for k in got if k != "n")
    force = impacts.mean_pressure_kPa * impacts.contact_area_mm2 / 1000
    rows = rec["impact_force_N"]
    groups = sorted({(s, float(hh)) for s, hh in zip(impacts.specimen, impacts.drop_height_mm)})
    assert [(r["specimen"], r["drop_height_mm"]) for r in rows] == groups
    for r in rows:
        sel = (impacts.specimen == r["specimen"]) & (impacts.drop_height_mm == r["drop_height_mm"])
        want = _by_hand_stats(force[sel])
        assert {k: r[k] for k in ("n", "mean", "sd", "sem", "ci_half_width")} == pytest.approx(
            {k: want[k] for k in ("n", "mean", "sd", "sem", "ci_half_width")}, rel=1e-12)
    t = rec["target"]
    want = _by_hand_stats(force[(impacts.specimen == "pot") & (impacts.drop_height_mm == 350)])
    assert t.pop("specimen") == "pot"
    assert t == pytest.approx({"drop_height_mm": 350.0, "impact_force_N": want["mean"],
                               "sd_N": want["sd"], "n": want["n"], "ci_half_width_N": want["ci_half_width"],
                               "confidence": 0.95}, rel=1e-12)
    # the tables: per-trial values and the summaries' groups
    assert tables["restitution"].restitution.to_numpy() == pytest.approx(
        np.sqrt(bounce.rebound_height_mm / bounce.drop_height_mm).to_numpy(), rel=1e-15)
    assert tables["impact_forces"].impact_force_N.to_numpy() == pytest.approx(force.to_numpy(), rel=1e-15)
    assert "_line" not in tables["impact_forces"].columns   # the reader's line numbers stay out of the table
    rs = tables["restitution_summary"]
    assert list(rs.columns[:2]) == ["pair", "drop_height_mm"] and len(rs) == len(bounce.groupby(["pair", "drop_height_mm"]))
    assert set(tables) == {"pots", "restitution", "restitution_summary", "static_friction", "static_friction_summary",
                           "impact_forces", "impact_force_summary", "seedling_vs_pot"}


def test_summarise_one_trial_and_a_confidence_level():
    """A group of one has no scatter (NaN sd, sem, half-width); the half-width follows the confidence asked."""
    from scipy import stats
    from potcal.properties import summarise
    df = pd.DataFrame({"g": ["b", "a", "a", "a"], "v": [5.0, 1.0, 2.0, 4.0]})
    s = summarise(df, "g", "v", confidence=0.9)
    assert s.g.tolist() == ["a", "b"]              # sorted groups
    a, b = s.iloc[0], s.iloc[1]
    sd = np.std([1.0, 2.0, 4.0], ddof=1)
    assert (a["n"], a["mean"], a["min"], a["max"]) == (3, 7.0 / 3, 1.0, 4.0)
    assert a["sd"] == pytest.approx(sd, rel=1e-12) and a["sem"] == pytest.approx(sd / np.sqrt(3), rel=1e-12)
    assert a.ci_half_width == pytest.approx(stats.t.ppf(0.95, 2) * sd / np.sqrt(3), rel=1e-12)
    assert b["n"] == 1 and b["mean"] == 5.0 and np.isnan(b["sd"]) and np.isnan(b["sem"]) and np.isnan(b["ci_half_width"])
    two = summarise(pd.DataFrame({"g": ["x", "x"], "h": [1, 1], "v": [1.0, 3.0]}), ["g", "h"], "v")
    assert list(two.columns[:2]) == ["g", "h"] and two.sd[0] == pytest.approx(np.sqrt(2.0), rel=1e-12)


def test_target_checks_and_the_confidence_asked(tmp_path):
    """Two trials at the target are enough; a target with no trials is refused in full words; the confidence
    level reaches every summary; a sheet's own row labels do not leak into the tables."""
    from scipy import stats
    from potcal.errors import InputError
    sheets = read_raw_dir(RAW)
    imp = sheets["impacts"]
    at = imp[(imp.specimen == "pot") & (imp.drop_height_mm == 350.0)]
    two = dict(sheets, impacts=imp.drop(index=at.index[2:]))
    _, rec = derive_all(two)
    assert rec["target"]["n"] == 2 and np.isfinite(rec["target"]["ci_half_width_N"])
    with pytest.raises(InputError) as e:
        derive_all(sheets, target_drop_height_mm=123.0)
    assert str(e.value) == ("impacts.csv: expected trials of specimen 'pot' at 123 mm (the calibration target, "
                            "config key 'target'), got 'none'")
    with pytest.raises(InputError) as e:
        derive_all(dict(sheets, impacts=imp.drop(index=at.index[1:])))
    assert str(e.value) == ("impacts.csv: expected at least 2 trials of specimen 'pot' at 350 mm: the calibration "
                            "target (config key 'target') needs the scatter of its trials for its confidence "
                            "interval, got '1 trial'")
    tables, rec = derive_all(sheets, confidence=0.9)
    n = rec["target"]["n"]
    assert rec["target"]["ci_half_width_N"] == pytest.approx(stats.t.ppf(0.95, n - 1) * rec["target"]["sd_N"]
                                                              / np.sqrt(n), rel=1e-12)
    for key in ("restitution", "static_friction"):
        r = next(iter(rec[key].values()))
        assert r["ci_half_width"] == pytest.approx(stats.t.ppf(0.95, r["n"] - 1) * r["sem"], rel=1e-12)
    for name in ("restitution_summary", "static_friction_summary", "impact_force_summary"):
        r = tables[name].iloc[0]
        assert r["ci_half_width"] == pytest.approx(stats.t.ppf(0.95, r["n"] - 1) * r["sem"], rel=1e-12), name
    shifted = {k: v.set_axis(v.index + 100) for k, v in sheets.items()}
    tables, _ = derive_all(shifted)
    for name in ("pots", "restitution", "static_friction", "impact_forces"):
        assert tables[name].index.tolist() == list(range(len(tables[name]))), name
        assert "index" not in tables[name].columns, name


def test_seedling_shoot_mass_and_an_empty_comparison():
    from potcal.properties import seedling_shoot_mass, summarise
    imp = pd.DataFrame({"specimen": ["seedling", "seedling", "seedling", "pot", "seedling", "seedling", "seedling"],
                        "drop_height_mm": [150.0, 150.0, 150.0, 50.0, 50.0, 250.0, 250.0],
                        "shoot_mass_g": [4.0, 5.0, 7.0, 0.0, 3.0, 2.0, 4.0]})
    out = seedling_shoot_mass(imp)
    assert [r["drop_height_mm"] for r in out] == [50.0, 150.0, 250.0]   # sorted by height, seedlings only
    assert out[2]["sd"] == pytest.approx(np.sqrt(2.0), rel=1e-12)       # two trials have a scatter
    assert out[1]["n"] == 3 and out[1]["mean"] == pytest.approx(16 / 3)
    assert out[1]["sd"] == pytest.approx(np.std([4.0, 5.0, 7.0], ddof=1), rel=1e-12)
    assert out[0]["n"] == 1 and np.isnan(out[0]["sd"]) and set(out[0]) == {"drop_height_mm", "n", "mean", "sd"}
    two = summarise(pd.DataFrame({"g": ["a", "a"], "v": [1.0, 2.0]}), "g", "v").iloc[0]
    assert two["sem"] == pytest.approx(0.5, rel=1e-12) and np.isfinite(two["ci_half_width"])
    # no seedling trials: an empty Table 2 with its columns; a height with pots only is left out
    only_pots = pd.DataFrame({"specimen": ["pot"], "drop_height_mm": [50.0], "mean": [4.0]})
    empty = seedling_vs_pot(only_pots)
    assert empty.empty and list(empty.columns) == ["drop_height_mm", "seedling_N", "pot_N", "relative_error_pct"]
    mixed = pd.DataFrame({"specimen": ["pot", "pot", "seedling"], "drop_height_mm": [50.0, 150.0, 150.0],
                          "mean": [4.0, 5.0, 6.0]})
    assert seedling_vs_pot(mixed).drop_height_mm.tolist() == [150.0]
