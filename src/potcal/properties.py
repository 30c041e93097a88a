"""Bulk properties derived from the raw measurement sheets.

Rules (the paper's equations):
- density = wet mass / volume of the square frustum, V = h/3 (a^2 + a b + b^2);
- water content by the drying method, wet basis: w = (m_wet - m_dry) / m_wet;
- restitution e = sqrt(h2 / h1) (Eq. 4);
- static friction mu = tan(phi) (Eq. 5);
- impact force F = P * A * 1e-3 (Eq. 6; P in kPa, A in mm^2, F in N);
- relative error of seedling vs pot, (F_seedling - F_pot) / F_seedling (Table 2's definition).
- shoot mass of the seedlings (optional column ``shoot_mass_g``): n, mean and sd per drop height, in g.

The sheets carry laboratory units; conversion to SI happens here, once, and the JSON
record keeps both where a later stage needs the paper's units.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats

MM = 1e-3
G = 1e-3


def frustum_volume_mm3(top_side_mm, bottom_side_mm, height_mm):
    """Volume of a square frustum with sides a, b and height h: h/3 (a^2 + ab + b^2)."""
    a, b, h = np.asarray(top_side_mm, float), np.asarray(bottom_side_mm, float), np.asarray(height_mm, float)
    return h / 3.0 * (a * a + a * b + b * b)


def pot_properties(pots: pd.DataFrame) -> pd.DataFrame:
    out = pots[["pot_id", "top_side_mm", "bottom_side_mm", "height_mm", "wet_mass_g", "dry_mass_g"]].copy()
    out["volume_cm3"] = frustum_volume_mm3(pots.top_side_mm, pots.bottom_side_mm, pots.height_mm) / 1000.0
    out["density_kg_m3"] = (pots.wet_mass_g * G) / (out.volume_cm3 * 1e-6)
    out["water_content_pct"] = (pots.wet_mass_g - pots.dry_mass_g) / pots.wet_mass_g * 100.0
    return out.reset_index(drop=True)


def restitution(bounce: pd.DataFrame) -> pd.DataFrame:
    out = bounce[["trial", "pair", "drop_height_mm", "rebound_height_mm"]].copy()
    out["restitution"] = np.sqrt(bounce.rebound_height_mm / bounce.drop_height_mm)
    return out.reset_index(drop=True)


def static_friction(tilt: pd.DataFrame) -> pd.DataFrame:
    out = tilt[["trial", "pair", "angle_deg"]].copy()
    out["static_friction"] = np.tan(np.deg2rad(tilt.angle_deg))
    return out.reset_index(drop=True)


def impact_forces(impacts: pd.DataFrame) -> pd.DataFrame:
    keep = [c for c in impacts.columns if c != "_line"]
    out = impacts[keep].copy()
    out["impact_force_N"] = impacts.mean_pressure_kPa * impacts.contact_area_mm2 * 1e-3
    return out.reset_index(drop=True)


def summarise(df: pd.DataFrame, by, value: str, confidence: float = 0.95) -> pd.DataFrame:
    """n, mean, sd (ddof=1), min, max, standard error and the t confidence half-width per group."""
    rows = []
    for key, g in df.groupby(by, sort=True):
        v = g[value].to_numpy(float)
        n = len(v)
        sd = float(np.std(v, ddof=1)) if n > 1 else float("nan")
        sem = sd / np.sqrt(n) if n > 1 else float("nan")
        half = float(stats.t.ppf(0.5 + confidence / 2, n - 1) * sem) if n > 1 else float("nan")
        key = key if isinstance(key, tuple) else (key,)
        row = dict(zip([by] if isinstance(by, str) else by, key))
        row.update(n=n, mean=float(v.mean()), sd=sd, min=float(v.min()), max=float(v.max()), sem=sem,
                   ci_half_width=half)
        rows.append(row)
    return pd.DataFrame(rows)


def seedling_vs_pot(force_summary: pd.DataFrame) -> pd.DataFrame:
    """Table 2: mean force of whole seedlings and of pots per height and their relative error."""
    wide = force_summary.pivot(index="drop_height_mm", columns="specimen", values="mean")
    if not {"pot", "seedling"} <= set(wide.columns):
        return pd.DataFrame(columns=["drop_height_mm", "seedling_N", "pot_N", "relative_error_pct"])
    wide = wide.dropna(subset=["pot", "seedling"])
    out = pd.DataFrame({
        "drop_height_mm": wide.index.to_numpy(),
        "seedling_N": wide["seedling"].to_numpy(),
        "pot_N": wide["pot"].to_numpy(),
    })
    out["relative_error_pct"] = (out.seedling_N - out.pot_N) / out.seedling_N * 100.0
    return out


def seedling_shoot_mass(impacts: pd.DataFrame) -> list:
    """Per drop height with seedling trials: n, mean and sd (ddof=1) of ``shoot_mass_g``, in g.

    The validation simulates a seedling as its pot plus this mean as added mass (:mod:`potcal.dem_stage`)."""
    seedlings = impacts[impacts.specimen == "seedling"]
    out = []
    for h, g in seedlings.groupby("drop_height_mm", sort=True):
        v = g.shoot_mass_g.to_numpy(float)
        out.append({"drop_height_mm": float(h), "n": int(v.size), "mean": float(v.mean()),
                    "sd": float(np.std(v, ddof=1)) if v.size > 1 else float("nan")})
    return out


def derive_all(sheets: dict, *, target_specimen="pot", target_drop_height_mm=350.0, confidence=0.95):
    """All derived tables and the properties record read by later stages."""
    pots = pot_properties(sheets["pots"])
    rest = restitution(sheets["bounce"])
    fric = static_friction(sheets["tilt"])
    imp = impact_forces(sheets["impacts"])
    rest_s = summarise(rest, ["pair", "drop_height_mm"], "restitution", confidence)
    fric_s = summarise(fric, "pair", "static_friction", confidence)
    force_s = summarise(imp, ["specimen", "drop_height_mm"], "impact_force_N", confidence)
    svp = seedling_vs_pot(force_s)

    tgt = force_s[(force_s.specimen == target_specimen) & np.isclose(force_s.drop_height_mm, target_drop_height_mm)]
    if tgt.empty:
        from .errors import InputError
        raise InputError("impacts.csv", f"trials of specimen '{target_specimen}' at {target_drop_height_mm:g} mm "
                         "(the calibration target, config key 'target')", got="none")
    tgt = tgt.iloc[0]
    if int(tgt.n) < 2:
        from .errors import InputError
        raise InputError("impacts.csv", f"at least 2 trials of specimen '{target_specimen}' at "
                         f"{target_drop_height_mm:g} mm: the calibration target (config key 'target') needs "
                         "the scatter of its trials for its confidence interval", got=f"{int(tgt.n)} trial")
    mean_geom = pots[["top_side_mm", "bottom_side_mm", "height_mm"]].mean()
    record = {
        "pot": {
            "n_pots": int(len(pots)),
            "top_side_mm": float(mean_geom.top_side_mm),
            "bottom_side_mm": float(mean_geom.bottom_side_mm),
            "height_mm": float(mean_geom.height_mm),
            "volume_cm3": float(pots.volume_cm3.mean()),
            "wet_mass_g": float(pots.wet_mass_g.mean()),
            "density_kg_m3": float(pots.density_kg_m3.mean()),
            "water_content_pct": {"mean": float(pots.water_content_pct.mean()),
                                  "min": float(pots.water_content_pct.min()),
                                  "max": float(pots.water_content_pct.max())},
            # SI copies for the DEM stage
            "top_side_m": float(mean_geom.top_side_mm) * MM,
            "bottom_side_m": float(mean_geom.bottom_side_mm) * MM,
            "height_m": float(mean_geom.height_mm) * MM,
            "mass_kg": float(pots.wet_mass_g.mean()) * G,
        },
        "restitution": _pair_stats(summarise(rest, "pair", "restitution", confidence)),
        "static_friction": _pair_stats(fric_s),
        "impact_force_N": [
            {"specimen": r.specimen, "drop_height_mm": float(r.drop_height_mm), "n": int(r.n), "mean": r.mean,
             "sd": r.sd, "sem": r.sem, "ci_half_width": r.ci_half_width}
            for r in force_s.itertuples()
        ],
        "target": {
            "specimen": target_specimen,
            "drop_height_mm": float(target_drop_height_mm),
            "impact_force_N": float(tgt["mean"]),
            "sd_N": float(tgt.sd),
            "n": int(tgt.n),
            "ci_half_width_N": float(tgt.ci_half_width),
            "confidence": confidence,
        },
    }
    if "shoot_mass_g" in imp.columns:  # optional: absent, the record is as without the column
        record["seedling_shoot_mass_g"] = seedling_shoot_mass(imp)
    tables = {
        "pots": pots,
        "restitution": rest,
        "restitution_summary": rest_s,
        "static_friction": fric,
        "static_friction_summary": fric_s,
        "impact_forces": imp,
        "impact_force_summary": force_s,
        "seedling_vs_pot": svp,
    }
    return tables, record


def _pair_key(pair: str) -> str:
    return pair.replace("-", "_")


def _pair_stats(summary: pd.DataFrame) -> dict:
    out = {}
    for r in summary.to_dict("records"):
        out[_pair_key(r["pair"])] = {k: (int(r[k]) if k == "n" else float(r[k]))
                                     for k in ("n", "mean", "sd", "min", "max", "sem", "ci_half_width")}
    return out
