"""The virtual mat's readings of the DEM candidate stage (issue 36), on a finished default study, on demand:
the saturation and sensel-area readings with their exact early stop (potcal.discrepancy.dem_candidates.
clipped_peak_force) against the sensor read in full on the scaled record (read_sensor), and the time of each
measurement candidate's design at 17 and 9 points on the validation runs' stored contacts of packing 1.

    .venv/bin/python benchmarks/discrepancy/mat_readings.py [RESULTS]

Writes benchmarks/discrepancy/results/mat_readings.json (the worst relative difference, the seconds, the
machine)."""
import glob
import json
import os
import platform
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def main(argv=None):
    from potcal.discrepancy import dem_candidates as dc
    from potcal.model.sensor import SensorSpec, load_contacts, read_sensor

    results = Path((argv or sys.argv[1:] or ["results"])[0])
    runs = {}
    for p in glob.glob(str(results / "dem" / "runs" / "*-s1" / "summary.json")):
        s = json.loads(Path(p).read_text())
        if s.get("stage") == "val" and s.get("specimen", "pot") == "pot" and not s.get("added_mass_g"):
            runs[float(s["drop_height_mm"])] = (load_contacts(Path(p).parent / "plate_contacts.npz"),
                                                s["impact_force_N"])
    if not runs:
        sys.exit(f"{results}/dem/runs: no validation run of the pot on packing 1 (run the default study first)")
    worst = 0.0
    for spec in (SensorSpec(saturation=0.02e6), SensorSpec(saturation=0.05e6), SensorSpec(saturation=0.179e6),
                 SensorSpec(sensels_per_cm2=1.0), SensorSpec(sensels_per_cm2=10.0, saturation=0.03e6),
                 SensorSpec(saturation=0.04e6, levels=255, noise_threshold=2e3)):
        for c, _ in runs.values():
            for level in (0.5, 1.0, 1.9):
                full = read_sensor(dc.scaled_contacts(c, level), scan_rate=1e5, spec=spec).force.max()
                worst = max(worst, abs(dc.clipped_peak_force(c, spec, level) / full - 1.0))
    contacts = {h: c for h, (c, _) in runs.items()}
    forces = {h: f for h, (_, f) in runs.items()}
    seconds = {}
    for n in (17, 9):
        for cand in dc.CANDIDATES:
            if cand.kind != "measurement":
                continue
            dc._FRAMES.clear()
            t = time.perf_counter()
            dc.measurement_points(cand, cand.grid(n), contacts, max(contacts), forces[max(contacts)], forces,
                                  with_scatter=False)
            seconds[f"{cand.name}, {n} points"] = round(time.perf_counter() - t, 2)
    report = {"worst_relative_difference": worst, "seconds": seconds, "heights_mm": sorted(contacts),
              "machine": f"{platform.machine()}, {os.cpu_count()} cores"}
    out = ROOT / "benchmarks" / "discrepancy" / "results" / "mat_readings.json"
    out.write_text(json.dumps(report, indent=1) + "\n")
    print(json.dumps(report, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
