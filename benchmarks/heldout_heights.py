"""Held-out heights: how well models fitted at 350 mm predict the pot forces at the other measured heights.

    .venv/bin/python benchmarks/heldout_heights.py BASELINE.json MODEL.json [...] [--reading stored_N]
        [--fitted-height-mm 350 [50 ...]]

Reads the outputs of ``peak_reading_by_height.py`` (one per model, the first the baseline) and prints, per
model, the reading at each height against the measured pot force, the log ratio at each height not in
--fitted-height-mm (the heights no model was fitted to: name every height any of them was fitted at), their RMS, and the gain: the baseline's RMS
over the model's (above 1: the model predicts the held-out heights better); and the restitution per height.
Nothing is run.
"""
import argparse
import json
import math
from pathlib import Path


def heldout(rows, reading, fitted):
    """(log ratios at the held-out heights, their RMS)."""
    logs = {r["drop_height_mm"]: math.log(r[reading] / r["measured_N"]) for r in rows
            if r["drop_height_mm"] not in fitted}
    return logs, math.sqrt(sum(v * v for v in logs.values()) / len(logs))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("results", nargs="+", help="peak_reading_by_height JSON files, the baseline first")
    ap.add_argument("--reading", default="stored_N", help="which reading is the model's force")
    ap.add_argument("--fitted-height-mm", type=float, nargs="+", default=[350.0],
                    help="the heights left out of the score (those any of the models was fitted at)")
    a = ap.parse_args()
    base = None
    for path in a.results:
        res = json.loads(Path(path).read_text())
        logs, rms = heldout(res["rows"], a.reading, a.fitted_height_mm)
        base = rms if base is None else base
        print(Path(path).name)
        for r in res["rows"]:
            h = r["drop_height_mm"]
            tag = "not scored" if h in a.fitted_height_mm else f"log ratio {logs[h]:+.3f}"
            print(f"  {h:5.0f} mm  model {r[a.reading]:6.3f} N  measured {r['measured_N']:5.2f} N  ({tag})  "
                  f"e {r['restitution'] if r['restitution'] is None else round(r['restitution'], 3)}")
        print(f"  held-out RMS log ratio {rms:.3f}; gain over the baseline {base / rms:.3f}")


if __name__ == "__main__":
    main()
