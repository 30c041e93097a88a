"""Side-by-side comparison of the paper's printed tables with ours, cell by cell, at printed precision."""

from __future__ import annotations

from decimal import Decimal
from pathlib import Path

import numpy as np
import pandas as pd


def printed_decimals(text: str) -> int:
    text = str(text).strip().lstrip("<>")
    if "e" in text.lower():
        return 6
    d = Decimal(text)
    return max(-d.as_tuple().exponent, 0)


def parse_printed(text):
    """'0.0002' -> (0.0002, 4, '='); '<0.0001' -> (0.0001, 4, '<'); '' -> None."""
    if text is None or (isinstance(text, float) and np.isnan(text)) or str(text).strip() == "":
        return None
    s = str(text).strip()
    rel = "<" if s.startswith("<") else ">" if s.startswith(">") else "="
    return float(s.lstrip("<>")), printed_decimals(s), rel


def compare_cell(table, row, column, paper_text, ours) -> dict:
    parsed = parse_printed(paper_text)
    if parsed is None:
        return None
    value, dec, rel = parsed
    tol = 0.5 * 10.0 ** (-dec)
    ours = float(ours)
    if rel == "<":
        agrees = ours < value
    elif rel == ">":
        agrees = ours > value
    else:
        agrees = abs(round(ours, dec) - value) <= tol * 1.0001
    return {"table": table, "row": row, "column": column, "paper": str(paper_text).strip(), "ours": ours,
            "ours_rounded": round(ours, dec), "difference": ours - value, "printed_decimals": dec,
            "agrees_at_printed_precision": bool(agrees)}


def compare_frame(table_name, paper: pd.DataFrame, ours: pd.DataFrame, key: str, columns) -> pd.DataFrame:
    """Compare the named columns of two frames joined on ``key``; paper cells are kept as printed text."""
    ours = ours.set_index(key)
    rows = []
    for _, prow in paper.iterrows():
        k = prow[key]
        for c in columns:
            if k not in ours.index or c not in ours.columns:
                continue
            r = compare_cell(table_name, k, c, prow[c], ours.loc[k, c])
            if r:
                rows.append(r)
    return pd.DataFrame(rows)


def read_paper_text(path) -> pd.DataFrame:
    return pd.read_csv(Path(path), dtype=str, keep_default_na=False)
