"""potcal.calibration's search for the unloading ratio, step by step, and the fit's record on a stub drop
(issue 38: the survivors of its mutation run).  No DEM here: the pot's restitution is a given function of u."""
import math

import numpy as np
import pytest

from potcal import calibration as cal

FACTORS = [{"symbol": "X9", "name": "bond_stiffness", "unit": "MN/m3"},
           {"symbol": "X11", "name": "bond_radius", "unit": "mm"}]
BASE = {"X9": 0.7, "X11": 2.08}


def kinked(b_below, b_above, u0=36.0, target=0.21):
    """A restitution that falls as u^b_below below u0 and as u^b_above above it, through target at u0."""
    return lambda u: target * (u / u0) ** (b_below if u < u0 else b_above)


def test_the_secant_uses_the_measured_slope():
    """e = 0.21 (u / 3000)^-0.2 from u = 30: a first step along the guessed slope (-0.5), a second along the
    measured one, clipped to a factor of 10, and then the secant is exact: four evaluations."""
    f = kinked(-0.2, -0.2, u0=3000.0)
    fit = cal.fit_unloading_ratio(f, 0.21, relative_tolerance=1e-9)
    us = [u for u, _ in fit["evaluations"]]
    g0 = -0.2 * math.log(30 / 3000)
    assert us[1] == pytest.approx(30 * math.exp(g0 / 0.5), rel=1e-12)
    assert us[2] == pytest.approx(10 * us[1], rel=1e-12)
    assert len(us) == 4 and fit["converged"] and fit["value"] == pytest.approx(3000.0, rel=1e-9)


def test_no_rebound_comes_back_halfway_in_log_u():
    """From u = 500, where the pot sticks, the next try is halfway back to the lower bound in ln u."""
    f = kinked(-0.6, -0.6)
    stuck = lambda u: 0.0 if u > 100.0 else f(u)   # noqa: E731
    fit = cal.fit_unloading_ratio(stuck, 0.21, relative_tolerance=1e-6, start=500.0)
    us = [u for u, _ in fit["evaluations"]]
    assert us[1] == pytest.approx(math.sqrt(500.0), rel=1e-12) and fit["evaluations"][0][1] == 0.0
    assert fit["converged"] and fit["value"] == pytest.approx(36.0, rel=1e-5)


def test_out_of_evaluations_before_a_straddle_is_not_converged():
    f = kinked(-0.2, -0.2, u0=3000.0)
    fit = cal.fit_unloading_ratio(f, 0.21, relative_tolerance=1e-9, max_evaluations=3)
    assert not fit["converged"] and len(fit["evaluations"]) == 3
    assert fit["value"] == pytest.approx(fit["evaluations"][-1][0])      # the evaluation nearest the target


def test_once_straddled_the_search_is_regula_falsi():
    """From u = 300 (rebound too low) to 30 (too high): the root is bracketed, and each next point is the
    false position of the closest straddling pair (Illinois: the stale end's value halved after two steps
    on one side), not a secant through the last two points."""
    f = kinked(-0.2, -1.0)
    fit = cal.fit_unloading_ratio(f, 0.21, relative_tolerance=1e-4, start=300.0)
    ev = fit["evaluations"]
    assert [round(u, 6) for u, _ in ev[:2]] == [300.0, 30.0]
    g = [(math.log(u), math.log(e / 0.21)) for u, e in ev]

    def false_position(lo, hi):
        return math.exp((lo[0] * hi[1] - hi[0] * lo[1]) / (hi[1] - lo[1]))
    assert ev[2][0] == pytest.approx(false_position(g[1], g[0]), rel=1e-12)
    assert g[2][1] > 0                                             # still below the root: lo moves
    assert ev[3][0] == pytest.approx(false_position(g[2], g[0]), rel=1e-12)
    assert g[3][1] > 0                                             # the same side again: hi's value halved
    assert ev[4][0] == pytest.approx(false_position(g[3], (g[0][0], 0.5 * g[0][1])), rel=1e-12)
    assert fit["converged"] and all(30.0 * (1 - 1e-12) <= u <= 300.0 * (1 + 1e-12) for u, _ in ev[1:])


def test_count_curve():
    d = {3: [0.001, 0.002, 0.002, 0.004], 5.0: [0.0015]}
    assert cal.count_curve(d, [0.0, 0.002, 0.003, 0.01]) == {3: [0, 1, 3, 4], 5: [0, 1, 1, 1]}
    assert list(cal.count_curve(d, [0.002])) == [3, 5]


def test_resolving_the_yield_pressure_keeps_the_other_settings():
    factors = [{"symbol": "X10", "name": "ultimate_stress", "unit": "MPa", "low": 0.06, "high": 0.16}]
    out = cal.resolve_yield_pressure({"yield_pressure_pot_steel_MPa": "ultimate_stress", "rayleigh_fraction": 0.05},
                                     factors)
    assert out == {"yield_pressure_pot_steel_MPa": pytest.approx(0.11), "rayleigh_fraction": 0.05}


def _stub_drops(monkeypatch, law):
    """calibration._drop_restitution replaced: each seed's pot rebounds with law(u) (seed 2 a little higher)."""
    seen = []

    def drop(job):
        seen.append(job)
        u = job["params"]["bond_unloading_stiffness_ratio"]
        return job["seed"], law(u) * (1.01 if job["seed"] == 2 else 0.99), 1.5
    monkeypatch.setattr(cal, "_drop_restitution", drop)
    return seen


def test_the_fit_record_on_stub_drops(monkeypatch):
    seen = _stub_drops(monkeypatch, kinked(-0.6, -0.6))
    rec = cal.unloading_ratio_fit({1: "/p/seed1", 2: "/p/seed2"}, BASE, FACTORS, {"rayleigh_fraction": 0.05},
                                  350.0, (0.21, 0.014, 10, "bounce.csv"), relative_tolerance=1e-6)
    assert rec["key"] == "bond_unloading_stiffness_ratio" and rec["converged"]
    assert rec["value"] == pytest.approx(36.0, rel=1e-5)                  # the mean of 1.01 and 0.99 is 1
    assert rec["target"] == {"restitution": 0.21, "ci_half_width": 0.014, "n": 10, "source": "bounce.csv"}
    assert rec["restitution_at_value"] == pytest.approx(0.21, rel=1e-6)
    assert rec["restitution_by_seed_at_value"] == {1: pytest.approx(0.21 * 0.99, rel=1e-5),
                                                   2: pytest.approx(0.21 * 1.01, rel=1e-5)}
    lo, hi = rec["interval_from_measurement"]
    assert lo == pytest.approx(36.0 * (0.224 / 0.21) ** (1 / -0.6), rel=1e-4) and hi > rec["value"] > lo
    assert rec["local_exponent_dlne_dlnu"] == pytest.approx(-0.6, rel=1e-6)
    assert rec["point"] == BASE and rec["drop_height_mm"] == 350.0 and rec["seeds"] == [1, 2]
    n = len(rec["evaluations"])
    assert rec["drop_seconds"] == pytest.approx(2 * 1.5 * n) and rec["evaluations"][0]["u"] == pytest.approx(cal.U_START, rel=1e-12)
    assert rec["evaluations"][0]["restitution_by_seed"] == {1: pytest.approx(0.99 * kinked(-0.6, -0.6)(30.0)),
                                                            2: pytest.approx(1.01 * kinked(-0.6, -0.6)(30.0))}
    assert rec["method"].startswith("secant steps, then Illinois regula falsi") and "1.00e-04 %" not in rec["method"]
    assert "to 0.00%" in rec["method"]
    job = seen[0]
    assert job["packing"] == "/p/seed1" and job["drop_height_mm"] == 350.0 and job["seed"] == 1
    assert job["params"]["bond_stiffness_MN_per_m3"] == 0.7 and job["params"]["bond_radius_mm"] == 2.08
    with pytest.raises(ValueError, match="did not reach a restitution within 0.10% of 0.21 in 2 evaluations"):
        monkeypatch.setattr(cal, "fit_unloading_ratio", lambda f, mean, relative_tolerance: {
            "converged": False, "evaluations": [(30.0, f(30.0)), (40.0, f(40.0))], "value": 30.0})
        cal.unloading_ratio_fit({1: "/p"}, BASE, FACTORS, {}, 350.0, (0.21, 0.01, 5, "x"), relative_tolerance=1e-3)


def test_the_pool_is_no_larger_than_the_seeds(monkeypatch):
    import concurrent.futures
    made = []

    class Pool:
        def __init__(self, max_workers):
            made.append(max_workers)

        def map(self, fn, jobs):
            return map(fn, jobs)

        def shutdown(self):
            made.append("shut")
    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", Pool)
    _stub_drops(monkeypatch, kinked(-0.6, -0.6))
    cal.unloading_ratio_fit({1: "a", 2: "b"}, BASE, FACTORS, {}, 350.0, (0.21, 0.01, 5, "x"), workers=4)
    assert made == [2, "shut"]
    made.clear()
    cal.unloading_ratio_fit({1: "a", 2: "b", 3: "c"}, BASE, FACTORS, {}, 350.0, (0.21, 0.01, 5, "x"), workers=2)
    assert made == [2, "shut"]
    made.clear()
    cal.unloading_ratio_fit({1: "a", 2: "b"}, BASE, FACTORS, {}, 350.0, (0.21, 0.01, 5, "x"), workers=1)
    assert made == []                                                    # one worker: no pool


# --- the bond formation distance ------------------------------------------------------------------------------

def test_pair_distances_grow_the_cutoff_by_a_quarter_at_a_time():
    r = 0.001
    # four spheres on a line at gaps 2.5 r, 3.0 r and 5.0 r: none within 2.2 r, two within 2.2 r * 1.25 ** 2
    x = np.array([[0.0, 0.0, 0.0], [2.5 * r, 0.0, 0.0], [5.5 * r, 0.0, 0.0], [10.5 * r, 0.0, 0.0]])
    d = cal.pair_distances(x, r, 1)
    np.testing.assert_allclose(d, [2.5 * r])                      # within 2.75 r: one pair
    d = cal.pair_distances(x, r, 2)
    np.testing.assert_allclose(d, [2.5 * r, 3.0 * r])             # within 3.4375 r: two
    # the last cutoff tried is 2.2 r * 1.25 ** 19; a pair beyond it is refused, naming the cutoff after
    far = np.array([[0.0, 0.0, 0.0], [2.2 * r * 1.25 ** 19.5, 0.0, 0.0]])
    with pytest.raises(ValueError, match=f"a packing of 2 spheres has fewer than 1 pairs within "
                                         f"{2.2 * r * 1.25 ** 20 * 1e3:.3g} mm"):
        cal.pair_distances(far, r, 1)
    near = np.array([[0.0, 0.0, 0.0], [2.2 * r * 1.25 ** 18.5, 0.0, 0.0]])
    np.testing.assert_allclose(cal.pair_distances(near, r, 1), [2.2 * r * 1.25 ** 18.5])


def test_the_formation_fit_record(monkeypatch):
    import potcal.model.pot as pot
    r = 0.001
    lines = {1: [0.0, 2.1, 4.3, 6.6], 2: [0.0, 2.05, 4.2, 6.4]}          # spheres on a line, gaps in r
    monkeypatch.setattr(pot, "read_pot", lambda folder: (
        np.array([[v * r, 0.0, 0.0] for v in lines[int(folder[-1])]]), r, {}))
    rec, distances = cal.bond_formation_fit({2: "seed2", 1: "seed1"}, 2)
    assert rec["key"] == "bond_formation_distance_mm" and rec["seeds"] == [1, 2]
    assert rec["value"] == rec["bond_formation_distance_mm"]
    np.testing.assert_allclose(distances[1], [2.1 * r, 2.2 * r, 2.3 * r])
    np.testing.assert_allclose(distances[2], [2.05 * r, 2.15 * r, 2.2 * r])
    # merged: 2.05, 2.1, 2.15, 2.2, 2.2, 2.3 (r): the 4th and 5th, both 2.2 r
    assert rec["value"] == pytest.approx(2.2, rel=1e-12)
    assert rec["method"].endswith("count reaches the target; bonds form below it (strictly)")


def test_a_missing_calibration_height_names_the_sheet_and_column():
    import pandas as pd
    from potcal.errors import InputError
    table = pd.DataFrame({"pair": ["pot-steel"], "drop_height_mm": [350.0], "n": [10], "mean": [0.21],
                          "ci_half_width": [0.014]})
    with pytest.raises(InputError) as err:
        cal.restitution_target(table, "pot-steel", 500)
    assert str(err.value).startswith("bounce.csv, column 'drop_height_mm': expected trials of the pair pot-steel")
    assert err.value.got == [350.0]
