"""Screening analysis of a two-level design: effects, sums of squares, contributions, Lenth's test."""

from __future__ import annotations

import numpy as np
import pandas as pd
from scipy import stats


def main_effects(coded: pd.DataFrame, y) -> pd.DataFrame:
    """Effect = mean(y | +1) - mean(y | -1); SS = N effect^2 / 4; contribution = SS / sum SS.

    ``coded`` has one column per factor holding -1/+1. Rank 1 is the largest sum of squares.
    This is what Design-Expert prints in the paper's Table 5 ("Stdized effect" is the plain effect).
    """
    y = np.asarray(y, float)
    n = len(y)
    rows = []
    for factor in coded.columns:
        x = coded[factor].to_numpy(float)
        if not set(np.unique(x)) <= {-1.0, 1.0}:
            raise ValueError(f"factor {factor}: a two-level design holds only -1 and +1")
        eff = y[x > 0].mean() - y[x < 0].mean()
        rows.append({"factor": factor, "effect": eff, "sum_of_squares": n * eff * eff / 4.0})
    df = pd.DataFrame(rows)
    df["contribution_pct"] = df.sum_of_squares / df.sum_of_squares.sum() * 100.0
    df["rank"] = df.sum_of_squares.rank(ascending=False, method="min").astype(int)
    df["lenth_t"], df["lenth_p"], pse = lenth_test(df.effect.to_numpy())
    df.attrs["lenth_pse"] = pse
    return df


def lenth_pseudo_se(effects) -> float:
    """Lenth (1989): s0 = 1.5 median|c|; PSE = 1.5 median{|c| : |c| < 2.5 s0}."""
    a = np.abs(np.asarray(effects, float))
    s0 = 1.5 * np.median(a)
    trimmed = a[a < 2.5 * s0]
    return float(1.5 * np.median(trimmed)) if len(trimmed) else float(s0)


def lenth_test(effects):
    """t = c / PSE with m/3 degrees of freedom (Lenth 1989); two-sided p-values."""
    c = np.asarray(effects, float)
    pse = lenth_pseudo_se(c)
    dfree = len(c) / 3.0
    if pse <= 0:
        t = np.full_like(c, np.inf)
        return t, np.zeros_like(c), pse
    t = c / pse
    p = 2.0 * stats.t.sf(np.abs(t), dfree)
    return t, p, pse


def half_normal_scores(effects) -> pd.DataFrame:
    """Ordered |effects| against half-normal quantiles Phi^-1(0.5 + 0.5 (i - 0.5) / m)."""
    a = np.sort(np.abs(np.asarray(effects, float)))
    m = len(a)
    q = stats.norm.ppf(0.5 + 0.5 * (np.arange(1, m + 1) - 0.5) / m)
    return pd.DataFrame({"abs_effect": a, "half_normal_quantile": q})


def select_significant(effects: pd.DataFrame, *, alpha: float, max_factors: int | None, pinned=None) -> dict:
    """The stated rule: factors with Lenth p < alpha, at most ``max_factors`` of them by largest |effect|.

    ``pinned`` (a list of factor symbols) overrides the rule; the record says which happened.
    """
    ranked = effects.assign(abs_effect=effects.effect.abs()).sort_values("abs_effect", ascending=False)
    significant = ranked[ranked.lenth_p < alpha].factor.tolist()
    capped = significant[:max_factors]   # max_factors None: no cap
    chosen = [f for f in effects.factor if f in set(capped)]  # keep the design's factor order
    dropped = [f for f in effects.factor if f in set(significant) and f not in chosen]
    record = {
        "rule": f"Lenth p < {alpha:g}, at most {max_factors} factors by largest |effect|",
        "alpha": alpha,
        "max_factors": max_factors,
        "lenth_pse": float(effects.attrs.get("lenth_pse", lenth_pseudo_se(effects.effect))),
        "significant_by_lenth": [f for f in effects.factor if f in set(significant)],
        "dropped_by_cap": dropped,
        "selected": chosen,
        "pinned": False,
    }
    if pinned:
        unknown = [p for p in pinned if p not in set(effects.factor)]
        if unknown:
            raise ValueError(f"pinned factors {unknown} are not among the screened factors")
        record.update(selected=list(pinned), pinned=True, rule=record["rule"] + " (overridden by config)")
    if not record["selected"]:
        record["note"] = "no factor is significant: the response surface stage has nothing to fit"
    return record
