"""Screening and response-surface statistics against the paper's Tables 5 and 9, Eq. 7 and its fit figures,
and against planted effects in synthetic data."""

import numpy as np
import pandas as pd
import pytest
import statsmodels.api as sm
import statsmodels.formula.api as smf

from potcal import designs, optimise, rsm, screening

from support import paper_table

FACTORS = [f"X{i}" for i in range(1, 12)]


def within_printed(ours, printed_text, slack_units=0.5):
    s = str(printed_text).strip()
    dec = len(s.split(".")[1]) if "." in s else 0
    return abs(ours - float(s)) <= slack_units * 10 ** (-dec) + 1e-12


# ------------------------------------------------------------------ screening (Tables 4 -> 5)


@pytest.fixture(scope="module")
def table5_ours():
    t4 = paper_table("table4_pb_design_results.csv")
    return screening.main_effects(t4[FACTORS], t4.impact_force_N).set_index("factor")


def test_table5_effects_ss_contribution_rank(table5_ours):
    t5 = paper_table("table5_pb_significance.csv", dtype=str).set_index("factor")
    for f in FACTORS:
        assert within_printed(table5_ours.loc[f, "effect"], t5.loc[f, "effect"]), f
        assert within_printed(table5_ours.loc[f, "contribution_pct"], t5.loc[f, "contribution_pct"]), f
        assert table5_ours.loc[f, "rank"] == int(t5.loc[f, "rank"]), f
        # X4: the paper prints SS 0.0047 but its own contribution (0.002253 %) implies 0.0048, which we get
        slack = 1.0 if f == "X4" else 0.5
        assert within_printed(table5_ours.loc[f, "sum_of_squares"], t5.loc[f, "sum_of_squares"], slack), f


def test_lenth_pse_by_hand(table5_ours):
    # Lenth 1989 on these effects, by hand: median |c| = 0.68 -> s0 = 1.02; |c| < 2.55 leaves
    # {1.70, 0.68, 0.64, 0.52, 0.45, 0.33, 0.04} (to 2 d.p.) whose median is 0.52 -> PSE = 0.78
    pse = screening.lenth_pseudo_se(table5_ours.effect)
    assert pse == pytest.approx(1.5 * np.median(np.sort(np.abs(table5_ours.effect))[:7]))
    assert round(pse, 2) == 0.78


def test_selection_rule_gives_papers_factors(table5_ours):
    sel = screening.select_significant(table5_ours.reset_index(), alpha=0.05, max_factors=3)
    assert sel["selected"] == ["X5", "X9", "X11"]
    # Lenth's test also flags X1 (rank 4); the cap of 3 factors drops it, as the paper did
    assert sel["significant_by_lenth"] == ["X1", "X5", "X9", "X11"] and sel["dropped_by_cap"] == ["X1"]


def test_lenth_finds_a_planted_effect_and_nothing_in_noise():
    X = designs.plackett_burman_matrix(11)
    rng = np.random.default_rng(7)
    found_planted, false_pos = 0, 0
    n_sim = 400
    for _ in range(n_sim):
        noise = rng.normal(0, 1.0, 12)
        y = 10 + 3.0 * X[:, 4] + noise  # planted: effect of X5 = 6 (six noise sd)
        e = screening.main_effects(pd.DataFrame(X, columns=FACTORS), y)
        s = screening.select_significant(e, alpha=0.05, max_factors=None)
        found_planted += "X5" in s["selected"]
        e0 = screening.main_effects(pd.DataFrame(X, columns=FACTORS), 10 + noise)
        s0 = screening.select_significant(e0, alpha=0.05, max_factors=None)
        false_pos += len(s0["selected"])
    assert found_planted / n_sim > 0.95
    # per-effect false-positive rate near the nominal 5 % (Lenth's test is close to its level)
    assert false_pos / (11 * n_sim) < 0.08


# ------------------------------------------------------------------ response surface (Table 8 -> 9, Eq. 7)


@pytest.fixture(scope="module")
def bbd_fit():
    t8 = paper_table("table8_bbd_design_results.csv")
    return rsm.fit_quadratic(t8[["X5", "X9", "X11"]], t8.impact_force_N, ["X5", "X9", "X11"]), t8


def test_table9_every_cell(bbd_fit):
    fit, _ = bbd_fit
    t9 = paper_table("table9_bbd_anova.csv", dtype=str, keep_default_na=False).set_index("source")
    ours = fit.anova.set_index("source")
    assert list(ours.index) == list(t9.index)
    n_cells = 0
    for src in t9.index:
        for col in ("sum_of_squares", "df", "mean_square", "F_value", "p_value"):
            printed = t9.loc[src, col]
            if printed == "":
                continue
            n_cells += 1
            if printed.startswith("<"):
                assert ours.loc[src, col] < float(printed[1:]), (src, col)
            else:
                assert within_printed(ours.loc[src, col], printed), (src, col, ours.loc[src, col], printed)
    assert n_cells == 63


def test_eq7_coefficients_coded(bbd_fit):
    fit, _ = bbd_fit
    eq7 = {"Intercept": "9.52", "X5": "-0.57", "X9": "0.45", "X11": "-0.40", "X5:X9": "2.13", "X5:X11": "1.82",
           "X9:X11": "-1.51", "X5^2": "1.81", "X9^2": "-1.17", "X11^2": "-0.44"}
    for term, printed in eq7.items():
        assert within_printed(fit.coefficients[term], printed), term


def test_fit_statistics(bbd_fit):
    fit, _ = bbd_fit
    assert round(fit.fit["r2"], 4) == 0.9699
    assert round(fit.fit["adj_r2"], 4) == 0.9312
    assert round(fit.fit["cv_pct"], 2) == 5.60
    assert round(fit.fit["lack_of_fit_p"], 3) == 0.051


def test_anova_matches_statsmodels_type3(bbd_fit):
    """Our partial sums of squares equal statsmodels' type III ANOVA on the same formula."""
    fit, t8 = bbd_fit
    m = smf.ols("impact_force_N ~ X5 + X9 + X11 + X5:X9 + X5:X11 + X9:X11 + I(X5**2) + I(X9**2) + I(X11**2)",
                t8).fit()
    ref = sm.stats.anova_lm(m, typ=3)
    ours = fit.anova.set_index("source")
    names = {"X5": "X5", "X5^2": "I(X5 ** 2)", "X9:X11": "X9:X11", "Residual": "Residual"}
    for o, r in names.items():
        assert ours.loc[o, "sum_of_squares"] == pytest.approx(ref.loc[r, "sum_sq"], rel=1e-10)
    # predicted R^2 from leave-one-out refits
    press = 0.0
    for i in range(len(t8)):
        mi = smf.ols(m.model.formula, t8.drop(index=i)).fit()
        press += (t8.impact_force_N[i] - mi.predict(t8.iloc[[i]]).iloc[0]) ** 2
    assert fit.fit["pred_r2"] == pytest.approx(1 - press / np.sum((t8.impact_force_N - t8.impact_force_N.mean()) ** 2))


def test_quadratic_recovers_planted_surface():
    coded = pd.DataFrame(np.asarray(__import__("pyDOE3").bbdesign(3, center=5), float), columns=["A", "B", "C"])
    X = rsm.model_matrix(coded, ["A", "B", "C"]).to_numpy()
    beta = np.array([5, 1, -2, 0.5, 0.3, 0, -0.7, 1.1, 0, -0.4])
    rng = np.random.default_rng(3)
    y = X @ beta + rng.normal(0, 1e-6, len(X))
    fit = rsm.fit_quadratic(coded, y, ["A", "B", "C"])
    assert np.allclose(fit.coefficients.to_numpy(), beta, atol=1e-5)
    # with nothing planted but noise, lack of fit is not significant on average
    ps = []
    for k in range(200):
        yk = X @ beta + rng.normal(0, 0.5, len(X))
        ps.append(rsm.fit_quadratic(coded, yk, ["A", "B", "C"]).fit["lack_of_fit_p"])
    assert 0.02 < np.mean(np.array(ps) < 0.05) < 0.10


# ------------------------------------------------------------------ optimisation


def test_level_set_and_paper_optima(bbd_fit):
    fit, _ = bbd_fit
    t7 = paper_table("table7_bbd_levels.csv")
    f3 = [designs.Factor(r.factor, r.name, r.unit, r.level_minus1, r.level_plus1) for r in t7.itertuples()]
    table = optimise.solutions_table(fit, f3, 6.84, 0.3, {
        "en": {"X5": 0.35, "X9": 0.53, "X11": 1.97}, "zh": {"X5": 0.36, "X9": 0.22, "X11": 1.66}})
    ours, en, zh = table.iloc[0], table.iloc[1], table.iloc[2]
    assert ours.predicted_force_N == pytest.approx(6.84, abs=1e-6) and ours.match
    # the central solution is no further from the centre than any other grid point on the target band
    ls, summary = optimise.level_set(fit, 6.84, 0.3, 41)
    r_ours = np.linalg.norm([ours.X5_coded, ours.X9_coded, ours.X11_coded])
    near = ls[np.abs(ls.predicted_force_N - 6.84) < 0.01]
    assert r_ours <= np.linalg.norm(near[["X5_coded", "X9_coded", "X11_coded"]].to_numpy(), axis=1).min() + 1e-3
    # Eq. 7 by hand at the English optimum (coded -1, 0.65, 0.952): about 6.87 N; rolling friction at its edge
    assert en.predicted_force_N == pytest.approx(6.87, abs=0.02) and en.at_range_edge and not en.match
    # the Chinese abstract's optimum is far from the target
    assert zh.predicted_force_N > 8.5 and not zh.within_uncertainty
    assert summary["target_reachable"] and 0 < summary["fraction_of_design_region"] < 0.5


def test_unreachable_target_is_said(bbd_fit):
    fit, _ = bbd_fit
    _, summary = optimise.level_set(fit, 30.0, 0.3, 21)
    assert not summary["target_reachable"] and summary["reachable_max_N"] < 30
    sol = optimise.central_solution(fit, 30.0)
    assert not sol["reached"]
