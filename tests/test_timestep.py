"""The time step chosen by measured convergence (potcal.timestep): the Richardson reference, the rule that
chooses the step from a convergence study's drops, and the workflow's reading of the study's result."""
import json
import math

import numpy as np
import pytest

from potcal import timestep as ts
from potcal.errors import InputError


# ----------------------------------------------------------------------------- the reference
@pytest.mark.parametrize("order", [1.0, 2.0, 3.0])
def test_reference_recovers_a_planted_limit_and_order(order):
    f = [0.005, 0.01, 0.02]
    y = [6.8 + 0.3 * x ** order for x in f]
    y0, unc, p = ts.reference(f, y)
    assert y0 == pytest.approx(6.8, rel=1e-12, abs=1e-12)
    assert p == pytest.approx(order, rel=1e-9)
    assert unc == pytest.approx(0.3 * 0.005 ** order, rel=1e-6)


def test_reference_uses_only_the_three_smallest_fractions():
    f = [0.4, 0.005, 0.02, 0.01, 0.1]
    y = [99.0 if x > 0.02 else 1.0 + 2.0 * x ** 2 for x in f]
    y0, _, p = ts.reference(f, y)
    assert y0 == pytest.approx(1.0, rel=1e-12) and p == pytest.approx(2.0)


@pytest.mark.parametrize("y", [[1.0, 1.001, 1.0005],     # not monotone: no clean order
                               [1.0, 1.0 + 1e-3, 1.0 + 1.001e-3],   # order < 0.5
                               [1.0, 1.0, 1.0]])         # no change at all
def test_reference_without_a_clean_order_is_the_smallest_step_with_its_change_as_uncertainty(y):
    y0, unc, p = ts.reference([0.005, 0.01, 0.02], y)
    assert p is None and y0 == y[0] and unc == pytest.approx(abs(y[1] - y[0]))


# ----------------------------------------------------------------------------- the rule
def planted_rows(error_per_fraction, seed_offsets, fractions=(0.005, 0.01, 0.02, 0.05, 0.1, 0.2),
                 failed=(), missing_restitution=False):
    """Drops of two points at two heights on seeds 1-3 whose observables are a level per case times
    (1 + seed offset) times (1 + error(f)), the error planted: error_per_fraction(observable, f)."""
    rows = []
    for point, level in (("centre", 5.0), ("corner", 9.0)):
        for h in (50.0, 350.0):
            for seed, off in seed_offsets.items():
                for f in fractions if seed in (1, 2) else (ts.PAPER_FRACTION,):
                    if (point, h, f) in failed:
                        rows.append({"point": point, "height_mm": h, "seed": seed, "fraction": f,
                                     "status": "BlowUpError: planted", "wall_seconds": 1.0})
                        continue
                    row = {"point": point, "height_mm": h, "seed": seed, "fraction": f, "status": "ok",
                           "steps": int(100 / f), "wall_seconds": 1.0, "stability_limit_s": 4e-5,
                           "rayleigh_time_step_s": 1e-4}
                    for obs in ts.OBSERVABLES:
                        row[obs] = level * (1.0 + off) * (1.0 + error_per_fraction(obs, f)) * (h / 100.0)
                    if missing_restitution and h == 50.0:
                        row["restitution"] = None
                    rows.append(row)
    return rows


SPREAD = {1: -0.01, 2: 0.0, 3: 0.01}   # a relative SD of 1 % between the packings


def test_the_chosen_step_is_the_largest_within_a_third_of_the_seed_spread():
    # second-order errors 0.5 f^2 in the force: 0.0002 at 2 %, 0.00125 at 5 %, 0.005 at 10 %
    rows = planted_rows(lambda obs, f: 0.5 * f * f if obs == "peak_force_stored_N" else 0.0, SPREAD)
    out = ts.analyse(rows, {1, 2, 3})
    for obs in ts.OBSERVABLES:
        assert out["seed_spread"][obs]["pooled_relative_sd"] == pytest.approx(0.01, rel=1e-9)
        assert out["tolerance"][obs] == pytest.approx(0.01 / 3, rel=1e-9)   # below the 0.5 % cap
    # 0.00125 at 5 % is within 0.0033, 0.005 at 10 % is not
    assert out["default_rayleigh_fraction"] == 0.05
    worst = out["by_fraction"]["0.1"]["worst"]["peak_force_stored_N"]
    assert worst["max_relative_error"] == pytest.approx(0.5 * 0.1 ** 2, rel=1e-6) and not worst["within_tolerance"]
    assert out["observed_order_median"]["peak_force_stored_N"] == pytest.approx(2.0, rel=1e-6)
    # the paper's step against the reference
    assert out["paper_step_error"]["peak_force_stored_N"]["max_relative_error"] == pytest.approx(0.5e-4, rel=1e-6)


def test_the_tolerance_is_never_more_than_half_a_percent():
    rows = planted_rows(lambda obs, f: 0.2 * f if obs == "restitution" else 0.0, {1: -0.1, 2: 0.0, 3: 0.1})
    out = ts.analyse(rows, {1, 2, 3})
    assert out["tolerance"]["restitution"] == ts.MAX_TOLERANCE
    # first order, 0.2 f: 0.004 at 2 % is within 0.5 %, 0.01 at 5 % is not
    assert out["default_rayleigh_fraction"] == 0.02


def test_a_failed_run_stops_the_choice_below_its_step():
    rows = planted_rows(lambda obs, f: 0.0, SPREAD, failed={("corner", 350.0, 0.1)})
    out = ts.analyse(rows, {1, 2, 3})
    assert out["default_rayleigh_fraction"] == 0.05
    assert out["by_fraction"]["0.1"]["failed_runs"] and not out["by_fraction"]["0.1"]["within_tolerance"]


def test_an_observable_a_run_does_not_have_is_left_out_of_its_case():
    rows = planted_rows(lambda obs, f: 0.0, SPREAD, missing_restitution=True)
    out = ts.analyse(rows, {1, 2, 3})
    cases = {(c["point"], c["drop_height_mm"]) for c in out["cases"] if "restitution" in c["observables"]}
    assert cases == {("centre", 350.0), ("corner", 350.0)}
    assert out["default_rayleigh_fraction"] == 0.2


# ----------------------------------------------------------------------------- the workflow's reading
MODEL = {"contact_while_bonded": False, "rolling_friction_torque": "implicit", "use_bulk_density": True,
         "particle_radius_mm": 1.3, "n_particles": None, "scale_bond_radius": False, "start_gap_mm": 0.5,
         "plate": {"density_kg_m3": 7850, "shear_modulus_MPa": 70000, "poisson_ratio": 0.3},
         "bond_formation_distance_mm": 5.12, "bond_compressive_strength_MPa": None,
         "bond_unloading_stiffness_ratio": 36.16, "yield_pressure_pot_steel_MPa": 0.1}
FACTORS = [{"symbol": "X9", "name": "bond_stiffness", "unit": "MN/m3", "low": 0.2, "high": 1.2},
           {"symbol": "X11", "name": "bond_radius", "unit": "mm", "low": 1.56, "high": 2.6}]


@pytest.fixture
def study(tmp_path):
    path = tmp_path / "timestep_convergence.json"
    path.write_text(json.dumps({"default_rayleigh_fraction": 0.2, "model": MODEL, "factors": FACTORS}))
    return path


def test_a_number_is_used_as_given(study):
    assert ts.resolve(dict(MODEL, rayleigh_fraction=0.01), FACTORS, study) == (0.01, "dem.rayleigh_fraction")
    # even where the study would not apply
    assert ts.resolve(dict(MODEL, rayleigh_fraction=0.05, contact_while_bonded=True), FACTORS, "nowhere")[0] == 0.05


def test_null_takes_the_studys_step(study):
    settings = dict(MODEL, rayleigh_fraction=None, bond_unloading_stiffness_ratio=12.0)   # refitted: still on
    assert ts.resolve(settings, FACTORS, study) == (0.2, str(study))
    narrower = [dict(FACTORS[0], low=0.3, high=1.0), FACTORS[1]]
    assert ts.resolve(settings, narrower, study)[0] == 0.2


@pytest.mark.parametrize("key, value", [("contact_while_bonded", True), ("rolling_friction_torque", "capped"),
                                        ("particle_radius_mm", 2.0), ("plate", {"density_kg_m3": 1})])
def test_another_model_is_refused_naming_the_key(study, key, value):
    with pytest.raises(InputError, match=rf"config key 'dem.{key}'.*time-step study.*dem.rayleigh_fraction"):
        ts.resolve(dict(MODEL, rayleigh_fraction=None, **{key: value}), FACTORS, study)


@pytest.mark.parametrize("key", ["bond_unloading_stiffness_ratio", "yield_pressure_pot_steel_MPa"])
def test_a_mechanism_switched_off_is_another_model(study, key):
    with pytest.raises(InputError, match=rf"'dem.{key}'.*on, as in the model"):
        ts.resolve(dict(MODEL, rayleigh_fraction=None, **{key: None}), FACTORS, study)


def test_factor_ranges_beyond_the_study_are_refused(study):
    wider = [dict(FACTORS[0], high=1.6), FACTORS[1]]
    with pytest.raises(InputError, match=r"config key 'factors.X9'.*inside the one.*0.2 to 1.2.*0.2 to 1.6"):
        ts.resolve(dict(MODEL, rayleigh_fraction=None), wider, study)


@pytest.mark.parametrize("content, match", [("{", "not JSON"), ("[]", "a JSON object"),
                                            ('{"default_rayleigh_fraction": null, "model": {}, "factors": []}',
                                             "default_rayleigh_fraction"),
                                            ('{"default_rayleigh_fraction": 1.5, "model": {}, "factors": []}',
                                             "default_rayleigh_fraction"),
                                            ('{"default_rayleigh_fraction": 0.1, "factors": []}', "model")])
def test_a_damaged_study_file_is_refused_naming_it(tmp_path, content, match):
    path = tmp_path / "study.json"
    path.write_text(content)
    with pytest.raises(InputError, match=match) as err:
        ts.resolve(dict(MODEL, rayleigh_fraction=None), FACTORS, path)
    assert str(path) in str(err.value)
    with pytest.raises(InputError, match="cannot be read"):
        ts.resolve(dict(MODEL, rayleigh_fraction=None), FACTORS, tmp_path / "absent.json")


def test_the_shipped_study_is_readable_and_chose_a_step():
    """The repo's result file (benchmarks/results/timestep_convergence.json) is what the default config reads."""
    from support import ROOT
    study = ts.read_study(ROOT / "benchmarks" / "results" / "timestep_convergence.json")
    assert ts.PAPER_FRACTION <= study["default_rayleigh_fraction"] <= 1.0
    assert math.isfinite(sum(study["tolerance"].values()))
    assert np.all([t <= ts.MAX_TOLERANCE for t in study["tolerance"].values()])


def test_cases_outside_the_rule_are_reported_and_do_not_limit_the_choice():
    # the corner at 50 mm errs by 0.2 f (first order); the rule admits the corner at 350 mm and the centre only
    rows = planted_rows(lambda obs, f: 0.0, SPREAD)
    for r in rows:
        if r["status"] == "ok" and (r["point"], r["height_mm"]) == ("corner", 50.0):
            r["peak_force_stored_N"] *= 1.0 + 0.2 * r["fraction"]
    everything = ts.analyse(rows, {1, 2, 3})
    assert everything["default_rayleigh_fraction"] == ts.PAPER_FRACTION   # 0.2 % at 1 %, 0.4 % at 2 %
    scoped = ts.analyse(rows, {1, 2, 3}, rule_cases={("centre", 50.0), ("centre", 350.0), ("corner", 350.0)})
    assert scoped["default_rayleigh_fraction"] == 0.2
    assert scoped["rule_cases"] == [["centre", 50.0], ["centre", 350.0], ["corner", 350.0]]
    out = scoped["by_fraction_everywhere"]["0.1"]["worst"]["peak_force_stored_N"]
    assert out["where"]["point"] == "corner" and out["where"]["drop_height_mm"] == 50.0
    assert not out["within_tolerance"]


def test_the_rule_reads_only_its_observables():
    rows = planted_rows(lambda obs, f: 0.3 * f if obs == "peak_force_N" else 0.0, SPREAD)
    assert ts.analyse(rows, {1, 2, 3})["default_rayleigh_fraction"] < 0.02
    assert ts.analyse(rows, {1, 2, 3}, rule_observables=("peak_force_stored_N", "restitution"))[
        "default_rayleigh_fraction"] == 0.2


def test_each_case_carries_its_reference_and_its_errors():
    """Every case of the analysis holds its values, fractions, Richardson reference (and its uncertainty) and
    the observed order: the reference of an exactly second-order error is the error-free value."""
    rows = planted_rows(lambda obs, f: 0.5 * f * f if obs == "peak_force_stored_N" else 0.0, SPREAD)
    case = ts.analyse(rows, {1, 2, 3})["cases"][0]["observables"]["peak_force_stored_N"]
    assert {"values", "fractions", "reference", "reference_uncertainty", "observed_order",
            "relative_error"} <= set(case)
    assert case["relative_error"] == [ts._relative(y, case["reference"]) for y in case["values"]]
    assert case["observed_order"] == pytest.approx(2.0, rel=1e-6)


def test_a_relative_error_against_a_zero_reference():
    assert ts._relative(2.0, 1.0) == 1.0 and ts._relative(0.5, 2.0) == -0.75
    assert ts._relative(0.0, 0.0) == 0.0 and ts._relative(1e-3, 0.0) == math.inf


def test_the_refusals_name_the_study_s_file_and_what_it_must_hold(tmp_path):
    path = tmp_path / "study.json"
    path.write_text('{"default_rayleigh_fraction": 0.0, "model": {}, "factors": []}')
    with pytest.raises(InputError, match=r"default_rayleigh_fraction: a fraction of the Rayleigh step in \(0, 1\]"):
        ts.read_study(path)
    with pytest.raises(InputError, match=r"the time-step convergence study's result \(benchmarks/dem/"
                                         r"timestep_convergence.py\).*cannot be read"):
        ts.read_study(tmp_path / "absent.json")


def test_a_model_refusal_names_the_config(study):
    with pytest.raises(InputError) as err:
        ts.resolve(dict(MODEL, rayleigh_fraction=None, contact_while_bonded=True), FACTORS, study)
    assert str(err.value).startswith("config, config key 'dem.contact_while_bonded'")


def test_a_range_refusal_names_the_config_and_how_to_measure_it(study):
    wider = [dict(FACTORS[0], high=1.6), FACTORS[1]]
    with pytest.raises(InputError) as err:
        ts.resolve(dict(MODEL, rayleigh_fraction=None), wider, study)
    assert str(err.value).startswith("config, config key 'factors.X9'")
    assert "(0.01 is the paper's; or rerun benchmarks/dem/timestep_convergence.py with this configuration)" in str(err.value)
    # a factor the study did not cover at all is refused by name (not a KeyError)
    with pytest.raises(InputError, match=r"config key 'factors.X99'.*nan to nan"):
        ts.resolve(dict(MODEL, rayleigh_fraction=None), FACTORS + [dict(FACTORS[0], symbol="X99")], study)


def test_a_mechanism_the_study_had_off_is_refused_when_on(study):
    with pytest.raises(InputError, match=r"'dem.bond_compressive_strength_MPa'.*expected dem.bond_compressive_strength_MPa "
                                         r"off \(null\), as in the model"):
        ts.resolve(dict(MODEL, rayleigh_fraction=None, bond_compressive_strength_MPa=0.05), FACTORS, study)


def test_one_drop_s_point_inside_the_study_s_region_takes_its_step(tmp_path):
    path = tmp_path / "study.json"
    factors = [{"symbol": "X9", "name": "bond_stiffness", "unit": "MN/m3", "low": 0.2, "high": 1.2}]
    path.write_text(json.dumps({"default_rayleigh_fraction": 0.2, "model": MODEL, "factors": factors}))
    model = dict(MODEL, rayleigh_fraction=None)
    for x9 in (0.2, 0.7, 1.2):                 # both ends included
        assert ts.resolve_for_point(model, {"bond_stiffness_MN_per_m3": x9}, path) == (0.2, str(path))
    for x9 in (0.19, 1.21, None):
        with pytest.raises(InputError, match="bond_stiffness_MN_per_m3 inside the range"):
            ts.resolve_for_point(model, {"bond_stiffness_MN_per_m3": x9}, path)
    assert ts.resolve_for_point(dict(model, rayleigh_fraction=0.03), {}, "nowhere") == (0.03, "--rayleigh-fraction")


# ----------------------------------------------------------------------------- the mutation run's survivors
def test_three_fractions_not_halving_get_no_richardson_extrapolation():
    """The extrapolation assumes the steps halve; with fractions in the ratios 2.5 and 2 the reference is the
    smallest step's value, its change the uncertainty, and no order."""
    f = [0.005, 0.0125, 0.025]
    y = [1.0 + 2.0 * x ** 2 for x in f]
    y0, unc, p = ts.reference(f, y)
    assert p is None and y0 == y[0] and unc == pytest.approx(y[1] - y[0])


def test_a_failed_run_below_the_paper_s_step_does_not_stop_the_choice():
    """Below the paper's 1 % the drops are the reference's, not candidates for the step: one of them failing
    leaves the choice to the larger fractions (the largest within tolerance, 0.2); the analysis counts the cases
    each fraction's worst error is taken over and says which observables its rule read."""
    rows = planted_rows(lambda obs, f: 0.0, SPREAD, failed={("corner", 350.0, 0.005)})
    out = ts.analyse(rows, {1, 2, 3})
    assert not out["by_fraction"]["0.005"]["within_tolerance"] and out["by_fraction"]["0.005"]["failed_runs"]
    assert out["default_rayleigh_fraction"] == 0.2
    # 2 points x 2 heights x seeds 1 and 2 (seed 3 has the paper's step alone)
    assert out["by_fraction"]["0.1"]["worst"]["peak_force_stored_N"]["cases"] == 8
    assert out["rule_observables"] == list(ts.OBSERVABLES)
    scoped = ts.analyse(rows, {1, 2, 3}, rule_observables=("restitution",))
    assert scoped["rule_observables"] == ["restitution"]


def test_a_model_refusal_says_what_the_config_has(study):
    with pytest.raises(InputError) as err:
        ts.resolve(dict(MODEL, rayleigh_fraction=None, rolling_friction_torque="capped"), FACTORS, study)
    assert "'capped'" in str(err.value)


def test_a_mechanism_refusal_says_what_the_config_has(study):
    with pytest.raises(InputError) as err:
        ts.resolve(dict(MODEL, rayleigh_fraction=None, bond_compressive_strength_MPa=0.0375), FACTORS, study)
    assert "0.0375" in str(err.value)
