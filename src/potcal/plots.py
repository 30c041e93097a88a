"""Figures of the report. Each takes tables the workflow wrote and returns a matplotlib Figure."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from .screening import half_normal_scores  # noqa: E402


def pareto(effects: pd.DataFrame, selected, title="Screening effects (Pareto chart)"):
    d = effects.assign(a=effects.effect.abs()).sort_values("a")
    fig, ax = plt.subplots(figsize=(6, 4))
    colours = ["tab:red" if f in selected else ("tab:blue" if e > 0 else "tab:gray")
               for f, e in zip(d.factor, d.effect)]
    ax.barh(d.factor, d.a, color=colours)
    for y, (a, p) in enumerate(zip(d.a, d.lenth_p)):
        ax.text(a, y, f"  p={p:.3f}", va="center", fontsize=8)
    ax.set_xlabel("|effect| on impact force [N]")
    ax.set_title(title)
    ax.margins(x=0.25)
    fig.tight_layout()
    return fig


def half_normal(effects: pd.DataFrame, pse: float, selected):
    hn = half_normal_scores(effects.effect)
    order = effects.assign(a=effects.effect.abs()).sort_values("a").factor.tolist()
    fig, ax = plt.subplots(figsize=(5, 4))
    ax.scatter(hn.half_normal_quantile, hn.abs_effect, color=["tab:red" if f in selected else "k" for f in order])
    for q, a, f in zip(hn.half_normal_quantile, hn.abs_effect, order):
        ax.annotate(f, (q, a), textcoords="offset points", xytext=(4, 2), fontsize=8)
    qq = np.linspace(0, hn.half_normal_quantile.max() * 1.05, 10)
    ax.plot(qq, pse * qq, "--", color="tab:gray", label=f"Lenth PSE = {pse:.3f} N")
    ax.set_xlabel("half-normal quantile")
    ax.set_ylabel("|effect| [N]")
    ax.legend()
    ax.set_title("Half-normal plot of the screening effects")
    fig.tight_layout()
    return fig


def steepest_curve(path: pd.DataFrame, responses, target, interval: dict, paper=None):
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.plot(path.step, responses, "o-", label="response")
    if paper is not None:
        ax.plot(paper.step, paper.impact_force_N, "s--", mfc="none", color="tab:gray", label="paper (Table 6)")
    ax.axhline(target, color="tab:red", lw=1, label=f"target {target:.2f} N")
    ax.axvspan(interval["low_step"], interval["high_step"], color="tab:green", alpha=0.15, label="selected interval")
    ax.set_xlabel("step of the steepest-ascent path")
    ax.set_ylabel("impact force [N]")
    ax.legend(fontsize=8)
    ax.set_title("Steepest-ascent path")
    fig.tight_layout()
    return fig


def contours(fit, factors, target, half_width, fixed_coded=None):
    """One panel per factor pair, the third factor at ``fixed_coded`` (default 0), target band shaded."""
    from itertools import combinations

    k = len(fit.factors)
    if k == 1:
        g = np.linspace(-1, 1, 101)
        fig, ax = plt.subplots(figsize=(5, 3.8))
        ax.plot(factors[0].to_physical(g), fit.predict(g[:, None]))
        ax.axhspan(target - half_width, target + half_width, color="tab:red", alpha=0.2)
        ax.axhline(target, color="tab:red")
        ax.set_xlabel(f"{factors[0].symbol} {factors[0].name} [{factors[0].unit}]")
        ax.set_ylabel("impact force [N]")
        ax.set_title(f"Response surface; red: {target:.2f}±{half_width:.2f} N", fontsize=9)
        fig.tight_layout()
        return fig
    pairs = list(combinations(range(k), 2))
    fixed_coded = np.zeros(k) if fixed_coded is None else np.asarray(fixed_coded, float)
    fig, axes = plt.subplots(1, len(pairs), figsize=(4.2 * len(pairs), 3.8), squeeze=False)
    g = np.linspace(-1, 1, 81)
    for ax, (i, j) in zip(axes[0], pairs):
        A, B = np.meshgrid(g, g)
        X = np.tile(fixed_coded, (A.size, 1))
        X[:, i], X[:, j] = A.ravel(), B.ravel()
        Z = fit.predict(X).reshape(A.shape)
        pa, pb = factors[i].to_physical(A), factors[j].to_physical(B)
        cs = ax.contour(pa, pb, Z, levels=12, cmap="viridis")
        ax.clabel(cs, fontsize=7, fmt="%.1f")
        ax.contourf(pa, pb, np.abs(Z - target) <= half_width, levels=[0.5, 1.5], colors=["tab:red"], alpha=0.25)
        ax.contour(pa, pb, Z, levels=[target], colors="tab:red", linewidths=1.5)
        ax.set_xlabel(f"{factors[i].symbol} {factors[i].name} [{factors[i].unit}]", fontsize=8)
        ax.set_ylabel(f"{factors[j].symbol} {factors[j].name} [{factors[j].unit}]", fontsize=8)
        others = [f"{factors[m].symbol}={factors[m].to_physical(fixed_coded[m]):.3g}" for m in range(k) if m not in (i, j)]
        ax.set_title(", ".join(others) + f"; red: {target:.2f}±{half_width:.2f} N", fontsize=8)
    fig.suptitle("Response surface of the impact force [N]")
    fig.tight_layout()
    return fig


def predicted_vs_actual(fitted, observed):
    fig, ax = plt.subplots(figsize=(4.5, 4.5))
    ax.scatter(observed, fitted)
    lo, hi = min(np.min(fitted), np.min(observed)), max(np.max(fitted), np.max(observed))
    ax.plot([lo, hi], [lo, hi], "k--", lw=1)
    ax.set_xlabel("actual impact force [N]")
    ax.set_ylabel("predicted impact force [N]")
    ax.set_title("Quadratic model: predicted vs actual")
    fig.tight_layout()
    return fig


def force_by_height(summary: pd.DataFrame, trials: pd.DataFrame):
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for spec, colour in (("pot", "tab:blue"), ("seedling", "tab:orange")):
        t = trials[trials.specimen == spec]
        s = summary[summary.specimen == spec]
        ax.scatter(t.drop_height_mm, t.impact_force_N, s=12, alpha=0.5, color=colour)
        ax.errorbar(s.drop_height_mm, s["mean"], yerr=s.ci_half_width, fmt="o-", color=colour, capsize=3,
                    label=f"{spec} (mean ± 95 % CI)")
    ax.set_xlabel("drop height [mm]")
    ax.set_ylabel("impact force F = P·A [N]")
    ax.legend()
    ax.set_title("Measured drop-impact force")
    fig.tight_layout()
    return fig


def dem_figures(inp: dict, histories: list, out: dict):
    """The DEM-mode figures: validation by height, force histories, the pot, bond counts."""
    import json
    from pathlib import Path

    from .io import save_figure

    val = pd.read_csv(inp["validation"])
    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for ax, obs, label in ((axes[0], "impact_force_N", "impact force [N]"), (axes[1], "restitution", "restitution [-]")):
        v = val[val.observable == obs]
        for spec, colour in (("pot", "tab:blue"), ("seedling", "tab:orange")):
            s = v[v.specimen == spec]
            if s.empty:
                continue
            ax.errorbar(s.drop_height_mm, s.measured, yerr=1.96 * s.measured_sd / np.sqrt(s.measured_n), fmt="o",
                        color=colour, capsize=3, label=f"measured {spec}")
        s = v.drop_duplicates("drop_height_mm")
        ax.errorbar(s.drop_height_mm, s.simulated, yerr=s.simulated_sd.fillna(0), fmt="s--", color="k", mfc="none",
                    capsize=3, label="DEM (pot)")
        ax.set_xlabel("drop height [mm]")
        ax.set_ylabel(label)
        ax.legend(fontsize=8)
    fig.suptitle("Calibrated model against the measurements")
    fig.tight_layout()
    save_figure(fig, out["validation"])
    plt.close(fig)

    obs = pd.read_csv(inp["val_observations"])
    first_seed = obs.seed.min()
    fig, ax = plt.subplots(figsize=(6, 4))
    for path in histories:
        run_id = Path(path).parent.name
        row = obs[obs.dem_run_id == run_id]
        if row.empty or row.seed.iloc[0] != first_seed:
            continue
        h = pd.read_csv(path)
        spec = row.specimen.iloc[0] if "specimen" in row.columns else "pot"
        label = f"{row.drop_height_mm.iloc[0]:g} mm" + ("" if spec == "pot" or pd.isna(spec) else f", {spec}")
        tcol = "t" if "t" in h.columns else h.columns[0]
        fcol = "plate_force" if "plate_force" in h.columns else h.columns[1]
        t0 = h[tcol][h[fcol].abs() > 0].min() if (h[fcol].abs() > 0).any() else 0.0
        ax.plot((h[tcol] - t0) * 1e3, h[fcol].abs(), label=label, ls="-" if label.endswith("mm") else "--")
    ax.set_xlabel("time from first contact [ms]")
    ax.set_ylabel("plate normal force [N]")
    ax.set_xlim(left=-0.5)
    ax.legend(fontsize=8)
    ax.set_title("Plate force histories (calibrated model)")
    fig.tight_layout()
    save_figure(fig, out["histories"])
    plt.close(fig)

    p = pd.read_csv(inp["particles"])
    fig = plt.figure(figsize=(5, 5))
    ax = fig.add_subplot(projection="3d")
    ax.scatter(p.x * 1e3, p.y * 1e3, p.z * 1e3, s=4, c=p.z, cmap="copper")
    ax.set_xlabel("x [mm]")
    ax.set_ylabel("y [mm]")
    ax.set_zlabel("z [mm]")
    ax.set_box_aspect((1, 1, 45 / 40))
    info = json.loads(Path(inp["pot_info"]).read_text())
    ax.set_title(f"pot: {info['n_particles']} spheres of {info['radius_mm']:g} mm, packing {info['packing_fraction']:.3f}",
                 fontsize=9)
    save_figure(fig, out["pot"])
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5.5, 4))
    rows = pd.DataFrame(info.get("bond_counts", []))
    if not rows.empty:
        ax.plot(rows.bond_radius_mm, rows.n_bonds, "o-", label="this pot")
    if info.get("paper_bonds"):
        ax.axhline(info["paper_bonds"], color="k", ls="--", label=f"paper ({info['paper_bonds']})")
    ax.set_xlabel("bond radius [mm] (paper scale)")
    ax.set_ylabel("bonds")
    ax.legend()
    ax.set_title("Bond count against bond radius")
    fig.tight_layout()
    save_figure(fig, out["bond_counts"])
    plt.close(fig)


def discrepancy_figures(residuals_csv, candidates_csv, verdict_json, validation_csv, out: dict):
    """The discrepancy stage's figures: force and residuals against height, residuals against each
    covariate, and the candidates' held-out evidence.  Every input is a file the workflow wrote."""
    import json

    from .io import save_figure

    r = pd.read_csv(residuals_csv)
    cand = pd.read_csv(candidates_csv)
    verdict = json.loads(open(verdict_json).read())
    val = pd.read_csv(validation_csv) if validation_csv else None
    h = r.drop_height_m * 1e3
    markers = {"pot": "o", "seedling": "s"}
    # 1. force by height: measured, calibrated DEM, recalibrated baseline, extended
    fig, ax = plt.subplots(1, 2, figsize=(11, 4.2))
    for spec, m in markers.items():
        sel = r.specimen == spec
        if not sel.any():
            continue
        ax[0].scatter(h[sel], r.force_N[sel], marker=m, s=14, alpha=0.5, label=f"measured {spec}")
        g = r[sel].groupby("drop_height_m").mean(numeric_only=True)
        ax[0].plot(g.index * 1e3, g.baseline_fit_N, "--", label=f"baseline (recalibrated), {spec}")
        ax[0].plot(g.index * 1e3, g.extended_fit_N, "-", label=f"extended ({verdict['cause']}), {spec}")
        ax[1].scatter(h[sel] + (3 if spec == "seedling" else -3), (r.force_N - r.baseline_heldout_height_N)[sel],
                      marker=m, s=14, alpha=0.6, label=f"baseline, {spec}")
        ax[1].scatter(h[sel] + (3 if spec == "seedling" else -3), (r.force_N - r.extended_heldout_height_N)[sel],
                      marker=m, s=14, alpha=0.6, facecolors="none", edgecolors="k", label=f"extended, {spec}")
    if val is not None and len(val):
        v = val[(val.observable == "impact_force_N") & (val.specimen == "pot")]
        ax[0].plot(v.drop_height_mm, v.simulated, "k:", marker="x", label="calibrated DEM (pot)")
    ax[0].set(xlabel="drop height (mm)", ylabel="impact force (N)", title="Force against drop height")
    ax[0].legend(fontsize=7)
    ax[1].axhline(0, color="grey", lw=0.8)
    ax[1].set(xlabel="drop height (mm)", ylabel="measured - held-out prediction (N)",
              title="Residuals at held-out heights (fitted to the others)")
    ax[1].legend(fontsize=7)
    save_figure(fig, out["by_height"])
    # 2. residuals against the covariates
    covs = [(c, lab) for c, lab in (("sheet_water_content_pct", "water content (%)"), ("sheet_order", "trial order"),
                                    ("sheet_pot_id", "pot"), ("sheet_contact_area_mm2", "contact area (mm^2)"),
                                    ("sheet_mean_pressure_kPa", "mean pressure (kPa)")) if c in r.columns]
    fig, axes = plt.subplots(1, max(len(covs), 1), figsize=(3.3 * max(len(covs), 1), 3.4), squeeze=False)
    rel = (r.force_N - r.baseline_fit_N) / r.baseline_fit_N * 100
    for ax, (c, lab) in zip(axes[0], covs):
        x = r[c]
        if x.dtype == object:
            codes, uniq = pd.factorize(x, sort=True)
            ax.scatter(codes, rel, s=10)
            ax.set_xticks(range(len(uniq)), uniq, rotation=90, fontsize=6)
        else:
            ax.scatter(x, rel, s=10)
        ax.axhline(0, color="grey", lw=0.8)
        ax.set(xlabel=lab, ylabel="baseline residual (%)")
    fig.suptitle("Residuals of the recalibrated baseline against each covariate", fontsize=9)
    save_figure(fig, out["covariates"])
    # 3. evidence per candidate
    c = cand[cand.candidate != "baseline"].sort_values("evidence_nats")
    fig, ax = plt.subplots(figsize=(6.5, 3.6))
    colors = ["tab:green" if (e >= verdict["rules"]["threshold_nats"] and ok) else "tab:grey"
              for e, ok in zip(c.evidence_nats, c.gof_pass)]
    ax.barh(c.candidate, c.evidence_nats.clip(lower=-20), color=colors)
    ax.axvline(verdict["rules"]["threshold_nats"], color="tab:red", ls="--", label="threshold")
    ax.axvline(0, color="k", lw=0.8)
    ax.set(xlabel="held-out evidence against the baseline (nats, after penalty)",
           title=f"Candidates: verdict {verdict['cause']}")
    ax.legend(fontsize=8)
    save_figure(fig, out["evidence"])


def edem_one_to_one(table: pd.DataFrame, scores: dict):
    """Our DEM against EDEM at the paper's published points (edem_reproduction.csv), 1:1 line and
    the +-15 % band of the held-out goal; Table 4 (where settings are identified) apart from Tables 6, 8."""
    fig, ax = plt.subplots(figsize=(5.2, 4.8))
    styles = {"table4": ("o", "Table 4 (Plackett-Burman)"), "table6": ("s", "Table 6 (steepest ascent)"),
              "table8": ("^", "Table 8 (Box-Behnken)")}
    for name, (marker, label) in styles.items():
        t = table[table.table == name]
        if len(t):
            ax.errorbar(t.edem_N, t.ours_N, yerr=t.ours_sd_N.fillna(0.0), fmt=marker, ms=5, capsize=2,
                        label=label)
    hi = 1.1 * float(max(table.edem_N.max(), table.ours_N.max()))
    line = np.array([0.0, hi])
    ax.plot(line, line, "k-", lw=1, label="1:1")
    ax.fill_between(line, line * np.exp(-0.15), line * np.exp(0.15), color="0.85", zorder=0,
                    label="within 15 % (log ratio 0.15)")
    ax.set_xlim(0, hi)
    ax.set_ylim(0, hi)
    ax.set_xlabel("EDEM impact force (paper) [N]")
    ax.set_ylabel("our DEM impact force [N]")
    ax.set_title(f"RMS log ratio: Table 4 {scores['rms_log_ratio_table4']:.2f}, "
                 f"Tables 6+8 {scores['rms_log_ratio_tables6_8']:.2f}", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    return fig
