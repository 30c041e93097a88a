"""What the default study reaches, as one table built from a run's outputs (issue 37): so that the README's
table cannot drift from what the workflow computes.

:func:`study_summary` reads a results folder (DEM mode) into one JSON-able dict; the workflow writes it to
``results/study_summary.json`` (rule ``study_summary``).  :func:`render` makes the Markdown table from it
(and, where given, the measured time of command 1).  The README holds the rendered table between the lines
``<!-- study-table:begin -->`` and ``<!-- study-table:end -->``; ``python -m potcal.study_table --check
README.md SUMMARY [TIME]`` says whether it is the table of that summary (exit 1 where not), and
``--write`` puts it there.  The repository keeps the summary and time its README shows in
``benchmarks/results/`` (a test checks the README against them).
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import pandas as pd

BEGIN, END = "<!-- study-table:begin -->", "<!-- study-table:end -->"


def _interval(row):
    """The measured mean's 95 % interval (Student t over the trials)."""
    from scipy import stats
    n = int(row["measured_n"])
    half = stats.t.ppf(0.975, n - 1) * float(row["measured_sd"]) / math.sqrt(n) if n > 1 else float("nan")
    return float(row["measured"]) - half, float(row["measured"]) + half


def study_summary(results_dir) -> dict:
    """The numbers the README's table shows, from a DEM-mode results folder."""
    r = Path(results_dir)
    val = pd.read_csv(r / "dem" / "tables" / "validation.csv")
    rows = []
    for _, v in val.iterrows():
        lo, hi = _interval(v)
        rows.append({"observable": v["observable"], "specimen": v["specimen"],
                     "drop_height_mm": float(v["drop_height_mm"]), "measured": float(v["measured"]),
                     "measured_interval_95": [lo, hi], "simulated": float(v["simulated"]),
                     "relative_error_pct": float(v["relative_error_pct"]), "verification": bool(v["verification"]),
                     "simulated_as": str(v.get("simulated_as", v["specimen"])),
                     "inside_interval": bool(lo <= float(v["simulated"]) <= hi)})
    out = {"validation": rows}
    edem = r / "dem" / "tables" / "edem_reproduction.json"
    if edem.exists():
        e = json.loads(edem.read_text())
        out["edem"] = {"n_points": e["n_points"], "rms_log_ratio_table4": e["rms_log_ratio_table4"],
                       "rms_log_ratio_tables6_8": e["rms_log_ratio_tables6_8"]}
    emulator = r / "discrepancy" / "verdict.json"
    if emulator.exists():
        v = json.loads(emulator.read_text())
        out["emulator_verdict"] = {"cause": v["cause"], "closest_candidate": v.get("closest_candidate")}
    dem = r / "discrepancy" / "dem" / "verdict.json"
    if dem.exists():
        v = json.loads(dem.read_text())
        out["dem_verdict"] = {"verdict": v["verdict"], "cause": v["cause"], "nearest": v.get("nearest"),
                              "theta": v.get("theta"), "theta_bound": v.get("theta_bound"),
                              "nearest_implausible": v.get("nearest_implausible")}
    return out


def _pct(x):
    return f"{x:+.1f} %"


def render(summary: dict, timing: dict | None = None) -> str:
    """The Markdown table of :func:`study_summary`'s dict (and of ``timing``: {"wall_s", "machine"})."""
    lines = ["| what | measured | ours | error |", "|---|---|---|---|"]
    for v in summary["validation"]:
        if v["observable"] == "impact_force_N":
            what = ("verification: " if v["verification"] else "validation: ") + \
                f"{v['specimen']} force at {v['drop_height_mm']:g} mm"
        else:   # the rebound the bonds' unloading ratio u is fitted to
            what = f"calibrated (u): {v['specimen']} restitution at {v['drop_height_mm']:g} mm"
        unit = " N" if v["observable"] == "impact_force_N" else ""
        lo, hi = v["measured_interval_95"]
        digits = 2 if unit else 3
        inside = "inside" if v["inside_interval"] else "outside"
        if v.get("simulated_as", v["specimen"]) != v["specimen"]:
            what += f" (simulated as the bare {v['simulated_as']})"
        lines.append(f"| {what} | {v['measured']:.{digits}f}{unit} ({lo:.{digits}f}-{hi:.{digits}f}) | "
                     f"{v['simulated']:.{digits}f}{unit} | {_pct(v['relative_error_pct'])}, {inside} the 95 % interval |")
    if "edem" in summary:
        e = summary["edem"]
        lines.append(f"| EDEM's {e['n_points']} published points: RMS of ln(ours/EDEM), Table 4 / Tables 6-8 | | "
                     f"{e['rms_log_ratio_table4']:.3f} / {e['rms_log_ratio_tables6_8']:.3f} | |")
    if "emulator_verdict" in summary:
        v = summary["emulator_verdict"]
        lines.append(f"| discrepancy, on the one-contact emulator | | {v['cause']} (closest: {v['closest_candidate']}) | |")
    if "dem_verdict" in summary:
        v = summary["dem_verdict"]
        if v["verdict"] == "named":
            text = f"named: {v['cause']}"
            bound = v.get("theta_bound")
            if isinstance(bound, list) and len(bound) == 2 and not isinstance(bound[0], list):
                # a fit on a flat end of the range: the mechanism acts alike anywhere in the bound
                text += f" (its parameter anywhere from {bound[0]:.3g} to {bound[1]:.3g}, the range's edge)"
            elif isinstance(v.get("theta"), (int, float)):
                text += f" (its parameter at {v['theta']:.3g})"
            elif isinstance(v.get("theta"), list):    # a pair: each parameter, or its bound
                bounds = bound if isinstance(bound, list) else [None] * len(v["theta"])
                text += " (its parameters at " + " and ".join(
                    f"{b[0]:.3g} to {b[1]:.3g}, the range's edge" if b else f"{t:.3g}"
                    for t, b in zip(v["theta"], bounds)) + ")"
        else:
            text = f"{v['verdict']} (nearest: {v['nearest']}" + (
                ", only at the edge of its physical range)" if v.get("nearest_implausible") else ")")
        lines.append(f"| discrepancy, candidates run in the DEM | | {text} | |")
    if timing:
        lines.append(f"| command 1 in a fresh clone ({timing['machine']}), set-up included | | "
                     f"{timing['wall_s'] / 60:.0f} min | |")
    return "\n".join(lines)


def replace_block(text: str, table: str) -> str:
    """``text`` with the lines between the markers replaced by ``table``; ValueError without the markers."""
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        raise ValueError(f"expected one {BEGIN} line before one {END} line")
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    return f"{head}{BEGIN}\n{table}\n{END}{tail}"


def block(text: str) -> str:
    """The table between the markers."""
    return text.split(BEGIN, 1)[1].split(END, 1)[0].strip("\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m potcal.study_table", description=__doc__.split("\n\n")[0])
    ap.add_argument("readme", help="the README holding the table between the markers")
    ap.add_argument("summary", help="a study_summary.json, or a results folder")
    ap.add_argument("timing", nargs="?", help="a JSON with wall_s and machine (command 1's measured time)")
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", action="store_true", help="exit 1 where the README's table is not this one")
    mode.add_argument("--write", action="store_true", help="write this table into the README")
    a = ap.parse_args(argv)
    p = Path(a.summary)
    summary = study_summary(p) if p.is_dir() else json.loads(p.read_text())
    timing = json.loads(Path(a.timing).read_text()) if a.timing else None
    table = render(summary, timing)
    text = Path(a.readme).read_text()
    if a.write:
        Path(a.readme).write_text(replace_block(text, table))
        return 0
    if block(text) != table:
        print(f"{a.readme}: the study table differs from the one {a.summary} gives:\n{table}", file=sys.stderr)
        return 1
    print(f"{a.readme}: the study table is {a.summary}'s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
