"""Optimisation to a measured target: the target is a level set of the surface, not a point.

The surface is a prediction; the measured force has an uncertainty (the confidence half-width of its
mean). Every factor combination whose prediction lies within that band reaches the target equally well.
We report the whole band (a grid over the coded cube) and, as one representative solution, the point
on the target contour closest to the design centre (the least extrapolating choice). A solution with a
factor at the edge of the design's range is flagged: the target may lie outside the design region.
"""

from __future__ import annotations

import itertools

import numpy as np
import pandas as pd
from scipy import optimize

# about 1e-3 of the half-range; a binary fraction, so that 1 - EDGE_TOL and 1 + EDGE_TOL are exact and a
# coded value exactly at either tolerance is classified as documented (at the edge; not outside)
EDGE_TOL = 2.0 ** -10


def grid(n_factors: int, points_per_axis: int = 41) -> np.ndarray:
    axis = np.linspace(-1.0, 1.0, points_per_axis)
    return np.array(list(itertools.product(axis, repeat=n_factors)))


def extremes(fit, X: np.ndarray, yhat: np.ndarray) -> tuple[np.ndarray, float, np.ndarray, float]:
    """(x_min, y_min, x_max, y_max): where over the coded cube [-1, 1]^k the prediction is smallest and
    largest, and those predictions: the grid X's lowest and highest point (predictions yhat), refined by a
    bounded search (L-BFGS-B) from there, so that an extremum between grid points (a quadratic's interior
    peak, say) counts; at a corner, a grid point, the search stays where it starts.  (L-BFGS-B projects
    its iterates onto the bounds and never ends above its start, so its point lies in the cube and is no
    worse than the grid's.)"""
    bounds = [(-1.0, 1.0)] * X.shape[1]
    out = []
    for sign, i in ((1.0, int(np.argmin(yhat))), (-1.0, int(np.argmax(yhat)))):
        r = optimize.minimize(lambda x: sign * float(fit.predict(x)[0]), X[i], method="L-BFGS-B", bounds=bounds)
        out += [r.x, float(fit.predict(r.x)[0])]
    return tuple(out)


def prediction_range(fit, X: np.ndarray, yhat: np.ndarray) -> tuple[float, float]:
    """The smallest and largest prediction over the coded cube (:func:`extremes`)."""
    _, y_min, _, y_max = extremes(fit, X, yhat)
    return y_min, y_max


def level_set(fit, target: float, half_width: float, points_per_axis: int = 41) -> tuple[pd.DataFrame, dict]:
    """Grid points whose prediction is within +/- half_width of target, and a summary (the range reached
    over the cube: :func:`prediction_range`)."""
    X = grid(len(fit.factors), points_per_axis)
    yhat = fit.predict(X)
    y_min, y_max = prediction_range(fit, X, yhat)
    inside = np.abs(yhat - target) <= half_width
    df = pd.DataFrame(X[inside], columns=[f"{f}_coded" for f in fit.factors])
    df["predicted_force_N"] = yhat[inside]
    summary = {
        "target_N": target,
        "half_width_N": half_width,
        "grid_points_per_axis": points_per_axis,
        "fraction_of_design_region": float(inside.mean()),
        "reachable_min_N": y_min,
        "reachable_max_N": y_max,
        "target_reachable": bool(y_min <= target <= y_max),
        "extent_coded": {f: [float(df[f"{f}_coded"].min()), float(df[f"{f}_coded"].max())] if inside.any() else None
                         for f in fit.factors},
    }
    return df, summary


def central_solution(fit, target: float, starts: np.ndarray | None = None) -> dict:
    """Point with prediction == target minimising the coded distance to the centre, within [-1, 1]^k.

    If the target is not reachable inside the cube, returns the point whose prediction is nearest to the
    target (where the prediction is largest or smallest: :func:`extremes`), with ``reached = False``.
    """
    k = len(fit.factors)
    bounds = [(-1.0, 1.0)] * k
    coarse = grid(k, 21)
    yc = fit.predict(coarse)
    if starts is None:
        # start from the grid points nearest the target contour, closest to the centre first
        close = np.argsort(np.abs(yc - target))[: max(len(yc) // 50, 10)]
        central = close[np.argsort(np.linalg.norm(coarse[close], axis=1))][:10]
        starts = np.vstack([coarse[central], np.zeros(k)])
    best = None
    x_min, y_min, x_max, y_max = extremes(fit, coarse, yc)
    reachable = y_min <= target <= y_max
    if not reachable:
        starts = starts[:0]
    cons = {"type": "eq", "fun": lambda x: float(fit.predict(x)[0] - target)}
    for x0 in starts:
        r = optimize.minimize(lambda x: float(np.dot(x, x)), x0, method="SLSQP", bounds=bounds,
                              constraints=[cons], options={"ftol": 1e-12, "maxiter": 200})
        if not r.success or abs(fit.predict(r.x)[0] - target) > 1e-6:
            continue
        if best is None or r.fun < best.fun - 1e-12:
            best = r
    if best is not None:
        x = np.clip(best.x, -1, 1)
        return {"coded": x, "predicted": float(fit.predict(x)[0]), "reached": True}
    if reachable:   # every start failed (a guard; not seen on a quadratic): the grid point nearest the target
        i = int(np.argmin(np.abs(yc - target)))
        return {"coded": coarse[i], "predicted": float(yc[i]), "reached": False}
    # unreachable: the nearest prediction is the end of the range on the target's side
    x, y = (x_max, y_max) if target > y_max else (x_min, y_min)
    return {"coded": x, "predicted": y, "reached": False}


def solutions_table(fit, factors, target: float, half_width: float, named_points: dict) -> pd.DataFrame:
    """One row per reported solution: ours and each named physical point (e.g. the paper's optima).

    ``factors`` are the :class:`potcal.designs.Factor` objects of the response-surface design (their
    low/high are the coded -1/+1); ``named_points`` maps a label to {symbol: physical value}.
    """
    rows = []
    sol = central_solution(fit, target)
    label = ("ours: target contour point nearest the design centre" if sol["reached"] else
             "ours: prediction nearest the target (the target is outside the reachable range)")
    rows.append(_row(label, sol["coded"], fit, factors, target, half_width, reached=sol["reached"]))
    for label, phys in named_points.items():
        coded = np.array([factors[j].to_coded(phys[f.symbol]) for j, f in enumerate(factors)])
        rows.append(_row(label, coded, fit, factors, target, half_width))
    return pd.DataFrame(rows)


def _row(label, coded, fit, factors, target, half_width, reached=None):
    coded = np.asarray(coded, float)
    pred = float(fit.predict(coded)[0])
    row = {"solution": label}
    for f, c in zip(factors, coded):
        row[f.symbol] = float(f.to_physical(c))
    for f, c in zip(factors, coded):
        row[f"{f.symbol}_coded"] = float(c)
    at_edge = bool(np.any(np.abs(np.abs(coded) - 1.0) <= EDGE_TOL) or np.any(np.abs(coded) > 1.0))
    outside = bool(np.any(np.abs(coded) > 1.0 + EDGE_TOL))
    within = abs(pred - target) <= half_width
    row.update({
        "predicted_force_N": pred,
        "target_N": target,
        "deviation_N": pred - target,
        "relative_deviation_pct": (pred - target) / target * 100.0,
        "within_uncertainty": bool(within),
        "at_range_edge": at_edge,
        "outside_design_region": outside,
        # a solution on the edge of the region is never reported as a match: the target may lie beyond it
        "match": bool(within and not at_edge and (reached is not False)),
    })
    return row
