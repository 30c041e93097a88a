"""Some of the workflow's steps (potcal/stages.py, issue 38) in-process, on the shipped sheets and hand-made
tables: the factors' average values, the properties step's files, the Plackett-Burman design's file, the
screening step on planted effects, and the steepest-ascent interval with and without pinned levels."""
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from potcal import designs, stages
from potcal.properties import derive_all
from potcal.sheets import read_raw_dir

ROOT = Path(__file__).resolve().parents[1]
FACTORS = [{"symbol": "X1", "name": "a", "unit": "mm", "low": 1.0, "high": 3.0},
           {"symbol": "X2", "name": "b", "low": -4.0, "high": 0.0, "measured": "pot.density_kg_m3"},
           {"symbol": "X3", "name": "c", "unit": "-", "low": 0.2, "high": 0.4}]


def test_the_factors_average_values():
    props = {"pot": {"density_kg_m3": {"mean": "357.5", "sd": 1.0}}}
    assert stages.fixed_values(FACTORS, props) == {"X1": 2.0, "X2": 357.5, "X3": pytest.approx(0.3)}
    assert stages._lookup({"a": {"b": {"c": 4}}}, "a.b.c") == 4.0
    with pytest.raises(KeyError):
        stages._lookup({"a": {}}, "a.b")


def test_the_properties_step_writes_its_tables_and_record(tmp_path):
    raw = ROOT / "data" / "raw"
    record = stages.properties(raw, tmp_path / "p", target_specimen="pot", target_drop_height_mm=350.0)
    tables, expected = derive_all(read_raw_dir(raw), target_specimen="pot", target_drop_height_mm=350.0)
    assert record["source"] == {"raw_dir": str(raw)}
    assert json.loads((tmp_path / "p" / "properties.json").read_text()) == json.loads(json.dumps(record))
    assert {k: v for k, v in record.items() if k != "source"} == json.loads(json.dumps(expected))
    for name, df in tables.items():
        text = (tmp_path / "p" / f"{name}.csv").read_text()
        assert "_line" not in text.splitlines()[0]
        assert text == df.drop(columns=["_line"], errors="ignore").to_csv(index=False)
    other = stages.properties(raw, tmp_path / "q", target_drop_height_mm=150.0, confidence=0.9)
    assert other != record


def test_the_plackett_burman_step_writes_the_design(tmp_path):
    df = stages.design_pb(FACTORS, tmp_path / "pb.csv")
    pd.testing.assert_frame_equal(df, designs.plackett_burman(designs.factors_from_config(FACTORS)))
    pd.testing.assert_frame_equal(pd.read_csv(tmp_path / "pb.csv"), df, check_dtype=False)
    assert len(df) == 12


def _pb_responses(tmp_path):
    """The 12-run design for 5 factors with responses 10 + 2 x1 + 0.05 x2 - x3 - 0.04 x4 + 0.03 x5 (coded):
    effects 4 and -2, and three small ones for Lenth's pseudo standard error."""
    fac = designs.factors_from_config([{"symbol": f"X{k}", "name": f"f{k}", "low": 0.0, "high": 1.0}
                                       for k in range(1, 6)])
    d = designs.plackett_burman(fac)
    d["impact_force_N"] = 10 + 2 * d.X1_coded + 0.05 * d.X2_coded - d.X3_coded - 0.04 * d.X4_coded + 0.03 * d.X5_coded
    path = tmp_path / "pb_responses.csv"
    d.to_csv(path, index=False)
    return path


def test_the_screening_step_on_planted_effects(tmp_path):
    pb = _pb_responses(tmp_path)
    out = {k: tmp_path / f"{k}" for k in ("effects.csv", "selection.json", "half_normal.csv")}
    eff, sel = stages.screening_analysis(pb, {"alpha": 0.05, "max_factors": 3}, out["effects.csv"],
                                         out["selection.json"], out["half_normal.csv"])
    written = pd.read_csv(out["effects.csv"])
    assert list(written.columns) == ["factor", "effect", "sum_of_squares", "contribution_pct", "rank", "lenth_p",
                                     "lenth_t"]
    got = dict(zip(written.factor, written.effect))
    assert got["X1"] == pytest.approx(4.0) and got["X3"] == pytest.approx(-2.0)
    assert [got[f] for f in ("X2", "X4", "X5")] == pytest.approx([0.1, -0.08, 0.06])
    # the sums of squares N e^2 / 4: 48 and 12
    ss = dict(zip(written.factor, written.sum_of_squares))
    assert ss["X1"] == pytest.approx(48.0) and ss["X3"] == pytest.approx(12.0)
    assert sel["selected"] == ["X1", "X3"] and json.loads(out["selection.json"].read_text())["selected"] == ["X1", "X3"]
    hn = pd.read_csv(out["half_normal.csv"])
    assert hn.abs_effect.tolist() == pytest.approx(sorted(abs(v) for v in got.values()), abs=1e-12)
    # pinned factors override the rule; a cap of one keeps the largest
    _, pinned = stages.screening_analysis(pb, {"alpha": 0.05, "max_factors": 3, "pin_factors": ["X5"]},
                                          out["effects.csv"], out["selection.json"], out["half_normal.csv"])
    assert pinned["selected"] == ["X5"] and pinned["pinned"] is True
    _, one = stages.screening_analysis(pb, {"alpha": 0.05, "max_factors": 1}, out["effects.csv"],
                                       out["selection.json"], out["half_normal.csv"])
    assert one["selected"] == ["X1"]


def _path_files(tmp_path, target=7.0):
    path = pd.DataFrame({"step": [0, 1, 2, 3, 4], "X1": [1.0, 1.5, 2.0, 2.5, 3.0],
                         "impact_force_N": [4.0, 5.5, 6.8, 8.0, 9.5]})
    path.to_csv(tmp_path / "sa.csv", index=False)
    (tmp_path / "sel.json").write_text(json.dumps({"selected": ["X1"]}))
    (tmp_path / "props.json").write_text(json.dumps({"target": {"impact_force_N": target}}))
    return tmp_path / "sa.csv", tmp_path / "sel.json", tmp_path / "props.json"


def test_the_steepest_ascent_interval(tmp_path):
    sa, sel, props = _path_files(tmp_path)
    res = stages.steepest_interval(sa, sel, props, {}, tmp_path / "interval.json")
    # the step closest to 7.0 N is step 2 (6.8 N); its neighbours bound the interval
    assert (res["best_step"], res["low_step"], res["high_step"]) == (2, 1, 3)
    assert res["levels"]["X1"] == {"low": 1.5, "centre": 2.0, "high": 2.5}
    assert res["target_N"] == 7.0 and res["pinned"] is False
    assert res["rule"] == "the step closest to the target and its two neighbours"
    assert json.loads((tmp_path / "interval.json").read_text()) == json.loads(json.dumps(res))
    pinned = stages.steepest_interval(sa, sel, props, {"pin_interval": {"X1": ["1.2", 2.2]}}, tmp_path / "p.json")
    assert pinned["levels"] == {"X1": {"low": 1.2, "centre": pytest.approx(1.7), "high": 2.2}}
    assert pinned["pinned"] is True and pinned["best_step"] == 2
