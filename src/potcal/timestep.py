"""The DEM drop's time step: chosen by measured convergence (benchmarks/dem/timestep_convergence.py), or set.

``dem.rayleigh_fraction`` null (the default) takes the fraction of the Rayleigh step that the convergence
study chose (its ``default_rayleigh_fraction``, ``dem.time_step_study``): the largest step at which every
observable of the study (stored and instantaneous peak force, restitution, contact duration) at every
measured height and at the centre and corners of the design is within a third of its seed-to-seed spread,
and at most 0.5 %, of its Richardson-extrapolated reference.  The choice holds for the model and the design
region it was measured on, so :func:`resolve` refuses a configuration whose model conventions differ from
the study's or whose factor ranges reach beyond it, naming the key; a number (0.01 is the paper's "time step
was 1 %") is used as given.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from .errors import InputError

# what the convergence study measures of each drop (the drop's summary keys)
OBSERVABLES = ("peak_force_stored_N", "peak_force_N", "restitution", "contact_duration_s")
REFERENCE_FRACTIONS = 3          # the smallest fractions a reference is extrapolated from
PAPER_FRACTION = 0.01            # the paper's "time step was 1 %"
MAX_TOLERANCE = 0.005            # a tolerance is never more than 0.5 %
SPREAD_SHARE = 1.0 / 3.0         # ... nor more than a third of the observable's seed-to-seed spread

def reference(fractions, values):
    """(reference, its uncertainty, observed order or None) from the values at the smallest fractions."""
    f = np.asarray(fractions, float)
    y = np.asarray(values, float)
    order = np.argsort(f)[:REFERENCE_FRACTIONS]
    f, y = f[order], y[order]
    if len(f) < 2:
        return float(y[0]), math.nan, None
    d1 = y[1] - y[0]
    if len(f) == 3 and np.isclose(f[1] / f[0], 2.0) and np.isclose(f[2] / f[1], 2.0) and d1 != 0.0:
        d2 = y[2] - y[1]
        ratio = d2 / d1
        if ratio > 0:
            p = math.log2(ratio)
            if 0.5 <= p <= 4.0:
                y0 = y[0] - d1 / (2.0 ** p - 1.0)
                return float(y0), float(abs(y0 - y[0])), p
    return float(y[0]), float(abs(d1)), None


def _relative(y, y0):
    """y / y0 - 1, with 0 for y == y0 == 0 (a pot that does not leave the plate has a rebound of 0 at every
    step) and inf where only the reference is 0."""
    if y0 == 0.0:
        return 0.0 if y == 0.0 else math.inf
    return y / y0 - 1.0


def analyse(rows, spread_seeds, rule_cases=None, rule_observables=OBSERVABLES):
    """The convergence table, the tolerances and the chosen step from the drops' rows (dicts with point,
    height_mm, seed, fraction, status and the observables).  The choice reads ``rule_observables`` at the
    (point, height) pairs of ``rule_cases`` (None: every pair); the table and ``by_fraction_everywhere``
    report every observable at every pair."""
    ok = [r for r in rows if r["status"] == "ok"]
    cases = sorted({(r["point"], r["height_mm"], r["seed"]) for r in ok})
    table = []
    for point, h, seed in cases:
        runs = sorted((r for r in ok if (r["point"], r["height_mm"], r["seed"]) == (point, h, seed)),
                      key=lambda r: r["fraction"])
        if len(runs) < 2:
            continue   # a spread-only run (1 % on a packing outside the sweep)
        entry = {"point": point, "drop_height_mm": h, "seed": seed, "fractions": [r["fraction"] for r in runs],
                 "steps": [r["steps"] for r in runs], "wall_seconds": [r["wall_seconds"] for r in runs],
                 "stability_limit_fraction": runs[0]["stability_limit_s"] / runs[0]["rayleigh_time_step_s"],
                 "observables": {}}
        for obs in OBSERVABLES:
            fr = [r["fraction"] for r in runs if r[obs] is not None]
            ys = [r[obs] for r in runs if r[obs] is not None]
            if len(ys) < 2:
                continue
            y0, unc, p = reference(fr, ys)
            entry["observables"][obs] = {
                "values": ys, "fractions": fr, "reference": y0, "reference_uncertainty": unc, "observed_order": p,
                "relative_error": [_relative(y, y0) for y in ys]}
        table.append(entry)
    # the seed-to-seed spread at the paper's step, per point and height, pooled per observable
    spread = {}
    for obs in OBSERVABLES:
        cvs = []
        per = []
        for point, h in sorted({(r["point"], r["height_mm"]) for r in ok}):
            ys = [r[obs] for r in ok if (r["point"], r["height_mm"]) == (point, h) and r["seed"] in spread_seeds
                  and np.isclose(r["fraction"], PAPER_FRACTION) and r[obs] is not None]
            if len(ys) >= 2 and np.mean(ys) != 0.0:
                cv = float(np.std(ys, ddof=1) / abs(np.mean(ys)))
                cvs.append(cv)
                per.append({"point": point, "drop_height_mm": h, "n": len(ys), "relative_sd": cv})
        pooled = float(math.sqrt(np.mean(np.square(cvs)))) if cvs else math.nan
        spread[obs] = {"pooled_relative_sd": pooled, "cases": per}
    tolerance = {obs: float(min(SPREAD_SHARE * spread[obs]["pooled_relative_sd"], MAX_TOLERANCE))
                 if math.isfinite(spread[obs]["pooled_relative_sd"]) else MAX_TOLERANCE for obs in OBSERVABLES}
    fractions = sorted({r["fraction"] for r in rows})

    def in_rule(point, h):
        return rule_cases is None or (point, float(h)) in rule_cases

    verdict = _verdicts(fractions, rows, table, tolerance, rule_observables, in_rule)
    everywhere = _verdicts(fractions, rows, table, tolerance, OBSERVABLES, lambda point, h: True)
    chosen = None
    for f in fractions:
        if f < PAPER_FRACTION and not verdict[f]["within_tolerance"]:
            continue   # below the paper's step the reference fractions themselves
        if verdict[f]["within_tolerance"]:
            chosen = f
        else:
            break
    orders = {obs: [e["observables"][obs]["observed_order"] for e in table if obs in e["observables"]
                    and e["observables"][obs]["observed_order"] is not None] for obs in OBSERVABLES}
    return {
        "rule": (f"tolerance per observable: {SPREAD_SHARE:.3g} of its pooled seed-to-seed relative SD at the "
                 f"paper's {PAPER_FRACTION:g} step, at most {MAX_TOLERANCE:.3%}; the chosen fraction is the "
                 "largest tested one at which, and at every smaller one from the paper's step up, each of the "
                 "rule's observables at each of the rule's points and heights, on every packing, is within its "
                 "tolerance of its Richardson-extrapolated reference and every run there is stable"),
        "rule_observables": list(rule_observables),
        "rule_cases": None if rule_cases is None else sorted([list(c) for c in rule_cases]),
        "default_rayleigh_fraction": chosen,
        "tolerance": tolerance,
        "seed_spread": spread,
        "observed_order_median": {obs: (float(np.median(v)) if v else None) for obs, v in orders.items()},
        "by_fraction": {f"{f:g}": verdict[f] for f in fractions},
        "by_fraction_everywhere": {f"{f:g}": everywhere[f] for f in fractions},
        "paper_step_error": {obs: everywhere[PAPER_FRACTION]["worst"].get(obs) for obs in OBSERVABLES}
        if PAPER_FRACTION in everywhere else None,
        "cases": table,
    }


def _verdicts(fractions, rows, table, tolerance, observables, in_rule):
    """Per fraction: the runs that failed, each observable's largest relative error over the cases ``in_rule``
    admits, and whether all are within tolerance."""
    out = {}
    for f in fractions:
        worst = {}
        failed = [r for r in rows if np.isclose(r["fraction"], f) and r["status"] != "ok"
                  and in_rule(r["point"], r["height_mm"])]
        for obs in observables:
            errs = [(abs(e["observables"][obs]["relative_error"][i]), e["point"], e["drop_height_mm"], e["seed"])
                    for e in table if obs in e["observables"] and in_rule(e["point"], e["drop_height_mm"])
                    for i, ff in enumerate(e["observables"][obs]["fractions"]) if np.isclose(ff, f)]
            if errs:
                m = max(errs)
                worst[obs] = {"max_relative_error": m[0], "where": {"point": m[1], "drop_height_mm": m[2],
                                                                     "seed": m[3]},
                              "within_tolerance": bool(m[0] <= tolerance[obs]), "cases": len(errs)}
        out[f] = {"failed_runs": [f"{r['point']} {r['height_mm']:g} mm seed {r['seed']}: {r['status']}"
                                  for r in failed], "worst": worst,
                  "within_tolerance": not failed and all(w["within_tolerance"] for w in worst.values())}
    return out


# the conventions a study's step holds for: equal in the configuration and the study ...
SAME_VALUE = ("contact_while_bonded", "rolling_friction_torque", "use_bulk_density", "particle_radius_mm",
              "n_particles", "scale_bond_radius", "plate", "start_gap_mm")
# ... and switched on (not null) in both or in neither (their values may be fitted to a user's sheets)
SAME_SWITCH = ("bond_formation_distance_mm", "bond_compressive_strength_MPa", "bond_unloading_stiffness_ratio",
               "yield_pressure_pot_steel_MPa")


def _switched_on(settings: dict, key: str) -> bool:
    """Whether config ``dem``'s mechanism ``key`` is on: set to a number or to be fitted; the formation distance
    is on where it is fixed or fitted to dem.bond_count (off: twice the bond radius)."""
    if key == "bond_formation_distance_mm":
        return settings.get(key) is not None or settings.get("bond_count") is not None
    return settings.get(key) is not None


def read_study(path) -> dict:
    """The convergence study's result file, with the keys :func:`resolve` reads checked."""
    path = Path(path)
    try:
        study = json.loads(path.read_text())
    except OSError as exc:
        raise InputError(path, "the time-step convergence study's result (benchmarks/dem/timestep_convergence.py)",
                         got=f"cannot be read: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise InputError(path, "a JSON file", got=f"not JSON ({exc})") from None
    if not isinstance(study, dict):
        raise InputError(path, "a JSON object", got=type(study).__name__)
    fraction = study.get("default_rayleigh_fraction")
    if not (isinstance(fraction, (int, float)) and not isinstance(fraction, bool) and math.isfinite(fraction)
            and 0.0 < fraction <= 1.0):
        raise InputError(path, "default_rayleigh_fraction: a fraction of the Rayleigh step in (0, 1]",
                         key="default_rayleigh_fraction", got=fraction)
    for key in ("model", "factors"):
        if not isinstance(study.get(key), (dict, list)):
            raise InputError(path, f"{key}: what the study was measured on", key=key, got=study.get(key))
    return study


def check_model(settings: dict, study: dict, study_path) -> None:
    """Refuse, naming the config key, a model (config ``dem``'s ``settings``) other than the one the study
    ``study`` (:func:`read_study`) was measured on."""
    model = study["model"]
    for key in SAME_VALUE:
        if key in model and settings.get(key) != model[key]:
            raise InputError("config", f"the model the time-step study {study_path} was measured on "
                             f"({key}: {model[key]!r}), or a dem.rayleigh_fraction of its own (0.01 is the paper's)",
                             key=f"dem.{key}", got=settings.get(key))
    for key in SAME_SWITCH:
        if key in model and _switched_on(settings, key) != _switched_on(model, key):
            state = "off (null)" if model[key] is None else "on"
            raise InputError("config", f"dem.{key} {state}, as in the model the time-step study {study_path} was "
                             "measured on, or a dem.rayleigh_fraction of its own (0.01 is the paper's)",
                             key=f"dem.{key}", got=settings.get(key))


def study_ranges(study: dict) -> dict:
    """{factor symbol: (low, high)} of the design region the study covered."""
    return {f["symbol"]: (float(f["low"]), float(f["high"])) for f in study["factors"]}


def resolve(settings: dict, factors, study_path) -> tuple[float, str]:
    """(fraction of the Rayleigh step, where it comes from) for config ``dem`` ``settings`` and the
    config's ``factors``: ``settings["rayleigh_fraction"]`` where it is a number, else the study's choice,
    once the configuration is checked to be what the study measured."""
    given = settings.get("rayleigh_fraction")
    if given is not None:
        return float(given), "dem.rayleigh_fraction"
    study = read_study(study_path)
    check_model(settings, study, study_path)
    ranges = study_ranges(study)
    for f in factors:
        lo, hi = ranges.get(f["symbol"], (math.nan, math.nan))
        if not (float(f["low"]) >= lo - 1e-12 * abs(lo) and float(f["high"]) <= hi + 1e-12 * abs(hi)):
            raise InputError("config", f"a range inside the one the time-step study {study_path} covered "
                             f"({lo:g} to {hi:g}), or a dem.rayleigh_fraction of its own (0.01 is the paper's; "
                             "or rerun benchmarks/dem/timestep_convergence.py with this configuration)",
                             key=f"factors.{f['symbol']}", got=f"{f['low']:g} to {f['high']:g}")
    return float(study["default_rayleigh_fraction"]), str(study_path)


def resolve_for_point(settings: dict, paper_params: dict, study_path) -> tuple[float, str]:
    """:func:`resolve` for one drop (``potcal drop``): the study's step where the model is the study's and the
    point ``paper_params`` (the drop's parameter file, paper names and units) lies in the study's region."""
    given = settings.get("rayleigh_fraction")
    if given is not None:
        return float(given), "--rayleigh-fraction"
    study = read_study(study_path)
    check_model(settings, study, study_path)
    ranges = study_ranges(study)
    from .model.params import UNIT_SUFFIX
    for f in study["factors"]:
        key = f["name"] + UNIT_SUFFIX[f["unit"]]
        lo, hi = ranges[f["symbol"]]
        value = paper_params.get(key)
        if value is None or not (lo - 1e-12 * abs(lo) <= float(value) <= hi + 1e-12 * abs(hi)):
            raise InputError(None, f"{key} inside the range the time-step study {study_path} covered "
                             f"({lo:g} to {hi:g}), or --rayleigh-fraction (0.01 is the paper's)",
                             key=key, got=value)
    return float(study["default_rayleigh_fraction"]), str(study_path)
