"""potcal.discrepancy.likelihood on closed forms and a stub forward model (issue 38: its mutation run)."""
import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from scipy import optimize
from scipy.special import logsumexp

from potcal.discrepancy import likelihood as lk
from potcal.discrepancy.catalogue import CANDIDATES


def gauss_nll(res, tot):
    return 0.5 * float(np.sum(np.log(2 * math.pi * tot) + res ** 2 / tot))


Y = np.log(np.array([1.0, 1.3, 0.8, 1.1, 0.95, 1.4]))
LOGF = np.array([0.0, 0.1, -0.1, 0.05, 0.0, 0.2])


def test_force_profile_with_a_fixed_scatter_is_the_weighted_mean():
    var = np.array([0.0, 0.01, 0.02, 0.0, 0.03, 0.0])
    a, s2, nll = lk._force_profile(Y, LOGF, var, 0.1)
    w = 1 / (0.01 + var)
    r0 = Y - LOGF
    assert a == pytest.approx(np.sum(w * r0) / np.sum(w), rel=1e-12) and s2 == pytest.approx(0.01)
    assert nll == pytest.approx(gauss_nll(r0 - a, 0.01 + var), rel=1e-12)


def test_force_profile_fitted_is_the_maximum_likelihood():
    r0 = Y - LOGF
    a, s2, nll = lk._force_profile(Y, LOGF, np.zeros(6), None)      # no extra variance: mean and variance
    assert a == pytest.approx(r0.mean(), rel=1e-12) and s2 == pytest.approx(r0.var(), rel=1e-12)
    assert nll == pytest.approx(gauss_nll(r0 - a, np.full(6, r0.var())), rel=1e-12)
    var = np.array([0.0, 0.01, 0.04, 0.0, 0.02, 0.0])
    a, s2, nll = lk._force_profile(Y, LOGF, var, None)
    best = optimize.minimize(lambda p: gauss_nll(r0 - p[0], math.exp(p[1]) + var), [0.0, math.log(0.01)],
                             method="Nelder-Mead", options={"xatol": 1e-10, "fatol": 1e-13, "maxiter": 5000})
    assert a == pytest.approx(best.x[0], abs=2e-4) and s2 == pytest.approx(math.exp(best.x[1]), rel=2e-3)
    assert nll == pytest.approx(gauss_nll(r0 - a, s2 + var), rel=1e-12)
    assert nll <= best.fun + 1e-7
    # identical residuals: the scatter floors at 1e-8, not 0
    a, s2, nll = lk._force_profile(LOGF + 0.3, LOGF, np.zeros(6), None)
    assert a == pytest.approx(0.3) and s2 == 1e-8


def test_mixture_nll_is_the_log_mean_of_the_phase_densities():
    rng = np.random.default_rng(0)
    r = rng.normal(0, 0.1, 5)
    mix = rng.normal(0, 0.05, (5, 7))
    s2 = 0.004
    lp = -0.5 * (r[:, None] - mix) ** 2 / s2 - 0.5 * math.log(2 * math.pi * s2)
    expected = -float(np.sum(logsumexp(lp, axis=1) - math.log(7)))
    assert lk._mixture_nll(r, mix, s2) == pytest.approx(expected, rel=1e-12)
    # far from every phase (underflow without the shift by the maximum)
    far = lk._mixture_nll(np.array([10.0]), np.array([[0.0, 0.1]]), 1e-4)
    lp = -0.5 * (10.0 - np.array([0.0, 0.1])) ** 2 / 1e-4 - 0.5 * math.log(2 * math.pi * 1e-4)
    assert far == pytest.approx(-(logsumexp(lp) - math.log(2)), rel=1e-12)


def test_mixture_profile_is_the_maximum_likelihood():
    rng = np.random.default_rng(1)
    mix = np.log(rng.uniform(0.6, 1.0, (40, 16)))
    y = 0.7 + mix[np.arange(40), rng.integers(0, 16, 40)] + rng.normal(0, 0.03, 40)
    a, s2, nll = lk._mixture_profile(y, mix, None)
    best = optimize.minimize(lambda p: lk._mixture_nll(y - p[0], mix, math.exp(p[1])), [0.6, math.log(0.01)],
                             method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-12, "maxiter": 5000})
    assert a == pytest.approx(best.x[0], abs=1e-4) and s2 == pytest.approx(math.exp(best.x[1]), rel=1e-2)
    assert nll == pytest.approx(lk._mixture_nll(y - a, mix, s2), rel=1e-12) and nll <= best.fun + 1e-6
    # a fixed scatter stays fixed; the level is then its maximum
    a, s2, nll = lk._mixture_profile(y, mix, 0.05)
    assert s2 == pytest.approx(0.0025)
    one = optimize.minimize_scalar(lambda v: lk._mixture_nll(y - v, mix, 0.0025), bounds=(0, 1.5), method="bounded",
                                   options={"xatol": 1e-10})
    assert a == pytest.approx(one.x, abs=1e-6) and nll == pytest.approx(one.fun, rel=1e-9)
    # one phase: the Gaussian's mean and variance
    single = np.zeros((6, 1))
    a, s2, nll = lk._mixture_profile(Y, single, None)
    assert a == pytest.approx(Y.mean(), rel=1e-9) and s2 == pytest.approx(Y.var(), rel=1e-9)
    # few iterations: it stops where it is (no convergence claimed)
    a1, _, _ = lk._mixture_profile(y, mix, None, iterations=1)
    assert a1 != pytest.approx(best.x[0], abs=1e-4)


def test_rest_profile():
    assert lk._rest_profile(np.zeros(0), np.zeros(0), None) == (0.0, 0.0)
    y, e = np.log([0.5, 0.4, 0.45]), np.log([0.45, 0.45, 0.45])
    s2, nll = lk._rest_profile(y, e, None)
    assert s2 == pytest.approx(np.mean((y - e) ** 2), rel=1e-12)
    assert nll == pytest.approx(gauss_nll(y - e, np.full(3, s2)), rel=1e-12)
    s2, nll = lk._rest_profile(y, e, 0.2)
    assert s2 == pytest.approx(0.04) and nll == pytest.approx(gauss_nll(y - e, np.full(3, 0.04)), rel=1e-12)
    assert lk._rest_profile(e, e, None)[0] == 1e-8


class StubForward:
    """predict: log force = -(beta + 0.3)^2 (largest at beta = -0.3), plus value * x for a candidate;
    log restitution = 0.5 beta.  A mixture of two phases for sensor_sampling."""

    def __init__(self):
        self.em = SimpleNamespace(damping_ratio=-0.2)

    def predict(self, obs, candidate, value, beta, trials, rebounds):
        x = trials.x.to_numpy()
        logf = np.full(len(x), -(beta + 0.3) ** 2) + (value * x if candidate else 0.0)
        var = np.full(len(x), 0.001)
        mean = np.exp(logf)
        loge = np.full(len(rebounds), 0.5 * beta)
        mix = np.stack([logf, logf - 0.1], axis=1) if candidate == "sensor_sampling" else None
        return logf, var, mean, loge, mix


def _obs(sigma_force=None, sigma_restitution=None, slope=0.0):
    x = np.linspace(-1, 1, 12)
    rng = np.random.default_rng(4)
    force = np.exp(0.5 + slope * x + rng.normal(0, 0.02, 12))
    trials = pd.DataFrame({"x": x, "force_N": force})
    rebounds = pd.DataFrame({"restitution": np.exp(0.5 * -0.4 + rng.normal(0, 0.01, 5))})
    return SimpleNamespace(trials=trials, rebounds=rebounds, sigma_force=sigma_force,
                           sigma_restitution=sigma_restitution)


def test_model_nll_adds_the_force_and_rebound_parts():
    obs = _obs()
    m = lk.Model(StubForward(), obs)
    total, a, s2, s2e = m.nll(None, 0.0, -0.25, obs.trials, obs.rebounds)
    logf, var, _, loge, _ = StubForward().predict(obs, None, 0.0, -0.25, obs.trials, obs.rebounds)
    fa, fs2, fn = lk._force_profile(np.log(obs.trials.force_N.values), logf, var, None)
    rs2, rn = lk._rest_profile(np.log(obs.rebounds.restitution.values), loge, None)
    assert (total, a, s2, s2e) == pytest.approx((fn + rn, fa, fs2, rs2), rel=1e-12)
    total, a, s2, _ = m.nll("sensor_sampling", 0.0, -0.25, obs.trials, obs.rebounds)
    mix = np.stack([logf, logf - 0.1], axis=1)
    ma, ms2, mn = lk._mixture_profile(np.log(obs.trials.force_N.values), mix, None)
    assert (total, a, s2) == pytest.approx((mn + rn, ma, ms2), rel=1e-12)


def test_model_fit_finds_the_maximum():
    obs = _obs(slope=0.3)
    m = lk.Model(StubForward(), obs)
    base = m.fit(None)
    # the rebounds pin beta: their log restitution 0.5 beta about -0.2
    y_e = np.log(obs.rebounds.restitution.values)
    assert base.candidate is None and base.value == 0.0
    assert base.beta == pytest.approx(2 * y_e.mean(), abs=2e-3)
    assert base.nll == pytest.approx(m.nll(None, 0.0, base.beta, obs.trials, obs.rebounds)[0], rel=1e-12)
    # drift: value * x fits the planted slope 0.3 (within [-0.5, 0.5])
    fit = m.fit("sensor_drift")
    assert fit.candidate == "sensor_drift" and fit.value == pytest.approx(0.3, abs=0.03)
    assert fit.nll < base.nll - 5
    assert (fit.log_level, fit.sigma2_force, fit.sigma2_restitution) == pytest.approx(
        m.nll("sensor_drift", fit.value, fit.beta, obs.trials, obs.rebounds)[1:], rel=1e-9)
    # a parameter bounded above: the fit stops at the bound
    steep = lk.Model(StubForward(), _obs(slope=0.9)).fit("sensor_drift")
    assert steep.value == pytest.approx(CANDIDATES["sensor_drift"].parameters[0].upper, abs=1e-6)
    # the baseline is memoised per trial and rebound set
    assert m._baseline(obs.trials, obs.rebounds) is m._baseline(obs.trials, obs.rebounds)
    part = m._baseline(obs.trials.iloc[:6], obs.rebounds)
    assert part is not m._baseline(obs.trials, obs.rebounds)


def test_model_fit_from_a_given_start():
    obs = _obs(slope=0.3)
    m = lk.Model(StubForward(), obs)
    a = m.fit("sensor_drift", start=5.0)        # clipped into the bounds
    assert a.value == pytest.approx(0.3, abs=0.03)
    few = m.fit("sensor_drift", obs.trials.iloc[:8], obs.rebounds.iloc[:3], grid=3)
    assert few.nll == pytest.approx(m.nll("sensor_drift", few.value, few.beta, obs.trials.iloc[:8],
                                          obs.rebounds.iloc[:3])[0], rel=1e-12)


def test_predictive_density_and_mean():
    obs = _obs(sigma_force=0.05, sigma_restitution=0.02, slope=0.2)
    m = lk.Model(StubForward(), obs)
    fit = lk.Fit("sensor_drift", 0.2, -0.3, 0.5, 0.0025, 0.0004, 0.0)
    tr, rb = obs.trials.iloc[3:9], obs.rebounds.iloc[1:4]
    nll, mean = m.predictive(fit, tr, rb)
    logf, var, mu, loge, _ = StubForward().predict(obs, "sensor_drift", 0.2, -0.3, tr, rb)
    y, ye = np.log(tr.force_N.values), np.log(rb.restitution.values)
    expected = gauss_nll(y - logf - 0.5, 0.0025 + var) + gauss_nll(ye - loge, np.full(3, 0.0004))
    assert nll == pytest.approx(expected, rel=1e-12)
    np.testing.assert_allclose(mean, math.exp(0.5) * mu * math.exp(0.5 * 0.0025), rtol=1e-12)
    # no rebounds held out: the force part only
    nll0, _ = m.predictive(fit, tr, rb.iloc[:0])
    assert nll0 == pytest.approx(gauss_nll(y - logf - 0.5, 0.0025 + var), rel=1e-12)
    # the phase mixture
    fit = lk.Fit("sensor_sampling", 0.0, -0.3, 0.5, 0.0025, 0.0004, 0.0)
    nll, _ = m.predictive(fit, tr, rb.iloc[:0])
    logf, *_ = StubForward().predict(obs, "sensor_sampling", 0.0, -0.3, tr, rb)
    assert nll == pytest.approx(lk._mixture_nll(y - 0.5, np.stack([logf, logf - 0.1], axis=1), 0.0025), rel=1e-12)


class SpyForward(StubForward):
    """The stub, recording the candidate values it is asked for."""

    def __init__(self):
        super().__init__()
        self.asked = []

    def predict(self, obs, candidate, value, beta, trials, rebounds):
        if candidate is not None:
            self.asked.append(value)
        return super().predict(obs, candidate, value, beta, trials, rebounds)


@pytest.mark.parametrize("candidate, grid, expected", [
    ("sensor_drift", 9, np.linspace(-0.5, 0.5, 9)),                     # a linear grid of Parameter.grid points
    ("sensor_drift", 15, np.linspace(-0.5, 0.5, 15)),                   # more where asked
    ("sensor_sampling", 9, np.linspace(0.0, 1.2, 31)),                  # its own grid of 31
    ("sensor_saturation", 9, np.geomspace(0.005, 1.0, 13)),             # a logarithmic grid, 4 more points
])
def test_the_search_starts_on_the_parameters_grid(candidate, grid, expected):
    fw = SpyForward()
    lk.Model(fw, _obs(slope=0.3)).fit(candidate, grid=grid)
    np.testing.assert_allclose(fw.asked[:len(expected)], expected, rtol=1e-12)


def test_model_nll_with_a_fixed_scatter():
    obs = _obs(sigma_force=0.05, sigma_restitution=0.02)
    total, a, s2, s2e = lk.Model(StubForward(), obs).nll(None, 0.0, -0.25, obs.trials, obs.rebounds)
    assert s2 == pytest.approx(0.0025) and s2e == pytest.approx(0.0004)
    _, _, s2m, _ = lk.Model(StubForward(), obs).nll("sensor_sampling", 0.0, -0.25, obs.trials, obs.rebounds)
    assert s2m == pytest.approx(0.0025)
