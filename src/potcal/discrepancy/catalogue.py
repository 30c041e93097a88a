"""The candidate mechanisms: name, kind, parameter, signature and the measurement that tells them apart."""
from __future__ import annotations

from dataclasses import dataclass

import pandas as pd


@dataclass(frozen=True)
class Parameter:
    name: str
    unit: str
    lower: float
    upper: float
    off: float          # the value at which the mechanism does nothing
    description: str
    log_grid: bool = False  # start the search on a logarithmic grid (effect only over a small range)
    grid: int = 9           # start points of the search (more where the likelihood has narrow minima)


@dataclass(frozen=True)
class Candidate:
    name: str
    kind: str           # "measurement" (acts on stored runs through the sensor) or "physical" (engine)
    rationale: str
    acts_on: str
    parameters: tuple
    magnitude: str      # what --magnitude means in `potcal synthesize`
    magnitude_range: tuple
    signature: str      # what it does to the observables
    separated_by: str   # the measurement that tells it from the others


CATALOGUE = (
    Candidate(
        "sensor_sampling", "measurement",
        "The I-Scan mat is scanned at a finite rate (the paper's: up to 100 Hz) at a random phase; "
        "the largest frame of a pulse a few ms long misses its peak, more for the shorter pulses of "
        "higher drops, and by a different amount in every trial.",
        "the sensor reading of the stored force history",
        (Parameter("scan_interval_rel", "contact durations at 350 mm", 0.0, 1.2, 0.0,
                   "time between frames / the pot's contact duration at 350 mm", grid=31),),
        "mean under-read of the 350 mm pot force: 1 - E[reading]/peak", (0.0, 0.3),
        "forces read low, more at greater heights; extra scatter between trials; rebound unchanged",
        "a reading of the same impacts at a higher scan rate, or a load cell under the plate"),
    Candidate(
        "sensor_saturation", "measurement",
        "Each sensel clips at the top of its range (0.179 MPa for the 5250 at its nominal "
        "sensitivity; lower at a higher sensitivity setting), so the most loaded sensels under-read.",
        "the sensor reading of the stored plate contacts",
        (Parameter("saturation_rel", "of the 350 mm peak force per sensel area", 0.005, 1.0, 1.0,
                   "saturation pressure x sensel area / the model's 350 mm pot peak force", True),),
        "under-read of the 350 mm pot force: 1 - reading/peak", (0.0, 0.3),
        "forces read low above a level, increasingly with force; no extra scatter; rebound unchanged",
        "the pressure maps (saturated sensels at the peak frame), or a reading at a lower sensitivity"),
    Candidate(
        "rate_dependent_damping", "physical",
        "Viscoelastic (Kuwabara-Kono) damping proportional to the tangent stiffness: the dissipated "
        "fraction grows with impact speed, so restitution falls as the drop height rises.",
        "the pot-plate normal contact law (engine: damping_time)",
        (Parameter("damping_time_rel", "contact durations at 350 mm", 0.0, 1.0, 0.0,
                   "Kuwabara-Kono dissipative time A / the contact duration at 350 mm"),),
        "relative fall of restitution from 50 to 350 mm: 1 - e(350)/e(50)", (0.0, 0.5),
        "restitution falls with height; peak forces slightly lower at greater heights",
        "rebound heights at several drop heights"),
    Candidate(
        "plastic_yield", "physical",
        "Elastic-plastic contact (Thornton): beyond a yield force the substrate flows, which caps "
        "the contact pressure and dissipates more the harder the impact. The effective contact stands "
        "for any yield in the load path: at the plate, or, in a bond-carried pot, in the bonds (on the "
        "DEM only the bonds' yield lowers the whole pot's rebound; README, 'Beside EDEM').",
        "the pot-plate normal contact law (engine: yield_pressure), or the bonds' compressive yield "
        "(engine: bonds.compressive_strength)",
        (Parameter("yield_force_rel", "of the baseline's 350 mm peak", 0.05, 1.0, 1.0,
                   "yield force / the baseline model's 350 mm pot peak force (damping included: with "
                   "strong damping the elastic force peaks lower, and values near 1 do not yield)"),),
        "reduction of the 350 mm pot force against the elastic model", (0.0, 0.4),
        "forces flatten at greater heights and restitution falls with height",
        "rebound heights at several drop heights; the pot's permanent base deformation after a drop"),
    Candidate(
        "added_mass", "physical",
        "The stem and leaves of a whole seedling move with the pot but are not in the pot model.",
        "the mass of the falling body, seedlings only (engine: added_mass)",
        (Parameter("added_mass_rel", "of the pot mass", 0.0, 1.0, 0.0,
                   "above-ground mass of a seedling / the pot mass"),),
        "added mass of a seedling as a fraction of the pot mass", (0.0, 0.5),
        "seedlings read higher than pots by the same ratio at every height",
        "the shoot mass of each seedling (impacts.csv column shoot_mass_g)"),
    Candidate(
        "water_content", "physical",
        "The substrate's stiffness depends on its water content; pots of different water content "
        "then hit differently hard.",
        "the pot's stiffness (engine: pot shear modulus per pot)",
        (Parameter("stiffness_per_pct", "1/%", -0.5, 0.5, 0.0,
                   "d ln(stiffness) / d(water content, %)"),),
        "relative change of the force across the pots' water-content range", (-0.3, 0.3),
        "force residuals correlate with the pot's water content",
        "drops of the same pots at controlled, widely different water contents"),
    Candidate(
        "sensor_drift", "measurement",
        "The mat's reading creeps during a session (conditioning, temperature), so it depends on "
        "the order in which the trials were run.",
        "the sensor reading, by trial order",
        (Parameter("drift", "over the session", -0.5, 0.5, 0.0,
                   "relative change of the reading from the first trial to the last"),),
        "relative change of the reading from the first to the last trial", (-0.3, 0.3),
        "force residuals trend with trial order",
        "a known reference load read before and after the session"),
)
CANDIDATES = {c.name: c for c in CATALOGUE}


def catalogue_table():
    rows = []
    for c in CATALOGUE:
        p = c.parameters[0]
        rows.append({"candidate": c.name, "kind": c.kind, "acts_on": c.acts_on, "parameter": p.name,
                     "unit": p.unit, "lower": p.lower, "upper": p.upper, "rationale": c.rationale,
                     "signature": c.signature, "separated_by": c.separated_by, "magnitude": c.magnitude})
    return pd.DataFrame(rows)


