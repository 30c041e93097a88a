"""The physical x measurement pairs read off each physical design point's own plate contacts (issue 36):
the joint design's interpolation, its bookkeeping from the workers' records, and a pair whose measurement
effect depends on the physical one (a scan reading a plate-limited pulse), which the additive pair model
cannot represent and the joint design must recover. No DEM here: the designs' ln F are made by hand."""
import math

import numpy as np
import pytest

from potcal.discrepancy import dem_candidates as dc
from test_dem_candidates import _contacts as _pulse

HEIGHTS = [50.0, 150.0, 250.0, 350.0]
CAL = 3
BASE = np.log([2.6, 4.4, 5.7, 6.84])
W = np.array([1.0, 2.0 / 3.0, 1.0 / 3.0, 0.0])      # an effect falling to 0 at the calibration height
PLATE, SCAN = dc.BY_NAME["plate_yield_pressure"], dc.BY_NAME["sensor_scan_rate"]
GRID_P = [0.03, 0.17, 1.0]
GRID_M = list(np.geomspace(10.0, 40.0, 5))


def _plate(tp):
    """The plate's effect at 50 mm: +0.3 at 0.03 MPa, fading to 0 at 1 MPa (linear in ln p)."""
    return 0.3 * math.log(1.0 / tp) / math.log(1.0 / 0.03)


V = np.array([0.0, 1.0, 0.5, 0.0])   # the scan's loss on the baseline's pulse (relative to the calibration height)
U = np.array([0.0, 0.0, 1.0, 0.0])   # ... and on a plate-limited pulse: another shape


def _joint_effect(tp, tm):
    """ln F - BASE at (plate limit, scan interval): the scan's loss grows with the interval, and its shape over
    the heights moves from V to U as the plate limit reshapes the pulse (an interaction: not a sum of two
    effects, and not within the span of the halves' shapes)."""
    q = _plate(tp) / 0.3
    return _plate(tp) * W - 0.25 * math.log(tm / 10.0) / math.log(4.0) * ((1.0 - q) * V + q * U)


def _joint():
    values = np.array([[BASE + _joint_effect(tp, tm) for tm in GRID_M] for tp in GRID_P])
    return dc.JointResult(PLATE.name, SCAN.name, GRID_P, GRID_M, values, True, True)


def _singles():
    """Each half alone: the plate read at the shortest interval (no scan loss), the scan reading the baseline's
    pulse (the plate at 1 MPa, where it no longer acts)."""
    return {PLATE.name: dc.CandidateResult(PLATE.name, GRID_P, np.array([BASE + _joint_effect(tp, 10.0)
                                                                          for tp in GRID_P]), True),
            SCAN.name: dc.CandidateResult(SCAN.name, GRID_M, np.array([BASE + _joint_effect(1.0, tm)
                                                                        for tm in GRID_M]), True)}


def test_the_joint_design_is_exact_at_its_points_and_bilinear_between():
    jr = _joint()
    for i, tp in enumerate(GRID_P):
        for j, tm in enumerate(GRID_M):
            assert np.allclose(jr.at(tp, tm), BASE + _joint_effect(tp, tm), atol=1e-12)
    # halfway in ln p and in ln t between design points: the mean of the four corners
    tp, tm = math.sqrt(GRID_P[0] * GRID_P[1]), math.sqrt(GRID_M[1] * GRID_M[2])
    corners = np.mean([jr.log_force[i, j] for i in (0, 1) for j in (1, 2)], axis=0)
    assert np.allclose(jr.at(tp, tm), corners, atol=1e-12)
    # along the physical parameter alone: every measurement point's row
    assert jr.along_physical(GRID_P[2]).shape == (len(GRID_M), len(HEIGHTS))


def test_a_pair_with_an_interaction_is_recovered_on_the_joint_design_and_not_by_adding_effects():
    """Data made by the joint design at (0.17 MPa, 20 ms), within 0.3 SE of noise: on the joint design the pair
    fits (chi2 small), beats each half by the threshold and recovers both parameters; the additive pair model,
    given the same halves, cannot fit it."""
    jr, res = _joint(), _singles()
    s = np.full(4, 0.01)
    y = np.exp(jr.at(0.17, 20.0) + 0.3 * s * np.array([1.0, -1.0, 0.5, 0.0]))
    rows, base = dc.score(res, BASE, y, s, CAL, joint={(PLATE.name, SCAN.name): jr})
    pair = next(r for r in rows if r["kind"] == "pair")
    assert pair["candidate"] == f"{PLATE.name}+{SCAN.name}"
    assert pair["approximation"] == "measurement read off each physical design point's own plate contacts"
    assert abs(math.log(pair["theta"][0] / 0.17)) < math.log(1.3)
    assert abs(math.log(pair["theta"][1] / 20.0)) < math.log(1.2)
    assert pair["chi2"] < 1.0 and pair["named_if_best"], pair
    assert dc.name_cause(rows, base)["cause"] == pair["candidate"]
    additive, _ = dc.score(res, BASE, y, s, CAL)
    add = next(r for r in additive if r["kind"] == "pair")
    assert add["approximation"] == "effects added in ln F"
    assert add["chi2"] > 10.0 and add["evidence_nats"] < pair["evidence_nats"] - 10.0


def test_the_pair_s_degrees_of_freedom_are_the_held_out_heights_less_two():
    """Five heights, four held out: the pair's chi2 has 2 degrees of freedom, the additive pair's too; a bound
    on one half only is reported for that half (the other None)."""
    heights5 = np.array([1.0, 2.0 / 3.0, 0.5, 1.0 / 3.0, 0.0])
    base5 = np.log([2.6, 4.4, 5.0, 5.7, 6.84])
    values = np.array([[base5 + 0.1 * math.log(1 / tp) * heights5 - 0.02 * math.log(tm / 10) * heights5[::-1]
                        for tm in GRID_M] for tp in GRID_P])
    jr = dc.JointResult(PLATE.name, SCAN.name, GRID_P, GRID_M, values, True, True)
    s = np.full(5, 0.01)
    row = dc._joint_pair_row(jr, base5, np.exp(jr.at(0.17, 20.0)), s, 0.0, 0.8, [0, 1, 2, 3])
    assert row["dof"] == 2 and row["chi2"] < 1e-6
    flat = dc.CandidateResult(PLATE.name, GRID_P, np.array([base5, base5 + 0.1 * heights5, base5 + 0.1 * heights5]),
                              True)
    rising = dc.CandidateResult("bond_crushing", [0.002, 0.02, 0.2],
                                np.array([base5, base5 + 0.05 * heights5, base5 + 0.1 * heights5]), True)
    y = np.exp(base5 + 0.1 * heights5 + 0.1 * heights5)
    add = dc._pair_row(flat, rising, base5, y, s, 0.0, 0.8, [0, 1, 2, 3])
    assert add["dof"] == 2
    assert add["theta_bound"] == [[0.17, 1.0], None]


def test_the_joint_pair_names_nothing_on_data_the_baseline_explains():
    jr, res = _joint(), _singles()
    s = np.full(4, 0.01)
    y = np.exp(BASE + 0.5 * s * np.array([-1.0, 0.7, 0.2, 0.0]))
    rows, base = dc.score(res, BASE, y, s, CAL, joint={(PLATE.name, SCAN.name): jr})
    assert dc.name_cause(rows, base)["verdict"] == "none"
    pair = next(r for r in rows if r["kind"] == "pair")
    assert pair["evidence_nats"] < 0.0 and not pair["named_if_best"]


def _record(name, theta, readings=None):
    r = {"candidate": name, "theta": theta, "force_N": {f"{h:g}": 1.0 for h in HEIGHTS}, "X9": 0.5, "u": 9.0,
         "design_round": 0}
    if readings is not None:
        r["readings"] = readings
    return r


def _readings(tp, grid=GRID_M):
    return {SCAN.name: [{"theta": tm, "level": 1.1,
                         "force_N": {f"{h:g}": float(math.exp(v)) for h, v in
                                     zip(HEIGHTS, BASE + _joint_effect(tp, tm))}} for tm in grid[::-1]]}


def test_the_joint_design_is_built_from_the_workers_readings_in_order():
    """Records in any order, each physical point's readings listed from the longest interval down: the joint
    table sorted by both parameters; the measurement's own records (no readings) are not a pair."""
    recs = [_record(PLATE.name, tp, _readings(tp)) for tp in (1.0, 0.03, 0.17)]
    recs.append({"candidate": SCAN.name, "theta": 10.0, "force_N": {f"{h:g}": 1.0 for h in HEIGHTS}})
    joint = dc.joint_results_from_records(recs, HEIGHTS)
    assert list(joint) == [(PLATE.name, SCAN.name)]
    jr = joint[(PLATE.name, SCAN.name)]
    assert jr.grid_physical == GRID_P and jr.grid_measurement == pytest.approx(GRID_M)
    assert np.allclose(jr.log_force, _joint().log_force, atol=1e-12)


def test_a_physical_candidate_read_on_different_measurement_designs_has_no_joint_design():
    """A point with no readings, or read on another grid: the pair falls back to the additive model."""
    recs = [_record(PLATE.name, tp, _readings(tp)) for tp in (0.03, 0.17)] + [_record(PLATE.name, 1.0)]
    assert dc.joint_results_from_records(recs, HEIGHTS) == {}
    recs = [_record(PLATE.name, tp, _readings(tp)) for tp in (0.03, 0.17)]
    recs.append(_record(PLATE.name, 1.0, _readings(1.0, grid=list(np.geomspace(10.0, 40.0, 4)))))
    assert dc.joint_results_from_records(recs, HEIGHTS) == {}


def test_the_pair_design_rows_carry_both_parameters_and_the_level():
    recs = [_record(PLATE.name, 0.17, _readings(0.17))]
    rows = dc.pair_design_rows(recs, HEIGHTS)
    assert len(rows) == len(GRID_M)
    assert {r["candidate"] for r in rows} == {f"{PLATE.name}+{SCAN.name}"}
    assert sorted(r["theta_measurement"] for r in rows) == pytest.approx(GRID_M)
    first = min(rows, key=lambda r: r["theta_measurement"])
    assert first["theta"] == 0.17 and first["level"] == 1.1 and first["X9"] == 0.5
    assert first["force_50mm_N"] == pytest.approx(math.exp(BASE[0] + _joint_effect(0.17, 10.0)[0]))


def test_a_physical_point_reads_the_measurement_off_its_own_contacts(monkeypatch):
    """The worker reads each measurement candidate off the contacts of its own drops, the calibration
    height's from its last recalibration drop, never the baseline's; without measurement candidates it reads
    nothing."""
    seen = {}

    def drop(model, params, h):
        return 2.0, 0.2, {"drop": (params[PLATE.parameter], h)}, 0.1

    def recalibrated(model, params, jac, *a, **k):
        return dict(params, bond_stiffness_MN_per_m3=0.4), (6.8, 0.21), 2, True, {"drop": (params[PLATE.parameter],
                                                                                            "recalibration")}

    def points(cand, grid, contacts, cal_h, target, forces, with_scatter=True):
        seen.update(cand=cand.name, grid=list(grid), contacts=contacts, target=target, scatter=with_scatter,
                    forces=forces)
        return [{"candidate": cand.name, "theta": t, "level": 1.0, "force_N": {"350": 6.8}} for t in grid]

    monkeypatch.setattr(dc, "_drop", drop)
    monkeypatch.setattr(dc, "_recalibrated", recalibrated)
    monkeypatch.setattr(dc, "measurement_points", points)
    model = dc.Model({"bond_stiffness_MN_per_m3": 0.5}, {}, "", HEIGHTS, 350.0, 6.84, 0.21)
    job = {"model": model, "candidate": PLATE.name, "theta": 0.2, "jacobian": None,
           "measurement": [(SCAN.name, [10.0, 20.0])]}
    rec = dc.physical_point(job)
    assert seen["cand"] == SCAN.name and seen["grid"] == [10.0, 20.0] and seen["target"] == 6.84
    assert seen["contacts"] == {50.0: {"drop": (0.2, 50.0)}, 150.0: {"drop": (0.2, 150.0)},
                                250.0: {"drop": (0.2, 250.0)}, 350.0: {"drop": (0.2, "recalibration")}}
    assert not seen["scatter"] and seen["forces"] == {50.0: 2.0, 150.0: 2.0, 250.0: 2.0, 350.0: 6.8}
    assert [p["theta"] for p in rec["readings"][SCAN.name]] == [10.0, 20.0]
    assert rec["force_N"]["350"] == 6.8 and rec["force_N"]["50"] == 2.0
    seen.clear()
    assert "readings" not in dc.physical_point(dict(job, measurement=[]))
    assert seen == {}


def test_a_named_joint_pair_is_rerun_as_the_pair_and_an_additive_one_through_its_better_half():
    joint = {"candidate": "A+B", "kind": "pair", "approximation": dc.JOINT}
    additive = {"candidate": "A+C", "kind": "pair", "approximation": "effects added in ln F"}
    rows = [joint, additive, {"candidate": "A", "kind": "physical"}, {"candidate": "B", "kind": "measurement"}]
    assert dc.extension_candidate(rows, {"verdict": "named", "cause": "A+B"}) == (joint, "named pair")
    row, label = dc.extension_candidate(rows, {"verdict": "named", "cause": "A+C"})
    assert row is rows[2] and label == "the better half of the named pair"


def test_the_held_out_rmse_of_a_joint_pair_refits_both_parameters():
    """On data the joint design makes exactly, the pair's held-out predictions are the data (RMSE near 0), the
    baseline's are not, and the gain is large; the held-out predictions are the pair's own fits without each
    height."""
    jr = _joint()
    s = np.full(4, 0.01)
    y = np.exp(jr.at(0.17, 20.0))
    assert dc.heldout_rmse(jr, BASE, y, s, CAL) < 1e-6 * dc.heldout_rmse(None, BASE, y, s, CAL)
    g = dc.heldout_gain(jr, BASE, y, s, CAL, n_boot=20)
    assert g["gain"] > 100.0 and g["gain_ci_95"][0] > 1.0
    total, dens, pred = jr.held_out(y, s, [0, 1, 2])
    assert np.allclose(pred[:3], y[:3], rtol=1e-9) and np.isnan(pred[3])
    assert total == pytest.approx(float(np.sum(dens[:3])))


def test_the_extended_pair_reads_the_measurement_off_its_own_drops(monkeypatch):
    """The extension of a named pair: the physical half recalibrated and dropped on every packing, the
    measurement read off those drops' contacts (not the validation runs'), its level set so that the first
    packing's calibration height reads the measured force."""
    peaks = {50.0: 3.0, 150.0: 4.5, 250.0: 5.5, 350.0: 6.5}

    def seed_drop(job):
        model, params, packing, h, keep = job
        scale = 1.0 if packing == "p1" else 1.1
        return peaks[h] * scale, 0.2, (_pulse(peaks[h] * scale) if keep else None)

    monkeypatch.setattr(dc, "_seed_drop", seed_drop)
    monkeypatch.setattr(dc, "_recalibration", lambda job: (dict(job[1], bond_stiffness_MN_per_m3=0.4), 2, True))
    model = dc.Model({"bond_stiffness_MN_per_m3": 0.5}, {}, "p1", HEIGHTS, 350.0, 6.84, 0.21)
    sat = dc.BY_NAME["sensor_saturation"]
    validation = {1: {h: _pulse(100.0) for h in HEIGHTS}, 2: {h: _pulse(100.0) for h in HEIGHTS}}
    out = dc.extended_model(model, PLATE, 0.2, None, {1: "p1", 2: "p2"}, validation,
                            measurement=(sat, 1.0))
    assert out["candidate"] == PLATE.name and out["measurement"] == sat.name and out["theta_measurement"] == 1.0
    assert out["physical_force_N"]["2"]["50"] == pytest.approx(3.3)
    # 1 MPa: no sensel saturates, so the reading is the level times the drop's own peak
    assert out["level"] == pytest.approx(6.84 / 6.5, rel=1e-6)
    assert out["force_N"]["1"]["350"] == pytest.approx(6.84, rel=1e-3)
    assert out["force_N"]["2"]["50"] == pytest.approx(3.3 * 6.84 / 6.5, rel=1e-3)
    assert out["X9"] == 0.4 and out["recalibrated"]
    assert set(out["reading_cv"]) == {"1", "2"} and set(out["reading_cv"]["2"]) == {"50", "150", "250", "350"}
    # without the pair: the drops' own forces, no contacts kept
    plain = dc.extended_model(model, PLATE, 0.2, None, {1: "p1", 2: "p2"}, validation)
    assert plain["force_N"]["2"]["50"] == pytest.approx(3.3) and "measurement" not in plain


def test_the_stage_reruns_a_named_joint_pair_and_measures_its_gain_on_the_joint_design(tmp_path, monkeypatch):
    """run_stage with the design stubbed: where the verdict names a physical x measurement pair scored on its
    joint design, the extension drops the physical half at its fit and reads the measurement through at its
    own, and the held-out gain is the joint design's."""
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    peaks = {50.0: 2.6, 150.0: 4.4, 250.0: 5.7, 350.0: 6.84}
    summaries = []
    for seed in (1, 2):
        for h in HEIGHTS:
            d = tmp_path / f"val-{h:g}-s{seed}"
            d.mkdir()
            np.savez(d / "plate_contacts.npz", **_pulse(peaks[h]))
            (d / "summary.json").write_text(json.dumps(
                {"specimen": "pot", "drop_height_mm": h, "seed": seed, "impact_force_N": peaks[h],
                 "parameters_paper_units": {"bond_stiffness_MN_per_m3": 0.5}}))
            summaries.append(d / "summary.json")
    jr, singles = _joint(), _singles()
    s = np.full(4, 0.01)
    rows, base = dc.score(singles, BASE, np.exp(jr.at(0.17, 20.0)), s, CAL, joint={(PLATE.name, SCAN.name): jr})
    monkeypatch.setattr(dc, "design_and_score", lambda *a, **k: {
        "records": [], "results": singles, "joint": {(PLATE.name, SCAN.name): jr}, "rows": rows, "baseline": base,
        "jacobian": [[1.0, 0.0], [0.0, 1.0]], "rounds": 0})
    called = {}

    def extended(model, cand, theta, jac, packings, contacts, workers=1, measurement=None, forces=None):
        called.update(candidate=cand.name, theta=theta, measurement=measurement, packings=packings)
        return {"candidate": cand.name, "theta": theta, "force_N": {str(k): {f"{h:g}": peaks[h] for h in HEIGHTS}
                                                                     for k in packings}}

    def gain(result, *a, **k):
        called["gain_model"] = result
        return {"gain": 1.0}

    monkeypatch.setattr(dc, "extended_model", extended)
    monkeypatch.setattr(dc, "heldout_gain", gain)
    out = {k: tmp_path / "out" / f"{k}.{ext}" for k, ext in (("design", "csv"), ("candidates", "csv"),
                                                             ("verdict", "json"))}
    verdict = dc.run_stage(summaries, {1: "p1", 2: "p2"}, {}, root / "data" / "raw", 0.21, 350.0, out)
    assert verdict["verdict"] == "named" and verdict["cause"] == f"{PLATE.name}+{SCAN.name}"
    assert called["candidate"] == PLATE.name and called["theta"] == pytest.approx(0.17)
    m_cand, m_theta = called["measurement"]
    assert m_cand is SCAN and m_theta == pytest.approx(20.0)
    assert called["gain_model"] is jr and called["packings"] == {1: "p1", 2: "p2"}
    assert verdict["extension"]["label"] == "named pair"
