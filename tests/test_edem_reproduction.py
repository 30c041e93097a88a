"""The EDEM reproduction stage (issue 13): the paper's 35 published points, and the scores of ours against
EDEM's, checked against the paper's own Table 5 and against planted ratios."""
import copy
import math

import numpy as np
import pandas as pd
import pytest
import yaml

from potcal import edem_reproduction as er
from potcal.designs import factors_from_config, plackett_burman
from potcal.errors import InputError
from potcal.io import write_csv
from support import DEM_CONVENTION_KEYS, ROOT

PAPER = ROOT / "data" / "raw" / "paper"
CONFIG = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
FACTORS = CONFIG["factors"]
SYMBOLS = [f["symbol"] for f in FACTORS]


def test_edem_effects_from_table4_are_the_papers_table5():
    """EDEM's effects as the stage computes them from Table 4's responses reproduce the paper's printed
    Table 5 (effects to 2 decimals, ranks), so the comparison of factors uses the paper's numbers."""
    from potcal.screening import main_effects
    pts = er.published_points(PAPER, FACTORS)
    t4 = pts[pts.table == "table4"]
    coded = t4[[f"{s}_coded" for s in SYMBOLS]].rename(columns=lambda c: c[:-6])
    eff = main_effects(coded, t4.edem_N.to_numpy()).set_index("factor")
    t5 = pd.read_csv(PAPER / "table5_pb_significance.csv").set_index("factor")
    for f in t5.index:
        assert eff.loc[f, "effect"] == pytest.approx(t5.loc[f, "effect"], abs=0.005 + 1e-9), f
        assert eff.loc[f, "rank"] == t5.loc[f, "rank"], f


def test_published_points_and_design():
    pts = er.published_points(PAPER, FACTORS)
    assert pts.groupby("table").size().to_dict() == {"table4": 12, "table6": 6, "table8": 17}
    t7 = pd.read_csv(PAPER / "table7_bbd_levels.csv").set_index("factor")
    t8 = pts[pts.table == "table8"]
    assert set(t8.X9) == set(t7.loc["X9", ["level_minus1", "level_0", "level_plus1"]])
    for s, v in er.PAPER_HELD.items():           # the factors the paper did not vary
        assert (pts[pts.table != "table4"][s] == v).all()
    t4 = pts[pts.table == "table4"]
    lo = {f["symbol"]: f["low"] for f in FACTORS}
    assert (t4.X11[t4.X11_coded < 0] == lo["X11"]).all()


def test_design_runs_each_distinct_point_once(tmp_path):
    design = er.design_edem(PAPER, FACTORS, tmp_path / "edem_design.csv")
    tags = ";".join(design.published_as).split(";")
    assert len(tags) == 23 and len(set(tags)) == 23          # every point of Tables 6 and 8, once
    assert len(design) == 18                                # 5 centre runs + Table 6 step 2: one point
    assert design.run_id.is_unique and design.run_id.str.match(r"^edem\d{2}-[0-9a-f]{8}$").all()
    centre = design[design.published_as.str.contains("table8:1;")]
    assert centre[["X5", "X9", "X11"]].iloc[0].tolist() == [0.37, 0.4, 1.77]
    again = er.design_edem(PAPER, FACTORS, tmp_path / "again.csv")
    assert again.run_id.tolist() == design.run_id.tolist()  # stable ids


def _responses(tmp_path, ours_table4, ours_distinct):
    """PB design and responses, edem design and responses, with our responses given by functions of
    EDEM's values (a planted relation); returns the stage's result and table."""
    pb = plackett_burman(factors_from_config(FACTORS))
    write_csv(pb, tmp_path / "pb_design.csv")
    pts = er.published_points(PAPER, FACTORS)
    t4 = pts[pts.table == "table4"]
    coded = [f"{s}_coded" for s in SYMBOLS]
    force = []
    for _, row in pb.iterrows():
        hit = t4[(t4[coded].to_numpy() == row[coded].to_numpy(float)).all(axis=1)]
        force.append(ours_table4(float(hit.edem_N.iloc[0])))
    write_csv(pd.DataFrame({"run_id": pb.run_id, "impact_force_N": force, "impact_force_sd": 0.1,
                            "n_replicates": 3}), tmp_path / "pb.csv")
    design = er.design_edem(PAPER, FACTORS, tmp_path / "edem_design.csv")
    held = pts[pts.table != "table4"].set_index(["table", "table_run"]).edem_N
    forces = []
    for tags in design.published_as:
        edem = [held[(t.split(":")[0], int(t.split(":")[1]))] for t in tags.split(";")]
        forces.append(ours_distinct(edem))
    write_csv(pd.DataFrame({"run_id": design.run_id, "impact_force_N": forces, "impact_force_sd": 0.2,
                            "n_replicates": 1}), tmp_path / "edem.csv")
    result = er.reproduction(PAPER, FACTORS, tmp_path / "pb_design.csv", tmp_path / "pb.csv",
                             tmp_path / "edem_design.csv", tmp_path / "edem.csv", tmp_path / "t.csv",
                             tmp_path / "t.json")
    return result, pd.read_csv(tmp_path / "t.csv"), held


def test_a_planted_ratio_is_measured(tmp_path):
    """Ours = 1.2 x EDEM on Table 4 and 1.2 x the geometric mean of EDEM's values at each distinct point
    of Tables 6 and 8: the scores are the planted ones, computed here independently."""
    result, table, held = _responses(tmp_path, lambda e: 1.2 * e,
                                     lambda es: 1.2 * math.exp(np.mean(np.log(es))))
    assert len(table) == 35
    assert result["rms_log_ratio_table4"] == pytest.approx(math.log(1.2), rel=1e-12)
    # held out: at a point published k times, ln(ours / EDEM_i) = ln 1.2 + ln gm - ln EDEM_i
    design = pd.read_csv(tmp_path / "edem_design.csv")
    lr = []
    for tags in design.published_as:
        edem = np.array([held[(t.split(":")[0], int(t.split(":")[1]))] for t in tags.split(";")])
        lr += list(math.log(1.2) + np.mean(np.log(edem)) - np.log(edem))
    assert result["rms_log_ratio_tables6_8"] == pytest.approx(math.sqrt(np.mean(np.square(lr))), rel=1e-12)
    assert result["mean_log_ratio_table4"] == pytest.approx(math.log(1.2), rel=1e-12)
    assert result["mean_log_ratio_tables6_8"] == pytest.approx(np.mean(lr), rel=1e-12, abs=1e-15)
    # ours follows EDEM's geometric means, which break the orders: the largest break, by a plain loop here
    rows = table[table.table != "table4"].reset_index(drop=True)
    worst = max(math.log(rows.ours_N[a] / rows.ours_N[b]) for a in range(len(rows)) for b in range(len(rows))
                if a != b and math.isclose(rows.X5[a], rows.X5[b]) and rows.X9[a] <= rows.X9[b] + 1e-12
                and rows.X11[a] <= rows.X11[b] + 1e-12)
    assert worst > 0.1
    assert result["ours_largest_order_violation"]["monotone"] == pytest.approx(worst, rel=1e-12)
    # Table 4 effects scale by 1.2; Lenth's test is scale-free: the same p-values and ranks
    for e in result["effects_table4"]:
        assert e["ours_effect_N"] == pytest.approx(1.2 * e["edem_effect_N"], rel=1e-9, abs=1e-12)
        assert e["ours_lenth_p"] == pytest.approx(e["edem_lenth_p"], rel=1e-9)
        assert e["ours_rank"] == e["edem_rank"] and e["same_sign"]
    assert result["edem_repeat_log_sd"] == pytest.approx(np.std(np.log([7.67, 9.68, 9.53, 9.87, 9.46, 9.08]),
                                                                ddof=1), rel=1e-12)


def test_no_relation_is_found_where_none_is_planted(tmp_path):
    """Ours constant (a pot whose force ignores every factor): the correlation with EDEM is 0, the
    slope 0 (the correlation undefined), and every one of our effects 0 while EDEM's are not."""
    result, table, _ = _responses(tmp_path, lambda e: 20.0, lambda es: 20.0)
    assert result["ours_vs_edem"]["slope"] == pytest.approx(0.0, abs=1e-12)
    assert result["ours_vs_edem"]["correlation"] is None
    assert result["ours_largest_order_violation"] == {"monotone": 0.0, "monotone_x5_edem_sign": 0.0}
    assert all(abs(e["ours_effect_N"]) < 1e-12 for e in result["effects_table4"])
    assert max(abs(e["edem_effect_N"]) for e in result["effects_table4"]) > 3.0
    assert np.allclose(table.log_ratio, np.log(20.0 / table.edem_N))


def test_a_missing_response_is_named(tmp_path):
    _responses(tmp_path, lambda e: e, lambda es: es[0])
    resp = pd.read_csv(tmp_path / "edem.csv").iloc[1:]
    write_csv(resp, tmp_path / "edem.csv")
    with pytest.raises(ValueError, match=r"edem.csv: no response for table6 run 1"):
        er.reproduction(PAPER, FACTORS, tmp_path / "pb_design.csv", tmp_path / "pb.csv",
                        tmp_path / "edem_design.csv", tmp_path / "edem.csv", tmp_path / "t.csv", tmp_path / "t.json")


def test_config_checks():
    from potcal.config import check_config
    from snakemake.utils import validate
    cfg = copy.deepcopy(CONFIG)
    validate(cfg, str(ROOT / "workflow" / "schemas" / "config.schema.yaml"), set_default=True)
    check_config(copy.deepcopy(cfg))
    bad = copy.deepcopy(cfg)
    bad["edem_reproduction"]["seeds"] = [7]
    with pytest.raises(InputError, match=r"edem_reproduction.seeds.*among dem.seeds"):
        check_config(bad)
    few = copy.deepcopy(cfg)
    few["factors"] = [f for f in few["factors"] if f["symbol"] != "X2"]
    with pytest.raises(InputError, match=r"edem_reproduction.enabled"):
        check_config(few)
    few["edem_reproduction"]["enabled"] = False
    check_config(few)


def _merged(*overlays):
    """config.yaml with the overlays merged over it as Snakemake does, validated and checked."""
    from potcal.config import check_config
    from snakemake.utils import update_config, validate
    cfg = copy.deepcopy(CONFIG)
    for name in overlays:
        update_config(cfg, yaml.safe_load((ROOT / "config" / name).read_text()))
    validate(cfg, str(ROOT / "workflow" / "schemas" / "config.schema.yaml"), set_default=True)
    check_config(cfg)
    return cfg


def test_the_default_is_the_table_4_pot_with_its_calibration_s_hysteretic_bonds():
    """config.yaml: the conventions identified on Table 4 (one formation distance at every X11, no Hertz
    between bonded spheres, the bulk density, the save-grid peak), with the numbers beyond the paper's
    factors left to the workflow's fits (issue 36): the formation distance fitted to the paper's bond
    count, u to the measured rebound, the plate's limiting pressure the pot's ultimate stress."""
    dem = _merged()["dem"]
    assert dem["contact_while_bonded"] is False and dem["use_bulk_density"] is True
    assert dem["peak_force"] == "stored"
    assert dem["bond_formation_distance_mm"] is None and dem["bond_count"] == 42027
    assert dem["bond_unloading_stiffness_ratio"] == "fit"
    assert dem["yield_pressure_pot_steel_MPa"] == "ultimate_stress"
    assert dem["bond_compressive_strength_MPa"] is None


def test_the_schema_s_defaults_are_the_default_study():
    """A dem block left out entirely gets the schema's default: the same model as config.yaml's (and so does
    each key left out of it)."""
    import copy

    from jsonschema import Draft202012Validator
    from snakemake.utils import validate
    schema_path = ROOT / "workflow" / "schemas" / "config.schema.yaml"
    schema = yaml.safe_load(schema_path.read_text())
    dem_schema = schema["properties"]["dem"]
    assert dem_schema["default"] == CONFIG["dem"]
    for key, node in dem_schema["properties"].items():
        assert node["default"] == CONFIG["dem"][key], key
    Draft202012Validator(schema).validate(CONFIG)
    left_out = copy.deepcopy(CONFIG)
    del left_out["dem"]
    validate(left_out, str(schema_path), set_default=True)
    assert left_out["dem"] == CONFIG["dem"]
    partial = copy.deepcopy(CONFIG)
    partial["dem"] = {"seeds": [1]}
    validate(partial, str(schema_path), set_default=True)
    assert partial["dem"] == dict(CONFIG["dem"], seeds=[1])


@pytest.mark.parametrize("overlay, results_dir, bond_count, bonded_hertz, bulk, peak, u, plate_yield", [
    ("edem_like.yaml", "results_edem_like", 42027, False, True, "stored", None, None),
    ("touching_spheres.yaml", "results_touching_spheres", None, True, False, "instantaneous", None, None),
])
def test_the_overlays_are_valid_configs_with_the_conventions_they_name(overlay, results_dir, bond_count,
                                                                        bonded_hertz, bulk, peak, u, plate_yield):
    """edem_like.yaml (EDEM's elastic bonds on the Table 4 conventions) and touching_spheres.yaml (our
    pot before issue 13) over config.yaml: valid, merged rather than replacing (the seeds kept)."""
    cfg = _merged(overlay)
    dem = cfg["dem"]
    assert cfg["results_dir"] == results_dir
    assert dem["bond_formation_distance_mm"] is None
    assert (dem["bond_count"], dem["contact_while_bonded"], dem["use_bulk_density"],
            dem["peak_force"]) == (bond_count, bonded_hertz, bulk, peak)
    assert (dem["bond_unloading_stiffness_ratio"], dem["yield_pressure_pot_steel_MPa"]) == (u, plate_yield)
    assert dem["bond_compressive_strength_MPa"] is None
    assert dem["seeds"] == CONFIG["dem"]["seeds"]          # merged, not replaced


def test_the_two_seed_overlay_changes_only_the_seeds():
    """config/two_seeds.yaml: the default study on packing seeds 1 and 2, everything else as config.yaml."""
    cfg = _merged("two_seeds.yaml")
    assert cfg["dem"]["seeds"] == [1, 2] and cfg["results_dir"] == "results_two_seeds"
    assert {k: v for k, v in cfg["dem"].items() if k != "seeds"} == \
        {k: v for k, v in _merged()["dem"].items() if k != "seeds"}
    assert {k: v for k, v in cfg.items() if k not in ("dem", "results_dir")} == \
        {k: v for k, v in _merged().items() if k not in ("dem", "results_dir")}


def test_the_quick_pot_keeps_the_touching_sphere_conventions():
    """quick.yaml's coarse pot: the conventions of touching_spheres.yaml (the default's fixed formation
    distance and u are the 2587-sphere pot's), at its own resolution."""
    quick = _merged("quick.yaml")["dem"]
    touching = _merged("touching_spheres.yaml")["dem"]
    assert {k: quick[k] for k in DEM_CONVENTION_KEYS} == {k: touching[k] for k in DEM_CONVENTION_KEYS}
    assert quick["n_particles"] == 300 and quick["scale_bond_radius"] is True


def _pb12():
    pts = er.published_points(PAPER, FACTORS)
    t4 = pts[pts.table == "table4"]
    return t4[[f"{s}_coded" for s in SYMBOLS]].rename(columns=lambda c: c[:-6]).reset_index(drop=True), t4


def test_interaction_alias_on_edems_table4():
    """EDEM's X5 effect (Table 5: -3.18 N) is not the X9 x X11 interaction read in X5's column: each pair
    among X1, X9, X11 sits in X5's column at +-1/3, the raw effect splits exactly into X5's own part and
    the aliased interactions, and X5's own part stays significant."""
    coded, t4 = _pb12()
    a = er.interaction_alias(coded, t4.edem_N.to_numpy())
    t5 = pd.read_csv(PAPER / "table5_pb_significance.csv").set_index("factor")
    assert a["raw_effect"] == pytest.approx(t5.loc["X5", "effect"], abs=0.005)
    assert sorted(abs(i["alias_coefficient"]) for i in a["interactions"]) == pytest.approx([1 / 3] * 3)
    # mean(+1) - mean(-1) of X5's column = X5's own effect + sum(alias coefficient x interaction effect)
    split = a["effect_without_interactions"] + sum(i["alias_coefficient"] * i["effect"] for i in a["interactions"])
    assert split == pytest.approx(a["raw_effect"], abs=1e-9)
    assert a["residual_df"] == 12 - 8
    assert a["effect_without_interactions"] < -2.0 and a["p"] < 0.05


def test_interaction_alias_finds_a_planted_interaction_and_a_planted_effect():
    coded, _ = _pb12()
    x = coded.astype(float)
    rng = np.random.default_rng(5)
    # an interaction and no X5: X5's column shows -1/3 of the X9 x X11 effect (3 N), X5 itself nothing
    y = 10 + 2 * x.X9 + 2.5 * x.X11 + 1.5 * x.X9 * x.X11
    a = er.interaction_alias(coded, y + rng.normal(0, 0.05, 12))
    assert a["raw_effect"] == pytest.approx(-1.0, abs=0.1)
    assert a["effect_without_interactions"] == pytest.approx(0.0, abs=0.15) and a["p"] > 0.05
    inter = {i["pair"]: i for i in a["interactions"]}
    assert inter["X9*X11"]["effect"] == pytest.approx(3.0, abs=0.15) and inter["X9*X11"]["p"] < 0.01
    # a real X5 effect and no interaction: it stays
    a = er.interaction_alias(coded, 10 + 2 * x.X9 - 1.5 * x.X5 + rng.normal(0, 0.05, 12))
    assert a["effect_without_interactions"] == pytest.approx(-3.0, abs=0.15) and a["p"] < 0.01
    assert all(abs(i["effect"]) < 0.2 for i in a["interactions"])


def test_interaction_alias_refuses_what_it_cannot_fit():
    coded, _ = _pb12()
    with pytest.raises(ValueError, match="no column X12"):
        er.interaction_alias(coded, np.ones(12), large=("X9", "X12"))
    with pytest.raises(ValueError, match="cannot fit"):
        er.interaction_alias(coded.iloc[:6], np.arange(6.0))


# --- what EDEM's own numbers allow on the held-out tables (held_out_floors) ---------------------------------

def _pool_adjacent_violators(y):
    """Isotonic regression on a chain, written here independently of the library (the textbook PAV)."""
    blocks = []   # [mean, weight]
    for v in y:
        blocks.append([float(v), 1])
        while len(blocks) > 1 and blocks[-2][0] > blocks[-1][0]:
            m2, w2 = blocks.pop()
            m1, w1 = blocks.pop()
            blocks.append([(m1 * w1 + m2 * w2) / (w1 + w2), w1 + w2])
    return np.concatenate([[m] * w for m, w in blocks])


def test_monotone_fit_closed_forms():
    chain = [(0, 1), (1, 2)]
    assert np.array_equal(er.monotone_fit([1.0, 2.0, 3.0], chain), [1.0, 2.0, 3.0])   # already in order
    assert er.monotone_fit([2.0, 1.0], [(0, 1)]) == pytest.approx([1.5, 1.5], abs=1e-12)
    assert er.monotone_fit([3.0, 1.0, 2.0], chain) == pytest.approx([2.0, 2.0, 2.0], abs=1e-12)
    assert np.array_equal(er.monotone_fit([3.0, 1.0], []), [3.0, 1.0])   # incomparable: nothing to fit
    # both ways (a repeat): the mean, whatever the order
    assert er.monotone_fit([1.0, 4.0], [(0, 1), (1, 0)]) == pytest.approx([2.5, 2.5], abs=1e-12)
    rng = np.random.default_rng(7)
    for n in (2, 5, 12, 23):
        y = rng.normal(size=n)
        chain = [(k, k + 1) for k in range(n - 1)]
        assert er.monotone_fit(y, chain) == pytest.approx(_pool_adjacent_violators(y), abs=1e-10)


def test_monotone_fit_is_the_constrained_optimum_on_a_partial_order():
    """On a 2-D grid (ordered in both coordinates, not a chain) the fit keeps every order and no feasible
    point found by an independent solver (scipy's SLSQP from the data) is closer to the data."""
    from scipy.optimize import minimize
    rng = np.random.default_rng(3)
    grid = pd.DataFrame([{"X9": a, "X11": b, "X5": 0.37} for a in (0.2, 0.4, 0.6) for b in (1.56, 1.77, 1.98)])
    pairs = er.order_pairs(grid, ["X5", "X9", "X11"], ("X9", "X11"))
    assert len(pairs) == 27   # each point below itself-or-above in both coordinates: 36 pairs minus the 9 diagonal
    y = rng.normal(size=len(grid))
    f = er.monotone_fit(y, pairs)
    assert all(f[a] <= f[b] + 1e-12 for a, b in pairs)
    A = np.array([[(k == b) - (k == a) for k in range(len(y))] for a, b in pairs], float)
    ref = minimize(lambda g: np.sum((g - y) ** 2), y, jac=lambda g: 2 * (g - y), method="SLSQP",
                   constraints=[{"type": "ineq", "fun": lambda g: A @ g, "jac": lambda g: A}],
                   options={"ftol": 1e-14, "maxiter": 500})
    assert ref.success
    assert np.sum((f - y) ** 2) <= np.sum((ref.x - y) ** 2) + 1e-10
    assert f == pytest.approx(ref.x, abs=1e-5)


def test_order_pairs():
    pts = pd.DataFrame({"X5": [0.35, 0.35, 0.43, 0.35], "X9": [0.2, 0.4, 0.4, 0.2], "X11": [1.56, 1.56, 1.56, 1.56]})
    pairs = set(er.order_pairs(pts, ["X5", "X9", "X11"], ("X9", "X11")))
    # X5 is held: row 2 (another X5) is comparable with no one; rows 0 and 3 are the same point, both ways
    assert pairs == {(0, 1), (3, 1), (0, 3), (3, 0)}
    pairs = set(er.order_pairs(pts, ["X5", "X9", "X11"], ("X9", "X11"), ("X5",)))
    assert (2, 1) in pairs   # more X5 at the same X9 and X11: below
    assert (1, 2) not in pairs and (0, 2) not in pairs and (2, 0) not in pairs   # less X5, or less X9 too
    with pytest.raises(ValueError, match="X12 is not one of the factors"):
        er.order_pairs(pts, ["X5", "X9", "X11"], ("X12",))


def test_table4_first_order_is_table5_and_fits_table4():
    """The first-order model's coefficients are half of the paper's printed Table 5 effects, and, being
    saturated (12 terms, 12 orthogonal runs), it returns Table 4's responses at Table 4's own physical
    factor values: the physical-to-coded conversion is Table 3's."""
    intercept, coef, predict = er.table4_first_order(er.published_points(PAPER, FACTORS), FACTORS)
    t5 = pd.read_csv(PAPER / "table5_pb_significance.csv").set_index("factor")
    for f in t5.index:
        assert 2 * coef[f] == pytest.approx(t5.loc[f, "effect"], abs=0.005 + 1e-9), f
    pts = er.published_points(PAPER, FACTORS)
    t4 = pts[pts.table == "table4"]
    assert predict(t4) == pytest.approx(t4.edem_N.to_numpy(), abs=1e-9)
    assert intercept == pytest.approx(t4.edem_N.mean(), rel=1e-12)


def test_held_out_floors_on_the_papers_tables():
    """On the paper's tables: the repeat floor is that of the six published repeats (typed here from Tables
    6 and 8), and the floors grow as their classes narrow (any function, then monotone in X9 and X11, then
    also in X5)."""
    r = er.held_out_floors(er.published_points(PAPER, FACTORS), FACTORS)
    assert r["n_points"] == 23
    rep = np.log([7.67, 9.68, 9.53, 9.87, 9.46, 9.08])
    assert r["repeats"]["rms_log_ratio"] == pytest.approx(math.sqrt(np.sum((rep - rep.mean()) ** 2) / 23), rel=1e-9)
    assert r["repeats"]["rms_log_ratio"] < r["monotone"]["rms_log_ratio"] < r["monotone_x5_edem_sign"]["rms_log_ratio"]
    assert r["table4_first_order"]["rms_log_ratio"] > r["repeats"]["rms_log_ratio"]
    for name in ("repeats", "monotone", "monotone_x5_edem_sign"):   # one point fewer: never a larger misfit sum
        n = r["n_points"]
        assert (n - 1) * r[name]["rms_log_ratio_without_it"] ** 2 <= n * r[name]["rms_log_ratio"] ** 2 + 1e-12


def _planted_paper(tmp_path, force):
    """A copy of the paper's tables with EDEM's forces replaced by ``force(frame of physical values)``."""
    import shutil
    paper = tmp_path / "paper"
    shutil.copytree(PAPER, paper)
    pts = er.published_points(PAPER, FACTORS)
    for key, run_col in (("table4", "run"), ("table6", "step"), ("table8", "run")):
        path = paper / er.TABLE_FILES[key]
        t = pd.read_csv(path)
        sub = pts[pts.table == key].set_index("table_run").loc[t[run_col]]
        t["impact_force_N"] = np.asarray(force(sub), float)
        t.to_csv(path, index=False)
    return paper


def test_held_out_floors_find_nothing_where_the_reference_is_consistent(tmp_path):
    """EDEM's forces replaced by one smooth, monotone law (a bond-carried spring: F ~ sqrt(X9) X11, falling
    with X5), linear in nothing: every floor is 0 to round-off; the first-order model, linear, is not."""
    paper = _planted_paper(tmp_path, lambda f: 8.0 * np.sqrt(f.X9 / 0.4) * (f.X11 / 1.77) * (0.37 / f.X5))
    r = er.held_out_floors(er.published_points(paper, FACTORS), FACTORS)
    for name in ("repeats", "monotone", "monotone_x5_edem_sign"):
        assert r[name]["rms_log_ratio"] == pytest.approx(0.0, abs=1e-12), name
    assert r["table4_first_order"]["rms_log_ratio"] > 0.01


def test_held_out_floors_find_a_planted_inconsistency(tmp_path):
    """The same law with Table 8's run 17 (the BBD's top corner in X9 and X11) planted at half its force:
    the monotone floor is the misfit of pooling it with the points it must not fall below, computed here
    by hand, and it is named as the largest misfit; the repeat floor stays 0."""
    law = lambda f: 8.0 * np.sqrt(f.X9 / 0.4) * (f.X11 / 1.77)   # noqa: E731  (no X5: X5 is held in the order)

    def force(f):
        out = law(f).to_numpy().copy()
        if f.index.name == "table_run" and len(f) == 17:   # Table 8
            out[list(f.index).index(17)] *= 0.5
        return out
    paper = _planted_paper(tmp_path, force)
    r = er.held_out_floors(er.published_points(paper, FACTORS), FACTORS)
    assert r["repeats"]["rms_log_ratio"] == pytest.approx(0.0, abs=1e-12)
    m = r["monotone"]
    assert (m["largest_misfit"]["table"], m["largest_misfit"]["run"]) == ("table8", 17)
    assert m["rms_log_ratio_without_it"] == pytest.approx(0.0, abs=1e-12)   # the rest is consistent
    # independently: the points of Tables 6 and 8 at run 17's X5 that it must not fall below, then the
    # least-squares pooling on that little order by brute force over the pooled level
    pts = er.published_points(paper, FACTORS)
    held = pts[pts.table.isin(er.HELD_OUT_TABLES)].reset_index(drop=True)
    ln_f = np.log(held.edem_N.to_numpy())
    k = held.index[(held.table == "table8") & (held.table_run == 17)][0]
    below = [i for i in range(len(held)) if i != k and math.isclose(held.X5[i], held.X5[k])
             and held.X9[i] <= held.X9[k] + 1e-12 and held.X11[i] <= held.X11[k] + 1e-12]
    from scipy.optimize import minimize_scalar
    pooled = minimize_scalar(lambda lv: np.sum((np.minimum(ln_f[below], lv) - ln_f[below]) ** 2) + (lv - ln_f[k]) ** 2,
                             bounds=(ln_f.min() - 1, ln_f.max() + 1), method="bounded", options={"xatol": 1e-12})
    assert len(below) >= 3
    assert m["rms_log_ratio"] ** 2 * len(held) == pytest.approx(pooled.fun, rel=1e-6)


def test_a_first_order_prediction_at_or_below_zero_is_reported_not_logged(tmp_path):
    """A reference steep in X9 and X11 (F = exp(3 (x9 + x11)), coded on Table 3's levels): Table 4's
    first-order model, exact on Table 4, predicts a negative force at the low corner (Table 6's step 1), so
    it has no log ratio and says at how many points; the monotone floors are 0 (the law is monotone)."""
    paper = _planted_paper(tmp_path, lambda f: np.exp(3.0 * ((f.X9 - 0.7) / 0.5 + (f.X11 - 2.08) / 0.52)))
    r = er.held_out_floors(er.published_points(paper, FACTORS), FACTORS)
    first = r["table4_first_order"]
    assert first["rms_log_ratio"] is None and first["mean_log_ratio"] is None
    assert first["non_positive_predictions"] >= 1
    _, _, predict = er.table4_first_order(er.published_points(paper, FACTORS), FACTORS)
    pts = er.published_points(paper, FACTORS)
    held = pts[pts.table.isin(er.HELD_OUT_TABLES)]
    assert first["non_positive_predictions"] == int((predict(held) <= 0).sum())
    assert r["monotone_x5_edem_sign"]["rms_log_ratio"] == pytest.approx(0.0, abs=1e-12)


# --- issue 38: the mutation run's survivors ------------------------------------------------------------------

def test_each_row_carries_its_run_and_replicates_and_the_definition_names_the_keys(tmp_path):
    result, table, _ = _responses(tmp_path, lambda e: 1.1 * e, lambda es: es[0])
    pts = er.published_points(PAPER, FACTORS)
    assert table.table.tolist() == pts.table.tolist()
    assert table.run.tolist() == pts.table_run.astype(int).tolist()       # every row, Table 4's and the rest
    assert table.n_replicates.tolist() == [3] * 12 + [1] * (len(table) - 12)
    assert table.ours_sd_N.tolist() == [0.1] * 12 + [0.2] * (len(table) - 12)
    # the prose definition names the keys it defines as the result spells them
    for key in ("edem_repeat_log_sd", "x5_interaction_alias", "rms_log_ratio_tables6_8_scaled_on_table4",
                "ours_largest_order_violation", "held_out_floors"):
        assert key in result and f"{key}:" in result["definition"], key
    assert "(<= 0: ours keeps them all)" in result["definition"]


def test_table4_levels_must_be_the_papers_to_the_last_digits(tmp_path):
    _responses(tmp_path, lambda e: e, lambda es: es[0])
    pb = pd.read_csv(tmp_path / "pb_design.csv")
    pts = er.published_points(PAPER, FACTORS)
    pts4 = pts[pts.table == "table4"]
    pb_resp = pd.read_csv(tmp_path / "pb.csv")
    assert len(er._ours_for_table4(pts4, pb, pb_resp, SYMBOLS)) == 12
    off = pb.copy()
    off["X9"] = off["X9"] * (1 + 1e-10)      # a level printed to 10 significant digits: not the paper's
    with pytest.raises(ValueError, match="factor levels differ from Table 3's"):
        er._ours_for_table4(pts4, off, pb_resp, SYMBOLS)
    near = pb.copy()
    near["X9"] = near["X9"] * (1 + 1e-13)    # round-off: the same level
    assert len(er._ours_for_table4(pts4, near, pb_resp, SYMBOLS)) == 12


def test_interaction_alias_names_its_factor():
    coded, t4 = _pb12()
    assert er.interaction_alias(coded, t4.edem_N.to_numpy())["factor"] == "X5"
    a = er.interaction_alias(coded, t4.edem_N.to_numpy(), factor="X9", large=("X1", "X11"))
    assert a["factor"] == "X9" and [i["pair"] for i in a["interactions"]] == ["X1*X11"]


def test_summary_lines():
    alias = {"raw_effect": -3.18, "effect_without_interactions": -2.5, "p": 0.0123, "interactions": []}
    r = {"rms_log_ratio_table4": 0.1234, "rms_log_ratio_tables6_8": 0.2, "ours_vs_edem": {"slope": 1.234,
                                                                                            "intercept_N": -0.5},
         "x5_interaction_alias": {"edem": alias, "ours": None, "flat": {**alias, "p": None}}}
    assert er.summary_lines(r) == [
        "RMS log ratio ours/EDEM: Table 4 0.123, Tables 6+8 (held out) 0.200; ours = 1.23 x EDEM + -0.50 N",
        "X5 (edem): -3.18 N on Table 4, -2.50 N without the interactions among X1, X9, X11 (p = 0.0123)"]
    del r["x5_interaction_alias"]
    assert len(er.summary_lines(r)) == 1
