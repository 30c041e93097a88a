"""The evidence: per-trial forces and rebounds from the sheets, with their provenance (measured, summary, reconstructed)."""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from ..errors import InputError


PROVENANCE_FILE = "provenance.csv"
STATUSES = ("measured", "summary", "reconstructed")


def load_provenance(raw_dir):
    """{(sheet, column): status}.  No file: every column is measured (the user's own sheets).

    status: measured (per-trial values are measurements), summary (only the per-condition mean
    is published: the trial values are placed around it), reconstructed (invented)."""
    path = Path(raw_dir) / PROVENANCE_FILE
    if not path.exists():
        return {}
    try:
        df = pd.read_csv(path, dtype=str, keep_default_na=False)
    except (OSError, pd.errors.ParserError) as exc:
        raise InputError(path, "a readable CSV with columns sheet, column, status, note", got=str(exc)) from None
    for col in ("sheet", "column", "status"):
        if col not in df.columns:
            raise InputError(path, "columns sheet, column, status, note", column=col, got="missing")
    out = {}
    known = provenance_columns()
    for i, r in df.iterrows():
        if r.sheet not in known:
            raise InputError(path, "a sheet file name: " + ", ".join(known), line=i + 2, column="sheet", got=r.sheet)
        if r.column not in known[r.sheet]:
            near = difflib.get_close_matches(r.column, known[r.sheet], n=1, cutoff=0.6)
            raise InputError(path, f"a column of {r.sheet}: " + ", ".join(known[r.sheet]), line=i + 2,
                             column="column", got=r.column + (f" (did you mean '{near[0]}'?)" if near else ""))
        if r.status not in STATUSES:
            raise InputError(path, "one of " + ", ".join(STATUSES), line=i + 2, column="status", got=r.status)
        out[(r.sheet, r.column)] = r.status
    return out


# quantities derived from a sheet's columns whose provenance can be stated too
DERIVED_COLUMNS = {"impacts.csv": ("impact_force_N",)}


def provenance_columns() -> dict:
    """{sheet file: the column names provenance.csv may name}: each sheet's columns, optional columns and
    derived quantities.  A name not among them (a typo) would otherwise leave that column 'measured'."""
    from ..sheets import SHEETS
    return {s.filename: tuple(c.name for c in s.columns + s.optional) + DERIVED_COLUMNS.get(s.filename, ())
            for s in SHEETS.values()}


def status(prov, sheet, column):
    return prov.get((sheet, column), "measured")


@dataclass
class Observations:
    trials: pd.DataFrame        # specimen, drop_height_m, force_N, water_content_pct, order_frac, group
    rebounds: pd.DataFrame      # drop_height_m, restitution
    pot_mass_kg: float
    sigma_force: float | None   # fixed log scatter of a trial (None: fitted)
    sigma_restitution: float | None
    use_order: bool
    use_water: bool
    water_range_pct: float
    notes: list = field(default_factory=list)


def observations(sheets, raw_dir, assumed_trial_cv=0.056):
    """Observations from validated sheets (dict of DataFrames from potcal.sheets.read_raw_dir)."""
    prov = load_provenance(raw_dir)
    imp = sheets["impacts"].copy()
    imp["force_N"] = imp.mean_pressure_kPa * imp.contact_area_mm2 * 1e-3
    notes = []
    force_status = status(prov, "impacts.csv", "impact_force_N")
    sigma_f = None
    t = pd.DataFrame({"specimen": imp.specimen.values, "drop_height_m": imp.drop_height_mm.values * 1e-3,
                      "force_N": imp.force_N.values})
    if force_status != "measured":
        # only the condition means are evidence: replace the trials by their means, scatter assumed
        t["force_N"] = t.groupby(["specimen", "drop_height_m"]).force_N.transform(lambda s: math.exp(np.log(s).mean()))
        sigma_f = math.sqrt(math.log1p(assumed_trial_cv ** 2))
        notes.append(f"impacts.csv forces are {force_status}: only the per-condition means are used, with an "
                     f"assumed trial scatter of CV {assumed_trial_cv:.3f}; within-height scatter is not evidence.")
    use_water = "water_content_pct" in imp and status(prov, "impacts.csv", "water_content_pct") == "measured" \
        and force_status == "measured"
    use_order = "order" in imp and status(prov, "impacts.csv", "order") == "measured" and force_status == "measured"
    for col, used in (("water_content_pct", use_water), ("order", use_order)):
        if col in imp and not used:
            notes.append(f"impacts.csv column {col} is not used as evidence "
                         f"({status(prov, 'impacts.csv', col)}).")
        elif col not in imp:
            notes.append(f"impacts.csv has no column {col}: its candidate cannot be tested.")
    t["water_content_pct"] = imp.water_content_pct.values if use_water else np.nan
    if use_order:
        o = imp.order.values.astype(float)
        t["order_frac"] = (o - o.min()) / max(o.max() - o.min(), 1.0)
    else:
        t["order_frac"] = np.nan
    t["group"] = t.specimen + "@" + (t.drop_height_m * 1e3).round(1).astype(str)
    for col in ("pot_id", "mean_pressure_kPa", "contact_area_mm2", "order", "water_content_pct", "trial"):
        if col in imp:
            t["sheet_" + col] = imp[col].values
    b = sheets["bounce"]
    b = b[b.pair == "pot-steel"]
    rb = pd.DataFrame({"drop_height_m": b.drop_height_mm.values * 1e-3,
                       "restitution": np.sqrt(b.rebound_height_mm.values / b.drop_height_mm.values)})
    rb = rb[rb.restitution > 0].reset_index(drop=True)
    sigma_e = None
    if status(prov, "bounce.csv", "rebound_height_mm") != "measured" and len(rb):
        rb["restitution"] = rb.groupby("drop_height_m").restitution.transform(lambda s: math.exp(np.log(s).mean()))
        sigma_e = 0.5 * math.sqrt(math.log1p(assumed_trial_cv ** 2))
        notes.append("bounce.csv rebounds are summary values: only the per-height mean restitution is used.")
    pots = sheets["pots"]
    wr = float(np.ptp(t.water_content_pct)) if use_water else 0.0
    return Observations(t.reset_index(drop=True), rb, float(pots.wet_mass_g.mean() * 1e-3), sigma_f, sigma_e,
                        use_order, use_water, wr, notes)


