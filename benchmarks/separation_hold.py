"""How long a drop must run on after the pot leaves the plate (``run_drop``'s ``separation_hold``):
read from a study's own drops.

    .venv/bin/python benchmarks/separation_hold.py results [--holds 0.25,0.5,1]

For every run under RESULTS/dem/runs it finds the first history row after the first contact with no
plate contact (the separation) and then
  * whether any later row has a plate contact again (a re-contact inside the hold that run had), and
  * whether, at the run's end, a sphere was heading for the plate (would reach it within
    ``SEPARATION_LOOKAHEAD`` at its velocity: the drop's rule for holding on longer), and
  * the restitution that a shorter hold would have given: the ballistic apex of the centre of mass,
    com_z + com_vz^2 / (2 g), at the first row the given time after the separation, against the run's
    own restitution (read at the end of its hold); a hold as long as the run's own, or longer, is skipped.
After the separation only gravity acts on the pot's centre of mass (its spheres' bond and contact
forces cancel in pairs), so the two agree to round-off unless the pot touches the plate again in
between.  Prints one JSON line per hold and a last line with the count of re-contacts (the history rows
hold 10 significant digits, so agreement reads as about 1e-8).  The shorter default hold (0.5 ms since
2026-12-21, ``potcal.model.drop.SEPARATION_HOLD``) was chosen on a study run with the 2 ms one:
benchmarks/results/separation_hold.json (``--json``).
"""
import argparse
import json
import math
from pathlib import Path

import numpy as np
import pandas as pd

from potcal.model.drop import GRAVITY, SEPARATION_LOOKAHEAD, heading_for_plate


def run_figures(run_dir, holds):
    s = json.loads((run_dir / "summary.json").read_text())
    h = pd.read_csv(run_dir / "force_history.csv")
    on = h["n_plate_contacts"].to_numpy() > 0
    t = h["t"].to_numpy()
    touched = np.nonzero(on)[0]
    if not touched.size or not s.get("separated"):
        return None
    left = np.nonzero(~on[touched[0]:])[0]
    sep = touched[0] + int(left[0])
    recontact = bool(on[sep:].any())
    com_touch = float(h["com_z"].iloc[0]) - s["start_gap_mm"] * 1e-3
    height = s["drop_height_mm"] * 1e-3
    out = {"run": run_dir.name, "held_s": float(t[-1] - t[sep]), "recontact": recontact}
    final = pd.read_csv(run_dir / "final_particles.csv")
    out["heading_at_end"] = heading_for_plate(final["z"].to_numpy(), final["vz"].to_numpy(),
                                              final["radius"].to_numpy(), SEPARATION_LOOKAHEAD)
    for hold in holds:
        k = int(np.searchsorted(t, t[sep] + hold))
        if k >= len(t) - 1:   # the run stopped before (the last row is its own restitution's)
            out[hold] = None
            continue
        apex = float(h["com_z"].iloc[k]) + float(h["com_vz"].iloc[k]) ** 2 / (2 * GRAVITY)
        e = math.sqrt(max(apex - com_touch, 0.0) / height)
        out[hold] = abs(e / s["restitution"] - 1.0) if s["restitution"] else abs(e)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("results", type=Path)
    ap.add_argument("--holds", default="0.25,0.5,1", help="holds to try, ms (comma-separated)")
    ap.add_argument("--json", type=Path, help="also write the figures to this file")
    a = ap.parse_args()
    holds = [float(v) * 1e-3 for v in a.holds.split(",")]
    runs = sorted(p for p in (a.results / "dem" / "runs").iterdir() if (p / "summary.json").exists())
    rows = [r for r in (run_figures(p, holds) for p in runs) if r is not None]
    if not rows:
        raise SystemExit(f"{a.results}/dem/runs: no separated drop to read")
    out = {"results": str(a.results), "holds": []}
    for hold in holds:
        diffs = [r[hold] for r in rows if r[hold] is not None]
        entry = {"hold_ms": hold * 1e3, "runs": len(diffs),
                 "max_relative_restitution_difference": max(diffs) if diffs else None}
        out["holds"].append(entry)
        print(json.dumps(entry))
    out.update({"runs": len(rows), "recontacts_within_hold": sum(r["recontact"] for r in rows),
                "heading_for_plate_at_the_end": sum(r["heading_at_end"] for r in rows),
                "shortest_hold_run_s": min(r["held_s"] for r in rows)})
    if not any(e["runs"] for e in out["holds"]):
        print(f"note: every run stopped within {max(holds) * 1e3:g} ms of its separation; only the re-contact "
              "count below says something (a study run with a longer hold, e.g. `potcal drop "
              "--separation-hold-ms 2`, tests the shorter ones)")
    print(json.dumps({k: out[k] for k in ("runs", "recontacts_within_hold", "heading_for_plate_at_the_end",
                                          "shortest_hold_run_s")}))
    if a.json:
        a.json.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
