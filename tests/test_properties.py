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


@pytest.fixture(scope="module")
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
