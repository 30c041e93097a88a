"""Reconstruct per-trial raw measurement sheets from the paper's published summaries.

Zeng et al. (2022) publish only summaries (Table 1, Table 2 and ranges/means in
the text).  This module generates plausible per-trial sheets that reproduce
those summaries to the printed precision, deterministically from a seed:

* ``pots.csv``    - pot geometry, wet and oven-dry mass (Table 1, water content)
* ``bounce.csv``  - drop / rebound heights, ``e = sqrt(h2/h1)``
* ``tilt.csv``    - inclinometer sliding angles, ``mu = tan(phi)``
* ``impacts.csv`` - Tekscan 5250 mean pressure and contact area, ``F = P*A*1e-3``

The sheet builders (:func:`pots_sheet`, :func:`bounce_sheet`, :func:`tilt_sheet`,
:func:`impacts_sheet`) take the "true" per-condition values plus noise settings and
return DataFrames, so the same code can produce synthetic datasets with planted
effects (see :class:`ImpactEffects`).  :data:`PAPER` is the preset that reproduces
the paper; :func:`check_paper_targets` asserts every published number.

Regenerate the shipped sheets with::

    python -m potcal.reconstruct --out data/raw
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from .sheets import SHEETS, sheet_frame

#: Tekscan 5250: spatial resolution 3.2 sensels/cm^2 -> 100/3.2 mm^2 per sensel.
SENSEL_AREA_MM2 = 100.0 / 3.2
#: Tekscan 5250 pressure range 0-0.179 MPa.
SENSOR_MAX_KPA = 179.0
#: Force quantum (N) of one (0.01 kPa x 1 sensel) product: 0.01 * 31.25 * 1e-3.
_FORCE_QUANTUM_N = 0.01 * SENSEL_AREA_MM2 * 1e-3

DEFAULT_SEED = 2022

#: Sheet name (potcal.sheets.SHEETS) -> {column: decimals}; columns not listed are written as-is.
DECIMALS = {
    "pots": {
        "top_side_mm": 1, "bottom_side_mm": 1, "height_mm": 1,
        "wet_mass_g": 2, "dry_mass_g": 2,
    },
    "bounce": {"drop_height_mm": 0, "rebound_height_mm": 1},
    "tilt": {"angle_deg": 2},
    "impacts": {
        "drop_height_mm": 0, "mean_pressure_kPa": 2, "contact_area_mm2": 2,
        "water_content_pct": 2,
    },
}


# --------------------------------------------------------------------------- specs
@dataclass(frozen=True)
class TrialSpec:
    """Distribution of one repeated measurement (a derived quantity, e.g. ``e`` or ``mu``).

    ``n`` trials are drawn from a normal(``mean``, ``sd``).  If ``lo`` and ``hi`` are
    given, one trial is pinned at each (so min/max equal them exactly) and the others
    are drawn strictly inside.  With ``exact_mean`` one free trial is solved so the
    sample mean equals ``mean`` exactly.
    """

    n: int
    mean: float
    sd: float
    lo: float | None = None
    hi: float | None = None
    exact_mean: bool = True


@dataclass(frozen=True)
class PotSpec:
    """Pot geometry (mm), wet mass (g) and wet-basis water content (%)."""

    n: int = 10
    top_side_mm: float = 40.0
    bottom_side_mm: float = 20.0
    height_mm: float = 45.0
    wet_mass_mean_g: float = 15.0
    wet_mass_sd_g: float = 0.4
    exact_wet_mean: bool = True
    water: TrialSpec = TrialSpec(n=10, mean=60.6, sd=1.0, lo=58.78, hi=62.47, exact_mean=False)


@dataclass(frozen=True)
class ImpactCell:
    """True mean impact force (N) and mean contact area (sensels) of one condition."""

    specimen: str
    drop_height_mm: float
    force_N: float
    sensels: float
    n: int = 5


@dataclass(frozen=True)
class ImpactNoise:
    """Trial-to-trial scatter: relative sd of force, sd of contact area in sensels."""

    force_cv: float = 0.06
    sensel_sd: float = 0.6


@dataclass(frozen=True)
class ImpactEffects:
    """Multiplicative effects on the recorded force (all zero = none, as in the paper).

    factor = (1 + order_drift * (order - 1))
           * (1 + water_slope_per_pct * (water_content_pct - water_ref_pct))
           * (1 - underread_per_m * drop_height_mm / 1000)

    ``water_ref_pct`` defaults to the mean water content of the pots used.
    """

    order_drift: float = 0.0
    water_slope_per_pct: float = 0.0
    water_ref_pct: float | None = None
    underread_per_m: float = 0.0

    def factor(self, order, water_pct, drop_height_mm) -> np.ndarray:
        order = np.asarray(order, dtype=float)
        water_pct = np.asarray(water_pct, dtype=float)
        h = np.asarray(drop_height_mm, dtype=float)
        ref = float(np.mean(water_pct)) if self.water_ref_pct is None else self.water_ref_pct
        return ((1.0 + self.order_drift * (order - 1.0))
                * (1.0 + self.water_slope_per_pct * (water_pct - ref))
                * (1.0 - self.underread_per_m * h / 1000.0))


@dataclass(frozen=True)
class Preset:
    """Everything needed to generate the four sheets."""

    pots: PotSpec
    bounce: dict[str, TrialSpec]
    bounce_drop_height_mm: float
    tilt: dict[str, TrialSpec]
    impacts: tuple[ImpactCell, ...]
    impact_noise: ImpactNoise = ImpactNoise()
    impact_effects: ImpactEffects = ImpactEffects()
    exact_impact_means: bool = True
    seed: int = DEFAULT_SEED


# --------------------------------------------------------------------------- paper targets
#: Table 2 printed values: (specimen, drop height) -> impact force (N).
TABLE2_FORCE_N = {
    ("seedling", 50): 4.63, ("seedling", 150): 5.37, ("seedling", 250): 6.39, ("seedling", 350): 7.68,
    ("pot", 50): 3.95, ("pot", 150): 4.75, ("pot", 250): 5.64, ("pot", 350): 6.84,
}
#: Table 2 printed relative error (seedling - pot) / seedling * 100, per drop height.
TABLE2_REL_ERROR_PCT = {50: 14.69, 150: 11.55, 250: 11.74, 350: 10.94}
#: Text ranges and the "average values" used in the optimisation paragraph.
RESTITUTION = {"pot-steel": (0.17, 0.24, 0.21), "pot-pot": (0.26, 0.48, 0.37)}
STATIC_FRICTION = {"pot-pot": (0.75, 0.92, 0.84), "pot-steel": (0.70, 0.88, 0.79)}
WATER_CONTENT_RANGE_PCT = (58.78, 62.47)
TABLE1 = {"top_side": 40, "bottom_side": 20, "height": 45, "volume": 42, "mass": 15, "density": 357}


def _r(x: float, nd: int) -> float:
    """Round half up, as printed tables do (after removing float noise below 1e-9)."""
    from decimal import ROUND_HALF_UP, Decimal

    return float(Decimal(repr(round(float(x), 9))).quantize(Decimal(1).scaleb(-nd), rounding=ROUND_HALF_UP))


def paper_impact_means() -> dict[tuple[str, int], float]:
    """Cell means equal to Table 2's printed forces.

    The paper's text and Table 6 use the printed pot force (6.84 N) as the target, so the pot
    means are the printed values themselves; the relative errors computed from them round
    (half up) to Table 2's printed row (at 350 mm: 10.9375 % -> 10.94 %).
    """
    out = dict(TABLE2_FORCE_N)
    for h, r in TABLE2_REL_ERROR_PCT.items():
        rel = (out[("seedling", h)] - out[("pot", h)]) / out[("seedling", h)] * 100.0
        assert _r(rel, 2) == r, (h, rel)
    return out


def _paper_preset() -> Preset:
    means = paper_impact_means()
    # Contact area grows with drop height (and the heavier whole seedling spreads a
    # little more); a 20 mm x 20 mm pot base covers ~13 sensels of 5.6 mm pitch.
    sensels = {"seedling": {50: 9.0, 150: 10.5, 250: 12.0, 350: 13.5},
               "pot": {50: 8.0, 150: 9.5, 250: 11.0, 350: 12.5}}
    cells = tuple(ImpactCell(s, h, means[(s, h)], sensels[s][h], n=5)
                  for s in ("seedling", "pot") for h in (50, 150, 250, 350))
    e_sd = {"pot-steel": 0.02, "pot-pot": 0.06}
    mu_sd = {"pot-pot": 0.05, "pot-steel": 0.05}
    return Preset(
        pots=PotSpec(),
        bounce={p: TrialSpec(10, m, e_sd[p], lo, hi) for p, (lo, hi, m) in RESTITUTION.items()},
        bounce_drop_height_mm=350.0,
        tilt={p: TrialSpec(10, m, mu_sd[p], lo, hi) for p, (lo, hi, m) in STATIC_FRICTION.items()},
        impacts=cells,
    )


PAPER = _paper_preset()


# --------------------------------------------------------------------------- builders
def draw_trials(rng: np.random.Generator, spec: TrialSpec, max_tries: int = 10_000) -> np.ndarray:
    """Draw ``spec.n`` trial values (shuffled) following :class:`TrialSpec`."""
    pinned = [] if spec.lo is None or spec.hi is None else [spec.lo, spec.hi]
    m = spec.n - len(pinned)
    if m < (2 if spec.exact_mean else 0):
        raise ValueError("too few trials for the requested constraints")
    if pinned:
        # keep free trials clear of the pinned extremes so rounding cannot make a new min/max
        margin = 0.03 * (spec.hi - spec.lo)
        lo, hi = spec.lo + margin, spec.hi - margin
    else:
        lo, hi = -np.inf, np.inf
    for _ in range(max_tries):
        free = rng.normal(spec.mean, spec.sd, size=m)
        if np.any((free <= lo) | (free >= hi)):
            continue
        if spec.exact_mean:
            free[-1] = spec.n * spec.mean - sum(pinned) - free[:-1].sum()
            if not lo < free[-1] < hi:
                continue
        return rng.permutation(np.concatenate([pinned, free]))
    raise RuntimeError(f"could not draw trials for {spec}")


def pots_sheet(rng: np.random.Generator, spec: PotSpec = PotSpec()) -> pd.DataFrame:
    """Pots with nominal mould dimensions, wet mass and oven-dry mass (0.01 g balance).

    Water content is wet basis, ``w = (wet - dry) / wet * 100``.  Wet masses are
    integers in 0.01 g; with ``exact_wet_mean`` the last pot absorbs the remainder so
    the mean is exactly ``wet_mass_mean_g``.  Pots carrying a pinned min/max water
    content get a (wet, dry) pair searched so that w rounds to the pinned value.
    """
    n = spec.n
    if spec.water.n != n:
        raise ValueError("water spec must have one value per pot")
    w = draw_trials(rng, spec.water)
    pinned = {spec.water.lo, spec.water.hi} - {None}
    if w[-1] in pinned:  # the last pot balances the wet-mass sum, so keep it unpinned
        j = int(np.flatnonzero(~np.isin(w, list(pinned)))[0])
        w[[j, -1]] = w[[-1, j]]
    wet_c = np.rint(rng.normal(spec.wet_mass_mean_g, spec.wet_mass_sd_g, size=n) * 100).astype(np.int64)
    dry_c = np.zeros(n, dtype=np.int64)
    for i in range(n):
        if w[i] in pinned and i != n - 1:
            best = None
            for dw in sorted(range(-30, 31), key=abs):
                wc = wet_c[i] + dw
                dc = int(round(wc * (1 - w[i] / 100)))
                err = abs((wc - dc) / wc * 100 - w[i])
                if best is None or err < best[0] - 1e-12:
                    best = (err, wc, dc)
            wet_c[i], dry_c[i] = best[1], best[2]
    if spec.exact_wet_mean:
        wet_c[-1] = int(round(spec.wet_mass_mean_g * 100)) * n - wet_c[:-1].sum()
    for i in range(n):
        if not (w[i] in pinned and i != n - 1):
            dry_c[i] = int(round(wet_c[i] * (1 - w[i] / 100)))
    return sheet_frame("pots", {
        "pot_id": [f"P{i + 1:02d}" for i in range(n)],
        "top_side_mm": spec.top_side_mm,
        "bottom_side_mm": spec.bottom_side_mm,
        "height_mm": spec.height_mm,
        "wet_mass_g": wet_c / 100,
        "dry_mass_g": dry_c / 100,
    })


def water_content_pct(pots: pd.DataFrame) -> pd.Series:
    """Wet-basis water content (%) of each pot, indexed by pot_id."""
    wc = (pots["wet_mass_g"] - pots["dry_mass_g"]) / pots["wet_mass_g"] * 100
    return pd.Series(wc.to_numpy(), index=pots["pot_id"].to_numpy(), name="water_content_pct")


def bounce_sheet(rng: np.random.Generator, specs: dict[str, TrialSpec],
                 drop_height_mm: float = 350.0) -> pd.DataFrame:
    """Free-fall bounce trials; rebound height h2 = e^2 * h1 read to 0.1 mm."""
    rows = []
    for pair, spec in specs.items():
        e = draw_trials(rng, spec)
        rows += [(pair, drop_height_mm, round(float(x) ** 2 * drop_height_mm, 1)) for x in e]
    pair, h1, h2 = zip(*rows) if rows else ((), (), ())
    return sheet_frame("bounce", {"trial": np.arange(1, len(rows) + 1), "pair": list(pair),
                                  "drop_height_mm": list(h1), "rebound_height_mm": list(h2)})


def tilt_sheet(rng: np.random.Generator, specs: dict[str, TrialSpec]) -> pd.DataFrame:
    """Inclinometer trials; sliding angle phi = atan(mu) read to 0.01 deg."""
    rows = []
    for pair, spec in specs.items():
        mu = draw_trials(rng, spec)
        rows += [(pair, round(math.degrees(math.atan(float(x))), 2)) for x in mu]
    pair, angle = zip(*rows) if rows else ((), ())
    return sheet_frame("tilt", {"trial": np.arange(1, len(rows) + 1), "pair": list(pair),
                                "angle_deg": list(angle)})


def impacts_sheet(rng: np.random.Generator, cells: tuple[ImpactCell, ...] | list[ImpactCell],
                  pots: pd.DataFrame, noise: ImpactNoise = ImpactNoise(),
                  effects: ImpactEffects = ImpactEffects(), exact_means: bool = True,
                  max_tries: int = 10_000) -> pd.DataFrame:
    """Tekscan drop-impact trials.

    Each trial records a whole number of sensels (area = k * 31.25 mm^2) and a mean
    pressure to 0.01 kPa; F = P * A * 1e-3.  Trials are run in a random ``order``
    (1..N) on pots assigned at random (balanced) from ``pots``.  The recorded force
    is ``cell.force_N * effects.factor(...) * (1 + force_cv * z)``.  With
    ``exact_means`` the last trial of each cell is solved (sensel count and pressure)
    so that the cell mean force equals ``cell.force_N`` to the force quantum
    (0.01 kPa x 1 sensel = 3.125e-4 N, i.e. 6e-5 N on a mean of 5) -- use
    ``exact_means=False`` for planted-effect datasets.
    """
    spec_col, h_col, cell_idx = [], [], []
    for ci, c in enumerate(cells):
        spec_col += [c.specimen] * c.n
        h_col += [c.drop_height_mm] * c.n
        cell_idx += [ci] * c.n
    n_tot = len(spec_col)
    cell_idx = np.asarray(cell_idx)
    order = rng.permutation(n_tot) + 1
    pot_ids = rng.permutation(np.resize(pots["pot_id"].to_numpy(), n_tot))
    wc_by_pot = water_content_pct(pots)
    wc = wc_by_pot.loc[pot_ids].to_numpy()
    factor = effects.factor(order, wc, h_col)

    k = np.zeros(n_tot, dtype=np.int64)      # sensels
    p_c = np.zeros(n_tot, dtype=np.int64)    # pressure in 0.01 kPa
    for ci, c in enumerate(cells):
        idx = np.flatnonzero(cell_idx == ci)
        for _ in range(max_tries):
            kk = np.maximum(1, np.rint(c.sensels + noise.sensel_sd * rng.standard_normal(len(idx)))).astype(np.int64)
            f = c.force_N * factor[idx] * (1 + noise.force_cv * rng.standard_normal(len(idx)))
            pc = np.rint(f / (kk * _FORCE_QUANTUM_N)).astype(np.int64)
            if exact_means:
                target = int(round(len(idx) * c.force_N / _FORCE_QUANTUM_N))
                rest = target - int((pc[:-1] * kk[:-1]).sum())
                best = None
                for dk in (0, -1, 1, -2, 2):
                    k_last = int(kk[-1]) + dk
                    if k_last < 1:
                        continue
                    p_last = int(round(rest / k_last))
                    resid = abs(p_last * k_last - rest)
                    if best is None or resid < best[0]:
                        best = (resid, k_last, p_last)
                if best[0] != 0:
                    continue
                kk[-1], pc[-1] = best[1], best[2]
                f_last = pc[-1] * kk[-1] * _FORCE_QUANTUM_N
                if abs(f_last / (c.force_N * factor[idx[-1]]) - 1) > 3 * noise.force_cv:
                    continue
            if np.all((pc > 0) & (pc / 100 < SENSOR_MAX_KPA)):
                break
        else:
            raise RuntimeError(f"could not draw impact trials for {c}")
        k[idx], p_c[idx] = kk, pc

    return sheet_frame("impacts", {
        "trial": np.arange(1, n_tot + 1),
        "specimen": spec_col,
        "drop_height_mm": h_col,
        "mean_pressure_kPa": p_c / 100,
        "contact_area_mm2": k * SENSEL_AREA_MM2,
        "pot_id": pot_ids,
        "water_content_pct": np.round(wc, 2),
        "order": order,
    })


def generate(preset: Preset = PAPER, seed: int | None = None) -> dict[str, pd.DataFrame]:
    """Build all four sheets from one seeded Generator; returns {file name: DataFrame}."""
    rng = np.random.default_rng(preset.seed if seed is None else seed)
    pots = pots_sheet(rng, preset.pots)
    return {
        SHEETS["pots"].filename: pots,
        SHEETS["bounce"].filename: bounce_sheet(rng, preset.bounce, preset.bounce_drop_height_mm),
        SHEETS["tilt"].filename: tilt_sheet(rng, preset.tilt),
        SHEETS["impacts"].filename: impacts_sheet(rng, preset.impacts, pots, preset.impact_noise,
                                                  preset.impact_effects, preset.exact_impact_means),
    }


def write_sheets(sheets: dict[str, pd.DataFrame], out: str | Path) -> list[Path]:
    """Write sheets as CSV with fixed decimals per column and LF line endings."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, df in sheets.items():
        df = df.copy()
        sheet = next((k for k, v in SHEETS.items() if v.filename == name), None)
        for col, dec in DECIMALS.get(sheet, {}).items():
            df[col] = [f"{v:.{dec}f}" for v in df[col]]
        path = out / name
        df.to_csv(path, index=False, lineterminator="\n")
        paths.append(path)
    return paths


# --------------------------------------------------------------------------- checks


def paper_summary(sheets: dict[str, pd.DataFrame]) -> dict:
    """Derived values the paper publishes, computed from (parsed) sheets."""
    pots, bounce, tilt, imp = (sheets[k] for k in ("pots.csv", "bounce.csv", "tilt.csv", "impacts.csv"))
    a, b, h = pots["top_side_mm"].mean(), pots["bottom_side_mm"].mean(), pots["height_mm"].mean()
    vol_cm3 = h / 3 * (a * a + a * b + b * b) / 1000
    mass = pots["wet_mass_g"].mean()
    w = water_content_pct(pots)
    e = np.sqrt(bounce["rebound_height_mm"] / bounce["drop_height_mm"]).groupby(bounce["pair"])
    mu = np.tan(np.radians(tilt["angle_deg"])).groupby(tilt["pair"])
    force = (imp["mean_pressure_kPa"] * imp["contact_area_mm2"] * 1e-3).groupby(
        [imp["specimen"], imp["drop_height_mm"]]).mean()
    rel = {int(hh): (force[("seedling", hh)] - force[("pot", hh)]) / force[("seedling", hh)] * 100
           for hh in sorted(imp["drop_height_mm"].unique())}
    return {
        "dims_mm": (a, b, h), "volume_cm3": vol_cm3, "mass_g": mass, "density_kg_m3": mass / vol_cm3 * 1000,
        "water_pct": (w.min(), w.max()),
        "restitution": {p: (g.min(), g.max(), g.mean()) for p, g in e},
        "static_friction": {p: (g.min(), g.max(), g.mean()) for p, g in mu},
        "force_N": {(s, int(hh)): v for (s, hh), v in force.items()},
        "rel_error_pct": rel,
    }


def check_paper_targets(sheets: dict[str, pd.DataFrame]) -> dict:
    """Assert that sheets reproduce every published summary; returns the summary."""
    s = paper_summary(sheets)
    assert s["dims_mm"] == (40.0, 20.0, 45.0), s["dims_mm"]
    assert _r(s["volume_cm3"], 0) == TABLE1["volume"], s["volume_cm3"]
    assert _r(s["mass_g"], 2) == 15.00, s["mass_g"]
    assert _r(s["density_kg_m3"], 0) == TABLE1["density"], s["density_kg_m3"]
    assert tuple(_r(x, 2) for x in s["water_pct"]) == WATER_CONTENT_RANGE_PCT, s["water_pct"]
    for name, target in (("restitution", RESTITUTION), ("static_friction", STATIC_FRICTION)):
        assert set(s[name]) == set(target), s[name]
        for pair, vals in target.items():
            got = tuple(_r(x, 2) for x in s[name][pair])
            assert got == vals, (name, pair, s[name][pair])
    assert set(s["force_N"]) == set(TABLE2_FORCE_N), s["force_N"]
    for key, f in TABLE2_FORCE_N.items():
        assert _r(s["force_N"][key], 2) == f, (key, s["force_N"][key])
    for hh, r in TABLE2_REL_ERROR_PCT.items():
        assert _r(s["rel_error_pct"][hh], 2) == r, (hh, s["rel_error_pct"][hh])
    imp = sheets["impacts.csv"]
    assert sorted(imp["order"]) == list(range(1, len(imp) + 1))
    assert imp["pot_id"].isin(sheets["pots.csv"]["pot_id"]).all()
    assert (imp["mean_pressure_kPa"].between(0, SENSOR_MAX_KPA, inclusive="neither")).all()
    sensels = imp["contact_area_mm2"] / SENSEL_AREA_MM2
    assert np.allclose(sensels, np.rint(sensels))
    area = imp.groupby(["specimen", "drop_height_mm"])["contact_area_mm2"].mean()
    for spec in ("seedling", "pot"):
        assert area[spec].sort_index().is_monotonic_increasing and area[spec].is_unique, area[spec]
    return s


def read_sheets(directory: str | Path) -> dict[str, pd.DataFrame]:
    directory = Path(directory)
    return {s.filename: pd.read_csv(directory / s.filename) for s in SHEETS.values()}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m potcal.reconstruct", description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="data/raw", help="output directory (default: data/raw)")
    ap.add_argument("--seed", type=int, default=None, help=f"override the preset seed ({DEFAULT_SEED})")
    args = ap.parse_args(argv)
    sheets = generate(PAPER, seed=args.seed)
    check_paper_targets(sheets)               # in-memory values
    paths = write_sheets(sheets, args.out)
    s = check_paper_targets(read_sheets(args.out))  # as written, after decimal rounding
    for p in paths:
        print(f"wrote {p}")
    print(f"volume {s['volume_cm3']:.2f} cm3, mass {s['mass_g']:.2f} g, density {s['density_kg_m3']:.2f} kg/m3, "
          f"water {s['water_pct'][0]:.3f}-{s['water_pct'][1]:.3f} %")
    for name in ("restitution", "static_friction"):
        for pair, (lo, hi, m) in s[name].items():
            print(f"{name} {pair}: {lo:.4f}-{hi:.4f}, mean {m:.4f}")
    for hh, r in s["rel_error_pct"].items():
        print(f"h={hh} mm: seedling {s['force_N'][('seedling', hh)]:.5f} N, "
              f"pot {s['force_N'][('pot', hh)]:.5f} N, rel. error {r:.4f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
