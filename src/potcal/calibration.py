"""The model's numbers beyond the paper's eleven factors, fitted by the workflow to the user's data (issue 36).

* **The bond formation distance** (``dem.bond_count``): the centre distance below which two spheres bond,
  chosen so that the packings carry the bond count the configuration asks for (the paper's 42 027) on
  average over the replicate seeds: :func:`fit_formation_distance`, pure geometry.
* **The bonds' unloading stiffness ratio** u (``dem.bond_unloading_stiffness_ratio: fit``): the hysteretic
  bond unloads u times stiffer than it loads, which sets how much of the impact the pot gives back; u is
  chosen so that the DEM pot's whole-pot restitution at the calibration height, at the study's base point,
  matches the measured pot-steel restitution: :func:`fit_unloading_ratio`, a bracketed root search in
  log space (the Illinois variant of regula falsi) over a function that drops the pot.

Each fit returns a JSON-ready record with its value, its uncertainty and what it was computed from; the
workflow writes them under ``results/dem/fits/`` and every DEM run reads them from there.
"""
from __future__ import annotations

import math

import numpy as np

from .errors import InputError


# ----------------------------------------------------------------------------- bond formation distance
def pair_distances(x, radius, count_at_least):
    """The sorted centre distances of the closest pairs of a packing, at least ``count_at_least`` of them
    (all pairs within a cut-off grown until it holds that many)."""
    from dem.neighbours import build_pair_list

    x = np.ascontiguousarray(x, float)
    r = np.full(len(x), float(radius))
    cutoff = 2.2 * float(radius)
    for _ in range(20):
        pi, pj, _ = build_pair_list(x, r, 0.0, cutoff)
        d = np.sort(np.linalg.norm(x[pj] - x[pi], axis=1))
        d = d[d < cutoff]
        if d.size >= count_at_least:
            return d
        cutoff *= 1.25
    raise ValueError(f"a packing of {len(x)} spheres has fewer than {count_at_least} pairs within "
                     f"{cutoff * 1e3:.3g} mm")


def _between(sorted_d, k):
    """The midpoint between the k-th and (k+1)-th smallest of ``sorted_d`` (1-based k): a distance below
    which exactly k of them lie."""
    return 0.5 * (float(sorted_d[k - 1]) + float(sorted_d[k]))


def fit_formation_distance(distances_by_seed: dict, target_count: int) -> dict:
    """The formation distance (m) below which the packings hold ``target_count`` bonds on average.

    ``distances_by_seed``: {seed: the sorted pair distances of its packing (:func:`pair_distances`)}.  The
    mean count over S seeds reaches the target where the merged distances reach S times it, so the distance
    is the midpoint of the merged list's (S target)-th and next entries; each seed's own distance for the
    target, and the counts each seed gets at the fitted distance, come with it (their spread is the fit's
    uncertainty: one packing's count at one distance varies with the seed)."""
    target = int(target_count)
    if target < 1:
        raise ValueError(f"bond count: expected at least 1, got {target_count!r}")
    seeds = sorted(distances_by_seed)
    for s in seeds:
        if len(distances_by_seed[s]) <= target:
            raise ValueError(f"seed {s}: its packing has {len(distances_by_seed[s])} pairs listed, fewer than the "
                             f"{target} bonds asked")
    merged = np.sort(np.concatenate([np.asarray(distances_by_seed[s], float) for s in seeds]))
    distance = _between(merged, target * len(seeds))
    per_seed = {int(s): _between(distances_by_seed[s], target) for s in seeds}
    counts = {int(s): int(np.count_nonzero(np.asarray(distances_by_seed[s]) < distance)) for s in seeds}
    spread = float(np.std(list(per_seed.values()), ddof=1)) if len(seeds) > 1 else math.nan
    return {"bond_formation_distance_mm": distance * 1e3, "target_bond_count": target,
            "bonds_at_fitted_distance": counts, "mean_bonds": float(np.mean(list(counts.values()))),
            "distance_for_target_by_seed_mm": {s: d * 1e3 for s, d in per_seed.items()},
            "distance_sd_mm": spread * 1e3,
            "method": ("the midpoint between the merged pair distances of the seeds' packings where their mean "
                       "count reaches the target; bonds form below it (strictly)")}


def count_curve(distances_by_seed: dict, distances_m) -> dict:
    """{seed: the bond count at each of ``distances_m``} (for the fit's figure)."""
    return {int(s): np.searchsorted(np.asarray(d, float), np.asarray(distances_m, float), side="left").tolist()
            for s, d in distances_by_seed.items()}


# ----------------------------------------------------------------------------- unloading stiffness ratio
U_BOUNDS = (1.0, 5000.0)       # the unloading ratio's physical range: 1 (elastic) up to very nearly plastic
U_START = 30.0                 # where the search starts (the paper pot's rebound of 0.21 needs about 36)
SLOPE_GUESS = -0.5             # d ln e / d ln u before two evaluations give their own (about -0.5 to -0.6)


def fit_unloading_ratio(restitution_at, target, relative_tolerance=0.005, start=U_START, bounds=U_BOUNDS,
                        max_evaluations=12):
    """The unloading stiffness ratio u at which ``restitution_at(u)`` (the DEM pot's restitution, falling as u
    grows) equals ``target``, to ``relative_tolerance``.

    In log space, g(ln u) = ln e(u) - ln target: from ``start`` a first step along ``SLOPE_GUESS``, then
    secant steps (at most a factor of 10 at a time, inside ``bounds``) until two evaluations straddle the
    root, and from there the Illinois variant of regula falsi.  A pot that does not leave the plate
    (restitution 0) counts as a u too large.  Returns {"value", "evaluations": [(u, e), ...], "converged"};
    raises ValueError naming the reachable range where the target lies beyond what u in ``bounds`` gives."""
    target = float(target)
    if not (math.isfinite(target) and target > 0.0):
        raise ValueError(f"the restitution to match must be positive, got {target!r}")
    lo_bound, hi_bound = math.log(bounds[0]), math.log(bounds[1])
    evals, points = [], []   # points: (ln u, g)

    def g(log_u):
        u = math.exp(log_u)
        e = float(restitution_at(u))
        evals.append((u, e))
        value = math.log(e) - math.log(target) if (math.isfinite(e) and e > 0.0) else -math.inf
        points.append((log_u, value))
        return value

    def done(value):
        return math.isfinite(value) and abs(math.expm1(value)) <= relative_tolerance

    def result(converged):
        best = min(points, key=lambda p: abs(p[1]))
        return {"value": math.exp(best[0]), "evaluations": evals, "converged": converged}

    x = min(max(math.log(start), lo_bound), hi_bound)
    gx = g(x)
    if done(gx):
        return result(True)
    slope = SLOPE_GUESS
    while len(evals) < max_evaluations:
        above = [p for p in points if p[1] > 0.0]     # u too small: rebound too high
        below = [p for p in points if p[1] < 0.0]     # u too large
        if above and below:
            break
        last = points[-1]
        if len(points) >= 2 and math.isfinite(points[-2][1]) and math.isfinite(last[1]) and last[0] != points[-2][0]:
            s = (last[1] - points[-2][1]) / (last[0] - points[-2][0])
            slope = s if s < 0.0 else SLOPE_GUESS
        if not math.isfinite(last[1]):   # no rebound: come back halfway towards the rest
            step = -0.5 * abs(last[0] - (points[-2][0] if len(points) > 1 else lo_bound))
        else:
            step = max(min(-last[1] / slope, math.log(10.0)), -math.log(10.0))
        nxt = min(max(last[0] + step, lo_bound), hi_bound)
        if nxt == last[0]:   # at a bound, and the root lies beyond it
            es = [e for _, e in evals]
            raise ValueError(f"a restitution of {target:.4g} is out of reach of hysteretic bonds with u between "
                             f"{bounds[0]:g} and {bounds[1]:g} (they give {min(es):.4g} to {max(es):.4g})")
        if done(g(nxt)):
            return result(True)
    else:
        return result(False)
    # regula falsi (Illinois) between the closest straddling pair
    lo, g_lo = max((p for p in points if p[1] > 0.0), key=lambda p: p[0])
    hi, g_hi = min((p for p in points if p[1] < 0.0), key=lambda p: p[0])
    side = 0
    while len(evals) < max_evaluations:
        mid = 0.5 * (lo + hi) if g_hi == -math.inf else (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
        g_mid = g(mid)
        if done(g_mid):
            return result(True)
        if g_mid > 0.0:
            lo, g_lo = mid, g_mid
            if side == 1 and g_hi != -math.inf:
                g_hi *= 0.5
            side = 1
        else:
            hi, g_hi = mid, g_mid
            if side == -1:
                g_lo *= 0.5
            side = -1
    return result(False)


def unloading_ratio_interval(evaluations, target, half_width):
    """The u interval that the target's confidence interval (``target`` +- ``half_width``) maps to through the
    local power law e ~ u^b fitted to the two evaluations nearest the target: (low u, high u, b)."""
    pts = sorted((abs(math.log(e / target)), u, e) for u, e in evaluations if e > 0.0)[:2]
    if len(pts) < 2 or pts[0][1] == pts[1][1]:
        return math.nan, math.nan, math.nan
    (_, u1, e1), (_, u2, e2) = pts
    b = math.log(e2 / e1) / math.log(u2 / u1)
    if b >= 0.0:
        return math.nan, math.nan, b
    u_at = [u1 * ((target + s * half_width) / e1) ** (1.0 / b) for s in (+1.0, -1.0)]
    return min(u_at), max(u_at), b


def restitution_target(restitution_summary, pair, drop_height_mm):
    """(mean, ci_half_width, n, source) of the measured restitution of ``pair`` at ``drop_height_mm`` from the
    properties' restitution summary table (a DataFrame with pair, drop_height_mm, mean, ci_half_width, n)."""
    rows = restitution_summary[(restitution_summary.pair == pair)
                               & np.isclose(restitution_summary.drop_height_mm, float(drop_height_mm))]
    if rows.empty:
        raise InputError("bounce.csv", f"trials of the pair {pair} at the calibration height "
                         f"{float(drop_height_mm):g} mm (to fit dem.bond_unloading_stiffness_ratio to)",
                         column="drop_height_mm", got=sorted(set(restitution_summary.drop_height_mm.tolist())))
    r = rows.iloc[0]
    return float(r["mean"]), float(r["ci_half_width"]), int(r["n"]), f"bounce.csv, {pair} at {float(drop_height_mm):g} mm"


# ----------------------------------------------------------------------------- what the configuration asks
FITTED_UNLOADING_RATIO = "fit"                 # dem.bond_unloading_stiffness_ratio: fitted to the rebound
YIELD_AT_ULTIMATE_STRESS = "ultimate_stress"   # dem.yield_pressure_pot_steel_MPa: the pot's ultimate stress
ULTIMATE_STRESS_FACTOR = "ultimate_stress"     # the factor (by name) whose mid-range that is (Table 3's X10)


def check_fit_settings(settings: dict) -> None:
    """Refuse, naming the key, the combinations of config ``dem`` that a fit cannot serve."""
    if settings.get("bond_count") is not None:
        if settings.get("bond_formation_distance_mm") is not None:
            raise InputError("config", "dem.bond_formation_distance_mm null where dem.bond_count asks the workflow "
                             "to fit the distance to a count (or dem.bond_count null to fix the distance)",
                             key="dem.bond_formation_distance_mm", got=settings["bond_formation_distance_mm"])


def fits_wanted(settings: dict) -> list[str]:
    """The fits config ``dem`` asks for: ``bond_formation`` (dem.bond_count) and ``unloading_ratio``
    (dem.bond_unloading_stiffness_ratio: fit), in the order the workflow makes them."""
    out = []
    if settings.get("bond_count") is not None:
        out.append("bond_formation")
    if settings.get("bond_unloading_stiffness_ratio") == FITTED_UNLOADING_RATIO:
        out.append("unloading_ratio")
    return out


def resolve_yield_pressure(settings: dict, factors) -> dict:
    """``settings`` with ``yield_pressure_pot_steel_MPa: ultimate_stress`` replaced by the mid-range of the
    factor named ultimate_stress (MPa), the pot material's ultimate stress (Table 3's X10); others as given."""
    if settings.get("yield_pressure_pot_steel_MPa") != YIELD_AT_ULTIMATE_STRESS:
        return settings
    entries = [f for f in factors if f.get("name") == ULTIMATE_STRESS_FACTOR]
    if len(entries) != 1 or entries[0].get("unit") != "MPa":
        raise InputError("config", f"one factor named {ULTIMATE_STRESS_FACTOR} in MPa, whose mid-range "
                         "dem.yield_pressure_pot_steel_MPa: ultimate_stress takes (or a pressure in MPa)",
                         key="dem.yield_pressure_pot_steel_MPa", got=[f.get("name") for f in factors])
    e = entries[0]
    return dict(settings, yield_pressure_pot_steel_MPa=0.5 * (float(e["low"]) + float(e["high"])))


def with_fits(settings: dict, records) -> dict:
    """``settings`` with each fit record's ``key`` set to its ``value`` (the numbers a DEM run uses)."""
    out = dict(settings)
    for rec in records:
        key = rec.get("key")
        if key not in ("bond_formation_distance_mm", "bond_unloading_stiffness_ratio"):
            raise ValueError(f"a fit record names {key!r}, not a dem key a fit sets")
        out[key] = float(rec["value"])
    if out.get("bond_unloading_stiffness_ratio") == FITTED_UNLOADING_RATIO:
        raise ValueError("dem.bond_unloading_stiffness_ratio is to be fitted, and no unloading_ratio fit was given")
    return out


# ----------------------------------------------------------------------------- the workflow's fits
def bond_formation_fit(packing_dirs: dict, target_count: int) -> tuple[dict, dict]:
    """(the fit record, each seed's pair distances) of :func:`fit_formation_distance` on the packings
    ``packing_dirs`` ({seed: folder with particles.csv})."""
    from .model.pot import read_pot

    distances = {}
    for seed, folder in sorted(packing_dirs.items()):
        x, radius, _ = read_pot(folder)
        distances[int(seed)] = pair_distances(x, radius, int(target_count) + 1)
    rec = fit_formation_distance(distances, target_count)
    rec = {"key": "bond_formation_distance_mm", "value": rec["bond_formation_distance_mm"], **rec,
           "seeds": sorted(distances)}
    return rec, distances


def _drop_restitution(job):
    """One drop of the unloading-ratio fit, in a worker: (seed, restitution or 0 where the pot stays put)."""
    from .model.drop import run_drop
    from . import dem_stage

    settings = job["settings"]
    res = run_drop(job["packing"], job["params"], job["drop_height_mm"] * 1e-3,
                   rayleigh_fraction=float(settings["rayleigh_fraction"]),
                   start_gap=float(settings["start_gap_mm"]) * 1e-3, threads=1,
                   scale_bond_radius=bool(settings.get("scale_bond_radius", False)),
                   label=f"fit u={job['params']['bond_unloading_stiffness_ratio']:.4g} seed {job['seed']}",
                   **dem_stage.model_conventions(settings))
    return job["seed"], float(res.summary["restitution"] or 0.0), res.summary["wall_seconds"]


def unloading_ratio_fit(packing_dirs: dict, base_values: dict, factor_entries, settings: dict,
                        drop_height_mm: float, target, workers: int = 1, relative_tolerance=0.005) -> dict:
    """Fit u (:func:`fit_unloading_ratio`) so that the mean over ``packing_dirs``' seeds of the pot's
    restitution, dropped from ``drop_height_mm`` at ``base_values`` (the factors' average values, paper
    units by symbol) with the model of ``settings`` (config ``dem`` with its other fits applied), equals
    ``target`` = (mean, ci_half_width, n, source) of the measured pot-steel restitution.  Drops run in
    ``workers`` processes.  Returns the fit record (key, value, interval, evaluations with their seeds)."""
    from concurrent.futures import ProcessPoolExecutor

    from . import dem_stage

    mean, half, n, source = target
    params = {dem_stage.dem_parameter_name(e): float(base_values[e["symbol"]]) for e in factor_entries}
    extras = dem_stage.model_extras(dict(settings, bond_unloading_stiffness_ratio=None))
    by_u = []

    pool = ProcessPoolExecutor(max_workers=min(workers, len(packing_dirs))) if workers > 1 else None

    def restitution_at(u):
        jobs = [{"seed": int(s), "packing": str(folder), "drop_height_mm": float(drop_height_mm), "settings": settings,
                 "params": {**params, **extras, "bond_unloading_stiffness_ratio": float(u)}}
                for s, folder in sorted(packing_dirs.items())]
        out = list(pool.map(_drop_restitution, jobs)) if pool is not None else [_drop_restitution(j) for j in jobs]
        by_u.append({"u": float(u), "restitution_by_seed": {s: e for s, e, _ in out},
                     "wall_seconds": float(sum(w for _, _, w in out))})
        return float(np.mean([e for _, e, _ in out]))

    try:   # one pool for the whole search: its workers load the engine once
        fit = fit_unloading_ratio(restitution_at, mean, relative_tolerance=relative_tolerance)
    finally:
        if pool is not None:
            pool.shutdown()
    if not fit["converged"]:
        raise ValueError(f"the unloading ratio's search did not reach a restitution within {relative_tolerance:.2%} "
                         f"of {mean:.4g} in {len(fit['evaluations'])} evaluations: {fit['evaluations']}")
    lo, hi, b = unloading_ratio_interval(fit["evaluations"], mean, half)
    at = next(r for r in by_u if r["u"] == fit["value"])
    return {"key": "bond_unloading_stiffness_ratio", "value": fit["value"], "converged": fit["converged"],
            "target": {"restitution": mean, "ci_half_width": half, "n": n, "source": source},
            "restitution_at_value": float(np.mean(list(at["restitution_by_seed"].values()))),
            "restitution_by_seed_at_value": at["restitution_by_seed"],
            "interval_from_measurement": [lo, hi], "local_exponent_dlne_dlnu": b,
            "point": {k: float(v) for k, v in base_values.items()}, "drop_height_mm": float(drop_height_mm),
            "seeds": sorted(int(s) for s in packing_dirs), "evaluations": by_u,
            "drop_seconds": float(sum(r["wall_seconds"] for r in by_u)),
            "method": ("secant steps, then Illinois regula falsi, on ln e - ln e_measured in ln u over the mean "
                       f"restitution of the seeds' drops, to {relative_tolerance:.2%}; the interval maps the "
                       "measurement's confidence interval through the local power law of the two evaluations "
                       "nearest the target")}


def figure_bond_formation(record: dict, distances: dict, path) -> None:
    """Bonds against formation distance per seed, the target and the fitted distance."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d_fit = record["value"] * 1e-3
    grid = np.linspace(0.9 * d_fit, 1.1 * d_fit, 200)
    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    for seed, counts in count_curve(distances, grid).items():
        ax.plot(grid * 1e3, counts, lw=1, label=f"packing seed {seed}")
    ax.axhline(record["target_bond_count"], color="k", ls="--", lw=0.8, label="bond count asked")
    ax.axvline(record["value"], color="C3", lw=0.8, label=f"fitted {record['value']:.4g} mm")
    ax.set_xlabel("bond formation distance (mm)")
    ax.set_ylabel("bonds")
    ax.legend(fontsize=7)
    fig.tight_layout()
    from .io import save_figure
    save_figure(fig, path)
    plt.close(fig)


def figure_unloading_ratio(record: dict, path) -> None:
    """The fit's evaluations (restitution against u, per seed and their mean), the measured restitution with
    its confidence interval and the fitted u with its interval."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 3.6))
    ev = sorted(record["evaluations"], key=lambda r: r["u"])
    us = [r["u"] for r in ev]
    for seed in record["seeds"]:
        ax.plot(us, [r["restitution_by_seed"][seed] if seed in r["restitution_by_seed"]
                     else r["restitution_by_seed"][str(seed)] for r in ev], ".", ms=4, label=f"seed {seed}")
    ax.plot(us, [np.mean(list(r["restitution_by_seed"].values())) for r in ev], "k-", lw=1, label="mean")
    t = record["target"]
    ax.axhspan(t["restitution"] - t["ci_half_width"], t["restitution"] + t["ci_half_width"], color="0.85",
               label="measured, 95 % CI")
    ax.axhline(t["restitution"], color="0.4", lw=0.8)
    ax.axvline(record["value"], color="C3", lw=0.8, label=f"fitted u = {record['value']:.4g}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("bond unloading stiffness ratio u")
    ax.set_ylabel(f"restitution at {record['drop_height_mm']:g} mm")
    ax.legend(fontsize=7)
    fig.tight_layout()
    from .io import save_figure
    save_figure(fig, path)
    plt.close(fig)
