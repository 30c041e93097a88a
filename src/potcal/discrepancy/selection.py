"""Selection: held-out scores on folds of trials, goodness-of-fit tests, the verdict."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
from scipy import stats

from .catalogue import CANDIDATES, CATALOGUE
from .emulator import Emulator
from .observations import Observations
from .forward import Forward
from .likelihood import Fit, Model
from .naming import Settings, evidence_nats, name_cause, penalty_nats


def active_candidates(obs: Observations):
    out = []
    for c in CATALOGUE:
        if c.name == "water_content" and not obs.use_water:
            continue
        if c.name == "sensor_drift" and not obs.use_order:
            continue
        if c.name == "added_mass" and not (obs.trials.specimen == "seedling").any():
            continue
        if c.name == "sensor_sampling" and obs.sigma_force is not None:
            continue  # its signature is the trial-to-trial scatter, which is not evidence here
        out.append(c.name)
    return out


def untested(obs: Observations):
    """The candidates the data cannot test, and why."""
    out = {}
    for name in CANDIDATES:
        if name in active_candidates(obs):
            continue
        out[name] = {"water_content": "no measured water content per trial",
                     "sensor_drift": "no measured trial order",
                     "added_mass": "no seedling trials",
                     "sensor_sampling": "its signature is the trial-to-trial scatter, which is not measured here"}[name]
    return out


def trial_folds(obs: Observations, k=5, seed=0):
    """Fold index per trial and per rebound: within each specimen-height group (rebounds: each
    height) the trials are shuffled (seeded) and dealt round-robin to k folds, so that every fold
    holds a share of every condition."""
    rng = np.random.default_rng(seed)

    def deal(groups):
        out = np.empty(len(groups), int)
        for g in pd.unique(groups):
            idx = np.flatnonzero(groups == g)
            out[rng.permutation(idx)] = np.arange(idx.size) % k
        return out

    return deal(obs.trials.group.values), deal(np.round(obs.rebounds.drop_height_m.values, 9))


def heldout(model: Model, candidate, scheme="groups", k=5, seed=0, start=None):
    """Held-out predictive nll and the predicted reading of every trial when it was held out.

    scheme "groups": k folds of trials, each holding a share of every specimen and height (the
    score the selection uses); "heights": leave one drop height out (extrapolation to a height
    the model was not fitted to)."""
    obs = model.obs
    if scheme not in ("groups", "heights"):
        raise ValueError(f"heldout: scheme {scheme!r}, expected 'groups' or 'heights'")
    if scheme == "heights":
        hs = np.round(obs.trials.drop_height_m.values, 9)
        hr = np.round(obs.rebounds.drop_height_m.values, 9)
        labels = np.unique(hs)
        fold_t = np.searchsorted(labels, hs)
        fold_r = np.array([np.searchsorted(labels, h) if h in labels else -1 for h in hr], int)
        n_folds = labels.size
    else:
        fold_t, fold_r = trial_folds(obs, k, seed)
        n_folds = k
    nll = 0.0
    pred = np.empty(len(obs.trials))
    for f in range(n_folds):
        tr = fold_t != f
        rr = fold_r != f
        if not rr.any():
            rr = np.ones(len(obs.rebounds), bool)  # rebounds at this height only: keep them in the fit
        held_r = obs.rebounds[~rr]
        fit = model.fit(candidate, obs.trials[tr], obs.rebounds[rr], start=start)
        n, p = model.predictive(fit, obs.trials[~tr], held_r)
        nll += n
        pred[~tr] = p
    return nll, pred


def gof_tests(model: Model, fit: Fit):
    """p-values of the goodness-of-fit tests of a fitted model on all data."""
    obs = model.obs
    t = obs.trials
    logf, var, _, loge, _ = model.fw.predict(obs, fit.candidate, fit.value, fit.beta)
    tot = fit.sigma2_force + var
    z = (np.log(t.force_N.values) - logf - fit.log_level) / np.sqrt(tot)
    out = {}
    groups = t.group.values
    k = 1 + (fit.candidate is not None)
    gm = pd.Series(z).groupby(groups)
    ng, means = gm.size(), gm.mean()
    G, N = len(ng), len(z)
    if obs.sigma_force is None:
        ss_lof = float(np.sum(ng * means ** 2))
        ss_pe = float(np.sum((z - means.reindex(groups).values) ** 2))
        df1, df2 = G - k, N - G
        if df1 > 0 and df2 > 0 and ss_pe > 0:
            out["lack_of_fit_force"] = float(stats.f.sf((ss_lof / df1) / (ss_pe / df2), df1, df2))
    else:
        chi = float(np.sum(ng * means ** 2))
        if G - k > 0:
            out["lack_of_fit_force"] = float(stats.chi2.sf(chi, G - k))
    if len(obs.rebounds) and obs.rebounds.drop_height_m.nunique() > 1:
        ze = (np.log(obs.rebounds.restitution.values) - loge) / math.sqrt(max(fit.sigma2_restitution, 1e-12))
        ge = pd.Series(ze).groupby(obs.rebounds.drop_height_m.values)
        n_e, m_e = ge.size(), ge.mean()
        df1 = len(n_e) - 1
        if obs.sigma_restitution is None:
            ss_pe = float(np.sum((ze - m_e.reindex(obs.rebounds.drop_height_m.values).values) ** 2))
            df2 = len(ze) - len(n_e)
            if df2 > 0 and ss_pe > 0:
                out["lack_of_fit_restitution"] = float(stats.f.sf((np.sum(n_e * m_e ** 2) / df1) / (ss_pe / df2), df1, df2))
        else:
            out["lack_of_fit_restitution"] = float(stats.chi2.sf(float(np.sum(n_e * m_e ** 2)), df1))
    for name, col, used in (("trend_order", "order_frac", obs.use_order),
                            ("trend_water_content", "water_content_pct", obs.use_water)):
        if used:
            x = t[col].values
            r = z - means.reindex(groups).values  # within-group: the trend is not the height's
            xc = x - pd.Series(x).groupby(groups).transform("mean").values
            dof = N - G - 1
            sxx = np.sum(xc ** 2)
            if dof > 0 and sxx > 0:
                slope = np.sum(xc * r) / sxx
                resid = r - slope * xc
                se = math.sqrt(np.sum(resid ** 2) / dof / sxx)
                if se > 0:
                    out[name] = float(2 * stats.t.sf(abs(slope / se), dof))
                else:  # an exact line: a trend if it slopes at all
                    out[name] = 0.0 if slope != 0 else 1.0
    if obs.sigma_force is None and G > 1:
        samples = [z[groups == g] for g in ng.index if (groups == g).sum() > 1]
        if len(samples) > 1:
            out["scatter_by_height"] = float(stats.levene(*samples, center="median").pvalue)
    return out


def gain_bootstrap(e_base, e_ext, groups, n, seed):
    """The gain's bootstrap: n resamples of the trials with replacement within each specimen-height group
    (every resample keeps each group's size), each giving sqrt(mean e_base / mean e_ext) over the resampled
    trials; e_base and e_ext are the per-trial squared held-out errors of the baseline and the extension."""
    rng = np.random.default_rng(seed)
    idx_by_group = [np.flatnonzero(groups == g) for g in np.unique(groups)]
    ratios = np.empty(n)
    for b in range(n):
        pick = np.concatenate([rng.choice(ix, ix.size) for ix in idx_by_group])
        ratios[b] = math.sqrt(e_base[pick].mean() / max(e_ext[pick].mean(), 1e-300))
    return ratios


def rmse_gain(rmse_base: float, rmse_extended: float) -> float:
    """The extended model's gain: the baseline's held-out RMS error over its own (inf when its own is 0)."""
    return rmse_base / rmse_extended if rmse_extended > 0 else math.inf


def analyse(obs: Observations, emulator: Emulator, settings: Settings = Settings()):
    """The whole stage on one data set: the verdict dict, and tables for the report."""
    fw = Forward(emulator)
    model = Model(fw, obs)
    n_obs = len(obs.trials) + len(obs.rebounds)
    penalty = penalty_nats(n_obs)
    base_fit = model.fit(None)
    base_nll_cv, base_pred = heldout(model, None, seed=settings.seed)
    y = obs.trials.force_N.values
    rows = [{"candidate": "baseline", "heldout_nll": base_nll_cv, "penalty": 0.0, "score": base_nll_cv,
             "evidence_nats": 0.0, "parameter": "", "value": np.nan, "fit_nll": base_fit.nll,
             "heldout_rmse_N": float(np.sqrt(np.mean((y - base_pred) ** 2))),
             **{f"gof_{k}": v for k, v in gof_tests(model, base_fit).items()}}]
    fits = {None: base_fit}
    preds = {None: base_pred}
    for name in active_candidates(obs):
        f_all = model.fit(name)
        nll_cv, pred = heldout(model, name, seed=settings.seed, start=f_all.value)
        score = nll_cv + penalty
        evidence = evidence_nats(base_nll_cv, nll_cv, penalty)
        fits[name], preds[name] = f_all, pred
        par = CANDIDATES[name].parameters[0]
        rows.append({"candidate": name, "heldout_nll": nll_cv, "penalty": penalty, "score": score,
                     "evidence_nats": evidence, "parameter": par.name, "value": f_all.value,
                     "fit_nll": f_all.nll, "heldout_rmse_N": float(np.sqrt(np.mean((y - pred) ** 2))),
                     **{f"gof_{k}": v for k, v in gof_tests(model, f_all).items()}})
    table = pd.DataFrame(rows)
    gof_cols = [c for c in table.columns if c.startswith("gof_")]
    table["gof_pass"] = table[gof_cols].fillna(1.0).min(axis=1) >= settings.gof_alpha if gof_cols else True
    cause, ambiguous, cand = name_cause(table[table.candidate != "baseline"], bool(table.gof_pass.iloc[0]),
                                        settings)
    named = cause if cause in CANDIDATES else None
    ext_pred = preds[named]
    e_base = (y - base_pred) ** 2
    e_ext = (y - ext_pred) ** 2
    rmse_b, rmse_e = float(np.sqrt(e_base.mean())), float(np.sqrt(e_ext.mean()))
    ratios = gain_bootstrap(e_base, e_ext, obs.trials.group.values, settings.bootstrap, settings.seed)
    gain = rmse_gain(rmse_b, rmse_e)
    # extrapolation: each drop height predicted by the model fitted to the other heights
    _, base_pred_h = heldout(model, None, "heights")
    ext_pred_h = base_pred_h if named is None else heldout(model, named, "heights", start=fits[named].value)[1]
    rmse_bh = float(np.sqrt(np.mean((y - base_pred_h) ** 2)))
    rmse_eh = float(np.sqrt(np.mean((y - ext_pred_h) ** 2)))
    evidence = {}
    for _, r in table.iterrows():
        if r.candidate == "baseline":
            continue
        f = fits[r.candidate]
        evidence[r.candidate] = {"score": float(r.evidence_nats), "heldout_nll": float(r.heldout_nll),
                                 "penalty_nats": float(r.penalty), "gof_pass": bool(r.gof_pass),
                                 "fitted_parameters": physical_parameters(fw, obs, f)}
    verdict = {
        "cause": cause, "ambiguous_with": ambiguous,
        "closest_candidate": cand.candidate.iloc[0] if len(cand) else None,
        "separated_by": {c: CANDIDATES[c].separated_by for c in ([named] if named else []) + ambiguous},
        "evidence": evidence,
        "baseline_heldout_rmse_N": rmse_b, "extended_heldout_rmse_N": rmse_e,
        "gain": gain, "gain_ci": [float(np.quantile(ratios, 0.025)), float(np.quantile(ratios, 0.975))],
        "heldout": "5 folds of trials, each with a share of every specimen and height",
        "baseline_heldout_height_rmse_N": rmse_bh, "extended_heldout_height_rmse_N": rmse_eh,
        "gain_heldout_height": rmse_gain(rmse_bh, rmse_eh),
        "parameters_before": physical_parameters(fw, obs, base_fit),
        "parameters_after": physical_parameters(fw, obs, fits[named]),
        "baseline_gof": {k[4:]: float(v) for k, v in table.iloc[0][gof_cols].items() if pd.notna(v)},
        "rules": {"threshold_nats": settings.threshold_nats, "threshold_misfit_nats": settings.threshold_misfit_nats,
                  "ambiguity_nats": settings.ambiguity_nats,
                  "gof_alpha": settings.gof_alpha, "penalty_nats_per_parameter": penalty,
                  "heldout": "5 folds of trials stratified by specimen and height; also leave one height out"},
        "candidates_tested": [c for c in active_candidates(obs)],
        "notes": list(obs.notes) + [f"{c} is not tested: " + why for c, why in untested(obs).items()],
        "n_trials": int(len(obs.trials)), "n_rebounds": int(len(obs.rebounds)),
    }
    residuals = obs.trials.copy()
    residuals["baseline_heldout_N"] = base_pred
    residuals["extended_heldout_N"] = ext_pred
    residuals["baseline_heldout_height_N"] = base_pred_h
    residuals["extended_heldout_height_N"] = ext_pred_h
    logf, var, mean, _, _ = fw.predict(obs, None, 0.0, base_fit.beta)
    residuals["baseline_fit_N"] = np.exp(base_fit.log_level) * mean
    logf, var, mean, _, _ = fw.predict(obs, named, fits[named].value, fits[named].beta)
    residuals["extended_fit_N"] = np.exp(fits[named].log_level) * mean
    return verdict, table, residuals


def physical_parameters(fw: Forward, obs: Observations, fit: Fit):
    """The fitted parameters in physical units."""
    em = fw.em
    ref = fw.reference(fit.beta, obs.pot_mass_kg)
    f_ref = math.exp(fit.log_level)           # the model's elastic 350 mm pot peak, N
    scale = f_ref / ref["peak_force"]          # force factor against the emulator's own stiffness
    k = em.stiffness * scale ** (em.exponent + 1.0)
    # at a fixed impact speed F ~ K^(1/(n+1)) and the contact time T ~ K^(-1/(n+1)): T' = T / scale
    t_ref = ref["contact_duration"] / scale
    out = {"stiffness_factor": scale ** (em.exponent + 1.0), "effective_stiffness_N_per_m_n": k,
           "exponent": em.exponent, "damping_ratio": fit.beta, "restitution_350mm": ref["restitution"],
           "elastic_peak_350mm_N": f_ref, "force_scatter_cv": math.sqrt(math.expm1(fit.sigma2_force)),
           "contact_duration_350mm_s": t_ref}
    v = fit.value
    if fit.candidate == "sensor_sampling":
        out.update(scan_interval_rel=v, scan_interval_s=v * t_ref, scan_rate_Hz=1.0 / (v * t_ref) if v > 0 else None)
    elif fit.candidate == "sensor_saturation":
        out.update(saturation_rel=v, saturation_pressure_kPa=v * f_ref / em.sensel_area_m2 * 1e-3)
    elif fit.candidate == "rate_dependent_damping":
        out.update(damping_time_rel=v, damping_time_s=v * t_ref)
    elif fit.candidate == "plastic_yield":
        out.update(yield_force_rel=v, yield_force_N=v * f_ref)
    elif fit.candidate == "added_mass":
        out.update(added_mass_rel=v, added_mass_g=v * obs.pot_mass_kg * 1e3)
    elif fit.candidate == "water_content":
        out.update(stiffness_per_pct=v)
    elif fit.candidate == "sensor_drift":
        out.update(drift=v)
    return out


