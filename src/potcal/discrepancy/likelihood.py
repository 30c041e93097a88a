"""Likelihoods (Gaussian in logs; the exact scan-phase mixture of sensor_sampling) and the fits of a model to the observations."""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import optimize

from .catalogue import CANDIDATES
from .observations import Observations
from .forward import Forward


def _force_profile(y_log, logf, var, sigma_fixed):
    """Closed-form level and scatter: returns (log_level, sigma2, nll)."""
    r0 = y_log - logf
    if sigma_fixed is not None:
        s2 = sigma_fixed ** 2
        w = 1.0 / (s2 + var)
        a = float(np.sum(w * r0) / np.sum(w))
        tot = s2 + var
    else:
        s2 = max(float(np.var(r0)), 1e-8)
        for _ in range(6):
            w = 1.0 / (s2 + var)
            a = float(np.sum(w * r0) / np.sum(w))
            res2 = (r0 - a) ** 2
            # fixed point of d nll / d s2 = 0: sum w (1 - w res2) = 0
            s2 = max(float(np.sum(w * w * (res2 - var)) / np.sum(w * w)), 1e-8)
        tot = s2 + var
        a = float(np.sum(r0 / tot) / np.sum(1.0 / tot))
    res = r0 - a
    nll = 0.5 * float(np.sum(np.log(2 * math.pi * tot) + res ** 2 / tot))
    return a, s2, nll


def _mixture_nll(r, mix, s2):
    """-log of the mean over phases of N(r; mix_k, s2), summed over trials."""
    d = r[:, None] - mix
    lp = -0.5 * d * d / s2
    m = lp.max(axis=1, keepdims=True)
    return float(np.sum(0.5 * math.log(2 * math.pi * s2) - (m[:, 0] + np.log(np.mean(np.exp(lp - m), axis=1)))))


def _mixture_profile(y_log, mix, sigma_fixed, iterations=60):
    """Level and scatter of a phase mixture by EM: returns (log_level, sigma2, nll)."""
    r = y_log[:, None] - mix
    a = float(np.mean(r))
    s2 = sigma_fixed ** 2 if sigma_fixed is not None else max(float(np.var(r)), 1e-8)
    for _ in range(iterations):
        d = r - a
        lp = -0.5 * d * d / s2
        w = np.exp(lp - lp.max(axis=1, keepdims=True))
        w /= w.sum(axis=1, keepdims=True)
        a_new = float(np.sum(w * r) / len(r))
        if sigma_fixed is None:
            s2 = max(float(np.sum(w * (r - a_new) ** 2) / len(r)), 1e-8)
        if abs(a_new - a) < 1e-10:
            a = a_new
            break
        a = a_new
    return a, s2, _mixture_nll(y_log - a, mix, s2)


def _rest_profile(y_log, loge, sigma_fixed):
    if y_log.size == 0:
        return 0.0, 0.0
    res = y_log - loge
    s2 = sigma_fixed ** 2 if sigma_fixed is not None else max(float(np.mean(res ** 2)), 1e-8)
    return s2, 0.5 * float(np.sum(np.log(2 * math.pi * s2) + res ** 2 / s2))


@dataclass
class Fit:
    candidate: str
    value: float
    beta: float
    log_level: float
    sigma2_force: float
    sigma2_restitution: float
    nll: float


class Model:
    def __init__(self, forward: Forward, obs: Observations):
        self.fw = forward
        self.obs = obs

    def nll(self, candidate, value, beta, trials, rebounds):
        logf, var, _, loge, mix = self.fw.predict(self.obs, candidate, value, beta, trials, rebounds)
        if mix is not None:   # random scan phase: the exact mixture over phases, not its Gaussian moments
            a, s2, nf = _mixture_profile(np.log(trials.force_N.values), mix, self.obs.sigma_force)
        else:
            a, s2, nf = _force_profile(np.log(trials.force_N.values), logf, var, self.obs.sigma_force)
        s2e, ne = _rest_profile(np.log(rebounds.restitution.values), loge, self.obs.sigma_restitution)
        return nf + ne, a, s2, s2e

    def _baseline(self, trials, rebounds):
        """The baseline fit to these trials, memoised (every candidate starts from it)."""
        cache = self.__dict__.setdefault("_base_cache", {})
        key = (tuple(trials.index), tuple(rebounds.index))
        if key not in cache:
            cache[key] = self.fit(None, trials, rebounds)
        return cache[key]

    def fit(self, candidate, trials=None, rebounds=None, grid=9, start=None):
        """Maximum likelihood fit; start: an extra starting value of the candidate's parameter (the
        fit to all data, when refitting a fold)."""
        trials = self.obs.trials if trials is None else trials
        rebounds = self.obs.rebounds if rebounds is None else rebounds
        beta_lo, beta_hi = -0.95, -1e-3
        if candidate is None:
            f = lambda p: self.nll(None, 0.0, p[0], trials, rebounds)[0]  # noqa: E731
            starts = [[self.fw.em.damping_ratio]]
            bounds = [(beta_lo, beta_hi)]
        else:
            par = CANDIDATES[candidate].parameters[0]
            f = lambda p: self.nll(candidate, p[1], p[0], trials, rebounds)[0]  # noqa: E731
            bounds = [(beta_lo, beta_hi), (par.lower, par.upper)]
            grid = max(grid, par.grid)
            vals = (np.geomspace(par.lower, par.upper, grid + 4) if par.log_grid
                    else np.linspace(par.lower, par.upper, grid))
            b0 = self._baseline(trials, rebounds).beta
            scored = sorted(((f([b0, v]), v) for v in vals))
            starts = [[b0, v] for _, v in scored[:2]]
            if start is not None:
                starts.append([b0, float(np.clip(start, par.lower, par.upper))])
        best = None
        for s in starts:
            sol = optimize.minimize(f, s, method="L-BFGS-B", bounds=bounds,
                                    options={"eps": 1e-6, "maxiter": 200})
            if best is None or sol.fun < best.fun:
                best = sol
        if candidate is not None:  # the bounded 1-D refinement is robust to flat likelihoods
            b = best.x[0]
            sol1 = optimize.minimize_scalar(lambda v: f([b, v]), bounds=bounds[1], method="bounded",
                                            options={"xatol": 1e-5 * (bounds[1][1] - bounds[1][0])})
            if sol1.fun < best.fun:
                best.x = np.array([b, sol1.x])
                best.fun = sol1.fun
        beta = float(best.x[0])
        value = float(best.x[1]) if candidate is not None else 0.0
        nll, a, s2, s2e = self.nll(candidate, value, beta, trials, rebounds)
        return Fit(candidate, value, beta, a, s2, s2e, nll)

    def predictive(self, fit: Fit, trials, rebounds):
        """Held-out negative log density and the predicted mean readings (N)."""
        logf, var, mean, loge, mix = self.fw.predict(self.obs, fit.candidate, fit.value, fit.beta, trials, rebounds)
        y = np.log(trials.force_N.values)
        if mix is not None:
            nll = _mixture_nll(y - fit.log_level, mix, fit.sigma2_force)
        else:
            mu = logf + fit.log_level
            tot = fit.sigma2_force + var
            nll = 0.5 * float(np.sum(np.log(2 * math.pi * tot) + (y - mu) ** 2 / tot))
        if len(rebounds):
            ye = np.log(rebounds.restitution.values)
            s2e = fit.sigma2_restitution
            nll += 0.5 * float(np.sum(np.log(2 * math.pi * s2e) + (ye - loge) ** 2 / s2e))
        pred_mean = np.exp(fit.log_level) * mean * math.exp(0.5 * fit.sigma2_force)
        return nll, pred_mean


