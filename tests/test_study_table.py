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


def _with_edem(tmp_path):
    r = _results(tmp_path)
    (r / "dem" / "tables" / "edem_reproduction.json").write_text(json.dumps(
        {"n_points": 35, "rms_log_ratio_table4": 0.3304, "rms_log_ratio_tables6_8": 0.5061, "other": 1}))
    return r


def test_the_summary_holds_what_the_table_shows(tmp_path):
    s = study_table.study_summary(_with_edem(tmp_path))
    assert s["edem"] == {"n_points": 35, "rms_log_ratio_table4": 0.3304, "rms_log_ratio_tables6_8": 0.5061}
    assert s["emulator_verdict"] == {"cause": "unexplained", "closest_candidate": "sensor_saturation"}
    assert s["dem_verdict"] == {"verdict": "named", "cause": "plate_yield_pressure", "nearest": "plate_yield_pressure",
                                "theta": 0.5, "theta_bound": None, "nearest_implausible": None}
    v = s["validation"]
    assert [r["specimen"] for r in v] == ["pot", "pot", "seedling"]
    assert v[0]["measured"] == 3.95 and v[0]["simulated"] == 2.62 and v[0]["drop_height_mm"] == 50.0
    assert v[0]["measured_interval_95"] == pytest.approx([3.95 - 2.776445 * 0.384 / 5 ** 0.5,
                                                          3.95 + 2.776445 * 0.384 / 5 ** 0.5], rel=1e-6)
    assert v[1]["verification"] is True and v[0]["verification"] is False
    assert v[2]["simulated_as"] == "pot" and v[0]["inside_interval"] is False and v[1]["inside_interval"] is True
    table = study_table.render(s)
    assert "| EDEM's 35 published points: RMS of ln(ours/EDEM), Table 4 / Tables 6-8 | | 0.330 / 0.506 | |" in table
    # without the optional stages' files, their rows are left out
    for f in ("dem/tables/edem_reproduction.json", "discrepancy/verdict.json", "discrepancy/dem/verdict.json"):
        (tmp_path / f).unlink()
    bare = study_table.study_summary(tmp_path)
    assert set(bare) == {"validation"} and "discrepancy" not in study_table.render(bare)


def test_one_trial_has_no_interval():
    lo, hi = study_table._interval({"measured": 3.0, "measured_sd": 0.1, "measured_n": 1})
    assert lo != lo and hi != hi                          # nan: no scatter from one trial
    lo, hi = study_table._interval({"measured": 3.0, "measured_sd": 0.1, "measured_n": 2})
    assert hi - 3.0 == pytest.approx(12.7062 * 0.1 / 2 ** 0.5, rel=1e-4)


def test_the_dem_verdict_s_words():
    base = {"validation": []}
    named = study_table.render(dict(base, dem_verdict={"verdict": "named", "cause": "A", "nearest": "A"}))
    assert named.endswith("| discrepancy, candidates run in the DEM | | named: A | |")
    at = study_table.render(dict(base, dem_verdict={"verdict": "named", "cause": "A", "nearest": "A", "theta": 0.4321}))
    assert at.endswith("| named: A (its parameter at 0.432) | |")
    bound = study_table.render(dict(base, dem_verdict={"verdict": "named", "cause": "A", "nearest": "A",
                                                        "theta": 0.7, "theta_bound": [0.645, 1.0]}))
    assert bound.endswith("| named: A (its parameter anywhere from 0.645 to 1, the range's edge) | |")
    pair = study_table.render(dict(base, dem_verdict={"verdict": "named", "cause": "A+B", "nearest": "A+B",
                                                       "theta": [0.2, 3.0], "theta_bound": [[0.1, 1.0], None]}))
    assert pair.endswith("| named: A+B (its parameters at 0.1 to 1, the range's edge and 3) | |")
    both = study_table.render(dict(base, dem_verdict={"verdict": "named", "cause": "A+B", "nearest": "A+B",
                                                       "theta": [0.2, 3.0]}))
    assert both.endswith("| named: A+B (its parameters at 0.2 and 3) | |")
    edge = study_table.render(dict(base, dem_verdict={"verdict": "unexplained", "cause": "unexplained",
                                                       "nearest": "B", "nearest_implausible": True}))
    assert edge.endswith("| unexplained (nearest: B, only at the edge of its physical range) | |")
    plain = study_table.render(dict(base, dem_verdict={"verdict": "none", "cause": "none", "nearest": "B"}))
    assert plain.endswith("| none (nearest: B) | |")
    restitution = study_table.render({"validation": [
        {"observable": "restitution", "specimen": "pot", "drop_height_mm": 350.0, "measured": 0.21,
         "measured_interval_95": [0.196, 0.224], "simulated": 0.214, "relative_error_pct": 1.8,
         "verification": False, "inside_interval": True}]})
    assert "| calibrated (u): pot restitution at 350 mm | 0.210 (0.196-0.224) | 0.214 | +1.8 %, inside" in restitution


def test_the_markers_must_come_once_and_in_order():
    b, e = study_table.BEGIN, study_table.END
    for text in (f"{e}\n{b}\n", f"{b}\n{b}\n{e}\n", f"{b}\n{e}\n{e}\n", f"{b}\n"):
        with pytest.raises(ValueError, match="expected one"):
            study_table.replace_block(text, "| t |")
    text = f"a\n\n{b}\n\n| old |\n\n{e}\n\nz\n"
    assert study_table.block(text) == "| old |"
    assert study_table.replace_block(text, "| new |") == f"a\n\n{b}\n| new |\n{e}\n\nz\n"


def test_the_command_checks_and_writes_the_readme(tmp_path, capsys):
    results = _with_edem(tmp_path / "run")
    summary = tmp_path / "summary.json"
    summary.write_text(json.dumps(study_table.study_summary(results)))
    timing = tmp_path / "time.json"
    timing.write_text(json.dumps({"wall_s": 700.0, "machine": "2 cores"}))
    readme = tmp_path / "README.md"
    readme.write_text(f"# t\n{study_table.BEGIN}\n| stale |\n{study_table.END}\nend\n")
    assert study_table.main([str(readme), str(summary), str(timing), "--check"]) == 1
    err = capsys.readouterr().err
    assert f"{readme}: the study table differs from the one {summary} gives" in err and "| 12 min | |" in err
    assert study_table.main([str(readme), str(summary), str(timing), "--write"]) == 0
    assert readme.read_text().startswith(f"# t\n{study_table.BEGIN}\n| what |") and readme.read_text().endswith("end\n")
    assert study_table.main([str(readme), str(summary), str(timing), "--check"]) == 0
    assert "the study table is" in capsys.readouterr().out
    # a results folder stands for its summary; without a timing the time row is left out
    assert study_table.main([str(readme), str(results), "--check"]) == 1
    assert study_table.main([str(readme), str(results), "--write"]) == 0
    assert "min |" not in readme.read_text()
    with pytest.raises(SystemExit):
        study_table.main([str(readme), str(summary)])        # --check or --write


def test_the_summary_keeps_the_dem_verdict_s_flags_and_the_simulated_specimen(tmp_path):
    r = _results(tmp_path)
    (r / "discrepancy" / "dem" / "verdict.json").write_text(json.dumps(
        {"verdict": "unexplained", "cause": "unexplained", "nearest": "B", "nearest_implausible": True}))
    val = pd.read_csv(r / "dem" / "tables" / "validation.csv").drop(columns=["simulated_as"])
    val.to_csv(r / "dem" / "tables" / "validation.csv", index=False)
    s = study_table.study_summary(r)
    assert s["dem_verdict"]["nearest_implausible"] is True
    assert [v["simulated_as"] for v in s["validation"]] == ["pot", "pot", "seedling"]   # without the column
    assert "simulated as the bare" not in study_table.render(s)


def test_a_bound_of_the_dem_verdict_reaches_the_table(tmp_path):
    """A cause named on a flat end of its range: the summary carries its bound and the table says it."""
    r = _with_edem(tmp_path)
    (r / "discrepancy" / "dem" / "verdict.json").write_text(json.dumps(
        {"verdict": "named", "cause": "plate_yield_pressure", "nearest": "plate_yield_pressure", "theta": 0.7,
         "theta_bound": [0.645, 1.0]}))
    s = study_table.study_summary(r)
    assert s["dem_verdict"]["theta_bound"] == [0.645, 1.0]
    assert "| named: plate_yield_pressure (its parameter anywhere from 0.645 to 1, the range's edge) | |" in \
        study_table.render(s)
