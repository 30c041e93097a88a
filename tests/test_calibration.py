"""The model's numbers beyond the paper's factors, fitted to the data (potcal.calibration): the bond formation
distance to a bond count, and the bonds' unloading ratio to a measured restitution, on planted data."""
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from potcal import calibration as cal
from potcal.errors import InputError

sys.path.insert(0, str(Path(__file__).parent / "dem"))   # pot_helpers


# ----------------------------------------------------------------------------- the formation distance
def test_the_distance_gives_the_target_count_on_average():
    rng = np.random.default_rng(3)
    seeds = {s: np.sort(rng.uniform(2.0e-3, 6.0e-3, 5000)) for s in (1, 2, 3)}
    fit = cal.fit_formation_distance(seeds, 3000)
    d = fit["bond_formation_distance_mm"] * 1e-3
    counts = [int(np.count_nonzero(seeds[s] < d)) for s in seeds]
    assert sum(counts) == 3 * 3000                         # the mean is the target exactly
    assert fit["bonds_at_fitted_distance"] == dict(zip(seeds, counts))
    for s, ds in fit["distance_for_target_by_seed_mm"].items():
        assert np.count_nonzero(seeds[s] < ds * 1e-3) == 3000   # each seed's own distance gives it exactly
    assert fit["distance_sd_mm"] == pytest.approx(np.std(list(fit["distance_for_target_by_seed_mm"].values()),
                                                         ddof=1))


def test_identical_packings_share_their_distance():
    d = np.sort(np.linspace(2.6e-3, 5.5e-3, 1001))
    fit = cal.fit_formation_distance({1: d, 2: d.copy()}, 500)
    assert fit["bond_formation_distance_mm"] == pytest.approx(0.5 * (d[499] + d[500]) * 1e3)
    assert fit["distance_sd_mm"] == 0.0 and fit["mean_bonds"] == 500


def test_a_target_beyond_the_listed_pairs_is_refused():
    with pytest.raises(ValueError, match="fewer than the 2000 bonds"):
        cal.fit_formation_distance({1: np.linspace(1, 2, 100)}, 2000)
    with pytest.raises(ValueError, match="at least 1"):
        cal.fit_formation_distance({1: np.linspace(1, 2, 100)}, 0)


def test_pair_distances_of_a_lattice():
    """A simple cubic lattice of spacing a: 3 n^2 (n - 1) nearest pairs at a, then face diagonals at a sqrt 2."""
    n, a = 6, 2.6e-3
    g = np.arange(n) * a
    x = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
    d = cal.pair_distances(x, 1.3e-3, 3 * n * n * (n - 1) + 10)
    nearest = 3 * n * n * (n - 1)
    np.testing.assert_allclose(d[:nearest], a, rtol=1e-12)
    assert d[nearest] == pytest.approx(a * math.sqrt(2), rel=1e-12)
    assert np.all(np.diff(d) >= 0)


# ----------------------------------------------------------------------------- the unloading ratio
def planted(e_at_1=0.9, exponent=-0.6):
    """A restitution that falls as a power of u, the hysteretic pot's shape: e = e1 u^b."""
    calls = []

    def restitution_at(u):
        calls.append(u)
        return e_at_1 * u ** exponent
    return restitution_at, calls


@pytest.mark.parametrize("target", [0.21, 0.05, 0.6])
def test_the_fit_finds_a_planted_power_law_root(target):
    f, calls = planted()
    fit = cal.fit_unloading_ratio(f, target, relative_tolerance=1e-4)
    exact = (target / 0.9) ** (1.0 / -0.6)
    assert fit["converged"] and fit["value"] == pytest.approx(exact, rel=2e-4)
    assert len(calls) <= 5                      # a power law: the secant is exact after two evaluations
    assert fit["evaluations"][0][0] == pytest.approx(cal.U_START, rel=1e-12)


def test_a_curved_restitution_converges_too():
    """Not a power law: e = 0.9 / (1 + 0.08 u) + 0.02."""
    fit = cal.fit_unloading_ratio(lambda u: 0.9 / (1.0 + 0.08 * u) + 0.02, 0.1, relative_tolerance=1e-5)
    u = fit["value"]
    assert 0.9 / (1.0 + 0.08 * u) + 0.02 == pytest.approx(0.1, rel=1e-5)


def test_a_rebound_out_of_reach_is_refused_with_the_range():
    f, _ = planted(e_at_1=0.3)
    with pytest.raises(ValueError, match=r"restitution of 0.5 is out of reach .* u between 1 and 5000"):
        cal.fit_unloading_ratio(f, 0.5)


def test_a_pot_that_sticks_at_large_u_is_bisected_past():
    def f(u):
        return 0.0 if u > 60.0 else 0.9 * u ** -0.6   # no rebound at all beyond u = 60
    fit = cal.fit_unloading_ratio(f, 0.21, relative_tolerance=1e-4)
    assert fit["converged"] and fit["value"] == pytest.approx((0.21 / 0.9) ** (1 / -0.6), rel=2e-4)


def test_the_interval_maps_the_measurement_through_the_local_power_law():
    f, _ = planted()
    fit = cal.fit_unloading_ratio(f, 0.21, relative_tolerance=1e-6)
    lo, hi, b = cal.unloading_ratio_interval(fit["evaluations"], 0.21, 0.014)
    assert b == pytest.approx(-0.6, rel=1e-6)
    assert lo == pytest.approx((0.224 / 0.9) ** (1 / -0.6), rel=1e-6)
    assert hi == pytest.approx((0.196 / 0.9) ** (1 / -0.6), rel=1e-6)


def test_the_target_is_the_measured_pair_at_the_calibration_height():
    table = pd.DataFrame({"pair": ["pot-pot", "pot-steel", "pot-steel"], "drop_height_mm": [350.0, 350.0, 200.0],
                          "n": [10, 10, 5], "mean": [0.37, 0.21, 0.25], "ci_half_width": [0.05, 0.014, 0.02]})
    assert cal.restitution_target(table, "pot-steel", 350)[:3] == (0.21, 0.014, 10)
    with pytest.raises(InputError, match=r"bounce.csv.*calibration height 500 mm"):
        cal.restitution_target(table, "pot-steel", 500)


# ----------------------------------------------------------------------------- on a coarse pot, in the DEM
COARSE = {"rayleigh_fraction": 0.05, "start_gap_mm": 0.5, "scale_bond_radius": True, "bond_formation_distance_mm": None,
          "contact_while_bonded": False, "rolling_friction_torque": "implicit", "plate": None,
          "bond_compressive_strength_MPa": None, "bond_unloading_stiffness_ratio": "fit",
          "yield_pressure_pot_steel_MPa": 0.1}
FACTORS = [{"symbol": "X1", "name": "pot_poisson_ratio", "unit": "-"},
           {"symbol": "X2", "name": "pot_shear_modulus", "unit": "MPa"},
           {"symbol": "X3", "name": "restitution_pot_pot", "unit": "-"},
           {"symbol": "X4", "name": "static_friction_pot_pot", "unit": "-"},
           {"symbol": "X5", "name": "rolling_friction_pot_pot", "unit": "-"},
           {"symbol": "X6", "name": "restitution_pot_steel", "unit": "-"},
           {"symbol": "X7", "name": "static_friction_pot_steel", "unit": "-"},
           {"symbol": "X8", "name": "rolling_friction_pot_steel", "unit": "-"},
           {"symbol": "X9", "name": "bond_stiffness", "unit": "MN/m3"},
           {"symbol": "X10", "name": "ultimate_stress", "unit": "MPa"},
           {"symbol": "X11", "name": "bond_radius", "unit": "mm"}]
BASE = {"X1": 0.37, "X2": 1.4, "X3": 0.37, "X4": 0.84, "X5": 0.39, "X6": 0.21, "X7": 0.79, "X8": 0.28, "X9": 0.7,
        "X10": 0.11, "X11": 2.08}


def test_the_unloading_ratio_fit_matches_a_restitution_the_dem_gave(tmp_path_factory):
    """Plant: drop the coarse pot at u = 12 and take its restitution as the 'measurement'; the fit, started
    from its usual bracket, must find u back (to the restitution's tolerance through the local slope)."""
    from pot_helpers import small_pot
    from potcal import dem_stage
    from potcal.model.drop import run_drop

    folder, _ = small_pot(tmp_path_factory, n=300, seed=2)
    settings = dict(COARSE)
    params = {dem_stage.dem_parameter_name(f): BASE[f["symbol"]] for f in FACTORS}
    planted = run_drop(folder, {**params, **dem_stage.model_extras(dict(settings, bond_unloading_stiffness_ratio=12.0))},
                       0.35, rayleigh_fraction=0.05, scale_bond_radius=True,
                       **dem_stage.model_conventions(settings)).summary["restitution"]
    rec = cal.unloading_ratio_fit({2: folder}, BASE, FACTORS, settings, 350.0, (planted, 0.01, 10, "planted"),
                                  relative_tolerance=1e-3)
    assert rec["converged"] and rec["key"] == "bond_unloading_stiffness_ratio"
    assert abs(rec["restitution_at_value"] / planted - 1.0) <= 1e-3
    b = rec["local_exponent_dlne_dlnu"]
    assert b < 0 and abs(math.log(rec["value"] / 12.0)) <= 1e-3 / abs(b) * 1.5
    lo, hi = rec["interval_from_measurement"]
    assert lo < rec["value"] < hi


def test_with_fits_sets_the_fitted_numbers_and_refuses_a_missing_one():
    settings = {"bond_formation_distance_mm": None, "bond_count": 42027, "bond_unloading_stiffness_ratio": "fit"}
    out = cal.with_fits(settings, [{"key": "bond_formation_distance_mm", "value": 5.1},
                                   {"key": "bond_unloading_stiffness_ratio", "value": 30.0}])
    assert out["bond_formation_distance_mm"] == 5.1 and out["bond_unloading_stiffness_ratio"] == 30.0
    assert settings["bond_unloading_stiffness_ratio"] == "fit"   # not changed in place
    with pytest.raises(ValueError, match="no unloading_ratio fit"):
        cal.with_fits(settings, [{"key": "bond_formation_distance_mm", "value": 5.1}])
    with pytest.raises(ValueError, match="not a dem key"):
        cal.with_fits(settings, [{"key": "rayleigh_fraction", "value": 0.1}])
    assert cal.fits_wanted(settings) == ["bond_formation", "unloading_ratio"]
    assert cal.fits_wanted({"bond_count": None, "bond_unloading_stiffness_ratio": 36.0}) == []


def test_the_plate_yield_is_the_ultimate_stress_mid_range_and_bad_combinations_are_refused():
    factors = [{"symbol": "X10", "name": "ultimate_stress", "unit": "MPa", "low": 0.06, "high": 0.16}]
    out = cal.resolve_yield_pressure({"yield_pressure_pot_steel_MPa": "ultimate_stress"}, factors)
    assert out["yield_pressure_pot_steel_MPa"] == pytest.approx(0.11)
    assert cal.resolve_yield_pressure({"yield_pressure_pot_steel_MPa": 0.2}, factors)["yield_pressure_pot_steel_MPa"] == 0.2
    with pytest.raises(InputError, match="dem.yield_pressure_pot_steel_MPa"):
        cal.resolve_yield_pressure({"yield_pressure_pot_steel_MPa": "ultimate_stress"}, [])
    with pytest.raises(InputError, match="'dem.bond_formation_distance_mm'"):
        cal.check_fit_settings({"bond_count": 100, "bond_formation_distance_mm": 5.0})
    cal.check_fit_settings({"bond_count": 100, "bond_formation_distance_mm": None, "scale_bond_radius": True})
    cal.check_fit_settings({"bond_count": None, "bond_formation_distance_mm": 5.0, "scale_bond_radius": True})
