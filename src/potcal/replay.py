"""Replay mode: the responses of each design point come from the paper's Tables 4, 6 and 8.

Each design point is matched to the paper's row by its coded levels (screening, Box-Behnken) or by its
step number (steepest ascent), never by position, so a design generated here that differs from the
paper's is detected instead of silently paired with the wrong response.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

PAPER_FILES = {
    "pb": "table4_pb_design_results.csv",
    "sa": "table6_steepest_ascent.csv",
    "bbd": "table8_bbd_design_results.csv",
}


def replay_response(design: pd.DataFrame, run_id: str, stage: str, table_csv) -> dict:
    """The paper's response for one design row, with the paper row it came from (``table_csv``: the paper's
    table for this stage, see ``PAPER_FILES``)."""
    table = pd.read_csv(table_csv)
    idx = design.index[design.run_id == run_id]
    if len(idx) != 1:
        raise KeyError(f"run id {run_id} is not in the {stage} design")
    i = idx[0]
    row = design.loc[i]
    coded_cols = [c for c in design.columns if c.endswith("_coded")]
    symbols = [c[: -len("_coded")] for c in coded_cols]
    if stage == "sa":
        match = table[table.step == int(row["step"])]
        if match.empty:
            raise KeyError(f"the paper's Table 6 has no step {int(row['step'])}")
        prow = match.iloc[0]
        paper_levels = {"X5": prow.X5, "X9": prow.X9_MN_per_m3, "X11": prow.X11_mm}
        return {"impact_force_N": float(prow.impact_force_N), "source": f"Table 6 step {int(prow.step)}",
                "paper_levels": {k: float(v) for k, v in paper_levels.items() if k in symbols}}
    missing = [s for s in symbols if s not in table.columns]
    if missing:
        raise KeyError(f"the paper's table for {stage} has no factor {missing}: replay needs the paper's factors")
    coded = np.rint(design[coded_cols].to_numpy(float)).astype(int)
    target = tuple(int(v) for v in coded[list(design.index).index(i)])   # plain ints: the message prints them
    # occurrence of this coded point among earlier rows of our design (centre points repeat)
    occurrence = sum(1 for k in range(list(design.index).index(i)) if tuple(coded[k]) == target)
    paper_coded = table[symbols].to_numpy(int)
    hits = [k for k in range(len(table)) if tuple(paper_coded[k]) == target]
    if occurrence >= len(hits):
        raise KeyError(f"the paper's table for {stage} has no (further) run at coded levels {target}")
    prow = table.iloc[hits[occurrence]]
    return {"impact_force_N": float(prow.impact_force_N), "source": f"{PAPER_FILES[stage]} run {int(prow.run)}"}
