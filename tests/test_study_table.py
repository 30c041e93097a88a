"""The README's table of what the study reaches (potcal.study_table): built from a run's outputs, and the
README's copy checked against the run summary the repository keeps (so the two cannot drift)."""
import json
from pathlib import Path

import pandas as pd
import pytest

from potcal import study_table

ROOT = Path(__file__).resolve().parents[1]


def _results(tmp_path, simulated_50=2.62):
    t = tmp_path / "dem" / "tables"
    t.mkdir(parents=True)
    pd.DataFrame([
        {"observable": "impact_force_N", "specimen": "pot", "drop_height_mm": 50.0, "measured": 3.95,
         "measured_sd": 0.384, "measured_n": 5, "simulated": simulated_50, "relative_error_pct":
         100 * (simulated_50 / 3.95 - 1), "simulated_as": "pot", "verification": False},
        {"observable": "impact_force_N", "specimen": "pot", "drop_height_mm": 350.0, "measured": 6.84,
         "measured_sd": 0.407, "measured_n": 5, "simulated": 6.85, "relative_error_pct": 0.15,
         "simulated_as": "pot", "verification": True},
        {"observable": "impact_force_N", "specimen": "seedling", "drop_height_mm": 50.0, "measured": 4.63,
         "measured_sd": 0.21, "measured_n": 5, "simulated": 2.62, "relative_error_pct": -43.4,
         "simulated_as": "pot", "verification": False},
    ]).to_csv(t / "validation.csv", index=False)
    (tmp_path / "discrepancy" / "dem").mkdir(parents=True)
    (tmp_path / "discrepancy" / "verdict.json").write_text(json.dumps({"cause": "unexplained",
                                                                      "closest_candidate": "sensor_saturation"}))
    (tmp_path / "discrepancy" / "dem" / "verdict.json").write_text(json.dumps(
        {"verdict": "named", "cause": "plate_yield_pressure", "nearest": "plate_yield_pressure", "theta": 0.5}))
    return tmp_path


def test_the_table_says_what_holds_where(tmp_path):
    s = study_table.study_summary(_results(tmp_path))
    table = study_table.render(s, {"wall_s": 660.0, "machine": "2 cores"})
    lines = table.splitlines()
    assert lines[2].startswith("| validation: pot force at 50 mm | 3.95 N (3.47-4.43) | 2.62 N | -33.7 %, outside")
    assert lines[3].startswith("| verification: pot force at 350 mm") and "inside the 95 % interval" in lines[3]
    assert "(simulated as the bare pot)" in lines[4]
    assert "named: plate_yield_pressure" in table and "unexplained (closest: sensor_saturation)" in table
    assert lines[-1].endswith("| 11 min | |")
    # a simulated value inside the measured interval is said to be
    inside = study_table.render(study_table.study_summary(_results(tmp_path / "b", simulated_50=3.9)))
    assert "| validation: pot force at 50 mm | 3.95 N (3.47-4.43) | 3.90 N | -1.3 %, inside" in inside


def test_the_readme_block_is_replaced_and_read_back():
    text = f"intro\n{study_table.BEGIN}\nold\n{study_table.END}\nafter\n"
    new = study_table.replace_block(text, "| a |")
    assert new == f"intro\n{study_table.BEGIN}\n| a |\n{study_table.END}\nafter\n"
    assert study_table.block(new) == "| a |"
    with pytest.raises(ValueError):
        study_table.replace_block("no markers", "| a |")


def test_the_readme_shows_the_table_of_the_kept_run_summary():
    """README.md's table is the one rendered from benchmarks/results/study_summary.json (a copy of command 1's
    results/study_summary.json) and benchmarks/results/command1_time.json; rewrite it with
    python -m potcal.study_table README.md results/study_summary.json benchmarks/results/command1_time.json --write"""
    summary = ROOT / "benchmarks" / "results" / "study_summary.json"
    timing = ROOT / "benchmarks" / "results" / "command1_time.json"
    assert study_table.main([str(ROOT / "README.md"), str(summary), str(timing), "--check"]) == 0
