"""The DEM candidate stage's reasoning (potcal.discrepancy.dem_candidates) on planted data: a design whose
candidate 'A' at a known parameter makes the measured forces must be named, with its parameter recovered;
data with nothing planted (the baseline within its errors) must name nothing; a cause that only fits at
the edge of its physical range must not be named. No DEM here: the design's ln F are made by hand."""
import math

import numpy as np
import pytest

from potcal.discrepancy import dem_candidates as dc

HEIGHTS = [50.0, 150.0, 250.0, 350.0]
CAL = 3
BASE = np.log([2.6, 4.4, 5.7, 6.84])          # the calibrated model: F about proportional to v


def _design(effect_at_50, grid=(0.1, 0.3, 1.0), log_scale=True):
    """A candidate whose effect on ln F falls linearly from ``effect_at_50(theta)`` at 50 mm to 0 at the
    calibration height (recalibrated there), on a 3-point design."""
    weights = np.array([1.0, 2.0 / 3.0, 1.0 / 3.0, 0.0])
    return np.array([BASE + effect_at_50(t) * weights for t in grid]), list(grid)


def _results(**effects):
    out = {}
    for name, fun in effects.items():
        values, grid = _design(fun)
        out[name] = dc.CandidateResult(name, grid, values, True)
    return out


def _measured(theta_true, fun, noise, s):
    values, grid = _design(fun)
    mean = dc.interpolate(grid, values, theta_true, True)
    return np.exp(mean + noise * s)


S = np.full(4, 0.03)


def test_interpolation_and_the_fit_recover_a_planted_parameter():
    values, grid = _design(lambda t: 0.4 * math.log(t / 0.1) / math.log(10.0))
    y = np.exp(dc.interpolate(grid, values, 0.5, True))
    theta, chi2 = dc.fit_theta(grid, values, y, S, np.array([True, True, True, False]), True)
    assert theta == pytest.approx(0.5, rel=1e-3) and chi2 < 1e-8
    # beyond the grid the model is held at its end
    assert np.allclose(dc.interpolate(grid, values, 5.0, True), values[-1])


def test_a_planted_cause_is_named_with_its_parameter():
    """The measured force made by candidate A at 0.4 (noise within the errors): A named, not B (whose effect
    has the wrong sign) nor C (none)."""
    fun_a = lambda t: 0.45 * math.log(t / 0.1) / math.log(10.0)          # noqa: E731
    res = _results(A=fun_a, B=lambda t: -0.3 * math.log(t / 0.1) / math.log(10.0), C=lambda t: 0.0)
    y = _measured(0.4, fun_a, np.array([0.5, -0.8, 0.3, 0.0]), S)
    rows, base = dc.score(res, BASE, y, S, CAL)
    verdict = dc.name_cause(rows, base)
    assert base["gof_p"] < 1e-3                       # the baseline is rejected
    assert verdict["verdict"] == "named" and verdict["cause"] == "A"
    assert verdict["theta"] == pytest.approx(0.4, rel=0.1)
    by = {r["candidate"]: r for r in rows}
    assert by["A"]["evidence_nats"] > math.log(100.0) > by["B"]["evidence_nats"]
    assert by["C"]["evidence_nats"] < 0               # no effect: the penalty alone


def test_nothing_planted_names_nothing():
    """The measured forces are the baseline's within their errors: verdict 'none' (the baseline passes its
    goodness of fit), whatever the candidates can do."""
    res = _results(A=lambda t: 0.45 * math.log(t / 0.1) / math.log(10.0),
                   B=lambda t: -0.3 * math.log(t / 0.1) / math.log(10.0))
    y = np.exp(BASE + np.array([0.6, -0.9, 0.4, 0.0]) * S)
    rows, base = dc.score(res, BASE, y, S, CAL)
    verdict = dc.name_cause(rows, base)
    assert verdict["verdict"] == "none" and verdict["cause"] == "none"
    assert all(not r["named_if_best"] for r in rows if r["evidence_nats"] > 0) or \
        max(r["evidence_nats"] for r in rows) < math.log(100.0)


def test_a_cause_that_fits_only_at_its_range_edge_is_not_named():
    """The data need twice the effect A can give inside its range: A's fit sits at the edge, and the verdict
    is 'unexplained' with A the nearest, flagged implausible."""
    fun_a = lambda t: 0.2 * math.log(t / 0.1) / math.log(10.0)          # noqa: E731
    res = _results(A=fun_a)
    y = np.exp(BASE + np.array([0.45, 0.3, 0.15, 0.0]) * 2.0)
    rows, base = dc.score(res, BASE, y, S, CAL)
    verdict = dc.name_cause(rows, base)
    assert rows[0]["theta_at_range_edge"]
    assert verdict["verdict"] == "unexplained" and verdict["nearest"] == "A" and verdict["nearest_implausible"]
    assert verdict["cause"] == "unexplained" and verdict["nearest_evidence_nats"] == rows[0]["evidence_nats"]


def test_held_out_heights_are_predicted_without_themselves():
    """Leave one height out: the parameter fitted to the other held-out heights only (a height's own
    measurement moved far does not move its own fitted parameter)."""
    fun_a = lambda t: 0.45 * math.log(t / 0.1) / math.log(10.0)          # noqa: E731
    values, grid = _design(fun_a)
    y = _measured(0.4, fun_a, np.zeros(4), S)
    _, _, _, thetas = dc.held_out(grid, values, y, S, CAL, True)
    y2 = y.copy()
    y2[0] *= 3.0
    _, _, _, thetas2 = dc.held_out(grid, values, y2, S, CAL, True)
    assert thetas2[0] == pytest.approx(thetas[0], rel=1e-6)
    assert thetas2[1] != pytest.approx(thetas[1], rel=1e-3)


def _contacts(peak, duration=0.007, n=701, spread=0.01):
    """Plate contacts of a half-sine pulse of ``peak`` N over ``duration`` s, on 16 contacts in a square."""
    t = np.linspace(0.0, duration, n)
    f = peak * np.sin(np.pi * t / duration)
    g = np.linspace(-spread, spread, 4)
    xs, ys = np.meshgrid(g, g)
    k = xs.size
    return {"time_fall": t, "offsets": np.arange(n + 1) * k, "x": np.tile(xs.ravel(), n),
            "y": np.tile(ys.ravel(), n), "normal_force": np.repeat(f / k, k)}


def test_the_sensor_candidates_read_what_the_mat_would():
    """Saturation clips only above the sensels' limit (a control below it); a slower scan reads less than
    the continuous peak; the sensel count changes nothing below saturation."""
    c = _contacts(6.0)
    sat, scan, area = dc.BY_NAME["sensor_saturation"], dc.BY_NAME["sensor_scan_rate"], dc.BY_NAME["sensor_sensel_area"]
    pitch_area = 1e-4 / 3.2
    per_sensel = 6.0 / 16 / pitch_area                 # Pa on each loaded sensel at the peak
    assert dc.sensor_reading(c, sat, 2 * per_sensel * 1e-6) == pytest.approx(6.0, rel=1e-3)
    assert dc.sensor_reading(c, sat, 0.5 * per_sensel * 1e-6) == pytest.approx(3.0, rel=1e-3)
    slow = dc.sensor_reading(c, scan, 10.0)
    assert 0.3 * 6.0 < slow < 6.0 and dc.sensor_reading(c, scan, 1.0) > slow
    assert dc.sensor_reading(c, area, 5.0) == pytest.approx(6.0, rel=1e-3)


def test_the_measurement_design_meets_the_calibration_force():
    """Each measurement design point's force level is scaled so that the calibration height reads the
    measured force, as a recalibrated X9 would."""
    contacts = {50.0: _contacts(2.6), 350.0: _contacts(6.84, duration=0.006)}
    pts = dc.measurement_points(dc.BY_NAME["sensor_scan_rate"], [2.0, 10.0], contacts, 350.0, 6.84,
                                {50.0: 2.6, 350.0: 6.84})
    for p in pts:
        assert p["force_N"]["350"] == pytest.approx(6.84, rel=1e-4)
    assert [p["theta"] for p in pts] == [2.0, 10.0] and all(p["candidate"] == "sensor_scan_rate" for p in pts)
    assert set(pts[0]["reading_cv"]) == {"50", "350"} and pts[1]["reading_cv"]["50"] > 0
    assert pts[1]["level"] > pts[0]["level"] > 1.0


def test_a_measurement_candidate_scales_the_study_s_force_by_the_mat_s_own_ratio():
    """The study reads a drop's force its own way (here 5 % below the mat's, as a save grid misses a spike):
    an inactive candidate (a saturation far above every sensel's pressure) reports the study's force, scaled
    to the calibration force, not the mat's absolute reading; a saturating one reports it times the fraction
    of the ideal mat's reading that is left, up to the mat's limit."""
    contacts = {50.0: _contacts(2.6), 350.0: _contacts(6.84)}
    study = {50.0: 2.6 * 0.95, 350.0: 6.84 * 0.95}
    sat = dc.BY_NAME["sensor_saturation"]
    pitch_area = 1e-4 / 3.2
    idle, = dc.measurement_points(sat, [1e3], contacts, 350.0, 6.84, study)
    assert idle["level"] == pytest.approx(1.0 / 0.95, rel=1e-6)
    assert idle["force_N"]["50"] == pytest.approx(2.6, rel=1e-6) and idle["force_N"]["350"] == pytest.approx(6.84)
    assert dc.reference_reading(contacts[50.0]) == pytest.approx(2.6, rel=1e-3)
    # a limit at half the 350 mm peak's sensel pressure: 350 mm reads half of what an ideal mat would
    limit = 0.5 * 6.84 / 16 / pitch_area * 1e-6
    one, = dc.measurement_points(sat, [limit], contacts, 350.0, 6.84, {50.0: 2.6, 350.0: 6.84})
    at_level_1 = dc.read_force(6.84, contacts[350.0], sat, limit, 1.0, dc.reference_reading(contacts[350.0]))
    assert at_level_1 == pytest.approx(0.5 * 6.84, rel=1e-3)
    # every sensel clipped at the peak: no level reads more than the mat's limit, 16 sensels at it
    assert one["force_N"]["350"] == pytest.approx(0.5 * 6.84, rel=1e-3) and one["level"] > 19.0
    with pytest.raises(ValueError, match="no load on the mat"):
        dc.measurement_points(sat, [limit], {350.0: _contacts(0.0)}, 350.0, 6.84, {350.0: 6.84})


def test_the_measured_means_use_the_assumed_scatter_where_trials_are_not_measured(tmp_path):
    """The shipped sheets' per-trial forces are reconstructed around Table 2's means: the standard error
    is the assumed trial CV over sqrt(n), and the means are Table 2's."""
    from pathlib import Path
    raw = Path(__file__).resolve().parents[1] / "data" / "raw"
    heights, y, se, notes = dc.measured_means(raw, "pot", assumed_trial_cv=0.056)
    assert heights == HEIGHTS
    assert y == pytest.approx([3.95, 4.75, 5.64, 6.84], rel=0.01)
    assert se == pytest.approx(np.full(4, math.sqrt(math.log1p(0.056 ** 2)) / math.sqrt(5)))
    assert any("assumed" in n for n in notes)


def test_the_model_scatter_pools_the_packings():
    sd = dc.model_scatter({50.0: [2.0, 2.0 * math.exp(0.02)], 350.0: [6.8, 6.8 * math.exp(-0.02)], 150.0: [4.4]})
    assert sd == pytest.approx(math.sqrt(2 * 0.02 ** 2 / 2 / 2))


def test_the_speed_exponent_of_a_power_law():
    v = np.sqrt(2 * 9.81 * np.array(HEIGHTS) * 1e-3)
    assert dc.speed_exponent(HEIGHTS, 3.0 * v ** 0.53) == pytest.approx(0.53, abs=1e-12)


def test_the_gain_of_a_planted_cause_and_of_none():
    """Held-out RMSE: the candidate that made the data predicts each held-out height (gain far above 1, its
    interval too); a candidate with no effect has the baseline's RMSE (gain 1)."""
    fun_a = lambda t: 0.45 * math.log(t / 0.1) / math.log(10.0)          # noqa: E731
    res = _results(A=fun_a, C=lambda t: 0.0)
    y = _measured(0.4, fun_a, np.zeros(4), S)
    g = dc.heldout_gain(res["A"], BASE, y, S, CAL, n_boot=100)
    assert g["extended_heldout_rmse_N"] < 1e-3 * g["baseline_heldout_rmse_N"]
    assert g["gain_ci_95"][0] > 1.5
    g0 = dc.heldout_gain(res["C"], BASE, y, S, CAL, n_boot=20)
    assert g0["gain"] == pytest.approx(1.0, rel=1e-9)


def test_the_extension_table_says_inside_or_outside():
    y = np.array([3.95, 4.75, 5.64, 6.84])
    se = np.full(4, 0.025)
    base = {1: dict(zip(HEIGHTS, [2.62, 4.47, 5.73, 6.85])), 2: dict(zip(HEIGHTS, [2.64, 4.45, 5.75, 6.83]))}
    ext = {"force_N": {"1": {f"{h:g}": f for h, f in zip(HEIGHTS, [3.9, 4.7, 5.7, 6.84])},
                       "2": {f"{h:g}": f for h, f in zip(HEIGHTS, [4.0, 4.8, 5.6, 6.84])}},
           "reading_cv": {"1": {f"{h:g}": 0.1 for h in HEIGHTS}, "2": {f"{h:g}": 0.3 for h in HEIGHTS}}}
    t = dc.extension_table(HEIGHTS, y, se, base, ext, trial_cv=0.056)
    assert t["rows"][0]["interval_95_N"] == pytest.approx([3.95 * math.exp(-1.96 * 0.025),
                                                          3.95 * math.exp(1.96 * 0.025)])
    assert t["rows"][0]["extended_trial_cv"] == pytest.approx(0.2) and t["stated_trial_cv"] == 0.056
    assert t["rows"][1]["extended_N"] == pytest.approx(4.75) and t["rows"][1]["extended_error_pct"] == pytest.approx(0.0)
    assert [r["calibrated_inside"] for r in t["rows"]] == [False, False, True, True]
    assert all(r["extended_inside"] for r in t["rows"])
    assert t["rows"][0]["calibrated_N"] == pytest.approx(2.63)
    assert t["speed_exponent"]["calibrated"] > 0.9 > 0.6 > t["speed_exponent"]["extended"]


def test_the_extension_reruns_the_named_cause_or_the_nearest():
    rows = [{"candidate": "A+B", "kind": "pair"}, {"candidate": "B", "kind": "physical"},
            {"candidate": "A", "kind": "measurement"}]
    assert dc.extension_candidate(rows, {"verdict": "named", "cause": "A"}) == (rows[2], "named cause")
    assert dc.extension_candidate(rows, {"verdict": "named", "cause": "A+B"})[1] == "the better half of the named pair"
    assert dc.extension_candidate(rows, {"verdict": "named", "cause": "A+B"})[0] is rows[1]
    assert dc.extension_candidate(rows, {"verdict": "unexplained"}) == (rows[1], "nearest candidate (not named)")


def test_the_account_says_what_the_extension_still_misses():
    row = {"candidate": "sensor_scan_rate", "theta": 20.0, "passes_gof": False, "chi2": 124.8, "dof": 2,
           "gof_p": 8e-28, "theta_at_range_edge": False}
    table = {"rows": [{"drop_height_mm": 50.0, "extended_inside": False, "extended_N": 2.98, "measured_N": 3.93,
                       "extended_error_pct": -24.2, "extended_trial_cv": 1.48},
                      {"drop_height_mm": 350.0, "extended_inside": True, "extended_N": 6.85, "measured_N": 6.84,
                       "extended_error_pct": 0.2, "extended_trial_cv": 1.64}],
             "speed_exponent": {"measured": 0.53, "calibrated": 0.98, "extended": 0.84}}
    text = " ".join(dc.extension_account(row, table, 0.056, 350.0))
    assert "fails the goodness of fit" in text and "chi2 124.8 on 2" in text
    assert "CV of 148-164 %" in text and "5.6 %" in text
    assert "the paper states: the measurement contradicts it." in text
    assert "At 50 mm the extended model gives 2.98 N against the measured 3.93 N (-24 %" in text
    assert "At 350 mm" not in text and "v^0.53" in text and "v^0.98" in text and "v^0.84" in text
    ok = dict(row, passes_gof=True)
    quiet = {"rows": [dict(r, extended_inside=True, extended_trial_cv=0.05) for r in table["rows"]],
             "speed_exponent": table["speed_exponent"]}
    assert dc.extension_account(ok, quiet, 0.056, 350.0) == [
        "The force grows with the impact speed as v^0.53 in the measurements, v^0.98 in the calibrated DEM and "
        "v^0.84 in the extended one."]
    assert "edge of its physical range" in " ".join(dc.extension_account(dict(ok, theta_at_range_edge=True), quiet,
                                                                         0.056, 350.0))


def test_the_design_s_records_become_each_candidate_s_table():
    recs = [{"candidate": "bond_crushing", "theta": 0.2, "force_N": {"50": 2.0, "350": 6.0}},
            {"candidate": "bond_crushing", "theta": 0.002, "force_N": {"50": 3.0, "350": 6.1}}]
    r = dc.results_from_records(recs, [50.0, 350.0])["bond_crushing"]
    assert r.grid == [0.002, 0.2] and r.log_scale
    assert np.allclose(r.log_force, np.log([[3.0, 6.1], [2.0, 6.0]]))


def test_the_points_not_recalibrated_are_listed_with_what_they_reached():
    recs = [{"candidate": "bond_damage", "theta": 0.003, "force_N": {"50": 2.6, "350": 6.7},
             "restitution": {"50": 0.0, "350": 0.01}, "recalibrated": False, "X9": 0.46, "u": 6.7},
            {"candidate": "bond_damage", "theta": 0.06, "force_N": {"50": 2.0, "350": 6.8}, "recalibrated": True},
            {"candidate": "bond_crushing", "theta": 0.2, "force_N": {"50": 2.0, "350": 6.0}, "recalibrated": False},
            {"candidate": "sensor_scan_rate", "theta": 10.0, "force_N": {"50": 2.5, "350": 6.9}}]
    assert dc.not_recalibrated(recs, 350.0) == [
        {"candidate": "bond_damage", "theta": 0.003, "force_N": 6.7, "restitution": 0.01, "X9": 0.46, "u": 6.7},
        {"candidate": "bond_crushing", "theta": 0.2, "force_N": 6.0, "restitution": None, "X9": None, "u": None}]
    res = dc.results_from_records(recs, [50.0, 350.0])          # every point still in its candidate's table
    assert res["bond_damage"].grid == [0.003, 0.06] and res["bond_crushing"].grid == [0.2]


def test_the_recalibration_moves_u_only_where_the_model_has_it():
    assert dc.calibrated_keys({dc.X9: 0.5, dc.U: 36.0}) == [dc.X9, dc.U]
    assert dc.calibrated_keys({dc.X9: 0.5}) == [dc.X9] == dc.calibrated_keys({dc.X9: 0.5, dc.U: None})


def test_the_verdict_is_plain_json():
    v = dc._jsonable({"a": np.float64(1.5), "b": [np.bool_(True), np.int64(3)], "c": np.array([1.0, 2.0]), 4: "x"})
    assert v == {"a": 1.5, "b": [True, 3], "c": [1.0, 2.0], "4": "x"}
    assert type(v["a"]) is float and type(v["b"][0]) is bool and type(v["b"][1]) is int


def _summary(tmp, run, h, seed, force, specimen="pot", **extra):
    import json
    d = tmp / run
    d.mkdir()
    (d / "summary.json").write_text(json.dumps({"drop_height_mm": h, "seed": seed, "impact_force_N": force,
                                                "specimen": specimen, **extra}))
    return d / "summary.json"


def test_the_stage_reads_the_validation_runs_by_height_and_seed(tmp_path):
    paths = [_summary(tmp_path, "val01-s1", 50.0, 1, 2.6), _summary(tmp_path, "val01-s2", 50.0, 2, 2.62),
             _summary(tmp_path, "val02-s1", 350.0, 1, 6.8), _summary(tmp_path, "sd-s1", 350.0, 1, 7.5,
                                                                    specimen="seedling")]
    import json
    older = tmp_path / "val03-s1"
    older.mkdir()
    (older / "summary.json").write_text(json.dumps({"drop_height_mm": 150.0, "seed": 1, "impact_force_N": 4.4}))
    paths.append(older / "summary.json")      # a record without a specimen is the pot's
    runs = dc.stage_inputs(paths)
    assert sorted(runs) == [50.0, 150.0, 350.0] and sorted(runs[50.0]) == [1, 2]
    assert runs[350.0][1][1]["impact_force_N"] == 6.8          # the seedling run is not the pot's
    assert runs[50.0][2][0] == tmp_path / "val01-s2"


def test_the_emulator_is_checked_against_the_dem_it_stands_for(tmp_path):
    """An emulator whose contact is the DEM's passes; one whose pulse is twice as long fails on the duration."""
    import json

    from potcal.model.effective_contact import drop_response
    em = {"stiffness_N_per_m_n": 900.0, "exponent": 1.0, "damping_ratio": -0.3, "pot_mass_kg": 0.015,
          "sensel_fractions": [1.0], "sensel_area_m2": 3.1e-5}
    path = tmp_path / "em.json"
    path.write_text(json.dumps(em))
    runs = {}
    for h in (50.0, 350.0):
        r = drop_response(0.015, h * 1e-3, 900.0, 1.0, -0.3)
        runs[h] = {k: (None, {"impact_force_N": r["peak_force"] * f, "contact_duration_s": r["contact_duration"] * f,
                              "restitution": r["restitution"]}) for k, f in ((1, 1.0), (2, 1.001))}
    check = dc.emulator_check(path, runs, [50.0, 350.0])
    assert check["passes"] and all(r["peak_force_N_agrees"] for r in check["rows"])
    path.write_text(json.dumps(dict(em, stiffness_N_per_m_n=225.0)))   # 4x softer: the pulse twice as long
    check = dc.emulator_check(path, runs, [50.0, 350.0])
    assert not check["passes"] and not any(r["contact_duration_s_agrees"] for r in check["rows"])


def test_a_height_between_whole_millimetres_is_kept(tmp_path):
    """The measured heights as the sheets give them, to the micrometre (a drop from 50.5 mm is not 50 mm)."""
    import shutil
    from pathlib import Path
    raw = tmp_path / "raw"
    shutil.copytree(Path(__file__).resolve().parents[1] / "data" / "raw", raw)
    impacts = (raw / "impacts.csv").read_text().splitlines(True)
    head = impacts[0].split(",")
    k = head.index("drop_height_mm")
    rows = [line.split(",") for line in impacts[1:]]
    for r in rows:
        if r[k] == "50":
            r[k] = "50.5"
    (raw / "impacts.csv").write_text(impacts[0] + "".join(",".join(r) for r in rows))
    heights, _, _, _ = dc.measured_means(raw, "pot")
    assert heights == [50.5, 150.0, 250.0, 350.0]


def test_the_edges_of_a_physical_range():
    """A fit within 2 % of the range's ends (in ln theta for a log range) is at its edge; inside is not."""
    grid = [0.01, 1.0]
    span = np.log(100.0)
    assert dc._at_edge(0.01 * np.exp(0.019 * span), grid, True)
    assert not dc._at_edge(0.01 * np.exp(0.021 * span), grid, True)
    assert dc._at_edge(np.exp(-0.019 * span), grid, True) and not dc._at_edge(np.exp(-0.021 * span), grid, True)
    assert dc._at_edge(0.019, [0.0, 1.0], False) and not dc._at_edge(0.5, [0.0, 1.0], False)


def test_a_planted_pair_is_fitted_on_log_ranges():
    """Two candidates over three decades each, the data made by both: the pair's row holds its fit, with each
    parameter near the planted one (the joint search spaced in ln theta where the range is logarithmic)."""
    grid = (0.001, 0.03, 1.0)
    fa = lambda t: 0.3 * math.log(t / 0.001) / math.log(1000.0)      # noqa: E731
    fb = lambda t: -0.2 * math.log(t / 0.001) / math.log(1000.0)     # noqa: E731
    w_a, w_b = np.array([1.0, 2 / 3, 1 / 3, 0.0]), np.array([0.0, 1.0, 1.0, 0.0])
    res = {"A": dc.CandidateResult("A", list(grid), np.array([BASE + fa(t) * w_a for t in grid]), True),
           "B": dc.CandidateResult("B", list(grid), np.array([BASE + fb(t) * w_b for t in grid]), True)}
    planted = (0.003, 0.1)
    y = np.exp(dc.interpolate(list(grid), res["A"].log_force, planted[0], True)
               + dc.interpolate(list(grid), res["B"].log_force, planted[1], True) - BASE)
    rows, base = dc.score(res, BASE, y, S, CAL)
    pair = next(r for r in rows if r["kind"] == "pair")
    assert pair["candidate"] == "A+B" and pair["chi2"] < 0.5 and pair["dof"] == 1
    assert pair["heldout_log_density"] > base["heldout_log_density"]
    assert abs(math.log(pair["theta"][0] / planted[0])) < math.log(1.5)
    assert abs(math.log(pair["theta"][1] / planted[1])) < math.log(1.5)
    single = next(r for r in rows if r["candidate"] == "A")
    assert "heldout_log_density" in single and single["dof"] == 2


# ----------------------------------------------------------------------------- flat ends and the refined design
PLATE = dc.BY_NAME["plate_yield_pressure"]
W = np.array([0.2, 1.0, 1.0, 0.0])            # a plate limit's effect: most at 150-250 mm, none at calibration


def _saturating(theta, knee=0.5):
    """ln F of a limit that stops acting above ``knee`` (as a plate limit above every contact's pressure does):
    rising with ln theta from the range's bottom up to the knee, flat beyond."""
    return BASE + 0.3 * min(math.log(theta / PLATE.lower) / math.log(knee / PLATE.lower), 1.0) * W


def _result(grid, fun=_saturating):
    return dc.CandidateResult(PLATE.name, list(grid), np.array([fun(t) for t in grid]), True)


def test_a_flat_end_of_the_design_is_found_from_the_points_that_agree():
    """The flat stretch at an end: the innermost point within 0.1 standard errors of the end's at every height."""
    res = _result([0.03, 0.1, 0.3, 0.6, 0.8, 1.0])
    assert dc.plateau(res, S, -1) == 3                      # 0.6, 0.8 and 1.0 agree; 0.3 does not
    assert dc.plateau(res, S, 0) == 0                       # the lower end rises at once
    # a difference just over the tolerance at one height ends the stretch
    v = res.log_force.copy()
    v[3, 1] += 0.11 * S[1]
    assert dc.plateau(dc.CandidateResult(PLATE.name, res.grid, v, True), S, -1) == 4
    v[3, 1] -= 0.02 * S[1]
    assert dc.plateau(dc.CandidateResult(PLATE.name, res.grid, v, True), S, -1) == 3


def test_a_fit_on_a_flat_end_is_a_bound_not_an_implausible_value():
    """At the upper edge of a design whose last points agree, the fit is the interval of the flat stretch; at an
    edge where the response still changes, the fit is pressed against the range (implausible); inside, neither."""
    flat = _result([0.03, 0.17, 0.6, 1.0])
    assert dc.range_edge(1.0, flat, S) == (False, [0.6, 1.0])
    rising = _result([0.03, 0.17, 0.41, 1.0], fun=lambda t: _saturating(t, knee=2.0))
    assert dc.range_edge(1.0, rising, S) == (True, None)
    assert dc.range_edge(0.03, flat, S) == (True, None)      # the lower end rises
    assert dc.range_edge(0.3, flat, S) == (False, None)
    # a decreasing response flat at the bottom: the bound is the lower stretch
    low_flat = dc.CandidateResult(PLATE.name, [0.03, 0.1, 0.3, 1.0],
                                  np.array([BASE, BASE, BASE - 0.2 * W, BASE - 0.4 * W]), True)
    assert dc.range_edge(0.03, low_flat, S) == (False, [0.03, 0.1])
    # a linear range is judged in theta, not ln theta: 0.1 is 5 % of the way up 0-2, not at the edge;
    # 0.03 is within 2 % of it
    lin = dc.CandidateResult(PLATE.name, [0.0, 1.0, 2.0], np.array([BASE, BASE + 0.1 * W, BASE + 0.2 * W]), False)
    assert dc.range_edge(0.1, lin, S) == (False, None)
    assert dc.range_edge(0.03, lin, S) == (True, None)
    lin_flat = dc.CandidateResult(PLATE.name, [0.0, 1.0, 2.0], np.array([BASE, BASE + 0.1 * W, BASE + 0.1 * W]),
                                  False)
    assert dc.range_edge(1.98, lin_flat, S) == (False, [1.0, 2.0])
    assert dc.range_edge(0.5, lin_flat, S) == (False, None)      # below the flat stretch, inside the range


def test_the_next_design_point_is_where_the_fit_rests_on_interpolation():
    res = _result([0.03, 0.17, 1.0])
    # a fit between distant points: dropped there
    assert dc.next_point(res, 0.4, S) == pytest.approx(0.4)
    # on an interior design point (within 2 % of the range in ln theta): nothing new
    assert dc.next_point(res, 0.17 * math.exp(0.01 * math.log(1 / 0.03)), S) is None
    # at the upper end, whose neighbour responds differently: halfway (in ln theta) to the neighbour
    assert dc.next_point(res, 1.0, S) == pytest.approx(math.sqrt(0.17))
    assert dc.next_point(res, 0.03, S) == pytest.approx(math.sqrt(0.03 * 0.17))
    # at an end already flat to its neighbour: a bound, nothing new
    assert dc.next_point(_result([0.03, 0.17, 0.7, 1.0]), 1.0, S) is None
    # on a four-point design the lower end's neighbour is the second point, not the one below the top
    assert dc.next_point(_result([0.03, 0.1, 0.3, 1.0]), 0.03, S) == pytest.approx(math.sqrt(0.03 * 0.1))
    # a linear range: halfway in theta
    lin = dc.CandidateResult(PLATE.name, [0.0, 1.0, 2.0], np.array([BASE, BASE + 0.1 * W, BASE + 0.2 * W]), False)
    assert dc.next_point(lin, 2.0, S) == pytest.approx(1.5)


def test_only_the_physical_candidates_with_evidence_are_refined():
    res = {PLATE.name: _result([0.03, 0.17, 1.0]), "bond_crushing": _result([0.002, 0.02, 0.2]),
           "sensor_scan_rate": dc.CandidateResult("sensor_scan_rate", [10.0, 20.0, 40.0], np.array([BASE] * 3), True),
           "bond_damage": _result([0.003, 0.013, 0.06])}
    rows = [{"candidate": "sensor_scan_rate+plate_yield_pressure", "theta": [20.0, 0.5], "evidence_nats": 30.0},
            {"candidate": "plate_yield_pressure", "theta": 0.3, "evidence_nats": 25.0},
            {"candidate": "sensor_scan_rate", "theta": 14.0, "evidence_nats": 20.0},
            {"candidate": "bond_crushing", "theta": 0.007, "evidence_nats": 10.0},
            {"candidate": "bond_damage", "theta": 0.006, "evidence_nats": 9.0}]
    # the plate at its fit in its best row (the pair's), not the single's; the measurement candidate never; at
    # most two candidates
    assert dc.refinement_points(rows, res, S, 4.6) == [(PLATE.name, 0.5), ("bond_crushing", 0.007)]
    assert dc.refinement_points(rows, res, S, 4.6, max_candidates=1) == [(PLATE.name, 0.5)]
    # below the threshold: none
    assert dc.refinement_points(rows, res, S, 40.0) == []
    assert dc.refinement_points(rows[3:], res, S, 9.5) == [("bond_crushing", 0.007)]


def _stub_stage(monkeypatch, truth, se=0.03, rounds=3):
    """design_and_score with the drops replaced by the saturating response (exact at every design value)."""
    def point(job):
        f = np.exp(_saturating(job["theta"]))
        return {"candidate": job["candidate"], "theta": float(job["theta"]), "X9": 1.0, "u": None,
                "recalibration_drops": 1, "recalibrated": True,
                "force_N": {f"{h:g}": float(v) for h, v in zip(HEIGHTS, f)}, "restitution": {}}
    monkeypatch.setattr(dc, "physical_point", point)
    monkeypatch.setattr(dc, "baseline_jacobian", lambda model, mapper=map: [[1.0, 0.0], [0.0, 1.0]])
    model = dc.Model({}, {}, "", HEIGHTS, HEIGHTS[CAL], 1.0, 1.0)
    s = np.full(4, se)
    y = np.exp(_saturating(truth))
    return dc.design_and_score(model, {}, y, s, CAL, BASE, (PLATE,), n_grid=3, refinement_rounds=rounds)


def test_the_refined_design_finds_a_limit_that_has_stopped_acting(monkeypatch):
    """Data made by the limit at 0.8 MPa, above its knee (0.5): on the first design (0.03, 0.17, 1) the fit is at
    the range's edge, which would not be named; refined towards the edge, the design finds the response flat
    there and names the limit with its bound."""
    first = _stub_stage(monkeypatch, 0.8, rounds=0)
    assert first["rows"][0]["theta_at_range_edge"] and not first["rows"][0]["named_if_best"]
    d = _stub_stage(monkeypatch, 0.8)
    verdict = dc.name_cause(d["rows"], d["baseline"])
    assert verdict["verdict"] == "named" and verdict["cause"] == PLATE.name
    low, high = verdict["theta_bound"]
    assert 0.5 <= low < 0.8 and high == 1.0
    assert d["rounds"] == 2 and sorted({r["design_round"] for r in d["records"]}) == [0, 1, 2]


def test_the_refined_design_recovers_a_limit_inside_its_knee(monkeypatch):
    """Data made at 0.3 MPa, on the rising part: interpolation between 0.17 and 1 misplaces it; the refined
    design, dropped where the fit lands, recovers it within 5 %."""
    first = _stub_stage(monkeypatch, 0.3, rounds=0)
    assert abs(math.log(first["rows"][0]["theta"] / 0.3)) > math.log(1.05)
    d = _stub_stage(monkeypatch, 0.3)
    assert abs(math.log(d["rows"][0]["theta"] / 0.3)) < math.log(1.05)
    assert 1 <= d["rounds"] <= 3


def test_nothing_to_refine_where_nothing_is_found(monkeypatch):
    """Data that are the baseline (the limit below its effect's reach at the range's bottom): no evidence, no
    refinement drops."""
    d = _stub_stage(monkeypatch, PLATE.lower)
    assert d["rounds"] == 0 and len(d["records"]) == 3


def _pair_results():
    grid = (0.001, 0.03, 1.0)
    fa = lambda t: 0.3 * math.log(t / 0.001) / math.log(1000.0)      # noqa: E731
    fb = lambda t: -0.2 * math.log(t / 0.001) / math.log(1000.0)     # noqa: E731
    w_a, w_b = np.array([1.0, 2 / 3, 1 / 3, 0.0]), np.array([0.0, 1.0, 1.0, 0.0])
    return {"A": dc.CandidateResult("A", list(grid), np.array([BASE + fa(t) * w_a for t in grid]), True),
            "B": dc.CandidateResult("B", list(grid), np.array([BASE + fb(t) * w_b for t in grid]), True)}


def _made_by(res, ta, tb):
    grid = res["A"].grid
    return np.exp(dc.interpolate(grid, res["A"].log_force, ta, True)
                  + dc.interpolate(grid, res["B"].log_force, tb, True) - BASE)


def test_a_pair_is_named_only_where_its_second_cause_earns_its_own_evidence():
    """Data made by A alone, plus a deviation at one height that B can absorb by a little: the pair scores
    above A but by less than the threshold, so A alone is named. Data made by A and B, each clear: the pair is
    named, having beaten each half by more than the threshold."""
    res = _pair_results()
    y = _made_by(res, 0.01, 0.0012) * np.exp(np.array([0.0, -0.5, -0.3, 0.0]) * S)
    rows, base = dc.score(res, BASE, y, S, CAL)
    by = {r["candidate"]: r for r in rows}
    pair = by["A+B"]
    assert pair["evidence_nats"] > by["A"]["evidence_nats"]                  # the pair scores higher ...
    assert 0 < pair["gain_over_best_half_nats"] < math.log(100.0)           # ... but not by the threshold
    assert not pair["named_if_best"] and by["A"]["named_if_best"]
    assert dc.name_cause(rows, base)["cause"] == "A"
    y2 = _made_by(res, 0.01, 0.1)
    rows2, base2 = dc.score(res, BASE, y2, S, CAL)
    by2 = {r["candidate"]: r for r in rows2}
    assert by2["A+B"]["gain_over_best_half_nats"] >= math.log(100.0)
    assert dc.name_cause(rows2, base2)["cause"] == "A+B"


def test_the_clipped_reading_scales_the_frames_read_once():
    """The saturation and sensel-area readings scale the mat's unclipped frames, read once per record: the
    force at every level and limit as the sensor would read the scaled record, a second record read as itself
    (not served the first one's frames), and a record with nothing on the plate read as 0."""
    from potcal.model.sensor import SensorSpec, read_sensor

    a, b = _contacts(6.0), _contacts(2.0, duration=0.004, spread=0.03)
    pitch_area = 1e-4 / 3.2
    per_sensel = 6.0 / 16 / pitch_area
    for c, specs in ((a, (SensorSpec(saturation=0.5 * per_sensel), SensorSpec(sensels_per_cm2=1.0,
                                                                             saturation=0.4 * per_sensel))),
                     (b, (SensorSpec(saturation=0.9 * per_sensel, noise_threshold=0.2 * per_sensel, levels=7),)),
                     (a, (SensorSpec(saturation=0.3 * per_sensel),))):
        for spec in specs:
            for level in (0.5, 1.7):
                direct = read_sensor(dc.scaled_contacts(c, level), scan_rate=1.0e5, spec=spec).force.max()
                assert dc.clipped_peak_force(c, spec, level) == pytest.approx(direct, rel=1e-9)
    assert dc.clipped_peak_force(a, SensorSpec(), 1.0) == pytest.approx(6.0, rel=1e-3)
    assert dc.clipped_peak_force(b, SensorSpec(), 1.0) == pytest.approx(2.0, rel=1e-3)
    empty = {"time_fall": np.zeros(0), "offsets": np.zeros(1, np.int64), "x": np.zeros(0), "y": np.zeros(0),
             "normal_force": np.zeros(0)}
    assert dc.clipped_peak_force(empty, SensorSpec(), 2.0) == 0.0
    # the candidate's reading at a level is the scaled record's
    sat = dc.BY_NAME["sensor_saturation"]
    assert dc.sensor_reading(a, sat, 0.5 * per_sensel * 1e-6, 1.6) == pytest.approx(
        dc.sensor_reading(dc.scaled_contacts(a, 1.6), sat, 0.5 * per_sensel * 1e-6), rel=1e-9)


# ----------------------------------------------------------------------------- the mutation run's survivors
def test_linear_interpolation_between_design_points():
    """A linear range: ln F linear in theta itself between design points, held at the ends."""
    grid = [0.0, 1.0, 3.0]
    values = np.array([[0.0, 1.0], [1.0, 1.0], [5.0, 0.0]])
    assert dc.interpolate(grid, values, 2.0, False) == pytest.approx([3.0, 0.5])
    assert dc.interpolate(grid, values, 0.25, False) == pytest.approx([0.25, 1.0])
    assert dc.interpolate(grid, values, 7.0, False) == pytest.approx([5.0, 0.0])


def test_a_flat_response_is_flat_from_either_end_and_a_fit_on_a_lower_flat_stretch_is_its_bound():
    flat = dc.CandidateResult(PLATE.name, [0.03, 0.1, 0.3, 1.0], np.array([BASE] * 4), True)
    assert dc.plateau(flat, S, -1) == 0 and dc.plateau(flat, S, 0) == 3
    low_flat = dc.CandidateResult(PLATE.name, [0.03, 0.1, 0.3, 1.0],
                                  np.array([BASE, BASE, BASE - 0.2 * W, BASE - 0.4 * W]), True)
    span = math.log(1.0 / 0.03)
    # just above the stretch's inner end (0.1), within 2 % of the range: in the stretch
    assert dc.range_edge(0.1 * math.exp(0.015 * span), low_flat, S) == (False, [0.03, 0.1])
    assert dc.range_edge(0.1 * math.exp(0.03 * span), low_flat, S) == (False, None)


def test_a_pair_row_says_it_is_an_approximation():
    res = _pair_results()
    rows, _ = dc.score(res, BASE, _made_by(res, 0.01, 0.1), S, CAL)
    pair = next(r for r in rows if r["kind"] == "pair")
    assert pair["approximation"] == "effects added in ln F"
    assert all("approximation" not in r for r in rows if r["kind"] != "pair")


def test_the_sensel_area_candidate_reads_one_value_without_scatter():
    c = _contacts(6.0)
    area = dc.BY_NAME["sensor_sensel_area"]
    r = dc.sensor_readings(c, area, 1.5)
    assert r.shape == (1,) and r[0] == pytest.approx(6.0, rel=1e-3)
    assert dc.reading_scatter(c, area, 1.5) == 0.0
    with pytest.raises(ValueError):
        dc.sensor_readings(c, dc.BY_NAME["plate_yield_pressure"], 0.1)


def test_the_emulator_check_allows_three_seed_sds(tmp_path):
    """Seeds that scatter by 2.8 % (SD): an emulator 8 % off agrees (within 3 SDs), 13 % off does not; one seed
    alone has no SD, and the 1 % floor holds."""
    import json

    from potcal.model.effective_contact import drop_response
    em = {"stiffness_N_per_m_n": 900.0, "exponent": 1.0, "damping_ratio": -0.3, "pot_mass_kg": 0.015,
          "sensel_fractions": [1.0], "sensel_area_m2": 3.1e-5}
    path = tmp_path / "em.json"
    path.write_text(json.dumps(em))
    r = drop_response(0.015, 0.35, 900.0, 1.0, -0.3)

    def runs(scale, spread):
        fs = [scale * (1 + spread), scale * (1 - spread)] if spread else [scale]
        return {350.0: {k: (None, {"impact_force_N": r["peak_force"] * f}) for k, f in enumerate(fs)}}
    sd_of = lambda spread: float(np.std([1 + spread, 1 - spread], ddof=1))   # noqa: E731
    row = dc.emulator_check(path, runs(1.09, 0.02), [350.0])["rows"][0]
    assert row["peak_force_N_dem_sd"] == pytest.approx(r["peak_force"] * 1.09 * sd_of(0.02))
    assert 0.09 < 3 * 1.09 * sd_of(0.02) and row["peak_force_N_agrees"]
    assert not dc.emulator_check(path, runs(1.15, 0.02), [350.0])["rows"][0]["peak_force_N_agrees"]
    one = dc.emulator_check(path, runs(1.009, 0.0), [350.0])["rows"][0]
    assert one["peak_force_N_dem_sd"] == 0.0 and one["peak_force_N_agrees"]
    assert not dc.emulator_check(path, runs(1.02, 0.0), [350.0])["rows"][0]["peak_force_N_agrees"]


def test_a_force_on_the_interval_s_upper_end_is_inside():
    y, se = np.array([4.0, 6.0]), np.array([0.05, 0.05])
    hi = 4.0 * math.exp(1.96 * 0.05)
    t = dc.extension_table([50.0, 350.0], y, se, {1: {50.0: hi, 350.0: 6.0}},
                           {"force_N": {"1": {"50": hi, "350": 6.0}}})
    assert t["rows"][0]["calibrated_inside"] and t["rows"][0]["extended_inside"]
