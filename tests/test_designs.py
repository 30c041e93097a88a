"""Designs: the generated designs contain the paper's runs; run ids are stable; the interval rule."""

import numpy as np
import pandas as pd
import pytest

from potcal import designs

from support import paper_table

FACTORS = designs.factors_from_config([
    {"symbol": r.factor, "name": r.name, "unit": r.unit, "low": r.low, "high": r.high}
    for r in paper_table("table3_pb_factor_levels.csv").itertuples()
])


def test_pb12_is_orthogonal_and_balanced():
    X = designs.plackett_burman_matrix(11)
    assert X.shape == (12, 11)
    assert np.array_equal(X.T @ X, 12 * np.eye(11))
    assert np.all(X.sum(axis=0) == 0)


def test_pb_rows_are_the_papers_rows():
    ours = designs.plackett_burman(FACTORS)
    coded = ours[[f"{f.symbol}_coded" for f in FACTORS]].to_numpy(int)
    paper = paper_table("table4_pb_design_results.csv")[[f.symbol for f in FACTORS]].to_numpy(int)
    assert sorted(map(tuple, coded)) == sorted(map(tuple, paper))


def test_pb_physical_values_are_table3_levels():
    ours = designs.plackett_burman(FACTORS)
    for f in FACTORS:
        assert set(np.round(ours[f.symbol], 10)) == {round(f.low, 10), round(f.high, 10)}


def test_run_ids_stable_unique_and_value_dependent():
    a = designs.plackett_burman(FACTORS)
    b = designs.plackett_burman(FACTORS)
    assert a.run_id.tolist() == b.run_id.tolist()
    assert a.run_id.is_unique
    moved = designs.factors_from_config([{"symbol": "X1", "name": "x", "low": 0.31, "high": 0.44}] +
                                        [{"symbol": f.symbol, "name": f.name, "low": f.low, "high": f.high}
                                         for f in FACTORS[1:]])
    c = designs.plackett_burman(moved)
    # only the runs whose physical values changed (X1 at its low level) get a new id
    low = (a.X1_coded < 0).to_numpy()
    assert (a.run_id.to_numpy()[low] != c.run_id.to_numpy()[low]).all()
    assert (a.run_id.to_numpy()[~low] == c.run_id.to_numpy()[~low]).all()


def test_full_range_path_reproduces_table6():
    path = designs.steepest_path(FACTORS, ["X5", "X9", "X11"], {}, {}, rule="full_range", n_steps=6, decimals=2)
    t6 = paper_table("table6_steepest_ascent.csv")
    assert np.allclose(path.X5, t6.X5, atol=1e-9)
    assert np.allclose(path.X9, t6.X9_MN_per_m3, atol=1e-9)
    # the paper stepped X11 by 0.21 mm; equal steps over 1.56-2.60 differ by 0.01 mm at steps 4 and 5
    assert np.allclose(path.X11, t6.X11_mm, atol=0.0100001)
    assert np.allclose(path.X11.iloc[[0, 1, 2, 5]], t6.X11_mm.iloc[[0, 1, 2, 5]], atol=1e-9)


def test_effects_path_follows_effect_signs():
    eff = {"X5": -3.18, "X9": 4.87, "X11": 4.94}
    path = designs.steepest_path(FACTORS, list(eff), eff, {}, rule="effects", n_steps=4, step_coded=0.5,
                                 target_above_centre=False)
    d = path[["X5_coded", "X9_coded", "X11_coded"]].diff().iloc[1]
    # descent (target below the centre response): move against each effect, largest effect by 0.5 coded
    assert d.X5_coded > 0 and d.X9_coded < 0 and d.X11_coded == pytest.approx(-0.5)
    assert d.X9_coded == pytest.approx(-0.5 * 4.87 / 4.94)


def test_interval_rule_gives_table7():
    path = designs.steepest_path(FACTORS, ["X5", "X9", "X11"], {}, {}, rule="full_range", n_steps=6, decimals=2)
    t6 = paper_table("table6_steepest_ascent.csv")
    res = designs.interval_from_path(path, t6.impact_force_N, ["X5", "X9", "X11"], 6.84)
    t7 = paper_table("table7_bbd_levels.csv").set_index("factor")
    assert res["best_step"] == 2 and not res["at_path_end"]
    for s, lv in res["levels"].items():
        assert (lv["low"], lv["centre"], lv["high"]) == pytest.approx(
            (t7.loc[s, "level_minus1"], t7.loc[s, "level_0"], t7.loc[s, "level_plus1"]))
    # the relative errors of Table 6 (against the printed 6.84 N)
    assert np.allclose(np.round(res["relative_error_pct"], 2), t6.relative_error_pct, atol=0.0051)


def test_interval_at_path_end_is_flagged():
    path = pd.DataFrame({"step": [1, 2, 3, 4], "X5": [0.1, 0.2, 0.3, 0.4]})
    res = designs.interval_from_path(path, pd.Series([9.0, 8.0, 7.5, 7.0]), ["X5"], 6.0)
    assert res["at_path_end"] and res["best_step"] == 4 and res["low_step"] == 2


def test_bbd_contains_the_papers_runs():
    t7 = paper_table("table7_bbd_levels.csv")
    f3 = [designs.Factor(r.factor, r.name, r.unit, r.level_minus1, r.level_plus1) for r in t7.itertuples()]
    d = designs.box_behnken(f3, {"X1": 0.37}, centre_points=5)
    assert len(d) == 17 and d.run_id.is_unique
    coded = d[["X5_coded", "X9_coded", "X11_coded"]].to_numpy(int)
    paper = paper_table("table8_bbd_design_results.csv")[["X5", "X9", "X11"]].to_numpy(int)
    assert sorted(map(tuple, coded)) == sorted(map(tuple, paper))
    assert (d.X1 == 0.37).all()


@pytest.mark.parametrize("k", [1, 2])
@pytest.mark.parametrize("centre_points", [1, 5])
def test_response_surface_design_for_one_or_two_factors(k, centre_points):
    """Box-Behnken needs three factors; for one or two the 3^k full factorial takes its place with the
    same total number of centre points: every point of the 3^k grid once, the centre centre_points times
    (the grid's own centre counts), 3^k + centre_points - 1 runs."""
    t7 = paper_table("table7_bbd_levels.csv")
    fk = [designs.Factor(r.factor, r.name, r.unit, r.level_minus1, r.level_plus1) for r in t7.itertuples()][:k]
    d = designs.box_behnken(fk, {"X1": 0.37}, centre_points=centre_points)
    coded = d[[f"{f.symbol}_coded" for f in fk]].to_numpy()
    assert len(d) == 3 ** k + centre_points - 1 and d.run_id.is_unique
    rows = [tuple(r) for r in coded]
    assert rows.count((0.0,) * k) == centre_points
    grid = {tuple(float(v) for v in p) for p in np.array(np.meshgrid(*[[-1, 0, 1]] * k)).reshape(k, -1).T}
    assert set(rows) == grid
    assert all(rows.count(p) == 1 for p in grid if p != (0.0,) * k)
    # physical values: -1/0/+1 are Table 7's levels (X5 0.35, 0.365, 0.38)
    assert sorted(set(np.round(d.X5, 10))) == [0.35, 0.365, 0.38]
    assert (d.X1 == 0.37).all()


def test_no_significant_factor_is_one_message_naming_the_key(tmp_path):
    """A screening that selects nothing used to end in a ValueError traceback in design_steepest; it is one
    message naming screening.pin_factors."""
    import json

    import yaml
    from potcal import stages
    from potcal.errors import InputError
    from support import ROOT
    factors = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["factors"]
    sel = tmp_path / "screening_selection.json"
    sel.write_text(json.dumps({"selected": [], "rule": "Lenth p < 0.05, at most 3 factors by largest |effect|"}))
    with pytest.raises(InputError, match=r"screening_selection.json, config key 'screening.pin_factors': expected at "
                                         r"least one factor chosen by the screening \(Lenth p < 0.05"):
        stages.design_steepest(factors, tmp_path / "unused.csv", sel, tmp_path / "unused.json",
                               tmp_path / "unused.csv", {"rule": "full_range"}, tmp_path / "sa.csv")
    assert not (tmp_path / "sa.csv").exists()


# ------------------------------------------------------------------ the paths' remaining branches (mutation testing)

TWO = [designs.Factor("A", "a", "-", 0.0, 2.0), designs.Factor("B", "b", "mm", 10.0, 20.0),
       designs.Factor("C", "c", "-", -1.0, 1.0)]


def test_effects_path_by_hand():
    """Ascent from the centre: coded step k * 0.4 * b / max|b| per factor, physical = centre + coded * half
    range; the factor not selected stays at its fixed value; columns in order, run ids from the values."""
    path = designs.steepest_path(TWO, ["A", "B"], {"A": 2.0, "B": -1.0}, {"C": 0.25}, rule="effects", n_steps=3,
                                 target_above_centre=True)
    assert list(path.columns) == ["run_id", "run", "step", "A_coded", "B_coded", "A", "B", "C"]
    assert path.run.tolist() == [1, 2, 3] and path.step.tolist() == [1, 2, 3]
    assert path.A_coded.tolist() == pytest.approx([0.0, 0.4, 0.8], abs=1e-15)
    assert path.B_coded.tolist() == pytest.approx([0.0, -0.2, -0.4], abs=1e-15)
    assert path.A.tolist() == pytest.approx([1.0, 1.4, 1.8], abs=1e-15)
    assert path.B.tolist() == pytest.approx([15.0, 14.0, 13.0], abs=1e-12)
    assert path.C.tolist() == [0.25, 0.25, 0.25]
    assert path.run_id.tolist() == [designs.point_id("sa", i + 1, {"A": a, "B": b, "C": 0.25})
                                    for i, (a, b) in enumerate(zip(path.A, path.B))]
    assert all(r.startswith("sa") for r in path.run_id)
    # descent; from a given start; a step of 0.5
    down = designs.steepest_path(TWO, ["A", "B"], {"A": 2.0, "B": -1.0}, {}, rule="effects", n_steps=2,
                                 target_above_centre=False, start_coded=0.1, step_coded=0.5)
    assert down.A_coded.tolist() == pytest.approx([0.1, -0.4]) and down.B_coded.tolist() == pytest.approx([0.1, 0.35])
    # bounds clip the physical values, and the coded columns follow the clipped values; decimals round
    clipped = designs.steepest_path(TWO, ["A", "B"], {"A": 2.0, "B": -1.0}, {}, rule="effects", n_steps=4,
                                    target_above_centre=True, step_coded=0.6, bounds={"A": [0.0, 2.2]}, decimals=1)
    assert clipped.A.tolist() == pytest.approx([1.0, 1.6, 2.2, 2.2])
    assert clipped.A_coded.tolist() == pytest.approx([0.0, 0.6, 1.2, 1.2])
    assert clipped.B.tolist() == pytest.approx([15.0, 13.5, 12.0, 10.5])   # 15 - 1.5 k exactly at one decimal
    rounded = designs.steepest_path(TWO, ["B"], {"B": 3.0}, {}, rule="effects", n_steps=2, target_above_centre=True,
                                    step_coded=0.123, decimals=0)
    assert rounded.B.tolist() == [15.0, 16.0] and rounded.B_coded.tolist() == pytest.approx([0.0, 0.2])


def test_full_range_path_directions_and_refusals():
    eff = {"A": 2.0, "B": -1.0}
    up = designs.steepest_path(TWO, ["A", "B"], eff, {}, rule="full_range", n_steps=3,
                               direction={"A": "up", "B": "down"})
    assert up.A.tolist() == [0.0, 1.0, 2.0] and up.B.tolist() == [20.0, 15.0, 10.0]
    # "effect": the way that moves the response to the target; default "up"
    toward = designs.steepest_path(TWO, ["A", "B"], eff, {}, rule="full_range", n_steps=3,
                                   direction={"A": "effect", "B": "effect"}, target_above_centre=False)
    assert toward.A.tolist() == [2.0, 1.0, 0.0] and toward.B.tolist() == [10.0, 15.0, 20.0]
    small = designs.steepest_path(TWO, ["A"], {"A": 0.5}, {}, rule="full_range", n_steps=2,
                                  direction={"A": "effect"}, target_above_centre=True)
    assert small.A.tolist() == [0.0, 2.0]          # a small positive effect is still upwards
    # a lower bound clips a descent
    low = designs.steepest_path(TWO, ["A"], {"A": 1.0}, {}, rule="effects", n_steps=3, target_above_centre=False,
                                step_coded=0.8, bounds={"A": [0.2, 2.0]})
    assert low.A.tolist() == pytest.approx([1.0, 0.2, 0.2])
    assert designs.steepest_path(TWO, ["B"], eff, {}, rule="full_range", n_steps=2).B.tolist() == [10.0, 20.0]
    with pytest.raises(ValueError, match=r"^direction 'effect' needs to know whether the target lies above the centre$"):
        designs.steepest_path(TWO, ["A"], eff, {}, rule="full_range", n_steps=3, direction={"A": "effect"})
    with pytest.raises(ValueError, match=r"^rule 'effects' needs to know whether the target lies above the centre$"):
        designs.steepest_path(TWO, ["A"], eff, {}, rule="effects", n_steps=3)
    with pytest.raises(ValueError, match=r"^unknown steepest-ascent rule 'other'$"):
        designs.steepest_path(TWO, ["A"], eff, {}, rule="other", n_steps=3)
    with pytest.raises(ValueError, match=r"^no factor selected for the steepest-ascent path$"):
        designs.steepest_path(TWO, ["Z"], eff, {}, rule="full_range", n_steps=3)


def test_interval_from_path_by_hand():
    """The closest step and its neighbours (the levels ordered low < high whichever way the path runs), the
    relative errors against the target, and the path's two ends."""
    path = pd.DataFrame({"step": [1, 2, 3, 4, 5], "A": [0.5, 0.4, 0.3, 0.2, 0.1], "B": [1.0, 2.0, 3.0, 4.0, 5.0]})
    res = designs.interval_from_path(path, pd.Series([10.0, 9.0, 7.9, 6.0, 5.0]), ["A", "B"], 8.0)
    assert (res["best_step"], res["low_step"], res["high_step"], res["at_path_end"]) == (3, 2, 4, False)
    assert res["levels"] == {"A": {"low": 0.2, "centre": 0.3, "high": 0.4}, "B": {"low": 2.0, "centre": 3.0, "high": 4.0}}
    assert res["relative_error_pct"] == pytest.approx([25.0, 12.5, 1.25, 25.0, 37.5])
    first = designs.interval_from_path(path, pd.Series([8.1, 9.0, 9.5, 9.9, 10.0]), ["A"], 8.0)
    assert (first["best_step"], first["low_step"], first["high_step"], first["at_path_end"]) == (1, 1, 3, True)
    assert first["levels"]["A"] == {"low": 0.3, "centre": 0.5, "high": 0.5}
    last = designs.interval_from_path(path, pd.Series([10.0, 9.9, 9.5, 9.0, 8.1]), ["A"], 8.0)
    assert (last["best_step"], last["low_step"], last["high_step"], last["at_path_end"]) == (5, 3, 5, True)
    two = designs.interval_from_path(path.iloc[:2], pd.Series([9.0, 8.0]), ["B"], 8.0)
    assert (two["low_step"], two["high_step"], two["at_path_end"]) == (1, 2, True)
    two = designs.interval_from_path(path.iloc[:2], pd.Series([8.0, 9.0]), ["B"], 8.0)
    assert (two["best_step"], two["low_step"], two["high_step"], two["at_path_end"]) == (1, 1, 2, True)
    three = designs.interval_from_path(path.iloc[:3], pd.Series([9.0, 8.0, 9.0]), ["B"], 8.0)
    assert (three["best_step"], three["low_step"], three["high_step"], three["at_path_end"]) == (2, 1, 3, False)


def test_design_tables_by_hand():
    """Run numbers from 1, run ids by stage, the fixed factors' columns, the default five centre points, and
    the Plackett-Burman matrix beyond 11 factors (pyDOE3's, 16 runs, +-1 integers)."""
    pb = designs.plackett_burman(FACTORS)
    assert pb.run.tolist() == list(range(1, 13)) and list(pb.columns[:2]) == ["run_id", "run"]
    assert [r[:4] for r in pb.run_id] == [f"pb{i:02d}" for i in range(1, 13)]
    bbd = designs.box_behnken(TWO, {"D": 7.5})
    assert len(bbd) == 12 + 5 and bbd.run.tolist() == list(range(1, 18)) and (bbd.D == 7.5).all()
    assert [r[:5] for r in bbd.run_id] == [f"bbd{i:02d}" for i in range(1, 18)] and list(bbd.columns[:2]) == ["run_id", "run"]
    with pytest.raises(ValueError, match=r"^a response-surface design needs at least one factor$"):
        designs.box_behnken([], {})
    m = designs.plackett_burman_matrix(12)
    assert m.shape == (16, 12) and m.dtype.kind == "i" and set(np.unique(m)) == {-1, 1}
    m11 = designs.plackett_burman_matrix(11)
    assert m11.shape == (12, 11) and m11.dtype.kind == "i" and (m11[-1] == -1).all()
    f = designs.factors_from_config([{"symbol": "X1", "name": "shear modulus", "low": 1, "high": 2}])[0]
    assert (f.symbol, f.name, f.unit, f.low, f.high) == ("X1", "shear modulus", "-", 1.0, 2.0)
    f = designs.factors_from_config([{"symbol": "X2", "name": "n", "unit": "mm", "low": 1, "high": 2}])[0]
    assert f.unit == "mm"
