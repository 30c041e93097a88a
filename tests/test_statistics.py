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


# function scope, not module: mutation testing (benchmarks/mutation) credits the code a fixture runs to the
# tests that ran it, and a module-scoped fixture runs once, in the first test only
@pytest.fixture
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


def test_lenth_pse_t_and_p_on_table4_by_hand(table5_ours):
    """Lenth (1989) step by step on Table 4's effects, computed here from the design itself:
    s0 = 1.5 median|c|, PSE = 1.5 median{|c| : |c| < 2.5 s0}, t = c / PSE, p two-sided on m/3
    degrees of freedom, the t tail written as the regularised incomplete beta function
    P(|T| > t) = I_{nu/(nu + t^2)}(nu/2, 1/2).  Pins the degrees of freedom (m - 1 = 10 gives
    p(X1) = 0.0039 instead of 0.0235) and the PSE."""
    from scipy import special
    t4 = paper_table("table4_pb_design_results.csv")
    y = t4.impact_force_N.to_numpy()
    c = np.array([y[t4[f] > 0].mean() - y[t4[f] < 0].mean() for f in FACTORS])
    a = np.sort(np.abs(c))                      # 0.04 0.33 0.45 0.52 0.643 0.677 1.70 2.92 3.18 4.87 4.94
    s0 = 1.5 * a[5]                             # the median of 11 is the 6th: 1.5 x 0.6767 = 1.015
    assert s0 == pytest.approx(1.015)
    kept = a[a < 2.5 * s0]                      # below 2.5375: the seven smallest (1.70 in, 2.92 out)
    assert len(kept) == 7
    pse = 1.5 * kept[3]                         # median of 7 is the 4th, |X6| = 0.52: PSE = 0.78
    assert pse == pytest.approx(0.78, abs=1e-12)
    nu = 11 / 3.0
    t = c / pse
    p = special.betainc(nu / 2, 0.5, nu / (nu + t * t))
    assert screening.lenth_pseudo_se(c) == pytest.approx(pse, rel=1e-12)
    assert table5_ours.attrs["lenth_pse"] == pytest.approx(pse, rel=1e-12)
    assert np.allclose(table5_ours.lenth_t.to_numpy(), t, rtol=1e-10)
    assert np.allclose(table5_ours.lenth_p.to_numpy(), p, rtol=1e-8)
    # the same numbers to 4 decimals: X1 t = 2.9167/0.78 = 3.7393, p = 0.0235; X11 t = 6.3291, p = 0.0043
    for f, t_printed, p_printed in (("X1", 3.7393, 0.0235), ("X11", 6.3291, 0.0043)):
        assert round(table5_ours.loc[f, "lenth_t"], 4) == t_printed and round(table5_ours.loc[f, "lenth_p"], 4) == p_printed
    assert round(table5_ours.loc["X3", "lenth_p"], 3) == 0.101      # X3 (rank 5) is not significant


def test_lenth_trims_below_two_and_a_half_s0():
    """An effect between 2.0 s0 and 2.5 s0 stays in the trimmed set.  |c| = 0.2 0.4 0.6 1.0 1.2 3.5 10:
    median 1.0, s0 = 1.5, 2.5 s0 = 3.75 > 3.5 (> 2.0 s0 = 3.0), so the kept set is the six smallest,
    median (0.6 + 1.0)/2 = 0.8 and PSE = 1.2 (a bound of 2.0 s0 would drop 3.5: PSE = 0.9);
    t = c/1.2 with 7/3 degrees of freedom."""
    from scipy import special
    c = np.array([0.2, -0.4, 0.6, 1.0, -1.2, 3.5, -10.0])
    assert screening.lenth_pseudo_se(c) == pytest.approx(1.2, rel=1e-12)
    t, p, pse = screening.lenth_test(c)
    assert pse == pytest.approx(1.2, rel=1e-12)
    assert np.allclose(t, c / 1.2, rtol=1e-12)
    nu = 7 / 3.0
    assert np.allclose(p, special.betainc(nu / 2, 0.5, nu / (nu + (c / 1.2) ** 2)), rtol=1e-8)


def test_lenth_trims_strictly_below_two_and_a_half_s0():
    """An effect exactly at 2.5 s0 is trimmed (Lenth: |c| < 2.5 s0).  |c| = 0.5 1 2 7.5 40: median 2,
    s0 = 3, 2.5 s0 = 7.5, so the kept set is 0.5 1 2 and PSE = 1.5 median = 1.5 (keeping 7.5 would give
    1.5 * 1.5 = 2.25).  All these numbers are exact in binary."""
    assert screening.lenth_pseudo_se([0.5, -1.0, 2.0, 7.5, -40.0]) == 1.5


def test_lenth_with_no_spread_at_all():
    """Effects all zero (a response that does not change, given as ints): s0 = 0, no effect below 2.5 s0,
    PSE = 0, and every t is infinite (float) with p = 0: the test cannot tell noise from effect."""
    assert screening.lenth_pseudo_se([0, 0, 0, 0]) == 0.0
    t, p, pse = screening.lenth_test([0, 0, 0, 0])
    assert pse == 0.0 and t.dtype == float and np.isinf(t).all() and (t > 0).all() and p.tolist() == [0.0] * 4


def test_effects_with_ties_rank_by_the_lowest_rank():
    """Two factors with equal sums of squares share the better rank (Design-Expert's 1, 1, 3), as ints.
    Runs (A, B, C) of a 2^(3-1) design with y = 3A + 3B + C: effects 6, 6, 2 (the factors' own)."""
    coded = pd.DataFrame({"A": [-1, 1, -1, 1], "B": [-1, -1, 1, 1], "C": [1, -1, -1, 1]})
    y = 3 * coded.A + 3 * coded.B + coded.C
    eff = screening.main_effects(coded, y.tolist())
    assert eff.effect.tolist() == [6.0, 6.0, 2.0]
    assert eff["rank"].tolist() == [1, 1, 3] and eff["rank"].dtype == "int64"
    assert eff.sum_of_squares.tolist() == [36.0, 36.0, 4.0]
    three = screening.main_effects(coded, (2 * (coded.A + coded.B + coded.C)).tolist())   # a three-way tie
    assert three["rank"].tolist() == [1, 1, 1]


def test_selection_cap_and_its_absence():
    """max_factors None keeps every significant factor, 1 keeps the largest |effect|; none significant
    leaves a note saying what it means for the next stage."""
    e = pd.DataFrame({"factor": ["A", "B", "C"], "effect": [1.0, -5.0, 3.0], "lenth_p": [0.01, 0.001, 0.02]})
    assert screening.select_significant(e, alpha=0.05, max_factors=None)["selected"] == ["A", "B", "C"]
    one = screening.select_significant(e, alpha=0.05, max_factors=1)
    assert one["selected"] == ["B"] and one["dropped_by_cap"] == ["A", "C"] and "note" not in one
    none = screening.select_significant(e, alpha=0.001, max_factors=3)
    assert none["selected"] == [] and none["note"] == ("no factor is significant: the response surface "
                                                       "stage has nothing to fit")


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


# function scope, not module: mutation testing (benchmarks/mutation) credits the code a fixture runs to the
# tests that ran it, and a module-scoped fixture runs once, in the first test only
@pytest.fixture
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


def test_adequate_precision_by_hand(bbd_fit):
    """Design-Expert's adequate precision, (max yhat - min yhat) / sqrt(mean prediction variance), by hand
    for Table 8's fit: least squares on the ten quadratic columns written out here, MSE = SSE / (17 - 10),
    the mean prediction variance MSE x mean_i x_i' (X'X)^-1 x_i (= p MSE / n, since trace H = p).  From
    the paper's printed numbers alone (Eq. 7's coefficients at Table 8's points: range 7.33 N; Table 9's
    residual mean square 0.29) it is 7.33 / sqrt(10 x 0.29 / 17) = 17.75."""
    fit, t8 = bbd_fit
    a, b, c = (t8[k].to_numpy(float) for k in ("X5", "X9", "X11"))
    X = np.column_stack([np.ones(len(a)), a, b, c, a * b, a * c, b * c, a * a, b * b, c * c])
    y = t8.impact_force_N.to_numpy()
    beta, *_ = np.linalg.lstsq(X, y, rcond=None)
    yhat = X @ beta
    mse = np.sum((y - yhat) ** 2) / (17 - 10)
    mean_var = mse * np.mean(np.einsum("ij,jk,ik->i", X, np.linalg.inv(X.T @ X), X))
    assert fit.fit["adeq_precision"] == pytest.approx((yhat.max() - yhat.min()) / np.sqrt(mean_var), rel=1e-9)
    eq7 = np.array([9.52, -0.57, 0.45, -0.40, 2.13, 1.82, -1.51, 1.81, -1.17, -0.44])
    printed = np.ptp(X @ eq7) / np.sqrt(10 * 0.29 / 17)
    assert printed == pytest.approx(17.75, abs=0.01)
    assert fit.fit["adeq_precision"] == pytest.approx(printed, rel=0.01)
    assert fit.fit["adeq_precision"] > 4    # Design-Expert's rule: above 4 the signal is adequate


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


def test_outside_design_region_is_any_factor_beyond_its_range(bbd_fit):
    """A solution is outside the design region when any one factor lies beyond its +-1 level (the
    region is the cube), not only when all do.  Table 7's levels: X5 0.35-0.38 (coded (x - 0.365)/0.015),
    X9 0.2-0.6, X11 1.56-1.98."""
    fit, _ = bbd_fit
    t7 = paper_table("table7_bbd_levels.csv")
    f3 = [designs.Factor(r.factor, r.name, r.unit, r.level_minus1, r.level_plus1) for r in t7.itertuples()]
    table = optimise.solutions_table(fit, f3, 6.84, 0.3, {
        "one out": {"X5": 0.41, "X9": 0.4, "X11": 1.77},      # X5 coded +3, the others at the centre
        "all out": {"X5": 0.41, "X9": 0.9, "X11": 2.40},      # coded +3, +2.5, +3
        "inside": {"X5": 0.37, "X9": 0.3, "X11": 1.70},       # coded +0.33, -0.5, -0.33
        "on the edge": {"X5": 0.38, "X9": 0.4, "X11": 1.77}}).set_index("solution")
    assert table.loc["one out", "X5_coded"] == pytest.approx(3.0)
    assert table.loc["one out", "outside_design_region"] and table.loc["all out", "outside_design_region"]
    assert not table.loc["inside", "outside_design_region"] and not table.loc["inside", "at_range_edge"]
    # on the +1 level exactly: at the edge (never a match) but not outside
    assert table.loc["on the edge", "at_range_edge"] and not table.loc["on the edge", "outside_design_region"]
    assert not table.loc["one out", "match"]


def test_unreachable_target_is_said(bbd_fit):
    fit, _ = bbd_fit
    _, summary = optimise.level_set(fit, 30.0, 0.3, 21)
    assert not summary["target_reachable"] and summary["reachable_max_N"] < 30
    sol = optimise.central_solution(fit, 30.0)
    assert not sol["reached"]


# ------------------------------------------------------------------ screening's remaining paths (mutation testing)


def test_half_normal_scores_are_the_closed_form_quantiles():
    """Sorted |c| beside Phi^-1(0.5 + 0.5 (i - 0.5) / m), here for m = 4: the quantiles of 0.5625, 0.6875,
    0.8125, 0.9375 (Daniel's half-normal plot)."""
    from scipy.special import ndtri
    hn = screening.half_normal_scores([-3.0, 0.5, 2.0, -1.0])
    assert hn.abs_effect.tolist() == [0.5, 1.0, 2.0, 3.0]
    expected = [ndtri(p) for p in (0.5625, 0.6875, 0.8125, 0.9375)]
    assert hn.half_normal_quantile.to_numpy() == pytest.approx(expected, rel=1e-12)
    assert list(hn.columns) == ["abs_effect", "half_normal_quantile"]


def _effects(values, p_values):
    df = pd.DataFrame({"factor": [f"X{k + 1}" for k in range(len(values))], "effect": values, "lenth_p": p_values})
    df.attrs["lenth_pse"] = 0.7
    return df


def test_selection_caps_by_largest_effect_and_keeps_the_design_order():
    e = _effects([1.0, -5.0, 0.1, 3.0, -2.0], [0.01, 0.001, 0.9, 0.02, 0.04])
    s = screening.select_significant(e, alpha=0.05, max_factors=3)
    assert s["significant_by_lenth"] == ["X1", "X2", "X4", "X5"]        # the design's order
    assert s["selected"] == ["X2", "X4", "X5"] and s["dropped_by_cap"] == ["X1"]   # |1.0| is the smallest
    assert s["lenth_pse"] == 0.7 and s["alpha"] == 0.05 and s["max_factors"] == 3 and s["pinned"] is False
    assert s["rule"] == "Lenth p < 0.05, at most 3 factors by largest |effect|" and "note" not in s
    # p exactly at alpha is not significant (p < alpha), and no cap keeps every significant factor
    e2 = _effects([1.0, 2.0], [0.05, 0.049])
    s2 = screening.select_significant(e2, alpha=0.05, max_factors=None)
    assert s2["selected"] == ["X2"] and s2["dropped_by_cap"] == []


def test_selection_pinned_overrides_and_an_empty_selection_is_noted():
    e = _effects([1.0, -5.0, 0.1], [0.01, 0.001, 0.9])
    s = screening.select_significant(e, alpha=0.05, max_factors=3, pinned=["X3", "X1"])
    assert s["selected"] == ["X3", "X1"] and s["pinned"] is True
    assert s["rule"].endswith(" (overridden by config)")
    assert s["significant_by_lenth"] == ["X1", "X2"]                      # still recorded
    with pytest.raises(ValueError, match=r"pinned factors \['X9'\] are not among the screened factors"):
        screening.select_significant(e, alpha=0.05, max_factors=3, pinned=["X1", "X9"])
    none = screening.select_significant(_effects([0.1, 0.2], [0.5, 0.6]), alpha=0.05, max_factors=3)
    assert none["selected"] == [] and "nothing to fit" in none["note"]
    # without a stored PSE the record computes it from the effects (Lenth: 1.5 median|c| here, no trimming)
    e3 = _effects([1.0, 2.0, 3.0], [0.5, 0.5, 0.5])
    e3.attrs.clear()
    assert screening.select_significant(e3, alpha=0.05, max_factors=3)["lenth_pse"] == pytest.approx(
        screening.lenth_pseudo_se([1.0, 2.0, 3.0]), rel=1e-12)


def test_main_effects_refuses_a_level_other_than_plus_minus_one():
    with pytest.raises(ValueError, match="factor X1: a two-level design holds only -1 and \\+1"):
        screening.main_effects(pd.DataFrame({"X1": [-1, 0, 1, 1]}), [1.0, 2.0, 3.0, 4.0])


# ------------------------------------------------------------------ optimisation's remaining paths (mutation testing)


class PlaneFit:
    """A response surface y = b + a.x (coded), whose level sets and nearest points have closed forms."""

    def __init__(self, a, b, factors=None):
        self.a, self.b = np.asarray(a, float), float(b)
        self.factors = factors or [f"X{k + 1}" for k in range(len(a))]

    def predict(self, coded):
        return self.b + np.atleast_2d(np.asarray(coded, float)) @ self.a


def test_grid_is_the_coded_cube_point_by_point():
    g = optimise.grid(2, 5)
    assert g.shape == (25, 2)
    axis = [-1.0, -0.5, 0.0, 0.5, 1.0]
    assert g.tolist() == [[u, v] for u in axis for v in axis]
    assert optimise.grid(3).shape == (41 ** 3, 3)


def test_level_set_counts_the_band_by_hand():
    """y = 1 + 2 x1 - x2 on a 5 x 5 grid; the band |y - 1| <= 1 holds the points with |2 x1 - x2| <= 1,
    counted here directly; the boundary points (|y - target| equal to the half-width) belong to it."""
    fit = PlaneFit([2.0, -1.0], 1.0)
    df, s = optimise.level_set(fit, 1.0, 1.0, points_per_axis=5)
    axis = np.linspace(-1, 1, 5)
    inside = [(u, v) for u in axis for v in axis if abs(2 * u - v) <= 1.0]
    assert sorted(map(tuple, df[["X1_coded", "X2_coded"]].to_numpy())) == sorted(inside)
    assert df.predicted_force_N.to_numpy() == pytest.approx(1 + 2 * df.X1_coded - df.X2_coded, abs=1e-15)
    assert list(df.columns) == ["X1_coded", "X2_coded", "predicted_force_N"]
    assert s["fraction_of_design_region"] == len(inside) / 25
    assert (s["target_N"], s["half_width_N"], s["grid_points_per_axis"]) == (1.0, 1.0, 5)
    assert (s["reachable_min_N"], s["reachable_max_N"]) == (-2.0, 4.0)
    assert s["target_reachable"]
    assert s["extent_coded"] == {"X1": [-1.0, 1.0], "X2": [-1.0, 1.0]}
    # a narrower band: x1 = x2 / 2 only, so x1 spans [-0.5, 0.5]
    df, s = optimise.level_set(fit, 1.0, 0.0, points_per_axis=5)
    assert s["extent_coded"]["X1"] == [-0.5, 0.5] and len(df) == 3
    # the target at the edge of the range is reachable; beyond it is not, and the band is empty
    assert optimise.level_set(fit, 4.0, 0.0, 5)[1]["target_reachable"]
    assert optimise.level_set(fit, -2.0, 0.0, 5)[1]["target_reachable"]
    df, s = optimise.level_set(fit, 4.5, 0.1, 5)
    assert not s["target_reachable"] and df.empty and s["extent_coded"] == {"X1": None, "X2": None}


def test_central_solution_is_the_foot_of_the_perpendicular():
    """On y = b + a.x the contour point nearest the centre is x* = (t - b) a / |a|^2; unreachable, the
    nearest prediction is at the corner sign(a) (above the range) with prediction b + |a|_1."""
    a = np.array([1.5, -0.5, 0.25])
    fit = PlaneFit(a, 2.0)
    sol = optimise.central_solution(fit, 2.6)
    assert sol["reached"] and sol["predicted"] == pytest.approx(2.6, abs=1e-6)
    np.testing.assert_allclose(sol["coded"], 0.6 * a / (a @ a), atol=1e-6)
    # from given starts only (one start, off the contour)
    sol = optimise.central_solution(fit, 2.6, starts=np.array([[0.9, 0.9, -0.9]]))
    np.testing.assert_allclose(sol["coded"], 0.6 * a / (a @ a), atol=1e-6)
    # a target whose contour cuts the cube off its centre line: the nearest contour point inside the cube
    # is x_i = clip(lam a_i, -1, 1) (the KKT conditions), here x1 = 1 at its bound and
    # 1.5 + (0.25 + 0.0625) lam = 4.1 - 2: lam = 1.92, x2 = -0.96, x3 = 0.48
    sol = optimise.central_solution(fit, 4.1)
    assert sol["reached"]
    np.testing.assert_allclose(sol["coded"], [1.0, -0.96, 0.48], atol=1e-6)
    above = optimise.central_solution(fit, 9.0)
    assert not above["reached"]
    np.testing.assert_allclose(above["coded"], [1.0, -1.0, 1.0], atol=1e-6)
    assert above["predicted"] == pytest.approx(2.0 + 2.25, abs=1e-9)
    below = optimise.central_solution(fit, -9.0)
    np.testing.assert_allclose(below["coded"], [-1.0, 1.0, -1.0], atol=1e-6)
    assert not below["reached"]


def test_solution_rows_by_hand():
    """Each row's physical values, deviation, and the edge / outside / match flags at their tolerances."""
    fit = PlaneFit([1.0, 0.0], 5.0)
    fs = [designs.Factor("X1", "a", "-", 0.0, 2.0), designs.Factor("X2", "b", "-", 10.0, 20.0)]
    t = optimise.solutions_table(fit, fs, 5.5, 0.25, {
        "band edge": {"X1": 1.25, "X2": 15.0},          # coded 0.25, 0: prediction 5.25, |dev| = half-width
        "near edge": {"X1": 1.9995, "X2": 15.0},        # coded 0.9995: within EDGE_TOL of +1
        "not near": {"X1": 1.996, "X2": 15.0},          # coded 0.996
        "just out": {"X1": 2.0005, "X2": 15.0},         # coded 1.0005: beyond 1, within 1 + EDGE_TOL
        "out": {"X1": 1.0, "X2": 20.03},                # X2 coded 1.006
    }).set_index("solution")
    ours = t.iloc[0]
    assert t.index[0] == "ours: target contour point nearest the design centre"
    assert ours.X1_coded == pytest.approx(0.5, abs=1e-6) and ours.X1 == pytest.approx(1.5, abs=1e-6)
    assert ours.X2 == pytest.approx(15.0, abs=1e-5) and ours.match and not ours.at_range_edge
    r = t.loc["band edge"]
    assert (r.X1, r.X2, r.X1_coded, r.X2_coded) == (1.25, 15.0, 0.25, 0.0)
    assert r.predicted_force_N == 5.25 and r.target_N == 5.5 and r.deviation_N == -0.25
    assert r.relative_deviation_pct == pytest.approx(-0.25 / 5.5 * 100, rel=1e-12)
    assert r.within_uncertainty and r.match
    assert t.loc["near edge", "at_range_edge"] and not t.loc["near edge", "match"]
    assert not t.loc["not near", "at_range_edge"] and t.loc["not near", "match"] == t.loc["not near", "within_uncertainty"]
    assert t.loc["just out", "at_range_edge"] and not t.loc["just out", "outside_design_region"]
    assert t.loc["out", "outside_design_region"] and t.loc["out", "at_range_edge"]
    # an unreachable target: the label says so and the row is no match, though within the band
    t = optimise.solutions_table(fit, fs, 6.1, 0.2, {})
    assert t.solution[0] == "ours: prediction nearest the target (the target is outside the reachable range)"
    assert t.predicted_force_N[0] == pytest.approx(6.0, abs=1e-6) and t.within_uncertainty[0]
    assert not t.match[0]


def test_edge_flags_at_the_tolerance_exactly():
    """The tolerances are closed: |c| exactly 1 - EDGE_TOL is at the edge, exactly 1 + EDGE_TOL is at the edge
    but not outside; one ulp further in is not at the edge, one ulp further out is outside."""
    fit = PlaneFit([1.0, 0.0], 5.0)
    fs = [designs.Factor("X1", "a", "-", 0.0, 2.0), designs.Factor("X2", "b", "-", 10.0, 20.0)]
    tol = optimise.EDGE_TOL
    assert 1.0 - (1.0 - tol) == tol and (1.0 + tol) - 1.0 == tol   # exact in binary

    def flags(c):
        r = optimise._row("p", [c, 0.0], fit, fs, 5.0, 10.0)
        return r["at_range_edge"], r["outside_design_region"], r["match"]

    for sign in (1.0, -1.0):
        assert flags(sign * (1.0 - tol)) == (True, False, False)
        assert flags(sign * np.nextafter(1.0 - tol, 0.0)) == (False, False, True)
        assert flags(sign * (1.0 + tol)) == (True, False, False)
        assert flags(sign * np.nextafter(1.0 + tol, 2.0)) == (True, True, False)


# ------------------------------------------------------------------ the response surface's remaining paths (mutation testing)


def test_fit_record_by_hand(bbd_fit):
    """Every number of the fit's record against least squares written out here (Table 8, 17 runs, 10 terms)."""
    fit, t8 = bbd_fit
    a, b, c = (t8[k].to_numpy(float) for k in ("X5", "X9", "X11"))
    X = np.column_stack([np.ones(len(a)), a, b, c, a * b, a * c, b * c, a * a, b * b, c * c])
    y = t8.impact_force_N.to_numpy()
    beta, *_ = np.linalg.lstsq(X, y, rcond=None)
    resid = y - X @ beta
    mse = np.sum(resid ** 2) / 7
    assert fit.coefficients.to_numpy() == pytest.approx(beta, rel=1e-9, abs=1e-12)
    assert list(fit.coefficients.index) == ["Intercept", "X5", "X9", "X11", "X5:X9", "X5:X11", "X9:X11",
                                            "X5^2", "X9^2", "X11^2"]
    assert (fit.fit["n_observations"], fit.fit["n_terms"]) == (17, 10)
    assert fit.fit["mse"] == pytest.approx(mse, rel=1e-9)
    assert fit.fit["std_dev"] == pytest.approx(np.sqrt(mse), rel=1e-9)
    assert fit.fit["mean"] == pytest.approx(y.mean(), rel=1e-12)
    h = np.einsum("ij,jk,ik->i", X, np.linalg.inv(X.T @ X), X)
    assert fit.fit["press"] == pytest.approx(np.sum((resid / (1 - h)) ** 2), rel=1e-9)
    assert fit.fit["cv_pct"] == pytest.approx(np.sqrt(mse) / y.mean() * 100, rel=1e-9)
    assert fit.fit["adj_r2"] == pytest.approx(1 - mse / (np.sum((y - y.mean()) ** 2) / 16), rel=1e-9)
    np.testing.assert_allclose(fit.fitted, X @ beta, rtol=1e-9)
    assert fit.observed.tolist() == y.tolist()
    np.testing.assert_allclose(fit.cov_unscaled, np.linalg.inv(X.T @ X), rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(fit.predict(np.column_stack([a, b, c])), X @ beta, rtol=1e-9)
    # the mean squares: sum of squares over df, none for the total; F of a term over the residual's
    an = fit.anova.set_index("source")
    assert np.isnan(an.loc["Cor Total", "mean_square"]) and an.loc["Cor Total", "df"] == 16
    # F and p belong to the model's terms and the lack of fit only
    for src in ("Residual", "Pure Error", "Cor Total"):
        assert np.isnan(an.loc[src, "F_value"]) and np.isnan(an.loc[src, "p_value"]), src
    assert an.loc["Residual", "mean_square"] == pytest.approx(mse, rel=1e-9) and np.isnan(an.loc["Residual", "F_value"])
    assert an.loc["X9", "F_value"] == pytest.approx(an.loc["X9", "sum_of_squares"] / mse, rel=1e-9)
    assert an.loc["Model", "df"] == 9 and an.loc["Lack of Fit", "df"] == 3 and an.loc["Pure Error", "df"] == 4
    assert an["df"].dtype.kind == "i"


def test_fit_needs_more_runs_than_terms():
    coded = pd.DataFrame({"A": [-1.0, 0.0, 1.0]})
    with pytest.raises(ValueError, match=r"a full quadratic in 1 factors has 3 terms and needs more than 3 runs; got 3"):
        rsm.fit_quadratic(coded, [1.0, 2.0, 4.0], ["A"])


def test_fit_without_replicates_or_with_an_exactly_fitted_point():
    """y = 1 + x + x^2 plus a known residual on A = -1, -1, 0, 0, 1 (3 terms): the single point at +1 is
    fitted exactly (leverage 1), so PRESS and predicted R^2 are undefined; the replicates give 2 df of pure
    error, leaving none for lack of fit (no test).  Without replicates there is no pure error at all."""
    coded = pd.DataFrame({"A": [-1.0, -1.0, 0.0, 0.0, 1.0]})
    y = np.array([1.0 + 0.1, 1.0 - 0.1, 1.0 + 0.2, 1.0 - 0.2, 3.0])
    fit = rsm.fit_quadratic(coded, y, ["A"])
    assert np.isnan(fit.fit["press"]) and np.isnan(fit.fit["pred_r2"]) and np.isnan(fit.fit["lack_of_fit_p"])
    an = fit.anova.set_index("source")
    assert an.loc["Pure Error", "sum_of_squares"] == pytest.approx(0.02 + 0.08, rel=1e-9)
    assert an.loc["Pure Error", "df"] == 2 and an.loc["Lack of Fit", "df"] == 0
    assert np.isnan(an.loc["Lack of Fit", "mean_square"]) and np.isnan(an.loc["Lack of Fit", "F_value"])
    assert fit.coefficients.to_numpy() == pytest.approx([1.0, 1.0, 1.0], abs=1e-12)
    # rows equal to 9 decimals are one design point (replicates); no replicates: no pure error
    near = pd.DataFrame({"A": [-1.0, -1.0 + 3e-10, 0.0, 0.0 - 3e-10, 1.0, 0.5]})
    an = rsm.fit_quadratic(near, [1.1, 0.9, 1.2, 0.8, 3.0, 1.75], ["A"]).anova.set_index("source")
    assert an.loc["Pure Error", "df"] == 2
    single = pd.DataFrame({"A": [-1.0, -0.5, 0.0, 0.5, 1.0]})
    fit = rsm.fit_quadratic(single, [1.0, 0.9, 1.1, 1.8, 3.0], ["A"])
    an = fit.anova.set_index("source")
    assert an.loc["Pure Error", "df"] == 0 and an.loc["Pure Error", "sum_of_squares"] == 0.0
    assert np.isnan(fit.fit["lack_of_fit_p"]) and np.isfinite(fit.fit["press"])
    assert an.loc["Lack of Fit", "df"] == 2 and np.isnan(an.loc["Lack of Fit", "F_value"])
    # one replicate pair and one df of lack of fit: the test exists, F = (SS_lof / 1) / (SS_pe / 1)
    one = pd.DataFrame({"A": [-1.0, -1.0, -0.5, 0.0, 1.0]})
    y1 = [1.1, 0.9, 0.95, 1.2, 3.0]
    fit = rsm.fit_quadratic(one, y1, ["A"])
    an = fit.anova.set_index("source")
    assert (an.loc["Pure Error", "df"], an.loc["Lack of Fit", "df"]) == (1, 1)
    ss_pe = 0.02
    ss_lof = an.loc["Residual", "sum_of_squares"] - ss_pe
    from scipy import stats
    assert an.loc["Pure Error", "sum_of_squares"] == pytest.approx(ss_pe, rel=1e-9)
    assert an.loc["Lack of Fit", "F_value"] == pytest.approx(ss_lof / ss_pe, rel=1e-9)
    assert fit.fit["lack_of_fit_p"] == pytest.approx(stats.f.sf(ss_lof / ss_pe, 1, 1), rel=1e-9)
    # replicates with no scatter: pure error 0, so no lack-of-fit test either
    flat = pd.DataFrame({"A": [-1.0, -1.0, 0.0, 0.5, 1.0]})
    assert np.isnan(rsm.fit_quadratic(flat, [1.0, 1.0, 1.1, 1.8, 3.0], ["A"]).fit["lack_of_fit_p"])


def test_quadratic_features_and_terms_in_one_order():
    x = np.array([[2.0, 3.0, 5.0]])
    assert rsm.quadratic_terms(["a", "b", "c"]) == ["a", "b", "c", "a:b", "a:c", "b:c", "a^2", "b^2", "c^2"]
    assert rsm.quadratic_features(x).tolist() == [[1.0, 2.0, 3.0, 5.0, 6.0, 10.0, 15.0, 4.0, 9.0, 25.0]]
    mm = rsm.model_matrix(pd.DataFrame(x, columns=["a", "b", "c"], index=[7]), ["a", "b", "c"])
    assert list(mm.index) == [7]       # the observations keep their labels
    assert list(mm.columns) == ["Intercept"] + rsm.quadratic_terms(["a", "b", "c"])
    assert mm.to_numpy().tolist() == rsm.quadratic_features(x).tolist()


class ParabolaFit:
    """y = b + c2 x^2 + c1 x in one coded factor: two contour points, or an interior extremum."""

    def __init__(self, c2, c1, b=0.0):
        self.c2, self.c1, self.b, self.factors = c2, c1, b, ["X1"]

    def predict(self, coded):
        x = np.atleast_2d(np.asarray(coded, float))[:, 0]
        return self.b + self.c2 * x * x + self.c1 * x


def test_central_solution_takes_the_nearest_of_several_contour_points():
    """y = x^2 + 0.1 x = 0.3 at x = 0.5 and x = -0.6: the one nearer the centre wins whichever start finds
    it first; above the range the better corner (x = +1, y = 1.1, not -1, y = 0.9) is the nearest prediction."""
    fit = ParabolaFit(1.0, 0.1)
    for starts in (None, np.array([[-0.9], [0.9]]), np.array([[0.9], [-0.9]])):
        sol = optimise.central_solution(fit, 0.3, starts=starts)
        assert sol["reached"] and sol["coded"][0] == pytest.approx(0.5, abs=1e-6), starts
    above = optimise.central_solution(fit, 5.0)
    assert not above["reached"] and above["coded"][0] == pytest.approx(1.0) and above["predicted"] == pytest.approx(1.1)


def test_a_target_near_a_peak_between_grid_points_is_reached():
    """y = -(x - 0.03)^2 peaks at x = 0.03, between the grid points (0 and 0.05 on the level set's 41,
    0 and 0.1 on the solver's 21), where the grid's largest prediction is -4e-4: a target of -1e-4 lies
    inside the range the surface reaches (up to 0), on the contour x = 0.03 -/+ 0.01, of which 0.02 is
    nearer the centre; a target above the peak is not reached, and its nearest prediction is the peak."""
    fit = ParabolaFit(-1.0, 0.06, -0.0009)
    _, s = optimise.level_set(fit, -1e-4, 0.0)
    assert s["target_reachable"]
    assert s["reachable_max_N"] == pytest.approx(0.0, abs=1e-12)
    assert s["reachable_min_N"] == pytest.approx(-(1.03 ** 2))   # at x = -1, a grid point
    sol = optimise.central_solution(fit, -1e-4)
    assert sol["reached"] and sol["coded"][0] == pytest.approx(0.02, abs=1e-6)
    above = optimise.central_solution(fit, 1e-4)
    assert not above["reached"] and above["coded"][0] == pytest.approx(0.03, abs=1e-4)
    assert above["predicted"] == pytest.approx(0.0, abs=1e-12)
    assert not optimise.level_set(fit, 1e-4, 0.0)[1]["target_reachable"]


def test_the_range_is_the_grid_s_at_the_corners():
    """A plane's extremes are at corners, which are grid points: the refined range is the grid's exactly."""
    fit = PlaneFit([1.5, -0.5, 0.25], 2.0)
    X = optimise.grid(3, 5)
    assert optimise.prediction_range(fit, X, fit.predict(X)) == (-0.25, 4.25)


def test_the_range_is_searched_from_the_grid_s_extremes():
    """y = -x^2 - 0.1 x is lowest at x = +1 (-1.1) and has a second, higher minimum at the other end of the
    range (x = -1: -0.9), where a bounded search started there would stay: the range is found from the
    grid's own lowest and highest points, [-1.1, 0.0025] (the top at x = -0.05)."""
    fit = ParabolaFit(-1.0, -0.1)
    X = optimise.grid(1, 41)
    y_min, y_max = optimise.prediction_range(fit, X, fit.predict(X))
    assert y_min == pytest.approx(-1.1, abs=1e-12) and y_max == pytest.approx(0.0025, abs=1e-12)
    x_min, _, x_max, _ = optimise.extremes(fit, X, fit.predict(X))
    assert x_min[0] == 1.0 and x_max[0] == pytest.approx(-0.05, abs=1e-6)
    _, summary = optimise.level_set(fit, -1.0, 0.05)
    assert (summary["reachable_min_N"], summary["reachable_max_N"]) == (pytest.approx(-1.1, abs=1e-12),
                                                                      pytest.approx(0.0025, abs=1e-12))


class JumpFit:
    """y = x below x = 0.3 and x + 0.6 from there: a surface (not a quadratic) with a jump over 0.3-0.9."""
    factors = ["X1"]

    def predict(self, coded):
        x = np.atleast_2d(np.asarray(coded, float))[:, 0]
        return np.where(x < 0.3, x, x + 0.6)


def test_a_target_inside_the_range_on_no_contour_is_not_reached():
    """A target inside the range the surface reaches (-1 ... 1.6) that no point takes (0.5, in the jump):
    every start fails, and the point returned is the grid point nearest the target (x = 0.2, predicting 0.2;
    x = 0.3 predicts 0.9), not reached."""
    sol = optimise.central_solution(JumpFit(), 0.5)
    assert sol == {"coded": pytest.approx([0.2], abs=1e-12), "predicted": pytest.approx(0.2, abs=1e-12),
                   "reached": False}


def test_target_at_the_end_of_the_range_is_reached():
    """The range's ends are reachable (the corner where the plane takes its largest and smallest value)."""
    a = np.array([1.5, -0.5, 0.25])
    fit = PlaneFit(a, 2.0)
    for target, corner in ((4.25, [1.0, -1.0, 1.0]), (-0.25, [-1.0, 1.0, -1.0])):
        sol = optimise.central_solution(fit, target)
        assert sol["reached"], target
        np.testing.assert_allclose(sol["coded"], corner, atol=1e-5)


def test_an_unreachable_target_is_no_match_even_inside_its_band():
    """y = -x^2 peaks at 0 in the middle of the range: a target of 0.1 is not reached, though the nearest
    prediction (0, at the centre, not at an edge) lies within a band of 0.2; it is still no match."""
    fs = [designs.Factor("X1", "a", "-", 0.0, 2.0)]
    t = optimise.solutions_table(ParabolaFit(-1.0, 0.0), fs, 0.1, 0.2, {})
    assert t.X1_coded[0] == pytest.approx(0.0, abs=1e-4) and t.within_uncertainty[0] and not t.at_range_edge[0]
    assert not t.match[0]
    assert optimise.level_set(ParabolaFit(-1.0, 0.0), 0.1, 0.2)[1]["grid_points_per_axis"] == 41
