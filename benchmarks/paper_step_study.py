"""The default study at the paper's time step (1 % of the Rayleigh step) beside the same study at the step
chosen by convergence (docs/timestep.md): the optimum, the verification, the validation table and the EDEM
scores of each, and their differences.

    .venv/bin/snakemake --cores 2 --config results_dir=results_1pct 'dem={rayleigh_fraction: 0.01}' \\
        'discrepancy={dem_candidates: false}'                     # about 30 min on 2 cores
    .venv/bin/python benchmarks/paper_step_study.py results results_1pct

Writes benchmarks/results/study_at_paper_step.json and prints it.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import pandas as pd

ROOT = Path(__file__).resolve().parents[1]


def read(results) -> dict:
    r = Path(results)
    opt = pd.read_csv(r / "dem" / "tables" / "optimum.csv").iloc[0]
    val = pd.read_csv(r / "dem" / "tables" / "validation.csv")
    edem = json.loads((r / "dem" / "tables" / "edem_reproduction.json").read_text())
    return {"optimum": {"X9": float(opt["X9"]), "X11": float(opt["X11"])},
            "validation": {f"{v.observable} {v.specimen} {v.drop_height_mm:g} mm": {
                "simulated": float(v.simulated), "relative_error_pct": float(v.relative_error_pct)}
                for v in val.itertuples()},
            "edem": {k: float(edem[k]) for k in ("rms_log_ratio_table4", "rms_log_ratio_tables6_8")}}


def compare(ours: dict, paper_step: dict) -> dict:
    val = {k: {"ours": ours["validation"][k]["simulated"], "paper_step": v["simulated"],
               "relative_difference": ours["validation"][k]["simulated"] / v["simulated"] - 1.0,
               "error_pct_ours": ours["validation"][k]["relative_error_pct"],
               "error_pct_paper_step": v["relative_error_pct"]}
           for k, v in paper_step["validation"].items() if k in ours["validation"]}
    return {"optimum": {k: {"ours": ours["optimum"][k], "paper_step": paper_step["optimum"][k],
                            "relative_difference": ours["optimum"][k] / paper_step["optimum"][k] - 1.0}
                        for k in ours["optimum"]},
            "validation": val,
            "largest_validation_difference": max(abs(v["relative_difference"]) for v in val.values()),
            "edem": {k: {"ours": ours["edem"][k], "paper_step": paper_step["edem"][k]} for k in ours["edem"]}}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("ours", help="the default study's results folder")
    ap.add_argument("paper_step", help="the same study's results at rayleigh_fraction 0.01")
    a = ap.parse_args(argv)
    out = compare(read(a.ours), read(a.paper_step))
    (ROOT / "benchmarks" / "results" / "study_at_paper_step.json").write_text(json.dumps(out, indent=1) + "\n")
    print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
