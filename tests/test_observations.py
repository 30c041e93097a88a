"""potcal.discrepancy.observations and catalogue on hand-made sheets (issue 38: their mutation runs)."""
import math

import numpy as np
import pandas as pd
import pytest

from potcal.discrepancy.catalogue import CATALOGUE, catalogue_table
from potcal.discrepancy.observations import (PROVENANCE_FILE, load_provenance, observations, provenance_columns,
                                             status)
from potcal.errors import InputError


def sheets(with_water=True, with_order=True):
    imp = pd.DataFrame({"trial": [1, 2, 3, 4, 5, 6],
                        "specimen": ["pot", "pot", "pot", "seedling", "seedling", "pot"],
                        "drop_height_mm": [50.0, 50.0, 350.0, 350.0, 350.0, 350.0],
                        "mean_pressure_kPa": [10.0, 20.0, 40.0, 30.0, 60.0, 10.0],
                        "contact_area_mm2": [100.0, 100.0, 50.0, 200.0, 100.0, 400.0],
                        "pot_id": ["a", "b", "a", "c", "c", "b"]})
    if with_water:
        imp["water_content_pct"] = [60.0, 61.0, 62.0, 59.0, 60.5, 58.5]
    if with_order:
        imp["order"] = [3, 5, 7, 9, 11, 13]
    bounce = pd.DataFrame({"pair": ["pot-steel", "pot-steel", "pot-pot", "pot-steel", "pot-steel"],
                           "drop_height_mm": [100.0, 100.0, 100.0, 400.0, 400.0],
                           "rebound_height_mm": [25.0, 16.0, 50.0, 0.0, 36.0]})
    pots = pd.DataFrame({"pot_id": ["a", "b", "c"], "wet_mass_g": [100.0, 110.0, 120.0]})
    return {"impacts": imp, "bounce": bounce, "pots": pots}


def test_measured_sheets_are_the_evidence(tmp_path):
    obs = observations(sheets(), tmp_path)
    t = obs.trials
    assert t.specimen.tolist() == ["pot", "pot", "pot", "seedling", "seedling", "pot"]
    np.testing.assert_allclose(t.drop_height_m, [0.05, 0.05, 0.35, 0.35, 0.35, 0.35])
    np.testing.assert_allclose(t.force_N, [1.0, 2.0, 2.0, 6.0, 6.0, 4.0])          # P A 1e-3
    np.testing.assert_allclose(t.water_content_pct, [60.0, 61.0, 62.0, 59.0, 60.5, 58.5])
    np.testing.assert_allclose(t.order_frac, [0.0, 0.2, 0.4, 0.6, 0.8, 1.0])
    assert t.group.tolist() == ["pot@50.0", "pot@50.0", "pot@350.0", "seedling@350.0", "seedling@350.0",
                                "pot@350.0"]
    assert t.sheet_pot_id.tolist() == ["a", "b", "a", "c", "c", "b"] and t.sheet_trial.tolist() == [1, 2, 3, 4, 5, 6]
    assert t.sheet_order.tolist() == [3, 5, 7, 9, 11, 13] and t.sheet_mean_pressure_kPa.iloc[3] == 30.0
    assert t.sheet_contact_area_mm2.iloc[5] == 400.0 and t.sheet_water_content_pct.iloc[0] == 60.0
    # pot-steel bounces only, a zero rebound left out
    np.testing.assert_allclose(obs.rebounds.drop_height_m, [0.1, 0.1, 0.4])
    np.testing.assert_allclose(obs.rebounds.restitution, [0.5, 0.4, 0.3])
    assert obs.rebounds.index.tolist() == [0, 1, 2]
    assert obs.pot_mass_kg == pytest.approx(0.11)
    assert obs.sigma_force is None and obs.sigma_restitution is None
    assert obs.use_water and obs.use_order and obs.water_range_pct == pytest.approx(3.5)
    assert obs.notes == []


def test_one_trial_order_gives_no_division_by_zero(tmp_path):
    s = sheets()
    s["impacts"]["order"] = 4
    np.testing.assert_array_equal(observations(s, tmp_path).trials.order_frac, np.zeros(6))
    s["impacts"]["order"] = [0, 0, 0, 1, 1, 1]        # a range of 1: o - min over 1
    np.testing.assert_array_equal(observations(s, tmp_path).trials.order_frac, [0, 0, 0, 1, 1, 1])


def test_missing_columns_are_named(tmp_path):
    obs = observations(sheets(with_water=False, with_order=False), tmp_path)
    assert not obs.use_water and not obs.use_order and obs.water_range_pct == 0.0
    assert obs.trials.water_content_pct.isna().all() and obs.trials.order_frac.isna().all()
    assert obs.notes == ["impacts.csv has no column water_content_pct: its candidate cannot be tested.",
                         "impacts.csv has no column order: its candidate cannot be tested."]
    assert "sheet_order" not in obs.trials and "sheet_water_content_pct" not in obs.trials


def test_summary_forces_and_rebounds_are_means_with_an_assumed_scatter(tmp_path):
    (tmp_path / PROVENANCE_FILE).write_text("sheet,column,status,note\nimpacts.csv,impact_force_N,summary,x\n"
                                            "bounce.csv,rebound_height_mm,reconstructed,y\n")
    obs = observations(sheets(), tmp_path, assumed_trial_cv=0.1)
    # geometric means per specimen and height: pot@50 sqrt(1*2), pot@350 sqrt(2*4), seedling@350 6
    np.testing.assert_allclose(obs.trials.force_N, [math.sqrt(2)] * 2 + [math.sqrt(8), 6.0, 6.0, math.sqrt(8)])
    assert obs.sigma_force == pytest.approx(math.sqrt(math.log(1.01)))
    np.testing.assert_allclose(obs.rebounds.restitution, [math.sqrt(0.2)] * 2 + [0.3])
    assert obs.sigma_restitution == pytest.approx(0.5 * math.sqrt(math.log(1.01)))
    # with the forces summaries, neither the water content nor the order is evidence
    assert not obs.use_water and not obs.use_order and obs.water_range_pct == 0.0
    assert obs.notes == [
        "impacts.csv forces are summary: only the per-condition means are used, with an assumed trial scatter "
        "of CV 0.100; within-height scatter is not evidence.",
        "impacts.csv column water_content_pct is not used as evidence (measured).",
        "impacts.csv column order is not used as evidence (measured).",
        "bounce.csv rebounds are summary values: only the per-height mean restitution is used."]


def test_a_column_not_measured_is_not_evidence(tmp_path):
    (tmp_path / PROVENANCE_FILE).write_text("sheet,column,status,note\nimpacts.csv,order,reconstructed,x\n")
    obs = observations(sheets(), tmp_path)
    assert obs.use_water and not obs.use_order and obs.sigma_force is None
    assert obs.notes == ["impacts.csv column order is not used as evidence (reconstructed)."]
    (tmp_path / PROVENANCE_FILE).write_text("sheet,column,status,note\nimpacts.csv,water_content_pct,summary,x\n")
    obs = observations(sheets(), tmp_path)
    assert not obs.use_water and obs.use_order and obs.water_range_pct == 0.0
    assert obs.notes == ["impacts.csv column water_content_pct is not used as evidence (summary)."]
    # a summary rebound sheet without a usable bounce: nothing to average
    (tmp_path / PROVENANCE_FILE).write_text("sheet,column,status,note\nbounce.csv,rebound_height_mm,summary,x\n")
    s = sheets()
    s["bounce"] = s["bounce"][s["bounce"].pair == "pot-pot"]
    obs = observations(s, tmp_path)
    assert len(obs.rebounds) == 0 and obs.sigma_restitution is None and obs.notes == []


def test_load_provenance(tmp_path):
    assert load_provenance(tmp_path) == {}
    (tmp_path / PROVENANCE_FILE).write_text("sheet,column,status,note\nimpacts.csv,order,summary,\n"
                                            "bounce.csv,rebound_height_mm,measured,x\n")
    prov = load_provenance(tmp_path)
    assert prov == {("impacts.csv", "order"): "summary", ("bounce.csv", "rebound_height_mm"): "measured"}
    assert status(prov, "impacts.csv", "order") == "summary" and status(prov, "pots.csv", "x") == "measured"
    (tmp_path / PROVENANCE_FILE).write_text("sheet,column,note\nimpacts.csv,order,x\n")
    with pytest.raises(InputError, match=r"provenance.csv, column 'status': expected columns sheet, column, "
                                         r"status, note, got 'missing'"):
        load_provenance(tmp_path)
    (tmp_path / PROVENANCE_FILE).write_text("sheet,column,status\nimpacts.csv,order,unknown\n")
    with pytest.raises(InputError) as err:
        load_provenance(tmp_path)
    assert str(err.value) == (f"{tmp_path / PROVENANCE_FILE}, line 2, column 'status': expected one of measured, "
                              "summary, reconstructed, got 'unknown'")
    # every cell read as text: a number is named as the text it is
    (tmp_path / PROVENANCE_FILE).write_text("sheet,column,status\nimpacts.csv,order,1\n")
    with pytest.raises(InputError, match=r"column 'status': expected one of .*, got '1'$"):
        load_provenance(tmp_path)
    (tmp_path / PROVENANCE_FILE).write_text("sheet,column,status\nimpacts.csv,order,summary\npots.csv,colour,x\n")
    with pytest.raises(InputError, match=r"line 3, column 'column': expected a column of pots.csv: pot_id, "
                                         r"top_side_mm.*got 'colour'$"):
        load_provenance(tmp_path)
    (tmp_path / PROVENANCE_FILE).write_text("sheet,column,status\nimpacts.csv,ordr,summary\n")
    with pytest.raises(InputError, match=r"got \"ordr \(did you mean 'order'\?\)\"|got 'ordr \(did you mean"):
        load_provenance(tmp_path)
    (tmp_path / PROVENANCE_FILE).write_text("sheet,column,status\nimpact.csv,order,summary\n")
    with pytest.raises(InputError, match=r"line 2, column 'sheet': expected a sheet file name: pots.csv, "
                                         r"bounce.csv, tilt.csv, impacts.csv, got 'impact.csv'"):
        load_provenance(tmp_path)
    (tmp_path / PROVENANCE_FILE).write_bytes(b'sheet,column,status\n"impacts.csv,order\n')
    with pytest.raises(InputError, match="expected a readable CSV with columns sheet, column, status, note"):
        load_provenance(tmp_path)


def test_provenance_columns():
    cols = provenance_columns()
    assert cols["impacts.csv"][-1] == "impact_force_N" and "shoot_mass_g" in cols["impacts.csv"]
    assert "impact_force_N" not in cols["bounce.csv"] and cols["tilt.csv"] == ("trial", "pair", "angle_deg")


def test_catalogue_table():
    t = catalogue_table()
    assert list(t.columns) == ["candidate", "kind", "acts_on", "parameter", "unit", "lower", "upper", "rationale",
                               "signature", "separated_by", "magnitude"]
    assert t.candidate.tolist() == [c.name for c in CATALOGUE]
    for (_, row), c in zip(t.iterrows(), CATALOGUE):
        p = c.parameters[0]
        assert row.to_dict() == {"candidate": c.name, "kind": c.kind, "acts_on": c.acts_on, "parameter": p.name,
                                 "unit": p.unit, "lower": p.lower, "upper": p.upper, "rationale": c.rationale,
                                 "signature": c.signature, "separated_by": c.separated_by,
                                 "magnitude": c.magnitude}
