"""The discrepancy stage's selection, piece by piece (issue 17): the folds, the held-out scheme, the
goodness-of-fit tests, the gain's bootstrap and the fitted parameters in physical units.

The planted-effect tests (test_discrepancy.py) judge the whole stage in minutes per data set; here each
piece runs on hand-made data in milliseconds and is compared with an independent value: statsmodels'
ANOVA and least squares for the tests' statistics, the calibration of their p-values under the null,
an exact enumeration of the stratified bootstrap, and closed-form impacts for the unit conversion.
"""
import itertools
import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
import statsmodels.formula.api as smf
from scipy import stats
from statsmodels.stats.anova import anova_lm

from potcal.discrepancy.catalogue import CANDIDATES, CATALOGUE
from potcal.discrepancy.emulator import Emulator
from potcal.discrepancy.forward import Forward
from potcal.discrepancy.likelihood import Fit
from potcal.discrepancy.observations import Observations
from potcal.discrepancy.selection import (active_candidates, gain_bootstrap, gof_tests, heldout, rmse_gain,
                                          physical_parameters, trial_folds, untested)
from potcal.synthesize import REFERENCE_EMULATOR

HEIGHTS = (0.05, 0.15, 0.25, 0.35)


def observations(n_per_group=5, heights=HEIGHTS, specimens=("pot",), rebound_heights=HEIGHTS,
                 rebounds_per_height=5, sigma_force=None, sigma_restitution=None, use_order=False,
                 use_water=False, seed=0, force_N=None):
    """Hand-made observations: n_per_group trials at each specimen and height, rebounds at each
    rebound height; forces lognormal around 5 N unless given."""
    rng = np.random.default_rng(seed)
    rows = [(s, h) for s in specimens for h in heights for _ in range(n_per_group)]
    t = pd.DataFrame(rows, columns=["specimen", "drop_height_m"])
    t["force_N"] = 5.0 * np.exp(0.05 * rng.standard_normal(len(t))) if force_N is None else force_N
    t["water_content_pct"] = rng.uniform(20, 40, len(t)) if use_water else np.nan
    t["order_frac"] = rng.permutation(len(t)) / max(len(t) - 1, 1) if use_order else np.nan
    t["group"] = t.specimen + "@" + (t.drop_height_m * 1e3).round(1).astype(str)
    rb = pd.DataFrame({"drop_height_m": np.repeat(rebound_heights, rebounds_per_height)})
    rb["restitution"] = 0.2 * np.exp(0.05 * rng.standard_normal(len(rb)))
    return Observations(t, rb, 0.0152, sigma_force, sigma_restitution, use_order, use_water,
                        20.0 if use_water else 0.0)


# --- the folds --------------------------------------------------------------------------------------


@pytest.mark.parametrize("n_per_group,k", [(5, 5), (7, 5), (12, 5), (3, 5), (6, 4)])
def test_every_fold_holds_its_share_of_every_condition(n_per_group, k):
    """Round-robin within each group: each fold gets floor(n/k) or ceil(n/k) of every group's trials
    (and of every height's rebounds), and the first n mod k folds the larger share."""
    obs = observations(n_per_group, specimens=("pot", "seedling"), rebounds_per_height=n_per_group)
    fold_t, fold_r = trial_folds(obs, k, seed=3)
    for labels, folds in ((obs.trials.group.values, fold_t), (obs.rebounds.drop_height_m.values, fold_r)):
        for g in np.unique(labels):
            counts = np.bincount(folds[labels == g], minlength=k)
            expected = [n_per_group // k + (f < n_per_group % k) for f in range(k)]
            assert counts.tolist() == expected, (g, counts)
    assert fold_t.min() >= 0 and fold_t.max() == min(k, n_per_group) - 1


def test_the_folds_default_to_five_seeded_by_zero():
    obs = observations(12, rebounds_per_height=12)
    a, b = trial_folds(obs), trial_folds(obs, 5, 0)
    assert np.array_equal(a[0], b[0]) and np.array_equal(a[1], b[1])


def test_the_folds_are_shuffled_by_the_seed():
    obs = observations(10, rebounds_per_height=10)
    a_t, a_r = trial_folds(obs, 5, seed=0)
    b_t, b_r = trial_folds(obs, 5, seed=0)
    c_t, c_r = trial_folds(obs, 5, seed=1)
    assert np.array_equal(a_t, b_t) and np.array_equal(a_r, b_r)
    assert not np.array_equal(a_t, c_t) and not np.array_equal(a_r, c_r)
    # not the unshuffled deal (0, 1, 2, 3, 4, 0, ...) in every group
    plain = np.tile(np.arange(10) % 5, len(HEIGHTS))
    assert not np.array_equal(a_t, plain) and not np.array_equal(a_r, plain)


# --- the held-out scheme ----------------------------------------------------------------------------


class RecordingModel:
    """A model whose fit remembers which trials and rebounds it saw, and whose prediction of a held-out
    trial is the mean force of the trials it was fitted to; its held-out nll is (trials, rebounds) counted
    as 1 and 1000 each, so the total tells how many of each were scored."""

    def __init__(self, obs):
        self.obs = obs
        self.fits = []

    def fit(self, candidate, trials=None, rebounds=None, start=None):
        f = SimpleNamespace(trials=set(trials.index), rebounds=set(rebounds.index),
                            mean=float(trials.force_N.mean()), candidate=candidate, start=start)
        self.fits.append(f)
        return f

    def predictive(self, fit, trials, rebounds):
        assert not (set(trials.index) & fit.trials), "a held-out trial was in its own fit"
        assert not (set(rebounds.index) & fit.rebounds), "a held-out rebound was in its own fit"
        return len(trials) + 1000.0 * len(rebounds), np.full(len(trials), fit.mean)


def test_each_trial_is_predicted_by_the_fit_that_left_its_fold_out():
    obs = observations(6, specimens=("pot", "seedling"), force_N=np.arange(1.0, 49.0))
    model = RecordingModel(obs)
    nll, pred = heldout(model, "plastic_yield", seed=2, start=0.4)
    fold_t, fold_r = trial_folds(obs, 5, seed=2)
    assert len(model.fits) == 5
    assert all(f.candidate == "plastic_yield" and f.start == 0.4 for f in model.fits)
    every = set(obs.trials.index)
    for f, fit in enumerate(model.fits):
        assert fit.trials == every - set(np.flatnonzero(fold_t == f))
        assert fit.rebounds == set(obs.rebounds.index) - set(np.flatnonzero(fold_r == f))
        held = fold_t == f
        assert np.allclose(pred[held], obs.trials.force_N[~held].mean())
    # every trial and every rebound scored exactly once
    assert nll == len(obs.trials) + 1000.0 * len(obs.rebounds)


def test_leaving_one_height_out_extrapolates_to_it():
    obs = observations(4, rebound_heights=(0.15, 0.35), rebounds_per_height=3,
                       force_N=np.repeat([1.0, 2.0, 3.0, 4.0], 4))
    model = RecordingModel(obs)
    nll, pred = heldout(model, None, "heights")
    assert len(model.fits) == len(HEIGHTS)
    h = obs.trials.drop_height_m.values
    hr = obs.rebounds.drop_height_m.values
    for fit, height in zip(model.fits, HEIGHTS):
        assert fit.trials == set(np.flatnonzero(~np.isclose(h, height)))
        # the rebounds at the left-out height are held out with its trials; at a height without rebounds
        # the fit keeps them all
        assert fit.rebounds == set(np.flatnonzero(~np.isclose(hr, height)))
    # each height predicted by the mean of the other three
    assert np.allclose(pred, np.repeat([3.0, 8 / 3, 7 / 3, 2.0], 4))
    assert nll == len(obs.trials) + 1000.0 * len(obs.rebounds)


def test_the_default_folds_and_rebounds_beside_the_trial_heights():
    """heldout's defaults are the selection's: 5 seeded folds (seed 0) by group; by height, a rebound at a
    height without trials is never held out."""
    obs = observations(6, force_N=np.arange(1.0, 25.0), rebounds_per_height=6)
    model = RecordingModel(obs)
    heldout(model, None)
    fold_t, _ = trial_folds(obs, 5, 0)
    assert fold_t.tolist() == trial_folds(obs)[0].tolist()
    assert [f.trials for f in model.fits] == [set(np.flatnonzero(fold_t != f)) for f in range(5)]
    obs = observations(3, heights=(0.15, 0.35), rebound_heights=(0.15, 0.25, 0.35), rebounds_per_height=2)
    model = RecordingModel(obs)
    heldout(model, None, "heights")
    at_250 = set(np.flatnonzero(np.isclose(obs.rebounds.drop_height_m.values, 0.25)))
    assert len(model.fits) == 2 and all(at_250 <= f.rebounds for f in model.fits)
    with pytest.raises(ValueError, match="scheme 'folds', expected 'groups' or 'heights'"):
        heldout(model, None, "folds")


def test_rebounds_at_one_height_only_stay_in_every_fit():
    """Leaving out the only rebound height would leave a fit with no restitution at all: those
    rebounds stay in that fit (and are not scored), while the trials are still held out."""
    obs = observations(3, rebound_heights=(0.35,), rebounds_per_height=4)
    model = RecordingModel(obs)
    nll, _ = heldout(model, None, "heights")
    assert all(fit.rebounds == set(obs.rebounds.index) for fit in model.fits)
    assert nll == len(obs.trials)


# --- the goodness-of-fit tests ----------------------------------------------------------------------


class FixedPrediction:
    """A forward model predicting one log force for every trial and one log restitution for every rebound
    (what a fitted level leaves when the emulator has no height dependence), or the given per-trial log
    force factors and extra variances; it remembers the arguments it was called with."""

    def __init__(self, loge=0.0, logf=None, var=None):
        self.loge, self.logf, self.var = loge, logf, var
        self.calls = []

    def predict(self, obs, candidate, value, beta, trials=None, rebounds=None):
        self.calls.append((candidate, value, beta))
        n = len(obs.trials)
        logf = np.zeros(n) if self.logf is None else self.logf
        var = np.zeros(n) if self.var is None else self.var
        return logf, var, np.ones(n), np.full(len(obs.rebounds), self.loge), None


def fitted(obs, candidate=None):
    """The model above with its level (and the restitution's) fitted by maximum likelihood, as a Fit."""
    y = np.log(obs.trials.force_N.values)
    ye = np.log(obs.rebounds.restitution.values)
    loge = float(ye.mean())
    s2 = obs.sigma_force ** 2 if obs.sigma_force is not None else float(np.var(y))
    s2e = obs.sigma_restitution ** 2 if obs.sigma_restitution is not None else float(np.var(ye))
    model = SimpleNamespace(obs=obs, fw=FixedPrediction(loge))
    return model, Fit(candidate, 0.0, -0.1, float(y.mean()), s2, s2e, 0.0)


def test_the_tests_standardise_by_the_prediction_and_its_variance():
    """With the scatter known, the lack-of-fit statistic is the chi-square of the standardised group means,
    sum over groups of n_g mean_g((ln F - ln f - a) / sqrt(s^2 + var))^2 on G - 1 degrees of freedom, here
    by hand with a per-group prediction ln f and extra variance var; and the model is asked for the fit's
    own candidate, value and damping."""
    rng = np.random.default_rng(8)
    offsets = np.repeat([0.3, -0.2, 0.1, 0.0], 5)
    extra = np.repeat([0.001, 0.004, 0.002, 0.003], 5)
    force = 5.0 * np.exp(offsets + 0.06 * rng.standard_normal(20))
    obs = observations(5, force_N=force, sigma_force=0.05)
    fw = FixedPrediction(logf=offsets, var=extra)
    model = SimpleNamespace(obs=obs, fw=fw)
    fit = Fit("added_mass", 0.25, -0.3, math.log(5.0), 0.05 ** 2, 0.0025, 0.0)
    p = gof_tests(model, fit)
    assert fw.calls == [("added_mass", 0.25, -0.3)]
    z = (np.log(force) - offsets - math.log(5.0)) / np.sqrt(0.05 ** 2 + extra)
    chi = sum(5 * z[i:i + 5].mean() ** 2 for i in range(0, 20, 5))
    assert p["lack_of_fit_force"] == pytest.approx(stats.chi2.sf(chi, 4 - 2), rel=1e-9)
    assert "scatter_by_height" not in p          # with the scatter known, its spread is not evidence


def test_the_tests_at_their_smallest_sizes():
    """Each test runs as soon as it has one degree of freedom of each kind, and not before."""
    # two groups, one spare trial: lack of fit on (1, 1) degrees of freedom, as statsmodels
    force = np.array([5.0, 5.55, 5.6])         # a pure-error sum of squares far below 1 in z units
    obs = observations(1, heights=(0.15, 0.35), force_N=np.zeros(2) + 1, rebound_heights=(0.15, 0.35))
    obs.trials = pd.concat([obs.trials, obs.trials.iloc[[1]]], ignore_index=True)
    obs.trials["force_N"] = force
    obs.rebounds = pd.DataFrame({"drop_height_m": [0.15, 0.15, 0.35], "restitution": [0.2, 0.21, 0.3]})
    p = gof_tests(*fitted(obs))
    assert p["lack_of_fit_force"] == pytest.approx(one_way_anova(np.log(force), obs.trials.group.values)[1])
    assert p["lack_of_fit_restitution"] == pytest.approx(
        one_way_anova(np.log(obs.rebounds.restitution.values), obs.rebounds.drop_height_m.values)[1])
    # a single group: no lack of fit, not even with the scatter known
    single = observations(3, heights=(0.35,), sigma_force=0.05, sigma_restitution=0.05)
    assert "lack_of_fit_force" not in gof_tests(*fitted(single))
    two = observations(3, heights=(0.15, 0.35), sigma_force=0.05)
    assert "lack_of_fit_force" in gof_tests(*fitted(two))
    # identical trials within every group (no pure error; four, so that their mean is exact): no F test
    flat = observations(4, force_N=np.repeat([4.0, 5.0, 6.0, 7.0], 4), rebounds_per_height=4)
    flat.rebounds["restitution"] = np.repeat([0.3, 0.25, 0.22, 0.2], 4)
    p = gof_tests(*fitted(flat))
    assert "lack_of_fit_force" not in p and "lack_of_fit_restitution" not in p


def one_way_anova(y, groups):
    """(F, p) of a one-way ANOVA by statsmodels."""
    table = anova_lm(smf.ols("y ~ C(g)", data=pd.DataFrame({"y": y, "g": groups})).fit())
    return float(table.F.iloc[0]), float(table["PR(>F)"].iloc[0])


def test_lack_of_fit_is_the_one_way_anova_of_the_standardised_residuals():
    force = 5.0 * np.exp(np.repeat([0.0, 0.08, 0.15, 0.0], 5) + 0.04 * np.random.default_rng(4).standard_normal(20))
    obs = observations(5, force_N=force, seed=4)
    model, fit = fitted(obs)
    p = gof_tests(model, fit)
    _, p_force = one_way_anova(np.log(force), obs.trials.group.values)
    _, p_rest = one_way_anova(np.log(obs.rebounds.restitution.values), obs.rebounds.drop_height_m.values)
    assert p["lack_of_fit_force"] == pytest.approx(p_force, rel=1e-9)
    assert p_force < 0.01        # the planted group offsets are found
    assert p["lack_of_fit_restitution"] == pytest.approx(p_rest, rel=1e-9)
    # a candidate's parameter costs the lack-of-fit one more degree of freedom
    f_force, _ = one_way_anova(np.log(force), obs.trials.group.values)
    _, fit_c = fitted(obs, "plastic_yield")
    assert gof_tests(model, fit_c)["lack_of_fit_force"] == pytest.approx(stats.f.sf(f_force * 3 / 2, 2, 16), rel=1e-9)


def test_no_lack_of_fit_test_without_pure_error_or_enough_groups():
    one_each = observations(1, rebounds_per_height=1)
    assert "lack_of_fit_force" not in gof_tests(*fitted(one_each))
    assert "lack_of_fit_restitution" not in gof_tests(*fitted(one_each))
    single_height = observations(5, heights=(0.35,), rebound_heights=(0.35,))
    p = gof_tests(*fitted(single_height))
    assert "lack_of_fit_force" not in p and "lack_of_fit_restitution" not in p
    assert "scatter_by_height" not in p


@pytest.mark.parametrize("known_scatter", [False, True])
def test_lack_of_fit_p_values_are_uniform_under_the_null(known_scatter):
    """With nothing planted and the level fitted, each lack-of-fit p-value is uniform on (0, 1) (250 data
    sets, a Kolmogorov-Smirnov test at 0.001): the
    degrees of freedom are right (the level costs one, with a known or a fitted scatter)."""
    s = 0.05
    p_force, p_rest = [], []
    for seed in range(250):
        obs = observations(4, seed=100 + seed, rebounds_per_height=4,
                           sigma_force=s if known_scatter else None,
                           sigma_restitution=s if known_scatter else None)
        p = gof_tests(*fitted(obs))
        p_force.append(p["lack_of_fit_force"])
        p_rest.append(p["lack_of_fit_restitution"])
    for ps in (p_force, p_rest):
        assert stats.kstest(ps, "uniform").pvalue > 1e-3


def test_the_trend_tests_are_the_within_group_least_squares_slopes():
    obs = observations(6, use_order=True, use_water=True, seed=7)
    t = obs.trials
    # plant a drift with the trial order, none with the water content
    t["force_N"] *= np.exp(0.2 * t.order_frac.values)
    model, fit = fitted(obs)
    p = gof_tests(model, fit)
    z = np.log(t.force_N.values)
    for key, col in (("trend_order", "order_frac"), ("trend_water_content", "water_content_pct")):
        ols = smf.ols("z ~ C(g) + x", data=pd.DataFrame({"z": z, "g": t.group.values, "x": t[col].values})).fit()
        assert p[key] == pytest.approx(float(ols.pvalues["x"]), rel=1e-8)
    assert p["trend_order"] < 0.01 < p["trend_water_content"]
    assert "trend_order" not in gof_tests(*fitted(observations(6, use_water=True, seed=7)))


def test_the_trend_tests_at_their_edges():
    obs = observations(4, use_order=True, seed=9)
    t = obs.trials
    # a covariate that is constant within each group carries no within-group trend: no test
    t["order_frac"] = np.repeat([0.1, 0.4, 0.6, 0.9], 4)
    assert "trend_order" not in gof_tests(*fitted(obs))
    # a narrow covariate (sum of its squared deviations far below 1) is still tested
    t["order_frac"] = np.tile([0.0, 0.01, 0.02, 0.03], 4)
    z = np.log(t.force_N.values)
    ols = smf.ols("z ~ C(g) + x", data=pd.DataFrame({"z": z, "g": t.group.values, "x": t.order_frac.values})).fit()
    assert gof_tests(*fitted(obs))["trend_order"] == pytest.approx(float(ols.pvalues["x"]), rel=1e-8)
    # one residual degree of freedom (N = G + 2), as statsmodels
    small = observations(1, heights=(0.15, 0.35), use_order=True)
    small.trials = pd.concat([small.trials] * 2, ignore_index=True)
    small.trials["force_N"] = [5.0, 6.0, 5.3, 6.4]
    small.trials["order_frac"] = [0.0, 0.2, 1.0, 0.7]
    t = small.trials
    ols = smf.ols("z ~ C(g) + x", data=pd.DataFrame({"z": np.log(t.force_N.values), "g": t.group.values,
                                                     "x": t.order_frac.values})).fit()
    assert ols.df_resid == 1
    assert gof_tests(*fitted(small))["trend_order"] == pytest.approx(float(ols.pvalues["x"]), rel=1e-8)
    # no residual degree of freedom left (N = G + 1): no trend test
    none_left = observations(1, heights=(0.15, 0.35), use_order=True)
    none_left.trials = pd.concat([none_left.trials, none_left.trials.iloc[[1]]], ignore_index=True)
    none_left.trials["force_N"] = [5.0, 6.0, 6.3]
    none_left.trials["order_frac"] = [0.0, 0.2, 1.0]
    assert "trend_order" not in gof_tests(*fitted(none_left))
    # an exact within-group line is a trend (p 0), a flat one none (p 1): readings of 1 N and predictions
    # in binary fractions, so that every residual is exact
    line = observations(4, use_order=True, force_N=np.ones(16))
    x = np.tile([0.0, 0.5, 1.0, 1.5], 4)
    line.trials["order_frac"] = x
    for slope, p in ((0.5, 0.0), (0.0, 1.0)):
        fw = FixedPrediction(logf=-(np.repeat([0.0, 0.25, 0.5, 0.75], 4) + slope * x))
        fit = Fit(None, 0.0, -0.1, 0.0, 1.0, 0.0025, 0.0)
        assert gof_tests(SimpleNamespace(obs=line, fw=fw), fit)["trend_order"] == p


def brown_forsythe(obs):
    """p of Levene's test about the median, as a one-way ANOVA of |ln F - median of its group|."""
    z = np.log(obs.trials.force_N.values)
    g = obs.trials.group.values
    return one_way_anova(np.abs(z - pd.Series(z).groupby(g).transform("median").values), g)[1]


def test_the_scatter_test_needs_two_groups_of_two():
    """Groups of one trial have no scatter and are left out; with fewer than two groups left, no test."""
    forces = [5.0, 5.2, 5.5, 6.0, 6.9, 6.1, 7.0, 7.7, 7.1]

    two = observations(3, heights=(0.15, 0.35), force_N=forces[:6])
    assert gof_tests(*fitted(two))["scatter_by_height"] == pytest.approx(brown_forsythe(two), rel=1e-9, abs=0)
    # a singleton group beside two groups of three: the test on those two alone
    three = observations(3, heights=(0.05, 0.15, 0.35), force_N=forces)
    three.trials = three.trials.drop(index=[1, 2]).reset_index(drop=True)
    pairs = three.trials[three.trials.group != three.trials.group[0]]
    assert gof_tests(*fitted(three))["scatter_by_height"] == pytest.approx(
        brown_forsythe(SimpleNamespace(trials=pairs)), rel=1e-9, abs=0)
    assert gof_tests(*fitted(three))["scatter_by_height"] != pytest.approx(brown_forsythe(three), rel=1e-3)
    # a group of two counts (the others of three)
    mixed = observations(3, heights=(0.05, 0.15, 0.35), force_N=forces)
    mixed.trials = mixed.trials.drop(index=[8]).reset_index(drop=True)
    assert gof_tests(*fitted(mixed))["scatter_by_height"] == pytest.approx(brown_forsythe(mixed), rel=1e-9, abs=0)
    one_group = observations(3, heights=(0.15, 0.35), force_N=forces[:6])
    one_group.trials = one_group.trials.drop(index=[4, 5]).reset_index(drop=True)
    assert "scatter_by_height" not in gof_tests(*fitted(one_group))


def test_scatter_by_height_is_the_brown_forsythe_test():
    """Levene's test about the median: a one-way ANOVA of |z - median of its group|; planted: a trial
    scatter that grows with the drop height."""
    rng = np.random.default_rng(5)
    scale = np.repeat([0.01, 0.02, 0.06, 0.12], 8)
    obs = observations(8, force_N=5.0 * np.exp(scale * rng.standard_normal(32)))
    p = gof_tests(*fitted(obs))["scatter_by_height"]
    assert p == pytest.approx(brown_forsythe(obs), rel=1e-9)
    assert p < 0.01


# --- the gain's bootstrap ---------------------------------------------------------------------------


def test_a_uniform_gain_is_the_same_in_every_resample():
    rng = np.random.default_rng(0)
    e_base = rng.uniform(0.5, 2.0, 20)
    ratios = gain_bootstrap(e_base, e_base / 4.0, np.repeat(list("abcd"), 5), 300, seed=1)
    assert ratios.shape == (300,) and np.allclose(ratios, 2.0)


def test_the_bootstrap_resamples_within_groups():
    """Groups of one, two and two trials: each group's draws with replacement give 1, 4 and 4 equally
    likely ordered outcomes, so the gain takes 16 equally likely values; 20000 resamples must reproduce
    their frequencies (within 4.5 binomial standard deviations)."""
    e_base = np.array([4.0, 1.0, 2.0, 3.0, 5.0])
    e_ext = np.array([1.0, 1.0, 1.0, 2.0, 1.0])
    groups = np.array(["c", "a", "a", "b", "b"])
    exact = {}
    for pa in itertools.product([1, 2], repeat=2):
        for pb in itertools.product([3, 4], repeat=2):
            pick = [0, *pa, *pb]
            r = round(math.sqrt(e_base[pick].mean() / e_ext[pick].mean()), 9)
            exact[r] = exact.get(r, 0.0) + 1 / 16
    n = 20000
    ratios = np.round(gain_bootstrap(e_base, e_ext, groups, n, seed=0), 9)
    values, counts = np.unique(ratios, return_counts=True)
    assert set(values) == set(exact)
    for v, c in zip(values, counts):
        p = exact[v]
        assert abs(c / n - p) < 4.5 * math.sqrt(p * (1 - p) / n), (v, c / n, p)
    assert np.array_equal(ratios, np.round(gain_bootstrap(e_base, e_ext, groups, n, seed=0), 9))


# --- which candidates the data can test -------------------------------------------------------------


def test_the_candidates_the_data_cannot_test_are_named_with_the_reason():
    bare = observations(5)
    assert set(active_candidates(bare)) | set(untested(bare)) == set(CANDIDATES)
    assert not set(active_candidates(bare)) & set(untested(bare))
    assert set(untested(bare)) == {"water_content", "sensor_drift", "added_mass"}
    assert "no seedling trials" == untested(bare)["added_mass"]
    full = observations(5, specimens=("pot", "seedling"), use_order=True, use_water=True)
    assert set(active_candidates(full)) == set(CANDIDATES) and untested(full) == {}
    fixed = observations(5, sigma_force=0.05)
    assert "sensor_sampling" in untested(fixed) and "sensor_sampling" not in active_candidates(fixed)
    assert untested(bare) == {"water_content": "no measured water content per trial",
                              "sensor_drift": "no measured trial order", "added_mass": "no seedling trials"}
    assert untested(fixed)["sensor_sampling"] == ("its signature is the trial-to-trial scatter, which is not "
                                                  "measured here")


@pytest.mark.parametrize("missing", ["sensor_sampling", "added_mass", "water_content", "sensor_drift"])
def test_one_untestable_candidate_leaves_the_others_in_catalogue_order(missing):
    kw = dict(specimens=("pot", "seedling"), use_order=True, use_water=True)
    kw.update({"sensor_sampling": {"sigma_force": 0.05}, "added_mass": {"specimens": ("pot",)},
               "water_content": {"use_water": False}, "sensor_drift": {"use_order": False}}[missing])
    obs = observations(5, **kw)
    assert active_candidates(obs) == [c.name for c in CATALOGUE if c.name != missing]
    assert list(untested(obs)) == [missing]


# --- the fitted parameters in physical units -------------------------------------------------------


def test_the_effective_stiffness_reproduces_the_fitted_peak_and_duration():
    """physical_parameters turns the fitted level into a contact stiffness by F ~ K^(1/(n+1)) and
    T ~ K^(-1/(n+1)) at a fixed impact speed; an emulator given that stiffness must then drop to the
    fitted level's peak and to the stated contact duration."""
    em = Emulator.read(REFERENCE_EMULATOR)
    fw = Forward(em)
    obs = observations(5)
    beta = em.damping_ratio
    ref = fw.reference(beta, obs.pot_mass_kg)
    for scale in (0.5, 1.7):
        fit = Fit("added_mass", 0.2, beta, math.log(scale * ref["peak_force"]), 0.0025, 0.0025, 0.0)
        out = physical_parameters(fw, obs, fit)
        stiff = Emulator(out["effective_stiffness_N_per_m_n"], em.exponent, beta, em.pot_mass_kg,
                         em.sensel_fractions, em.sensel_area_m2, em.reference_height_m)
        again = Forward(stiff).reference(beta, obs.pot_mass_kg)
        assert again["peak_force"] == pytest.approx(out["elastic_peak_350mm_N"], rel=2e-3)
        assert again["contact_duration"] == pytest.approx(out["contact_duration_350mm_s"], rel=2e-2)
        assert out["stiffness_factor"] == pytest.approx(out["effective_stiffness_N_per_m_n"] / em.stiffness)
        assert out["force_scatter_cv"] == pytest.approx(math.sqrt(math.exp(0.0025) - 1.0))
        assert out["added_mass_g"] == pytest.approx(0.2 * obs.pot_mass_kg * 1e3)
        assert out["added_mass_g"] == pytest.approx(out["added_mass_rel"] * obs.pot_mass_kg * 1e3)
        # the damping ratio's restitution does not depend on the stiffness
        assert again["restitution"] == pytest.approx(out["restitution_350mm"], rel=1e-3)


def test_each_candidate_parameter_in_physical_units():
    em = Emulator.read(REFERENCE_EMULATOR)
    fw = Forward(em)
    obs = observations(5)
    beta = em.damping_ratio
    level = math.log(6.0)

    def out(candidate, v):
        return physical_parameters(fw, obs, Fit(candidate, v, beta, level, 0.0025, 0.0025, 0.0))

    t_ref = out(None, 0.0)["contact_duration_350mm_s"]
    assert out("sensor_sampling", 0.25)["scan_interval_s"] == pytest.approx(0.25 * t_ref)
    assert out("sensor_sampling", 0.25)["scan_rate_Hz"] == pytest.approx(1.0 / (0.25 * t_ref))
    assert out("sensor_sampling", 0.0)["scan_rate_Hz"] is None
    # each physical value is its relative parameter times the model's own 350 mm reference
    for candidate, rel, phys, ref in (("sensor_sampling", "scan_interval_rel", "scan_interval_s", t_ref),
                                      ("rate_dependent_damping", "damping_time_rel", "damping_time_s", t_ref),
                                      ("plastic_yield", "yield_force_rel", "yield_force_N", 6.0),
                                      ("sensor_saturation", "saturation_rel", "saturation_pressure_kPa",
                                       6.0 / em.sensel_area_m2 / 1e3)):
        o = out(candidate, 0.35)
        assert o[phys] == pytest.approx(o[rel] * ref)
    # the saturation pressure is the fraction of the peak force spread over one sensel: kPa
    assert out("sensor_saturation", 0.5)["saturation_pressure_kPa"] == pytest.approx(0.5 * 6.0 / em.sensel_area_m2 / 1e3)
    assert out("rate_dependent_damping", 0.3)["damping_time_s"] == pytest.approx(0.3 * t_ref)
    assert out("plastic_yield", 0.6)["yield_force_N"] == pytest.approx(3.6)
    assert "yield_force_N" not in out(None, 0.0)


def test_the_gain_is_the_ratio_of_the_held_out_errors():
    """gain = baseline RMS error / extended RMS error; an extended model that predicts every held-out trial
    exactly has an infinite gain (not a division error)."""
    assert rmse_gain(0.6, 0.4) == pytest.approx(1.5, rel=1e-15)
    assert rmse_gain(0.4, 0.6) == pytest.approx(2.0 / 3.0, rel=1e-15)
    assert rmse_gain(0.3, 0.0) == math.inf
    assert rmse_gain(0.3, 1e-300) == pytest.approx(3e299)


# --- the stage put together -------------------------------------------------------------------------


@pytest.fixture(scope="module")
def small_planted(tmp_path_factory):
    """A small synthetic data set (3 trials per specimen and height, 3 rebounds per height, no water
    content or trial order) with added mass planted, analysed with a short bootstrap."""
    from potcal.discrepancy import analyse, observations as read_observations
    from potcal.discrepancy.naming import Settings
    from potcal.sheets import read_raw_dir
    from potcal.synthesize import synthesize

    raw = tmp_path_factory.mktemp("small")
    em = Emulator.read(REFERENCE_EMULATOR)
    synthesize("added_mass", 0.3, 4, 0.03, raw / "sheets", raw / "truth.json", em, trials_per_height=3,
               rebounds_per_height=3, n_pots=3, columns=("pot_id",))
    obs = read_observations(read_raw_dir(raw / "sheets"), raw / "sheets")
    settings = Settings(bootstrap=200, seed=3)
    return (obs, em, settings) + analyse(obs, em, settings)


@pytest.mark.slow  # 53 s on one core; the default run keeps analyse() covered by test_discrepancy.py
def test_the_stage_composes_its_parts(small_planted):
    """The verdict and the tables of analyse() are its parts put together as documented: each candidate's
    held-out nll is heldout()'s, its evidence the baseline's minus its own minus the ln(N)/2 penalty, the
    goodness-of-fit columns gof_tests()'s, the gain the ratio of the held-out RMS errors and its interval
    the 2.5 and 97.5 % quantiles of gain_bootstrap() over them, the extrapolated predictions heldout()'s
    by height."""
    from potcal.discrepancy.likelihood import Model

    obs, em, settings, verdict, table, residuals = small_planted
    model = Model(Forward(em), obs)
    n_obs = len(obs.trials) + len(obs.rebounds)
    assert (verdict["n_trials"], verdict["n_rebounds"]) == (len(obs.trials), len(obs.rebounds)) == (24, 12)
    assert verdict["candidates_tested"] == active_candidates(obs) == table.candidate.tolist()[1:]
    assert set(untested(obs)) == {"water_content", "sensor_drift"}
    assert all(any(n.startswith(c + " is not tested") for n in verdict["notes"]) for c in untested(obs))
    base_nll, base_pred = heldout(model, None, seed=settings.seed)
    # the evidence table's columns, in order: the baseline's row has no parameter and no value
    gof_keys = sorted({k for name in [None] + active_candidates(obs) for k in gof_tests(model, model.fit(name))})
    assert sorted(c for c in table.columns if c.startswith("gof_") and c != "gof_pass") == \
        ["gof_" + k for k in gof_keys]
    assert [c for c in table.columns if not c.startswith("gof_")] == [
        "candidate", "heldout_nll", "penalty", "score", "evidence_nats", "parameter", "value", "fit_nll",
        "heldout_rmse_N"]
    assert table.columns[-1] == "gof_pass"
    row = table.set_index("candidate")
    assert row.loc["baseline", "parameter"] == "" and np.isnan(row.loc["baseline", "value"])
    assert row.loc["baseline", "fit_nll"] == pytest.approx(model.fit(None).nll, rel=1e-12)
    assert row.loc["baseline", "heldout_rmse_N"] == pytest.approx(
        np.sqrt(np.mean((obs.trials.force_N.values - base_pred) ** 2)), rel=1e-12)
    assert row.loc["baseline", "heldout_nll"] == pytest.approx(base_nll, rel=1e-12)
    assert row.loc["baseline", "score"] == row.loc["baseline", "heldout_nll"]
    assert row.loc["baseline", "penalty"] == 0.0 and row.loc["baseline", "evidence_nats"] == 0.0
    y = obs.trials.force_N.values
    for name in active_candidates(obs):
        fit = model.fit(name)
        r = row.loc[name]
        if name == "added_mass":   # (each candidate's held-out refits cost seconds: the named one here)
            nll, _ = heldout(model, name, seed=settings.seed, start=fit.value)
            assert r.heldout_nll == pytest.approx(nll, rel=1e-9)
        assert r.penalty == pytest.approx(0.5 * math.log(n_obs))
        assert r.score == pytest.approx(r.heldout_nll + r.penalty)
        assert r.evidence_nats == pytest.approx(base_nll - r.heldout_nll - r.penalty, abs=1e-6)
        assert r.fit_nll == pytest.approx(fit.nll, rel=1e-9)
        assert r.value == pytest.approx(fit.value, rel=1e-9)
        assert r.parameter == CANDIDATES[name].parameters[0].name
        ev = verdict["evidence"][name]
        assert set(ev) == {"score", "heldout_nll", "penalty_nats", "gof_pass", "fitted_parameters"}
        assert ev["score"] == pytest.approx(r.evidence_nats)
        assert ev["heldout_nll"] == pytest.approx(r.heldout_nll) and ev["penalty_nats"] == pytest.approx(r.penalty)
        assert ev["gof_pass"] == bool(r.gof_pass)
        assert ev["fitted_parameters"] == pytest.approx(physical_parameters(model.fw, obs, fit), rel=1e-6)
        for key, p in gof_tests(model, fit).items():
            assert r["gof_" + key] == pytest.approx(p, rel=1e-6)
        assert r.gof_pass == (min(p for p in gof_tests(model, fit).values()) >= settings.gof_alpha)
    # the planted cause is named, and the gain is measured on the trials held out
    assert verdict["cause"] == "added_mass"
    assert np.allclose(residuals.baseline_heldout_N, base_pred)
    named_fit = model.fit("added_mass")
    ext_pred = heldout(model, "added_mass", seed=settings.seed, start=named_fit.value)[1]
    assert np.allclose(residuals.extended_heldout_N, ext_pred, rtol=1e-9)
    rmse_b, rmse_e = np.sqrt(np.mean((y - base_pred) ** 2)), np.sqrt(np.mean((y - ext_pred) ** 2))
    assert verdict["baseline_heldout_rmse_N"] == pytest.approx(rmse_b)
    assert verdict["extended_heldout_rmse_N"] == pytest.approx(rmse_e, rel=1e-9)
    assert verdict["gain"] == pytest.approx(rmse_b / rmse_e, rel=1e-9) and verdict["gain"] > 1.2
    ratios = gain_bootstrap((y - base_pred) ** 2, (y - ext_pred) ** 2, obs.trials.group.values, 200, 3)
    assert verdict["gain_ci"] == pytest.approx(list(np.quantile(ratios, [0.025, 0.975])), rel=1e-9)
    # extrapolation to each height from the others
    base_h = heldout(model, None, "heights")[1]
    ext_h = heldout(model, "added_mass", "heights", start=named_fit.value)[1]
    assert np.allclose(residuals.baseline_heldout_height_N, base_h)
    assert np.allclose(residuals.extended_heldout_height_N, ext_h, rtol=1e-9)
    assert verdict["baseline_heldout_height_rmse_N"] == pytest.approx(np.sqrt(np.mean((y - base_h) ** 2)))
    assert verdict["gain_heldout_height"] == pytest.approx(
        np.sqrt(np.mean((y - base_h) ** 2)) / np.sqrt(np.mean((y - ext_h) ** 2)), rel=1e-9)
    # the parameters before and after, and the in-sample fits
    assert verdict["parameters_before"] == pytest.approx(physical_parameters(model.fw, obs, model.fit(None)),
                                                        rel=1e-6)
    assert verdict["parameters_after"]["added_mass_rel"] == pytest.approx(named_fit.value, rel=1e-9)
    base_fit = model.fit(None)
    mean = model.fw.predict(obs, None, 0.0, base_fit.beta)[2]
    assert np.allclose(residuals.baseline_fit_N, math.exp(base_fit.log_level) * mean)
    mean = model.fw.predict(obs, "added_mass", named_fit.value, named_fit.beta)[2]
    assert np.allclose(residuals.extended_fit_N, math.exp(named_fit.log_level) * mean, rtol=1e-9)
    assert verdict["rules"] == {
        "threshold_nats": settings.threshold_nats, "threshold_misfit_nats": settings.threshold_misfit_nats,
        "ambiguity_nats": settings.ambiguity_nats, "gof_alpha": settings.gof_alpha,
        "penalty_nats_per_parameter": pytest.approx(0.5 * math.log(n_obs)),
        "heldout": "5 folds of trials stratified by specimen and height; also leave one height out"}
    assert verdict["heldout"] == "5 folds of trials, each with a share of every specimen and height"
    assert set(verdict) == {
        "cause", "ambiguous_with", "closest_candidate", "separated_by", "evidence", "baseline_heldout_rmse_N",
        "extended_heldout_rmse_N", "gain", "gain_ci", "heldout", "baseline_heldout_height_rmse_N",
        "extended_heldout_height_rmse_N", "gain_heldout_height", "parameters_before", "parameters_after",
        "baseline_gof", "rules", "candidates_tested", "notes", "n_trials", "n_rebounds"}
    assert verdict["baseline_gof"] == {k[4:]: pytest.approx(v) for k, v in row.loc["baseline"].items()
                                       if k.startswith("gof_") and k != "gof_pass" and pd.notna(v)}
    assert verdict["separated_by"] == {"added_mass": CANDIDATES["added_mass"].separated_by}
    assert verdict["closest_candidate"] == "added_mass"
