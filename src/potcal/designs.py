"""Experimental designs: Plackett-Burman screening, the steepest-ascent path, Box-Behnken.

Every design is a table with a ``run_id`` (a stable hash of the stage and the physical factor
values, so design rows become jobs through it, never through raw floats in paths), the coded
levels and the physical values of every factor.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import pyDOE3

from .layout import point_id

# Plackett & Burman (1946) generator for N = 12; cyclic shifts of it plus a row of minus signs.
# This is the design Design-Expert writes for 11 factors in 12 runs (the paper's Table 4 rows).
PB12_GENERATOR = (1, 1, -1, 1, 1, 1, -1, -1, -1, 1, -1)


@dataclass(frozen=True)
class Factor:
    symbol: str
    name: str
    unit: str
    low: float
    high: float

    @property
    def centre(self) -> float:
        return 0.5 * (self.low + self.high)

    @property
    def half_range(self) -> float:
        return 0.5 * (self.high - self.low)

    def to_physical(self, coded):
        return self.centre + np.asarray(coded, float) * self.half_range

    def to_coded(self, physical):
        return (np.asarray(physical, float) - self.centre) / self.half_range


def factors_from_config(entries) -> list[Factor]:
    return [Factor(e["symbol"], e["name"], e.get("unit", "-"), float(e["low"]), float(e["high"])) for e in entries]


def plackett_burman_matrix(n_factors: int) -> np.ndarray:
    """Coded +/-1 matrix. 12 runs (cyclic PB generator) for up to 11 factors, pyDOE3 otherwise."""
    if n_factors <= 11:
        g = np.array(PB12_GENERATOR, dtype=int)
        rows = [np.roll(g, k) for k in range(11)]
        rows.append(-np.ones(11, dtype=int))
        return np.array(rows)[:, :n_factors]
    return np.asarray(pyDOE3.pbdesign(n_factors), dtype=int)


def _design_table(stage, coded: np.ndarray, factors: list[Factor], fixed: dict | None = None) -> pd.DataFrame:
    rows = []
    for i, c in enumerate(coded, start=1):
        phys = {f.symbol: float(f.to_physical(v)) for f, v in zip(factors, c)}
        if fixed:
            phys.update(fixed)
        row = {"run": i}
        row.update({f"{f.symbol}_coded": float(v) for f, v in zip(factors, c)})
        row.update(phys)
        row["run_id"] = point_id(stage, i, phys)
        rows.append(row)
    df = pd.DataFrame(rows)
    cols = ["run_id", "run"] + [c for c in df.columns if c not in ("run_id", "run")]
    return df[cols]


def plackett_burman(factors: list[Factor]) -> pd.DataFrame:
    return _design_table("pb", plackett_burman_matrix(len(factors)), factors)


def steepest_path(factors: list[Factor], selected: list[str], effects: dict, fixed: dict, *, rule: str,
                  n_steps: int, direction: dict | None = None, step_coded: float = 0.4,
                  start_coded: float | None = None, target_above_centre: bool | None = None,
                  bounds: dict | None = None, decimals: int | None = None) -> pd.DataFrame:
    """The steepest-ascent (or descent) path over the selected factors.

    ``rule = "full_range"``: each selected factor goes from one end of its screening range to the other
    in ``n_steps`` equal steps, upwards or downwards per ``direction`` (``up``/``down``/``effect``; ``effect``
    means the way that moves the response towards the target). This is the paper's Table 6.

    ``rule = "effects"``: the classical path from the screening centre, each coded step proportional to the
    factor's effect, the largest moving ``step_coded``; ascent if the target lies above the centre response,
    descent otherwise (``target_above_centre``). Physical bounds (``bounds``: symbol -> [min, max]) clip it.

    Factors not selected stay at ``fixed`` (the paper used "the average value"). ``decimals`` rounds the
    physical values to what one would enter in the DEM code (the paper's Table 6 has 2 decimals).
    """
    sel = [f for f in factors if f.symbol in selected]
    if not sel:
        raise ValueError("no factor selected for the steepest-ascent path")
    direction = direction or {}
    steps = np.arange(n_steps)
    coded = np.zeros((n_steps, len(sel)))
    if rule == "full_range":
        for j, f in enumerate(sel):
            d = direction.get(f.symbol, "up")
            if d == "effect":
                if target_above_centre is None:
                    raise ValueError("direction 'effect' needs to know whether the target lies above the centre")
                d = "up" if (effects[f.symbol] > 0) == target_above_centre else "down"
            path = np.linspace(-1.0, 1.0, n_steps)
            coded[:, j] = path if d == "up" else path[::-1]
    elif rule == "effects":
        if target_above_centre is None:
            raise ValueError("rule 'effects' needs to know whether the target lies above the centre")
        b = np.array([effects[f.symbol] for f in sel], float)
        sign = 1.0 if target_above_centre else -1.0
        unit = sign * b / np.max(np.abs(b))
        start = 0.0 if start_coded is None else start_coded
        coded = start + np.outer(steps, unit * step_coded)
    else:
        raise ValueError(f"unknown steepest-ascent rule {rule!r}")
    physical = {f.symbol: f.to_physical(coded[:, j]) for j, f in enumerate(sel)}
    if bounds:
        for f in sel:
            if f.symbol in bounds:
                lo, hi = bounds[f.symbol]
                physical[f.symbol] = np.clip(physical[f.symbol], lo, hi)
    if decimals is not None:
        physical = {k: np.round(v, int(decimals)) for k, v in physical.items()}
    rows = []
    for i in range(n_steps):
        phys = {f.symbol: float(physical[f.symbol][i]) for f in sel}
        phys.update({k: float(v) for k, v in fixed.items() if k not in phys})
        row = {"run": i + 1, "step": i + 1}
        row.update({f"{f.symbol}_coded": float(f.to_coded(physical[f.symbol][i])) for f in sel})
        row.update(phys)
        row["run_id"] = point_id("sa", i + 1, phys)
        rows.append(row)
    df = pd.DataFrame(rows)
    return df[["run_id"] + [c for c in df.columns if c != "run_id"]]


def box_behnken(factors: list[Factor], fixed: dict, centre_points: int = 5) -> pd.DataFrame:
    """Response-surface design over ``factors`` (their low/high are the design's -1/+1) with centre points.

    Box-Behnken for three or more factors (the paper's). Box-Behnken is not defined for fewer: when the
    screening selects one or two factors, the three-level full factorial (3^k points, its centre among
    them) with the same total number of centre points takes its place; both support the full quadratic.
    """
    k = len(factors)
    if k >= 3:
        coded = np.asarray(pyDOE3.bbdesign(k, center=centre_points), float)
    elif k >= 1:
        grid = np.asarray(pyDOE3.fullfact([3] * k), float) - 1.0
        centre = np.zeros((max(centre_points - 1, 0), k))
        coded = np.vstack([grid, centre])
    else:
        raise ValueError("a response-surface design needs at least one factor")
    return _design_table("bbd", coded, factors, fixed=fixed)


def interval_from_path(path: pd.DataFrame, responses: pd.Series, selected: list[str], target: float):
    """The paper's rule: the step whose response is closest to the target and its two neighbours.

    Returns (best_step, low_step, high_step, levels) with ``levels[symbol] = (level_-1, level_0, level_+1)``
    in physical units; the lower and upper ends are the neighbouring steps' values (ordered low < high),
    the centre is the best step's. If the best step is at an end of the path the interval uses the two
    nearest steps and ``at_path_end`` is set: the target may lie beyond the explored path.
    """
    err = np.abs(responses.to_numpy(float) - target) / target
    best = int(np.argmin(err))
    n = len(path)
    lo_i, hi_i = best - 1, best + 1
    at_end = False
    if lo_i < 0:
        lo_i, hi_i, at_end = 0, min(2, n - 1), True
    if hi_i > n - 1:
        lo_i, hi_i, at_end = max(n - 3, 0), n - 1, True
    levels = {}
    for s in selected:
        a, b = float(path[s].iloc[lo_i]), float(path[s].iloc[hi_i])
        lo, hi = min(a, b), max(a, b)
        levels[s] = {"low": lo, "centre": float(path[s].iloc[best]), "high": hi}
    return {
        "best_step": int(path["step"].iloc[best]),
        "low_step": int(path["step"].iloc[lo_i]),
        "high_step": int(path["step"].iloc[hi_i]),
        "relative_error_pct": (err * 100).tolist(),
        "at_path_end": at_end,
        "levels": levels,
    }
