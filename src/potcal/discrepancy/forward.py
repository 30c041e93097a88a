"""The forward model: the emulator's force and restitution per trial, with each candidate's effect."""
from __future__ import annotations

import math

import numpy as np

from .emulator import Emulator
from .observations import Observations


class Forward:
    """Predictions of the emulator with one candidate mechanism (or none) switched on.

    All candidate parameters are relative to the model's own 350 mm pot response, so the force
    level L (the elastic 350 mm pot peak) is a pure scale and is profiled out in closed form."""

    def __init__(self, emulator: Emulator, n_phases=128):
        self.em = emulator
        self.n_phases = n_phases
        self._cache = {}
        self._groups = {}

    def _indices(self, df, keys):
        """Group indices of a frame, memoised per frame object (fits call predict many times)."""
        k = (id(df), tuple(keys))
        hit = self._groups.get(k)
        if hit is None or hit[0] is not df:
            if len(self._groups) > 256:
                self._groups.clear()
            hit = (df, list(df.groupby(keys if len(keys) > 1 else keys[0]).indices.items()))
            self._groups[k] = hit
        return hit[1]

    def _drop(self, mass, h, beta, damping_time=0.0, yield_force=0.0, scan_interval=0.0):
        from potcal.model.effective_contact import drop_response

        key = (round(mass, 12), round(h, 9), round(beta, 12), damping_time, yield_force, scan_interval)
        r = self._cache.get(key)
        if r is None:
            if len(self._cache) > 20000:
                self._cache.clear()
            r = drop_response(mass, h, self.em.stiffness, self.em.exponent, beta, damping_time, yield_force,
                              scan_interval, self.n_phases)
            r.pop("pulse", None)
            self._cache[key] = r
        return r

    def reference(self, beta, mass):
        return self._drop(mass, self.em.reference_height_m, beta)

    def predict(self, obs: Observations, candidate, value, beta, trials=None, rebounds=None):
        """(log force factor, extra log variance, mean reading factor) per trial and log restitution
        per rebound; the force factor multiplies the level L."""
        trials = obs.trials if trials is None else trials
        rebounds = obs.rebounds if rebounds is None else rebounds
        m = obs.pot_mass_kg
        ref = self.reference(beta, m)
        f_ref, t_ref = ref["peak_force"], ref["contact_duration"]
        kw = {}
        if candidate == "rate_dependent_damping":
            kw["damping_time"] = value * t_ref
        elif candidate == "plastic_yield" and value < 1.0:
            kw["yield_force"] = value * f_ref
        elif candidate == "sensor_sampling" and value > 1e-3:
            kw["scan_interval"] = value * t_ref
        n = len(trials)
        logf = np.empty(n)
        var = np.zeros(n)
        mean = np.empty(n)
        mix = np.empty((n, self.n_phases)) if "scan_interval" in kw else None
        for (spec, h), idx in self._indices(trials, ["specimen", "drop_height_m"]):
            mass = m * (1.0 + value) if (candidate == "added_mass" and spec == "seedling") else m
            r = self._drop(mass, h, beta, **kw)
            lf = math.log(r["peak_force"] / f_ref)
            if "sampled_fractions" in r:
                fr = np.maximum(r["sampled_fractions"], 1e-3)
                lu = np.log(fr)
                logf[idx] = lf + lu.mean()
                var[idx] = lu.var()
                mix[idx] = lf + lu
                mean[idx] = r["peak_force"] / f_ref * fr.mean()
                continue
            if candidate == "sensor_saturation" and value < 1.0:
                from potcal.model.effective_contact import saturated_fraction
                g = saturated_fraction(r["peak_force"] / f_ref, self.em.sensel_fractions, 1.0, value)
                lf += math.log(max(g, 1e-6))
            logf[idx] = lf
            mean[idx] = math.exp(lf)
        if candidate == "water_content" and obs.use_water:
            w = trials.water_content_pct.values
            adj = value * (w - np.nanmean(obs.trials.water_content_pct.values)) / (self.em.exponent + 1.0)
            logf = logf + adj
            mean = mean * np.exp(adj)
        if candidate == "sensor_drift" and obs.use_order:
            adj = np.log(np.maximum(1.0 + value * trials.order_frac.values, 1e-3))
            logf = logf + adj
            mean = mean * np.exp(adj)
        loge = np.empty(len(rebounds))
        for h, idx in self._indices(rebounds, ["drop_height_m"]):
            r = self._drop(m, h, beta, kw.get("damping_time", 0.0), kw.get("yield_force", 0.0))
            loge[idx] = math.log(max(r["restitution"], 1e-6))
        return logf, var, mean, loge, mix


