"""Planted-effect data sets: measurement sheets in ``data/raw``'s format from the forward model.

``potcal synthesize --effect NAME --magnitude M --seed N --noise-cv C -o DIR --truth FILE``

The forward model is the discrepancy stage's (:mod:`potcal.discrepancy`): the calibrated DEM
emulated by one effective contact (``--emulator``, default the reference emulator shipped in
``data/emulator/reference.json``, fitted to the full-resolution DEM validation runs).  Hidden true
parameters are drawn from the seed: the force level (the 350 mm pot force, 5-9 N), the
whole-pot restitution (0.15-0.35), ten pots' masses (15 g, sd 0.4 g) and water contents
(58.8-62.5 %, the paper's range), the trial order.  The named effect is planted at magnitude M
(its meaning per effect: ``MAGNITUDES``), every reading gets log-normal noise of coefficient of
variation C, and rebound heights are written at every drop height.  The truth goes to FILE only.

Effects outside the catalogue, for the stage's ``unexplained`` verdict: ``force_offset`` (a reading
offset of M x the 350 mm pot force, e.g. a zeroing error).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from .discrepancy import CANDIDATES, Emulator, damping_for_restitution
from .errors import InputError
from .io import write_csv, write_json
from .sheets import SHEETS, sheet_frame

REFERENCE_EMULATOR = Path(__file__).resolve().parents[2] / "data" / "emulator" / "reference.json"
OUTSIDE = {"force_offset": ("reading offset as a fraction of the 350 mm pot force (signed)", (-0.5, 0.5))}
EFFECTS = ("none",) + tuple(CANDIDATES) + tuple(OUTSIDE)
MAGNITUDES = {**{k: (c.magnitude, c.magnitude_range) for k, c in CANDIDATES.items()}, **OUTSIDE,
              "none": ("nothing is planted; the magnitude must be 0", (0.0, 0.0))}

# per candidate: (its stated detection limit, a clear magnitude) -- what the tests and
# benchmarks/discrepancy/bench_detection.py plant, and the README's detection table states
STATED_DETECTION = {
    "sensor_sampling": (0.2, 0.3),
    "sensor_saturation": (0.12, 0.25),
    "rate_dependent_damping": (0.08, 0.2),
    "plastic_yield": (0.05, 0.15),
    "added_mass": (0.12, 0.25),
    "water_content": (0.15, 0.3),
    "sensor_drift": (0.15, 0.3),
}
WATER_RANGE = (58.78, 62.47)
N_PHASES = 256
SHEET_FILES = {s.filename for s in SHEETS.values()} | {"provenance.csv"}   # what a data folder holds


def _solve(fun, target, lo, hi):
    """The parameter in [lo, hi] at which the monotone fun reaches target (bisection)."""
    from scipy.optimize import brentq

    f_lo, f_hi = fun(lo) - target, fun(hi) - target
    if f_lo * f_hi > 0:
        raise InputError(None, f"a magnitude the mechanism can reach ({fun(lo):.3g} to {fun(hi):.3g})",
                         option="--magnitude", got=target)
    return brentq(lambda x: fun(x) - target, lo, hi, xtol=1e-10 * max(abs(hi), 1.0))


def check_magnitude(effect, magnitude) -> None:
    """The magnitude within the effect's range (``MAGNITUDES``)."""
    lo_m, hi_m = MAGNITUDES[effect][1]
    if not lo_m - 1e-12 <= magnitude <= hi_m + 1e-12:
        raise InputError(None, f"for {effect} a magnitude in [{lo_m:g}, {hi_m:g}] ({MAGNITUDES[effect][0]})",
                         option="--magnitude", got=magnitude)


def planted_value(effect, magnitude, em: Emulator, beta, mass):
    """The candidate's relative parameter (as in the discrepancy catalogue) for magnitude M."""
    from potcal.model.effective_contact import drop_response, saturated_fraction

    check_magnitude(effect, magnitude)
    if effect in ("none", "force_offset", "added_mass", "sensor_drift") or magnitude == 0:
        return float(magnitude)
    h = em.reference_height_m
    ref = drop_response(mass, h, em.stiffness, em.exponent, beta)
    f_ref, t_ref = ref["peak_force"], ref["contact_duration"]
    if effect == "sensor_sampling":
        fun = lambda s: 1.0 - drop_response(mass, h, em.stiffness, em.exponent, beta, scan_interval=s * t_ref,  # noqa: E731
                                            n_phases=N_PHASES)["sampled_fractions"].mean()
        return _solve(fun, magnitude, 1e-4, 1.2)
    if effect == "sensor_saturation":
        fun = lambda q: 1.0 - saturated_fraction(1.0, em.sensel_fractions, 1.0, q)  # noqa: E731
        return _solve(fun, magnitude, 1e-3, 1.0)
    if effect == "rate_dependent_damping":
        def fun(a):
            e = [drop_response(mass, hh, em.stiffness, em.exponent, beta, damping_time=a * t_ref)["restitution"]
                 for hh in (0.05, 0.35)]
            return 1.0 - e[1] / e[0]
        return _solve(fun, magnitude, 0.0, 1.0)
    if effect == "plastic_yield":
        fun = lambda y: 1.0 - drop_response(mass, h, em.stiffness, em.exponent, beta,  # noqa: E731
                                            yield_force=y * f_ref)["peak_force"] / f_ref
        return _solve(fun, magnitude, 0.02, 1.0)
    if effect == "water_content":
        return math.log1p(magnitude) * (em.exponent + 1.0) / (WATER_RANGE[1] - WATER_RANGE[0])
    raise InputError(None, "one of " + ", ".join(EFFECTS), option="--effect", got=effect)


def synthesize(effect="none", magnitude=0.0, seed=0, noise_cv=0.05, out_dir="synthetic", truth_path=None,
               emulator=None, heights_mm=(50, 150, 250, 350), trials_per_height=10,
               rebounds_per_height=10, n_pots=10, sheets=("pots", "bounce", "tilt", "impacts"),
               columns=("pot_id", "water_content_pct", "order")):
    """Write the sheets into out_dir and the truth into truth_path; returns the truth dict."""
    from potcal.model.effective_contact import drop_response, saturated_fraction

    if effect not in EFFECTS:
        raise InputError(None, "one of " + ", ".join(EFFECTS), option="--effect", got=effect)
    if not 0 <= noise_cv < 1:
        raise InputError(None, "a coefficient of variation in [0, 1)", option="--noise-cv", got=noise_cv)
    if trials_per_height < 2 or rebounds_per_height < 0:
        raise InputError(None, "--trials-per-height >= 2 and --rebounds-per-height >= 0",
                         option="--trials-per-height", got=(trials_per_height, rebounds_per_height))
    if any(not h > 0 for h in heights_mm):
        raise InputError(None, "positive drop heights (mm)", option="--heights-mm", got=list(heights_mm))
    em = emulator if isinstance(emulator, Emulator) else Emulator.read(emulator or REFERENCE_EMULATOR)
    rng = np.random.default_rng(seed)
    # hidden truth
    force_350 = float(rng.uniform(5.0, 9.0))
    restitution = float(rng.uniform(0.15, 0.35))
    wet = np.round(rng.normal(15.0, 0.4, n_pots), 2)
    water = rng.uniform(*WATER_RANGE, n_pots)
    dry = np.round(wet * (1 - water / 100.0), 2)
    water = (wet - dry) / wet * 100.0
    mass = float(wet.mean() * 1e-3)
    beta = damping_for_restitution(restitution, em.exponent, mass, em.stiffness)
    value = planted_value(effect, magnitude, em, beta, mass)
    ref = drop_response(mass, em.reference_height_m, em.stiffness, em.exponent, beta)
    scale = force_350 / ref["peak_force"]
    sigma = math.sqrt(math.log1p(noise_cv ** 2))
    kw = {}
    if effect == "rate_dependent_damping":
        kw["damping_time"] = value * ref["contact_duration"]
    elif effect == "plastic_yield" and value < 1:
        kw["yield_force"] = value * ref["peak_force"]
    elif effect == "sensor_sampling" and value > 0:
        kw["scan_interval"] = value * ref["contact_duration"]
        kw["n_phases"] = N_PHASES

    specimens = ["pot", "seedling"]
    rows = []
    for spec in specimens:
        for h in heights_mm:
            m = mass * (1 + value) if (effect == "added_mass" and spec == "seedling") else mass
            r = drop_response(m, h * 1e-3, em.stiffness, em.exponent, beta, **kw)
            for _ in range(trials_per_height):
                pot = int(rng.integers(n_pots))
                true = r["peak_force"] * scale
                expected = true
                if effect == "sensor_sampling" and value > 0:
                    fr = r["sampled_fractions"]
                    reading = true * fr[rng.integers(fr.size)]
                    expected = true * fr.mean()
                elif effect == "sensor_saturation" and value < 1:
                    reading = expected = true * saturated_fraction(r["peak_force"] / ref["peak_force"],
                                                                   em.sensel_fractions, 1.0, value)
                else:
                    reading = true
                if effect == "water_content":
                    f = math.exp(value * (water[pot] - water.mean()) / (em.exponent + 1.0))
                    reading *= f
                    expected *= f
                rows.append({"specimen": spec, "drop_height_mm": float(h), "pot": pot, "reading": reading,
                             "expected": expected})
    t = pd.DataFrame(rows)
    t["order"] = rng.permutation(len(t)) + 1
    if effect == "sensor_drift":
        f = 1.0 + value * (t.order - 1) / (len(t) - 1)
        t["reading"] *= f
        t["expected"] *= f
    if effect == "force_offset":
        t["reading"] += value * force_350
        t["expected"] += value * force_350
    noise = np.exp(rng.normal(-0.5 * sigma ** 2, sigma, len(t)))
    t["force"] = t.reading * noise
    if (t.force <= 0).any():
        raise InputError(None, "a magnitude that keeps every reading positive", option="--magnitude",
                         got=magnitude)
    n_sensels = max(len(em.sensel_fractions), 1)
    area = n_sensels * em.sensel_area_m2 * 1e6
    imp = dict({"trial": np.arange(1, len(t) + 1), "specimen": t.specimen,
                        "drop_height_mm": t.drop_height_mm.map(lambda v: f"{v:g}"),
                        "mean_pressure_kPa": (t.force / area * 1e3).round(4),
                        "contact_area_mm2": round(area, 2)})
    if "pot_id" in columns:
        imp["pot_id"] = [f"P{p + 1:02d}" for p in t.pot]
    if "water_content_pct" in columns:
        imp["water_content_pct"] = [round(water[p], 2) for p in t.pot]
    if "order" in columns:
        imp["order"] = t.order.values
    imp = sheet_frame("impacts", imp)
    # rebounds: pot on steel at every height, noise of CV C on the rebound height
    brows = []
    k = 1
    for h in heights_mm:
        e = drop_response(mass, h * 1e-3, em.stiffness, em.exponent, beta,
                          kw.get("damping_time", 0.0), kw.get("yield_force", 0.0))["restitution"]
        for _ in range(rebounds_per_height):
            h2 = h * e * e * math.exp(rng.normal(-0.5 * sigma ** 2, sigma))
            brows.append({"trial": k, "pair": "pot-steel", "drop_height_mm": f"{h:g}",
                          "rebound_height_mm": round(h2, 3)})
            k += 1
    for _ in range(10):
        e = 0.37 * math.exp(rng.normal(0, sigma / 2))
        brows.append({"trial": k, "pair": "pot-pot", "drop_height_mm": "350",
                      "rebound_height_mm": round(350 * e * e, 3)})
        k += 1
    tilt = sheet_frame("tilt", {"trial": np.arange(1, 21), "pair": ["pot-pot"] * 10 + ["pot-steel"] * 10,
                         "angle_deg": np.round(np.r_[rng.normal(40.0, 1.5, 10), rng.normal(38.3, 1.5, 10)], 2)})
    pots = sheet_frame("pots", {"pot_id": [f"P{i + 1:02d}" for i in range(n_pots)], "top_side_mm": 40.0,
                                "bottom_side_mm": 20.0, "height_mm": 45.0, "wet_mass_g": wet, "dry_mass_g": dry})
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    bounce = sheet_frame("bounce", {c: [r[c] for r in brows] for c in brows[0]})
    tables = {"pots": pots, "bounce": bounce, "tilt": tilt, "impacts": imp}
    for name in sheets:
        if name not in tables:
            raise InputError(None, "sheets among pots, bounce, tilt, impacts", option="--sheets", got=name)
        write_csv(tables[name], out / SHEETS[name].filename, index=False)
    resid_sd = float(np.sqrt(np.mean((t.force - t.expected) ** 2)))
    truth = {"effect": effect, "magnitude": magnitude, "magnitude_means": MAGNITUDES[effect][0],
             "candidate_parameter": value, "seed": seed, "noise_cv": noise_cv,
             "parameters": {"force_350mm_pot_N": force_350, "restitution": restitution,
                            "damping_ratio": beta, "pot_mass_kg": mass, "stiffness_factor": scale ** (em.exponent + 1)},
             "irreducible_rmse_N": resid_sd,
             "irreducible_rmse_N_means": "rms of reading - the truth's expected reading: the planted noise "
                                         "(and, for sensor_sampling, the random scan phase)",
             "emulator": em.source.get("path", str(emulator or REFERENCE_EMULATOR)),
             "design": {"heights_mm": list(map(float, heights_mm)), "trials_per_height": trials_per_height,
                        "rebounds_per_height": rebounds_per_height}}
    if truth_path:
        write_json(truth, truth_path)
    return truth


MAX_TRIALS = 10_000          # per specimen and height, and rebounds per height: far more than a lab drops
MAX_HEIGHTS = 100
TRUTH_KEYS = {"effect", "magnitude", "candidate_parameter", "irreducible_rmse_N"}   # what synthesize writes


def check_options(a) -> None:
    """The numbers of the command line, before anything is drawn: the magnitude in the effect's range, a seed
    numpy takes, bounded counts."""
    check_magnitude(a.effect, a.magnitude)
    if a.seed < 0:
        raise InputError(None, "a seed >= 0", option="--seed", got=a.seed)
    for option, value in (("--trials-per-height", a.trials_per_height), ("--rebounds-per-height",
                                                                           a.rebounds_per_height)):
        if value > MAX_TRIALS:
            raise InputError(None, f"at most {MAX_TRIALS}", option=option, got=value)
    if len(a.heights_mm) > MAX_HEIGHTS:
        raise InputError(None, f"at most {MAX_HEIGHTS} drop heights", option="--heights-mm", got=len(a.heights_mm))


def _is_truth_file(path) -> bool:
    """Whether ``path`` is a truth JSON that potcal synthesize wrote (the only file --force replaces)."""
    import json

    from .bounded_yaml import read_text_bounded
    try:
        data = json.loads(read_text_bounded(path, "truth JSON"))
    except (InputError, ValueError, RecursionError):
        return False
    return isinstance(data, dict) and TRUTH_KEYS <= set(data)


def _file_in_the_way(folder):
    """The nearest existing path at or above ``folder`` where that is not a folder (None where it is)."""
    for p in (folder, *folder.parents):
        if p.exists():
            return None if p.is_dir() else p
    return None


def check_targets(out, truth, sheets, force=False) -> None:
    """Refuse to write over what synthesize did not write (issue 39): ``out`` (-o) that already holds sheets
    (pots.csv, ..., provenance.csv), unless ``force``, and even then one in the repository's data folder or
    one that would keep sheets of another data set beside the new ones; a ``truth`` (--truth) that exists
    (with ``force``: unless it is a truth synthesize wrote) or lies inside ``out`` or the repository's data
    folder.  Each message names the option and the path."""
    from .safe_paths import REPO_ROOT

    out, truth, data = Path(out), Path(truth), REPO_ROOT / "data"
    for option, path in (("-o/--out", out), ("--truth", truth.parent)):
        blocking = _file_in_the_way(path)
        if blocking is not None:
            raise InputError(None, "a path through folders (new or existing)", option=option,
                             got=f"{blocking} is a file")
    _check_truth_place(truth, out, data)
    _check_sheet_folder(out, sheets, force, data)
    if truth.is_dir() or (truth.exists() and not (force and _is_truth_file(truth))):
        raise InputError(None, "a new file (--force replaces a truth file potcal synthesize wrote)",
                         option="--truth", got=f"{truth} exists")


def _check_truth_place(truth, out, data):
    """The truth outside the sheets' folder (nothing there may reveal it) and the repository's data folder."""
    from .safe_paths import inside

    for folder, what in ((out, "--out (nothing in the data folder may reveal the truth)"),
                         (data, f"the repository's data folder {data}")):
        if inside(truth, folder):
            raise InputError(None, f"a file outside {what}", option="--truth", got=str(truth))


def _check_sheet_folder(out, sheets, force, data):
    """-o: new or without sheets; with --force, outside the repository's data folder, and every sheet there
    one that is written now (no sheet of another data set left beside the new ones)."""
    from .safe_paths import inside

    held = sorted(p.name for p in out.iterdir() if p.name in SHEET_FILES) if out.is_dir() else []
    if held and not force:
        raise InputError(None, "a new folder, or one without sheets (--force replaces them)", option="-o/--out",
                         got=f"{out} holds {', '.join(held)}")
    if held and inside(out, data):
        raise InputError(None, f"a folder outside the repository's data folder {data} (its sheets are never "
                               "replaced, not even with --force)", option="-o/--out", got=str(out))
    kept = [name for name in held if name not in {SHEETS[k].filename for k in sheets if k in SHEETS}]
    if kept:
        raise InputError(None, "a folder whose sheets are all replaced (--force would keep "
                               f"{', '.join(kept)} of another data set beside the new ones: remove them)",
                         option="-o/--out", got=str(out))


def main(argv=None):
    ap = argparse.ArgumentParser(prog="potcal synthesize", description=__doc__.split("\n\n")[0])
    ap.add_argument("--effect", default="none", choices=EFFECTS)
    ap.add_argument("--magnitude", type=float, default=0.0,
                    help="; ".join(f"{k}: {v[0]} [{v[1][0]:g}, {v[1][1]:g}]" for k, v in MAGNITUDES.items()))
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--noise-cv", type=float, default=0.05)
    ap.add_argument("-o", "--out", required=True, help="folder for the sheets")
    ap.add_argument("--truth", required=True, help="JSON file for the hidden truth (keep it outside --out)")
    ap.add_argument("--emulator", default=None, help=f"emulator JSON (default {REFERENCE_EMULATOR})")
    ap.add_argument("--heights-mm", type=float, nargs="+", default=[50, 150, 250, 350])
    ap.add_argument("--trials-per-height", type=int, default=10, help="impact trials per specimen and height")
    ap.add_argument("--rebounds-per-height", type=int, default=10)
    ap.add_argument("--sheets", nargs="+", default=["pots", "bounce", "tilt", "impacts"])
    ap.add_argument("--columns", nargs="*", default=["pot_id", "water_content_pct", "order"],
                    help="optional impacts.csv columns to write")
    ap.add_argument("--force", action="store_true",
                    help="replace the sheets in an existing -o folder (never in the repository's data folder) "
                         "and a truth file written by an earlier run")
    a = ap.parse_args(argv)
    try:
        check_options(a)
        check_targets(a.out, a.truth, a.sheets, a.force)
        synthesize(a.effect, a.magnitude, a.seed, a.noise_cv, a.out, a.truth, a.emulator, a.heights_mm,
                   a.trials_per_height, a.rebounds_per_height, sheets=a.sheets, columns=a.columns)
    except InputError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0
