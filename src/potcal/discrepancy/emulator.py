"""The calibrated DEM as one effective contact: fitted to the validation runs' peak forces and restitution."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import optimize

from ..errors import InputError


@dataclass
class Emulator:
    """The calibrated DEM as one effective contact (see the module docstring)."""
    stiffness: float                 # K, N / m^n
    exponent: float                  # n
    damping_ratio: float             # EDEM beta reproducing the DEM's whole-pot restitution
    pot_mass_kg: float
    sensel_fractions: list           # share of the 350 mm peak on each loaded sensel
    sensel_area_m2: float
    reference_height_m: float = 0.35
    source: dict = field(default_factory=dict)

    def to_dict(self):
        return {"stiffness_N_per_m_n": self.stiffness, "exponent": self.exponent,
                "damping_ratio": self.damping_ratio, "pot_mass_kg": self.pot_mass_kg,
                "sensel_fractions": list(map(float, self.sensel_fractions)),
                "sensel_area_m2": self.sensel_area_m2, "reference_height_m": self.reference_height_m,
                "source": self.source}

    @classmethod
    def from_dict(cls, d, path="emulator"):
        try:
            return cls(float(d["stiffness_N_per_m_n"]), float(d["exponent"]), float(d["damping_ratio"]),
                       float(d["pot_mass_kg"]), list(d["sensel_fractions"]), float(d["sensel_area_m2"]),
                       float(d.get("reference_height_m", 0.35)), d.get("source", {}))
        except KeyError as exc:
            raise InputError(path, f"an emulator with the key {exc.args[0]!r}", key=exc.args[0]) from None

    @classmethod
    def read(cls, path):
        try:
            return cls.from_dict(json.loads(Path(path).read_text()), path)
        except (OSError, json.JSONDecodeError) as exc:
            raise InputError(path, "a readable emulator JSON (written by the discrepancy_emulator rule)",
                             got=str(exc)) from None


def damping_for_restitution(restitution, exponent, mass=0.015, stiffness=1e6, height=0.35):
    """EDEM damping ratio beta at which the effective contact rebounds with this restitution."""
    from potcal.model.effective_contact import drop_response

    if not 0 < restitution < 1:
        raise ValueError(f"restitution must be in (0, 1), got {restitution}")
    f = lambda b: drop_response(mass, height, stiffness, exponent, b)["restitution"] - restitution  # noqa: E731
    return optimize.brentq(f, -0.999, 0.0, xtol=1e-10)


def _force_reading(summary):
    """(force, its definition) of one run as the calibration read it: ``impact_force_N`` and
    ``impact_force_definition``; the every-step ``peak_force_N`` for a record without them."""
    if "impact_force_N" in summary:
        return summary["impact_force_N"], summary.get("impact_force_definition", "peak_force_N")
    return summary["peak_force_N"], "peak_force_N"


def build_emulator(summaries, plate_contacts=None, sensor_spec=None):
    """Fit the effective contact to DEM validation runs (summary dicts, pot only: added mass 0).

    The force fitted is the one the calibration used, each run's ``impact_force_N`` (config
    ``dem.peak_force``: the peak on the save grid or at every step; ``peak_force_N``, the every-step peak,
    for a record without it).  plate_contacts: the plate contacts (npz dict) of the run at the largest
    height, for the load distribution over the sensels at the peak."""
    from potcal.model.effective_contact import fit_power_law
    from potcal.model.sensor import TEKSCAN_5250, load_contacts, sensel_loads

    readings = [_force_reading(s) for s in summaries]
    df = pd.DataFrame([{"h": s["drop_height_mm"] * 1e-3, "F": force, "e": s["restitution"],
                        "T": s.get("contact_duration_s"), "m": s["pot_mass_kg"]}
                       for s, (force, _) in zip(summaries, readings)])
    definitions = sorted({definition for _, definition in readings})
    if df.h.nunique() < 2:
        raise InputError("config", "DEM validation runs at two or more drop heights for the emulator",
                         key="validation.drop_heights_mm")
    g = df.groupby("h").mean().reset_index()
    mass = float(df.m.mean())
    e_dem = float(np.clip(df.e.mean(), 0.02, 0.98))
    beta0 = damping_for_restitution(e_dem, 1.5, mass)
    k, n, rel = fit_power_law(mass, g.h, g.F, beta0)
    beta = damping_for_restitution(e_dem, n, mass, k)
    k, n, rel = fit_power_law(mass, g.h, g.F, beta)
    spec = sensor_spec or TEKSCAN_5250
    fractions = [1.0]
    if plate_contacts is not None:
        c = load_contacts(plate_contacts)
        off = np.asarray(c["offsets"])
        totals = np.array([c["normal_force"][off[i]:off[i + 1]].clip(0).sum() for i in range(off.size - 1)])
        i = int(np.argmax(totals))
        grid = sensel_loads(c["x"][off[i]:off[i + 1]], c["y"][off[i]:off[i + 1]],
                            c["normal_force"][off[i]:off[i + 1]], spec)
        w = np.sort(grid[grid > 0].ravel())[::-1]
        fractions = list(w / w.sum())
    from potcal.model.effective_contact import drop_response
    fit = [drop_response(mass, h, k, n, beta) for h in g.h]
    source = {"heights_mm": list(g.h * 1e3), "dem_peak_force_N": list(g.F),
              "emulator_peak_force_N": [r["peak_force"] for r in fit], "relative_error": list(rel),
              "dem_contact_duration_s": list(g["T"]), "emulator_contact_duration_s": [r["contact_duration"] for r in fit],
              "dem_restitution": e_dem, "emulator_restitution": fit[-1]["restitution"], "n_runs": int(len(df)),
              "dem_force_definition": definitions}
    return Emulator(k, n, beta, mass, fractions, spec.sensel_area, float(g.h.max()), source)


