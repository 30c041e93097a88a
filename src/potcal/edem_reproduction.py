"""Our DEM at the paper's 35 published design points, beside EDEM's responses (issue 13).

The paper publishes EDEM's impact force at 35 parameter combinations: the 12 Plackett-Burman runs
(Table 4), the 6 steepest-ascent steps (Table 6) and the 17 Box-Behnken runs (Table 8, coded on
Table 7's levels).  They are an external reference nobody here wrote.

* :func:`design_edem` writes the design of the ``edem`` stage: the points of Tables 6 and 8, every
  factor the paper did not vary at the value the paper held it at (:data:`PAPER_HELD`).  Table 4's
  points are the Plackett-Burman design's own rows (same coded matrix, Table 3's levels), so they are
  not run twice: :func:`reproduction` takes their responses from the ``pb`` stage.
* :func:`reproduction` joins EDEM's and our responses into ``edem_reproduction.csv`` (one row per
  published point: table, run, factor values, edem_N, ours_N, ours_sd_N, log_ratio = ln(ours/EDEM))
  and ``edem_reproduction.json``: the RMS log ratio on Table 4 and, separately, on Tables 6 and 8
  (the held-out score when settings are identified on Table 4 alone), the slope and intercept of ours
  against EDEM's, and our Table 5 (effects on the 12 Plackett-Burman runs, Lenth p-values, ranks)
  beside EDEM's.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from .io import write_csv, write_json
from .designs import factors_from_config
from .layout import id_value, point_id
from .screening import main_effects

# The value the paper held each factor at where it did not vary it (Tables 6 and 8 vary X5, X9, X11
# only): Table 1's measured means for the restitution and static friction coefficients, the middle of
# Table 3's range for the rest (the same values as at its optimum, Section 3.4).
PAPER_HELD = {"X1": 0.37, "X2": 1.4, "X3": 0.37, "X4": 0.84, "X6": 0.21, "X7": 0.79, "X8": 0.28, "X10": 0.11}
PAPER_SYMBOLS = tuple(f"X{i}" for i in range(1, 12))
TABLE_FILES = {"table4": "table4_pb_design_results.csv", "table6": "table6_steepest_ascent.csv",
               "table7": "table7_bbd_levels.csv", "table8": "table8_bbd_design_results.csv",
               "table5": "table5_pb_significance.csv"}
FIT_TABLES = ("table4",)                  # settings are identified on these ...
HELD_OUT_TABLES = ("table6", "table8")    # ... and judged on these


def _paper(paper_dir, key) -> pd.DataFrame:
    return pd.read_csv(Path(paper_dir) / TABLE_FILES[key])


def published_points(paper_dir, factor_entries) -> pd.DataFrame:
    """EDEM's 35 points: table, run, every factor's physical value (paper units, by symbol), edem_N.
    Table 4 is coded on the config's factor levels (Table 3's); Table 8 on Table 7's levels."""
    symbols = [e["symbol"] for e in factor_entries]
    if sorted(symbols) != sorted(PAPER_SYMBOLS):
        raise ValueError(f"the EDEM reproduction needs the paper's eleven factors X1..X11; the config has {symbols}")
    levels = {e["symbol"]: (float(e["low"]), float(e["high"])) for e in factor_entries}
    rows = []
    t4 = _paper(paper_dir, "table4")
    for _, r in t4.iterrows():
        vals = {s: levels[s][0] if r[s] < 0 else levels[s][1] for s in symbols}
        rows.append({"table": "table4", "table_run": int(r["run"]), **vals,
                     **{f"{s}_coded": float(r[s]) for s in symbols}, "edem_N": float(r["impact_force_N"])})
    t6 = _paper(paper_dir, "table6")
    renamed = {c: c.split("_")[0] for c in t6.columns if c.startswith("X")}
    for _, r in t6.rename(columns=renamed).iterrows():
        vals = dict(PAPER_HELD)
        vals.update({s: float(r[s]) for s in renamed.values()})
        rows.append({"table": "table6", "table_run": int(r["step"]), **{s: vals[s] for s in symbols},
                     "edem_N": float(r["impact_force_N"])})
    t7 = _paper(paper_dir, "table7").set_index("factor")
    t8 = _paper(paper_dir, "table8")
    coded = [c for c in t8.columns if c.startswith("X")]
    for _, r in t8.iterrows():
        vals = dict(PAPER_HELD)
        for s in coded:
            lv = {-1: "level_minus1", 0: "level_0", 1: "level_plus1"}[int(r[s])]
            vals[s] = float(t7.loc[s, lv])
        rows.append({"table": "table8", "table_run": int(r["run"]), **{s: vals[s] for s in symbols},
                     "edem_N": float(r["impact_force_N"])})
    return pd.DataFrame(rows)


def design_edem(paper_dir, factor_entries, out_csv) -> pd.DataFrame:
    """The ``edem`` stage's design: the distinct points of Tables 6 and 8 (Table 4's are the PB design's
    rows).  Points published more than once (Table 8's five centre runs, and Table 6's step 2, the same
    parameters) are one design point: our runs at equal inputs are equal; ``published_as`` lists them."""
    symbols = [e["symbol"] for e in factor_entries]
    pts = published_points(paper_dir, factor_entries)
    pts = pts[pts.table.isin(HELD_OUT_TABLES)]
    rows = {}
    for _, r in pts.iterrows():
        key = tuple(id_value(r[s]) for s in symbols)
        if key not in rows:
            rows[key] = {"run": len(rows) + 1, **{s: float(r[s]) for s in symbols}, "published_as": []}
        rows[key]["published_as"].append(f"{r.table}:{int(r.table_run)}")
    design = pd.DataFrame(list(rows.values()))
    design["published_as"] = design.published_as.map(";".join)
    design.insert(0, "run_id", [point_id("edem", int(r.run), {s: r[s] for s in symbols})
                                for _, r in design.iterrows()])
    write_csv(design, out_csv)
    return design


def _ours_for_table4(pts4, pb_design, pb_responses, symbols):
    """Our responses at Table 4's points: the PB design's row with the same coded levels."""
    coded_cols = [f"{s}_coded" for s in symbols]
    resp = pb_responses.set_index("run_id")
    out = []
    for _, r in pts4.iterrows():
        hit = pb_design[(pb_design[coded_cols].to_numpy() == r[coded_cols].to_numpy(float)).all(axis=1)]
        if len(hit) != 1:
            raise ValueError(f"Table 4 run {r['table_run']}: no single row of the PB design has its levels")
        rid = hit.run_id.iloc[0]
        same = all(math.isclose(float(hit[s].iloc[0]), float(r[s]), rel_tol=1e-12) for s in symbols)
        if not same:
            raise ValueError(f"Table 4 run {r['table_run']}: the PB design's factor levels differ from Table 3's; "
                             f"set factors to the paper's levels to compare with EDEM")
        out.append((rid, float(resp.loc[rid, "impact_force_N"]), float(resp.loc[rid, "impact_force_sd"]),
                    int(resp.loc[rid, "n_replicates"])))
    return out


def reproduction(paper_dir, factor_entries, pb_design_csv, pb_responses_csv, edem_design_csv,
                 edem_responses_csv, out_csv, out_json) -> dict:
    """The side-by-side table and its scores (see the module docstring)."""
    symbols = [e["symbol"] for e in factor_entries]
    pts = published_points(paper_dir, factor_entries)
    pts4 = pts[pts.table == "table4"]
    ours4 = _ours_for_table4(pts4, pd.read_csv(pb_design_csv), pd.read_csv(pb_responses_csv), symbols)
    resp = pd.read_csv(edem_responses_csv)
    design = pd.read_csv(edem_design_csv)
    rows = []
    for (_, r), (rid, mean, sd, n) in zip(pts4.iterrows(), ours4):
        rows.append({"table": "table4", "run": int(r.table_run), "point_id": rid,
                     **{s: float(r[s]) for s in symbols}, "edem_N": r.edem_N, "ours_N": mean,
                     "ours_sd_N": sd, "n_replicates": n})
    by_published = {}
    for _, d in design.iterrows():
        for tag in str(d.published_as).split(";"):
            by_published[tag] = d.run_id
    resp = resp.set_index("run_id")
    for _, r in pts[pts.table.isin(HELD_OUT_TABLES)].iterrows():
        rid = by_published.get(f"{r.table}:{int(r.table_run)}")
        if rid is None or rid not in resp.index:
            raise ValueError(f"{edem_responses_csv}: no response for {r.table} run {int(r.table_run)}")
        rows.append({"table": r.table, "run": int(r.table_run), "point_id": rid,
                     **{s: float(r[s]) for s in symbols}, "edem_N": float(r.edem_N),
                     "ours_N": float(resp.loc[rid, "impact_force_N"]),
                     "ours_sd_N": float(resp.loc[rid, "impact_force_sd"]),
                     "n_replicates": int(resp.loc[rid, "n_replicates"])})
    table = pd.DataFrame(rows)
    table["log_ratio"] = np.log(table.ours_N / table.edem_N)
    write_csv(table, out_csv)

    def rms(mask):
        lr = table.log_ratio[mask].to_numpy()
        return _rms(lr) if lr.size else None

    # ours divided by one factor fitted on Table 4 (its geometric-mean ratio): the held-out shape, the level aside
    held_out = table.table.isin(HELD_OUT_TABLES).to_numpy()
    fit_mean = float(table.log_ratio[table.table.isin(FIT_TABLES)].mean())
    held_lr = table.log_ratio[held_out].to_numpy()
    rms_scaled = _rms(held_lr - fit_mean) if held_lr.size else None
    # how far ours is from the monotone classes of held_out_floors: its largest ln(F_a / F_b) over the pairs
    # with a below b (0 or less: it keeps every order)
    held_rows = table[held_out].reset_index(drop=True)
    ln_ours = np.log(held_rows.ours_N.to_numpy(float))
    violation = {}
    for name, dec in (("monotone", ()), ("monotone_x5_edem_sign", MONOTONE_DECREASING_EDEM_SIGN)):
        pairs = order_pairs(held_rows, symbols, MONOTONE_INCREASING, dec)
        violation[name] = max((float(ln_ours[a] - ln_ours[b]) for a, b in pairs), default=None)
    slope, intercept = np.polyfit(table.edem_N.to_numpy(), table.ours_N.to_numpy(), 1)
    coded = pts4[[f"{s}_coded" for s in symbols]].rename(columns=lambda c: c[:-6])
    ours_eff = main_effects(coded, table.ours_N[table.table == "table4"].to_numpy())
    edem_eff = main_effects(coded, pts4.edem_N.to_numpy())
    paper5 = _paper(paper_dir, "table5").set_index("factor")
    effects = []
    for (_, o), (_, e) in zip(ours_eff.iterrows(), edem_eff.iterrows()):
        f = o.factor
        effects.append({"factor": f, "ours_effect_N": float(o.effect), "ours_lenth_p": float(o.lenth_p),
                        "ours_rank": int(o["rank"]), "edem_effect_N": float(e.effect),
                        "edem_lenth_p": float(e.lenth_p), "edem_rank": int(e["rank"]),
                        "paper_table5_effect_N": float(paper5.loc[f, "effect"]) if f in paper5.index else None,
                        "same_sign": bool(np.sign(o.effect) == np.sign(e.effect))})
    y4 = table.ours_N[table.table == "table4"].to_numpy()
    alias = {"edem": interaction_alias(coded, pts4.edem_N.to_numpy()),
             "ours": interaction_alias(coded, y4) if np.ptp(y4) > 0 else None}
    held = pts[pts.table.isin(HELD_OUT_TABLES)]
    key = held[symbols].map(id_value).astype(str).agg("|".join, axis=1)   # one parameter set: layout's rule
    repeated = held[key == key.value_counts().idxmax()]
    repeats = repeated.edem_N.to_numpy()
    result = {
        "n_points": int(len(table)),
        "n_distinct_points_run": int(len(design)) + int(len(pts4)),
        "edem_repeat_log_sd": float(np.std(np.log(repeats), ddof=1)) if repeats.size > 1 else None,
        "edem_repeats": [{"table": t, "run": int(r), "edem_N": float(f)}
                         for t, r, f in zip(repeated.table, repeated.table_run, repeated.edem_N)],
        "rms_log_ratio_table4": rms(table.table.isin(FIT_TABLES)),
        "rms_log_ratio_tables6_8": rms(held_out),
        "rms_log_ratio_all": rms(np.ones(len(table), bool)),
        "mean_log_ratio": float(table.log_ratio.mean()),
        "mean_log_ratio_table4": fit_mean,
        "mean_log_ratio_tables6_8": float(held_lr.mean()) if held_lr.size else None,
        "ours_largest_order_violation": violation,
        "ours_vs_edem": {"slope": float(slope), "intercept_N": float(intercept),
                         "correlation": (float(np.corrcoef(table.edem_N, table.ours_N)[0, 1])
                                         if table.ours_N.std() > 0 else None)},
        "goal_rms_log_ratio_held_out": 0.15,
        "rms_log_ratio_tables6_8_scaled_on_table4": rms_scaled,
        "held_out_floors": held_out_floors(pts, factor_entries),
        "effects_table4": effects,
        "x5_interaction_alias": alias,
        "definition": "log_ratio = ln(ours_N / edem_N); RMS over the points of a table; Table 4 is where "
                      "unstated settings are identified, Tables 6 and 8 judge them (held out); effects: "
                      "mean(+1) - mean(-1) on the 12 Plackett-Burman runs, Lenth (1989) p-values; "
                      "edem_repeat_log_sd: the scatter of EDEM's own responses at one parameter set published "
                      "several times (Table 8's centre points and Table 6's step 2), a floor for any RMS log "
                      "ratio; x5_interaction_alias: X5's Table 4 effect with and without the interactions "
                      "among X1, X9 and X11 (each aliased into X5's column at +-1/3), fitted by least squares "
                      "(interaction_alias), in N; rms_log_ratio_tables6_8_scaled_on_table4: the held-out RMS of ours divided by "
                      "its geometric-mean ratio on Table 4 (one factor fitted on Table 4); ours_largest_order_violation: the "
                      "largest ln(ours_a / ours_b) over the held-out pairs with a below b in held_out_floors' orders "
                      "(<= 0: ours keeps them all); held_out_floors: the least "
                      "held-out RMS log ratio that any model of a class can reach, from EDEM's numbers alone "
                      "(held_out_floors)",
    }
    write_json(result, out_json)
    return result


# The factors with large effects in EDEM's Table 4 besides the one examined (Table 5: X11, X9, X1): the
# interactions among them are the likeliest to hide in another factor's column of the Plackett-Burman design
ALIAS_EXAMINED = "X5"
ALIAS_LARGE = ("X1", "X9", "X11")


def interaction_alias(coded: pd.DataFrame, y, factor=ALIAS_EXAMINED, large=ALIAS_LARGE) -> dict:
    """What the two-factor interactions among ``large`` put into ``factor``'s main-effect column.

    A 12-run Plackett-Burman design aliases every two-factor interaction not involving a factor into that
    factor's column with a coefficient of +-1/3, so a main effect read off the design can be an
    interaction.  This fits y = b0 + sum b_i x_i (``factor`` and ``large``) + sum b_ij x_i x_j (the pairs
    of ``large``) by least squares on the coded design and returns the raw effect (mean(+1) - mean(-1)),
    each pair's alias coefficient mean(x_f x_i x_j) and interaction effect 2 b_ij, and the effect left to
    ``factor`` itself, 2 b_f, with its t-test p-value (residual degrees of freedom: runs - terms).
    Effects in the response's unit."""
    import itertools
    import statsmodels.api as sm
    y = np.asarray(y, float)
    cols = [factor, *large]
    missing = [c for c in cols if c not in coded.columns]
    if missing:
        raise ValueError(f"interaction_alias: the design has no column {missing[0]}")
    X = coded[cols].astype(float).reset_index(drop=True).copy()
    pairs = list(itertools.combinations(large, 2))
    for a, b in pairs:
        X[f"{a}*{b}"] = X[a] * X[b]
    df_resid = len(y) - (X.shape[1] + 1)
    if df_resid < 1:
        raise ValueError(f"interaction_alias: {len(y)} runs cannot fit {X.shape[1] + 1} terms")
    fit = sm.OLS(y, sm.add_constant(X, has_constant="add")).fit()
    xf = X[factor].to_numpy()
    p = float(fit.pvalues[factor])
    return {
        "factor": factor,
        "raw_effect": float(y[xf > 0].mean() - y[xf < 0].mean()),
        "interactions": [{"pair": f"{a}*{b}",
                          "alias_coefficient": float(np.mean(xf * X[a].to_numpy() * X[b].to_numpy())),
                          "effect": float(2 * fit.params[f"{a}*{b}"]),
                          "p": float(fit.pvalues[f"{a}*{b}"]) if np.isfinite(fit.pvalues[f"{a}*{b}"]) else None}
                         for a, b in pairs],
        "effect_without_interactions": float(2 * fit.params[factor]),
        "p": p if np.isfinite(p) else None,
        "residual_df": int(df_resid),
    }


# What EDEM's own numbers allow on the held-out tables, whatever model is put beside them (paper tables only).
# A pot stiffer in its bonds (X9, the bond stiffness) or thicker in them (X11, the bond radius) is a stiffer
# spring and hits harder (F = v sqrt(k m) for a bond-carried pot); EDEM's Table 4 gives both a positive effect
# and the rolling friction X5 a negative one.
MONOTONE_INCREASING = ("X9", "X11")
MONOTONE_DECREASING_EDEM_SIGN = ("X5",)


def order_pairs(points: pd.DataFrame, symbols, increasing, decreasing=()) -> list[tuple[int, int]]:
    """The pairs (a, b) of row positions with a below b in the partial order: every factor of ``symbols``
    not named equal (to 12 significant digits), each of ``increasing`` no larger at a, each of
    ``decreasing`` no smaller.  Rows at the same parameters are below each other both ways."""
    unknown = [s for s in (*increasing, *decreasing) if s not in symbols]
    if unknown:
        raise ValueError(f"order_pairs: {unknown[0]} is not one of the factors {list(symbols)}")
    vals = points[list(symbols)].map(id_value).to_numpy(float)
    col = {s: k for k, s in enumerate(symbols)}
    held = [col[s] for s in symbols if s not in increasing and s not in decreasing]
    inc = [col[s] for s in increasing]
    dec = [col[s] for s in decreasing]
    n = len(vals)
    return [(a, b) for a in range(n) for b in range(n)
            if a != b and (vals[a, held] == vals[b, held]).all()
            and (vals[a, inc] <= vals[b, inc]).all() and (vals[a, dec] >= vals[b, dec]).all()]


def monotone_fit(y, pairs) -> np.ndarray:
    """The least-squares fit f of y with f[a] <= f[b] for every (a, b) in ``pairs`` (isotonic regression on
    a partial order), exact: f = y + A^T lam, lam >= 0 the non-negative least-squares solution of
    min |A^T lam + y| (the projection onto the dual cone), A the pairs' difference rows."""
    from scipy.optimize import nnls
    y = np.asarray(y, float)
    if not pairs:
        return y.copy()
    A = np.zeros((len(pairs), y.size))
    for k, (a, b) in enumerate(pairs):
        A[k, a] -= 1.0
        A[k, b] += 1.0
    lam, _ = nnls(A.T, -y, maxiter=50 * A.shape[0])
    return y + A.T @ lam


def table4_first_order(points: pd.DataFrame, factor_entries):
    """EDEM's Table 4 as the one model a 12-run two-level screening identifies: the intercept (Table 4's
    mean) and half of each factor's main effect (Table 5's effects) per coded unit of Table 3's levels.
    ``points``: :func:`published_points`.  Returns (intercept_N, {symbol: coefficient_N}, predict), predict
    mapping physical factor values (a frame with the symbols' columns) to forces in N."""
    factors = factors_from_config(factor_entries)
    t4 = points[points.table == "table4"]
    y = t4.edem_N.to_numpy(float)
    coded = t4[[f"{f.symbol}_coded" for f in factors]].rename(columns=lambda c: c[:-6])
    intercept = float(y.mean())
    coef = {r.factor: float(0.5 * r.effect) for r in main_effects(coded, y).itertuples()}

    def predict(frame):
        return intercept + sum(coef[f.symbol] * f.to_coded(frame[f.symbol].to_numpy(float)) for f in factors)

    return intercept, coef, predict


def _rms(x) -> float:
    return float(np.sqrt(np.mean(np.square(x))))


def held_out_floors(points: pd.DataFrame, factor_entries) -> dict:
    """How close any model can come to EDEM's held-out responses (Tables 6 and 8), from EDEM's numbers
    alone, as RMS log ratios over their 23 points (the held-out score's measure):

    * ``repeats``: any function of the parameters (EDEM's responses at one parameter set published
      several times differ; each is best matched by their geometric mean);
    * ``monotone``: any force that does not fall with the bond stiffness X9 or the bond radius X11, the
      other factors fixed, fitted to the held-out points themselves (:func:`monotone_fit` in ln F);
    * ``monotone_x5_edem_sign``: the same, and not rising with the rolling friction X5 (the sign of
      EDEM's Table 4 effect);
    * ``table4_first_order``: EDEM's Table 4 itself as the screening identifies it (Table 5's effects,
      :func:`table4_first_order`) predicting Tables 6 and 8: what the reference's own fitting table says
      about the held-out ones, with its mean log ratio.

    The first three are lower bounds for any model in their class, fitted on the held-out points; a
    model identified on Table 4 alone can only do worse.  Each names its largest misfit and gives the
    bound without that point (over the other points), to show how much it rests on one published run.
    ``points``: :func:`published_points`."""
    symbols = [e["symbol"] for e in factor_entries]
    held = points[points.table.isin(HELD_OUT_TABLES)].reset_index(drop=True)
    ln_f = np.log(held.edem_N.to_numpy(float))
    out = {"n_points": int(len(held))}
    for name, inc, dec in (("repeats", tuple(), tuple()),
                           ("monotone", MONOTONE_INCREASING, tuple()),
                           ("monotone_x5_edem_sign", MONOTONE_INCREASING, MONOTONE_DECREASING_EDEM_SIGN)):
        pairs = order_pairs(held, symbols, inc, dec)
        misfit = monotone_fit(ln_f, pairs) - ln_f   # ln(best model in the class / EDEM)
        worst = int(np.argmax(np.abs(misfit)))
        rest = held.drop(index=worst).reset_index(drop=True)   # how much the floor rests on that one point
        ln_rest = np.log(rest.edem_N.to_numpy(float))
        out[name] = {"rms_log_ratio": _rms(misfit), "increasing": list(inc), "decreasing": list(dec),
                     "order_pairs": len(pairs),
                     "largest_misfit": {"table": str(held.table[worst]), "run": int(held.table_run[worst]),
                                        "log_ratio": float(misfit[worst])},
                     "rms_log_ratio_without_it": _rms(monotone_fit(ln_rest, order_pairs(rest, symbols, inc, dec))
                                                      - ln_rest)}
    _, coef, predict = table4_first_order(points, factor_entries)
    pred = predict(held)
    positive = bool((pred > 0).all())   # a linear model can predict a force <= 0 far from its design: no log then
    lr = np.log(pred / held.edem_N.to_numpy(float)) if positive else None
    out["table4_first_order"] = {"rms_log_ratio": _rms(lr) if positive else None,
                                 "mean_log_ratio": float(lr.mean()) if positive else None,
                                 "non_positive_predictions": int((pred <= 0).sum()), "coefficients_N": coef}
    return out


def summary_lines(r: dict) -> list[str]:
    """A few lines for the stage's log from the result of :func:`reproduction` (what it wrote to its JSON): the two
    RMS log ratios, the 1:1 line and X5's effect with and without the interactions it is aliased with."""
    return [f"RMS log ratio ours/EDEM: Table 4 {r['rms_log_ratio_table4']:.3f}, Tables 6+8 (held out) "
            f"{r['rms_log_ratio_tables6_8']:.3f}; ours = {r['ours_vs_edem']['slope']:.2f} x EDEM + "
            f"{r['ours_vs_edem']['intercept_N']:.2f} N"] + [
        f"X5 ({who}): {a['raw_effect']:+.2f} N on Table 4, {a['effect_without_interactions']:+.2f} N without "
        f"the interactions among {', '.join(ALIAS_LARGE)} (p = {a['p']:.3g})"
        for who, a in r.get("x5_interaction_alias", {}).items() if a is not None and a["p"] is not None]


def stage(paper_dir, factor_entries, pb_design_csv, pb_responses_csv, edem_design_csv, edem_responses_csv,
          out_csv, out_json, out_png) -> dict:
    """The workflow's step: the table, its scores and the 1:1 figure."""
    from .io import save_figure
    from .plots import edem_one_to_one
    result = reproduction(paper_dir, factor_entries, pb_design_csv, pb_responses_csv, edem_design_csv,
                          edem_responses_csv, out_csv, out_json)
    save_figure(edem_one_to_one(pd.read_csv(out_csv), result), out_png, dpi=130)
    return result
