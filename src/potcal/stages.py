"""The workflow's steps as plain functions of paths and parameters (the Snakemake scripts call these).

Each function reads its inputs, calls the library and writes its outputs atomically, so that a failed
step leaves nothing behind and a rerun of the same command resumes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from . import compare, designs, optimise, plots, replay, rsm, screening
from .io import read_json, save_figure, write_csv, write_json
from .properties import derive_all
from .sheets import read_raw_dir

# ---------------------------------------------------------------- properties


def properties(raw_dir, out_dir, *, target_specimen="pot", target_drop_height_mm=350.0, confidence=0.95):
    sheets = read_raw_dir(raw_dir)
    tables, record = derive_all(sheets, target_specimen=target_specimen,
                                target_drop_height_mm=target_drop_height_mm, confidence=confidence)
    out_dir = Path(out_dir)
    for name, df in tables.items():
        write_csv(df.drop(columns=["_line"], errors="ignore"), out_dir / f"{name}.csv")
    record["source"] = {"raw_dir": str(raw_dir)}
    write_json(record, out_dir / "properties.json")
    return record


# ---------------------------------------------------------------- designs


def _lookup(record: dict, dotted: str):
    node = record
    for part in dotted.split("."):
        node = node[part]
    return float(node)


def fixed_values(factor_entries, props: dict) -> dict:
    """'The average value' of each factor: the measured mean where the factor was measured, else mid-range."""
    out = {}
    for e in factor_entries:
        if e.get("measured"):
            out[e["symbol"]] = _lookup(props, e["measured"] + ".mean")
        else:
            out[e["symbol"]] = 0.5 * (float(e["low"]) + float(e["high"]))
    return out


def design_pb(factor_entries, out_csv):
    df = designs.plackett_burman(designs.factors_from_config(factor_entries))
    write_csv(df, out_csv)
    return df


def design_steepest(factor_entries, effects_csv, selection_json, props_json, pb_responses_csv, sa_cfg, out_csv):
    factors = designs.factors_from_config(factor_entries)
    record = read_json(selection_json)
    sel = record["selected"]
    if not sel:
        from .errors import InputError
        raise InputError(selection_json, f"at least one factor chosen by the screening ({record['rule']}) for the "
                         "steepest-ascent path: name them in screening.pin_factors, or raise screening.alpha",
                         key="screening.pin_factors", got="no significant factor")
    eff = pd.read_csv(effects_csv)
    props = read_json(props_json)
    target = props["target"]["impact_force_N"]
    pb = pd.read_csv(pb_responses_csv)
    centre_response = float(pb.impact_force_N.mean())  # the fitted main-effects model's value at the centre
    bounds = {k: v for k, v in (sa_cfg.get("physical_bounds") or {}).items()}
    df = designs.steepest_path(
        factors, sel, dict(zip(eff.factor, eff.effect)), fixed_values(factor_entries, props),
        rule=sa_cfg["rule"], n_steps=int(sa_cfg["n_steps"]), direction=sa_cfg.get("direction") or {},
        step_coded=float(sa_cfg["step_coded"]), target_above_centre=target > centre_response, bounds=bounds,
        decimals=sa_cfg.get("decimals"))
    write_csv(df, out_csv)
    return df


def design_bbd(factor_entries, interval_json, props_json, centre_points, out_csv):
    interval = read_json(interval_json)
    props = read_json(props_json)
    levels = interval["levels"]
    entries = {e["symbol"]: e for e in factor_entries}
    rsm_factors = [designs.Factor(s, entries[s]["name"], entries[s].get("unit", "-"), lv["low"], lv["high"])
                   for s, lv in levels.items()]
    fixed = {k: v for k, v in fixed_values(factor_entries, props).items() if k not in levels}
    df = designs.box_behnken(rsm_factors, fixed, centre_points=int(centre_points))
    write_csv(df, out_csv)
    return df


# ---------------------------------------------------------------- responses


def replay_point(design_csv, run_id, stage, paper_table_csv, out_json):
    design = pd.read_csv(design_csv)
    r = replay.replay_response(design, run_id, stage, paper_table_csv)
    row = design[design.run_id == run_id].iloc[0]
    params = {c: float(row[c]) for c in design.columns if c.startswith("X") and not c.endswith("_coded")}
    record = {"run_id": run_id, "stage": stage, "mode": "paper", "parameters": params, **r}
    write_json(record, out_json)
    from .provenance import seal
    return seal(Path(out_json).parent)   # sealed as a DEM run is: an edit by hand is found (dem_stage.gather)


def gather_responses(design_csv, summaries, out_csv, observations_csv):
    from .dem_stage import gather

    return gather(design_csv, summaries, out_csv, observations_csv)


# ---------------------------------------------------------------- analysis


def screening_analysis(pb_responses_csv, screening_cfg, effects_csv, selection_json, half_normal_csv):
    d = pd.read_csv(pb_responses_csv)
    coded = d[[c for c in d.columns if c.endswith("_coded")]]
    coded.columns = [c[: -len("_coded")] for c in coded.columns]
    eff = screening.main_effects(coded, d.impact_force_N)
    sel = screening.select_significant(eff, alpha=float(screening_cfg["alpha"]),
                                       max_factors=screening_cfg.get("max_factors"),
                                       pinned=screening_cfg.get("pin_factors") or None)
    write_csv(eff[["factor", "effect", "sum_of_squares", "contribution_pct", "rank", "lenth_p", "lenth_t"]],
              effects_csv)
    write_csv(screening.half_normal_scores(eff.effect), half_normal_csv)
    write_json(sel, selection_json)
    return eff, sel


def steepest_interval(sa_responses_csv, selection_json, props_json, sa_cfg, out_json):
    path = pd.read_csv(sa_responses_csv)
    sel = read_json(selection_json)["selected"]
    target = read_json(props_json)["target"]["impact_force_N"]
    pinned = sa_cfg.get("pin_interval")
    res = designs.interval_from_path(path, path.impact_force_N, sel, target)
    res["target_N"] = target
    res["rule"] = "the step closest to the target and its two neighbours"
    res["pinned"] = False
    if pinned:
        res["levels"] = {s: {"low": float(v[0]), "centre": 0.5 * (float(v[0]) + float(v[1])), "high": float(v[1])}
                         for s, v in pinned.items()}
        res["pinned"] = True
    write_json(res, out_json)
    return res


def _rsm_factors(bbd: pd.DataFrame, factor_entries):
    entries = {e["symbol"]: e for e in factor_entries}
    symbols = [c[: -len("_coded")] for c in bbd.columns if c.endswith("_coded")]
    out = []
    for s in symbols:
        lo_i = bbd[f"{s}_coded"].idxmin()
        hi_i = bbd[f"{s}_coded"].idxmax()
        out.append(designs.Factor(s, entries[s]["name"], entries[s].get("unit", "-"),
                                  float(bbd.loc[lo_i, s]), float(bbd.loc[hi_i, s])))
    return out


def load_fit(responses_csv, factor_entries):
    """The quadratic fitted to a response-surface table (one row per observation) and its factors."""
    d = pd.read_csv(responses_csv)
    factors = _rsm_factors(d, factor_entries)
    syms = [f.symbol for f in factors]
    coded = d[[f"{s}_coded" for s in syms]]
    coded.columns = syms
    return rsm.fit_quadratic(coded, d.impact_force_N, syms), factors


def rsm_fit(bbd_responses_csv, factor_entries, anova_csv, coef_csv, fit_json, fitted_csv):
    fit, factors = load_fit(bbd_responses_csv, factor_entries)
    write_csv(fit.anova[["source", "sum_of_squares", "df", "mean_square", "F_value", "p_value"]], anova_csv)
    write_csv(pd.DataFrame({"term": fit.coefficients.index, "coefficient": fit.coefficients.to_numpy()}), coef_csv)
    fitrec = {k: fit.fit[k] for k in ("r2", "adj_r2", "pred_r2", "cv_pct", "adeq_precision", "lack_of_fit_p")}
    fitrec["details"] = {k: v for k, v in fit.fit.items() if k not in fitrec}
    fitrec["factors"] = [{"symbol": f.symbol, "name": f.name, "unit": f.unit, "low": f.low, "high": f.high}
                         for f in factors]
    write_json(fitrec, fit_json)
    write_csv(pd.read_csv(bbd_responses_csv).assign(predicted_force_N=fit.fitted), fitted_csv)
    return fit


def optimisation(bbd_responses_csv, factor_entries, props_json, opt_cfg, optimum_csv, level_set_csv,
                 level_summary_json):
    fit, factors = load_fit(bbd_responses_csv, factor_entries)
    tgt = read_json(props_json)["target"]
    target, hw = tgt["impact_force_N"], tgt["ci_half_width_N"]
    if not np.isfinite(hw):
        hw = 0.0
    named = {}
    for p in opt_cfg.get("named_points") or []:
        if all(f.symbol in p["values"] for f in factors):
            named[p["label"]] = {k: float(v) for k, v in p["values"].items()}
    table = optimise.solutions_table(fit, factors, target, hw, named)
    ls, summary = optimise.level_set(fit, target, hw, int(opt_cfg["grid_points_per_axis"]))
    for f in factors:
        ls[f.symbol] = f.to_physical(ls[f"{f.symbol}_coded"])
    summary["extent_physical"] = {f.symbol: [float(f.to_physical(v)) for v in summary["extent_coded"][f.symbol]]
                                  if summary["extent_coded"][f.symbol] else None for f in factors}
    summary["uncertainty"] = (f"{tgt['confidence'] * 100:g} % confidence half-width of the mean of {tgt['n']} "
                              f"trials ({tgt['specimen']}, {tgt['drop_height_mm']:g} mm)")
    write_csv(table, optimum_csv)
    write_csv(ls, level_set_csv)
    write_json(summary, level_summary_json)
    return table, summary


# ---------------------------------------------------------------- paper comparison


# Cells where the paper's own numbers disagree with each other; kept visible, not hidden.
KNOWN_PAPER_INCONSISTENCIES = {
    ("Table 5", "X4", "sum_of_squares"): "the paper's own contribution (0.002253 %) implies SS = 0.0048, as ours",
    ("Table 6", "4", "X11_mm"): "the paper's path steps X11 by 0.21 mm (2.19), equal steps over 1.56-2.60 give 2.18",
    ("Table 6", "5", "X11_mm"): "the paper's path steps X11 by 0.21 mm (2.40), equal steps over 1.56-2.60 give 2.39",
}


def compare_with_paper(paper: dict, ours: dict, out_csv, mode="paper"):
    """``paper`` maps table1..table9 to the paper's CSVs; ``ours`` maps properties, force_summary,
    seedling_vs_pot, effects, interval, sa_responses, anova, coefficients, fit and selection to our files."""
    rt = compare.read_paper_text
    parts = []
    # Table 1
    props = read_json(ours["properties"])["pot"]
    t1 = rt(paper["table1"])
    ours1 = pd.DataFrame({"parameter": ["top_side", "bottom_side", "height", "volume", "mass", "density"],
                          "value": [props["top_side_mm"], props["bottom_side_mm"], props["height_mm"],
                                    props["volume_cm3"], props["wet_mass_g"], props["density_kg_m3"]]})
    parts.append(compare.compare_frame("Table 1", t1, ours1, "parameter", ["value"]))
    # Table 2
    t2 = rt(paper["table2"])
    fs = pd.read_csv(ours["force_summary"])
    t2["key"] = t2.specimen + "@" + t2.drop_height_mm
    fs["key"] = fs.specimen + "@" + fs.drop_height_mm.map(lambda v: f"{v:g}")
    fs["impact_force_N"] = fs["mean"]
    parts.append(compare.compare_frame("Table 2", t2, fs, "key", ["impact_force_N"]))
    svp = pd.read_csv(ours["seedling_vs_pot"])
    paper_rel = pd.DataFrame({"drop_height_mm": ["50", "150", "250", "350"],
                              "relative_error_pct": ["14.69", "11.55", "11.74", "10.94"]})
    svp["drop_height_mm"] = svp.drop_height_mm.map(lambda v: f"{v:g}")
    parts.append(compare.compare_frame("Table 2 (relative error)", paper_rel, svp, "drop_height_mm",
                                       ["relative_error_pct"]))
    # Table 5
    t5 = rt(paper["table5"])
    e = pd.read_csv(ours["effects"])
    parts.append(compare.compare_frame("Table 5", t5, e, "factor", ["effect", "sum_of_squares", "contribution_pct",
                                                                      "rank"]))
    # Table 7 levels
    t7 = rt(paper["table7"])
    lv = read_json(ours["interval"])["levels"]
    rows = []
    for s, v in lv.items():
        rows.append({"factor": s, "level_minus1": v["low"], "level_0": v["centre"],
                     "level_plus1": v["high"]})
    parts.append(compare.compare_frame("Table 7", t7, pd.DataFrame(rows), "factor",
                                       ["level_minus1", "level_0", "level_plus1"]))
    # Table 6: the path's factor values and responses
    t6 = rt(paper["table6"])
    sa = pd.read_csv(ours["sa_responses"])
    sa_ours = pd.DataFrame({"step": sa.step.astype(str)})
    for col, sym in (("X5", "X5"), ("X9_MN_per_m3", "X9"), ("X11_mm", "X11")):
        if sym in sa.columns:
            sa_ours[col] = sa[sym].to_numpy()
    sa_ours["impact_force_N"] = sa.impact_force_N.to_numpy()
    sa_ours["relative_error_pct"] = read_json(ours["interval"])["relative_error_pct"]
    parts.append(compare.compare_frame("Table 6", t6, sa_ours, "step",
                                       [c for c in ("X5", "X9_MN_per_m3", "X11_mm", "impact_force_N",
                                                    "relative_error_pct") if c in sa_ours.columns]))
    # Table 9
    t9 = rt(paper["table9"])
    an = pd.read_csv(ours["anova"])
    parts.append(compare.compare_frame("Table 9", t9, an, "source",
                                       ["sum_of_squares", "df", "mean_square", "F_value", "p_value"]))
    # Eq. 7 and fit statistics
    eq7 = pd.DataFrame({"term": ["Intercept", "X5", "X9", "X11", "X5:X9", "X5:X11", "X9:X11", "X5^2", "X9^2",
                                 "X11^2"],
                        "coefficient": ["9.52", "-0.57", "0.45", "-0.40", "2.13", "1.82", "-1.51", "1.81", "-1.17",
                                        "-0.44"]})
    parts.append(compare.compare_frame("Eq. 7", eq7, pd.read_csv(ours["coefficients"]), "term",
                                       ["coefficient"]))
    fit = read_json(ours["fit"])
    stats_paper = pd.DataFrame({"statistic": ["r2", "adj_r2", "cv_pct", "lack_of_fit_p"],
                                "value": ["0.9699", "0.9312", "5.60", "0.051"]})
    ours_stats = pd.DataFrame({"statistic": list(fit), "value": [fit[k] if not isinstance(fit[k], (dict, list))
                                                                  else np.nan for k in fit]})
    parts.append(compare.compare_frame("Fit statistics", stats_paper, ours_stats, "statistic", ["value"]))
    out = pd.concat([p for p in parts if len(p)], ignore_index=True)
    out["note"] = ""
    for (tab, row, col), note in (KNOWN_PAPER_INCONSISTENCIES.items() if mode == "paper" else ()):
        out.loc[(out.table == tab) & (out.row == row) & (out.column == col), "note"] = note
    sel = read_json(ours["selection"])
    out.attrs["selected"] = sel["selected"]
    write_csv(out, out_csv)
    return out


# ---------------------------------------------------------------- figures


def figures(inp: dict, factor_entries, out: dict):
    """``inp``: effects, selection, interval, sa_responses, bbd_responses, properties, force_summary,
    forces, and optionally paper_table6; ``out``: one PNG path per figure."""
    eff = pd.read_csv(inp["effects"])
    sel = read_json(inp["selection"])
    save_figure(plots.pareto(eff, sel["selected"]), out["pareto"])
    save_figure(plots.half_normal(eff, sel["lenth_pse"], sel["selected"]), out["half_normal"])
    sa = pd.read_csv(inp["sa_responses"])
    interval = read_json(inp["interval"])
    target = read_json(inp["properties"])["target"]
    paper = pd.read_csv(inp["paper_table6"]) if inp.get("paper_table6") else None
    save_figure(plots.steepest_curve(sa, sa.impact_force_N, target["impact_force_N"], interval, paper),
                out["steepest"])
    fit, factors = load_fit(inp["bbd_responses"], factor_entries)
    hw = target["ci_half_width_N"] if np.isfinite(target["ci_half_width_N"]) else 0.0
    save_figure(plots.contours(fit, factors, target["impact_force_N"], hw), out["contours"])
    save_figure(plots.predicted_vs_actual(fit.fitted, fit.observed), out["predicted_vs_actual"])
    fsum = pd.read_csv(inp["force_summary"])
    trials = pd.read_csv(inp["forces"])
    save_figure(plots.force_by_height(fsum, trials), out["force_by_height"])
