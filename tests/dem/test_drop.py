"""Drop-impact scenario: parameters (names, units, ranges), analytic-fall equivalence, outputs,
impulse-momentum and energy bookkeeping, atomic outputs on failure."""
import json
import math

import numpy as np
import pytest

from potcal.model.drop import (PAPER_OPTIMUM, SEPARATION_HOLD, heading_for_plate, load_params, run_drop,
                               validate_params, write_drop)
from dem.errors import ScenarioError
from pot_helpers import small_pot


def params(**kw):
    p = dict(PAPER_OPTIMUM)
    p.update(kw)
    return p


def test_paper_units_converted_once():
    si = validate_params(params())
    assert si["shear_modulus"] == pytest.approx(1.4e6)
    assert si["bond_stiffness"] == pytest.approx(0.53e6)
    assert si["ultimate_stress"] == pytest.approx(0.11e6)
    assert si["bond_radius"] == pytest.approx(1.97e-3)
    assert si["rolling_friction_pp"] == 0.35 and si["restitution_ps"] == 0.21


def test_params_file_yaml_and_json(tmp_path):
    y = tmp_path / "p.yaml"
    y.write_text("".join(f"{k}: {v}\n" for k, v in PAPER_OPTIMUM.items()))
    j = tmp_path / "p.json"
    j.write_text(json.dumps(PAPER_OPTIMUM))
    assert load_params(y)[1] == load_params(j)[1]
    assert load_params(j)[1].as_si_dict() == validate_params(PAPER_OPTIMUM)


@pytest.mark.parametrize("change, match", [
    ({"restitution_pot_pot": 0.0}, "restitution_pot_pot: 0 is outside"),
    ({"restitution_pot_steel": 1.2}, "restitution_pot_steel: 1.2 is outside"),
    ({"static_friction_pot_steel": -0.1}, "static_friction_pot_steel"),
    ({"rolling_friction_pot_pot": -0.01}, "rolling_friction_pot_pot"),
    ({"bond_stiffness_MN_per_m3": 0.0}, "bond_stiffness_MN_per_m3: 0 MN/m\\^3 must be positive"),
    ({"ultimate_stress_MPa": -1.0}, "ultimate_stress_MPa"),
    ({"pot_shear_modulus_MPa": 0.0}, "pot_shear_modulus_MPa"),
    ({"pot_poisson_ratio": 0.5}, "pot_poisson_ratio"),
    ({"bond_radius_mm": "2"}, "bond_radius_mm: expected a finite number"),
    ({"bond_stifness_MN_per_m3": 0.5}, "unknown parameter \\(did you mean 'bond_stiffness_MN_per_m3'"),
])
def test_bad_parameters_named(change, match):
    with pytest.raises(ScenarioError, match=match):
        validate_params(params(**change))


def test_missing_parameter_named():
    p = params()
    del p["bond_radius_mm"]
    with pytest.raises(ScenarioError, match="missing parameter\\(s\\): bond_radius_mm"):
        validate_params(p)


def test_bad_drop_inputs(tmp_path_factory):
    d, pot = small_pot(tmp_path_factory)
    with pytest.raises(ScenarioError, match="drop height must be positive"):
        run_drop(pot, params(), 0.0, scale_bond_radius=True)
    with pytest.raises(ScenarioError, match="bond_radius_mm: .* smaller than the particle radius"):
        run_drop(pot, params(bond_radius_mm=1.0), 0.05)   # 1 mm < the coarse pot's 3.3 mm


def test_cli_failure_leaves_only_reason(tmp_path_factory, tmp_path):
    from potcal.cli import main
    d, pot = small_pot(tmp_path_factory)
    bad = tmp_path / "bad.yaml"
    bad.write_text("".join(f"{k}: {v}\n" for k, v in params(restitution_pot_pot=1.5).items()))
    out = tmp_path / "out"
    assert main(["drop", "--pot", d, "--params", str(bad), "--drop-height-mm", "350", "-o", str(out)]) == 2
    assert sorted(p.name for p in out.iterdir()) == ["run_failed.txt"]
    assert "restitution_pot_pot" in (out / "run_failed.txt").read_text()
    assert main(["drop", "--pot", d, "--params", str(bad), "--drop-height-mm", "-5", "-o", str(out)]) == 2
    good = tmp_path / "good.yaml"
    good.write_text("".join(f"{k}: {v}\n" for k, v in params().items()))
    for option, value in (("--start-gap-mm", "-1"), ("--after-contact-ms", "-5"), ("--after-contact-ms", "nan"),
                          ("--separation-hold-ms", "0"), ("--separation-hold-ms", "nan")):
        assert main(["drop", "--pot", d, "--params", str(good), "--drop-height-mm", "350", "-o", str(out),
                     option, value]) == 2
        assert option in (out / "run_failed.txt").read_text()


def test_short_start_gives_the_full_fall_peak(tmp_path_factory):
    """Starting 0.5 mm above the plate with sqrt(2 g (h - gap)) = the full fall from h (1 %)."""
    d, pot = small_pot(tmp_path_factory)
    h = 0.03
    short = run_drop(pot, params(), h, start_gap=5e-4, scale_bond_radius=True, rayleigh_fraction=0.05,
                     after_contact=0.004)
    full = run_drop(pot, params(), h, start_gap=h, scale_bond_radius=True, rayleigh_fraction=0.05,
                    after_contact=0.004)
    assert full.summary["start_gap_mm"] == pytest.approx(30.0)
    assert short.summary["impact_velocity_m_s"] == pytest.approx(math.sqrt(2 * 9.81 * h), rel=1e-12)
    assert full.summary["first_contact_s"] == pytest.approx(math.sqrt(2 * h / 9.81), rel=0.02)
    assert short.summary["peak_force_N"] == pytest.approx(full.summary["peak_force_N"], rel=0.01)
    # same time of the peak in the frame of the full fall (to a few steps)
    assert short.summary["peak_time_fall_s"] == pytest.approx(full.summary["peak_time_fall_s"], abs=3e-5)


@pytest.fixture(scope="module")
def drop_run(tmp_path_factory):
    d, pot = small_pot(tmp_path_factory)
    res = run_drop(pot, params(), 0.35, scale_bond_radius=True, rayleigh_fraction=0.05)
    out = tmp_path_factory.mktemp("drop")
    write_drop(res, out)
    return res, out, pot


def test_drop_outputs(drop_run):
    res, out, pot = drop_run
    names = sorted(p.name for p in out.iterdir())
    assert names == ["final_particles.csv", "force_history.csv", "plate_contacts.npz", "summary.json"]
    s = json.loads((out / "summary.json").read_text())
    for k in ("peak_force_N", "peak_force_stored_N", "contact_duration_s", "rebound_height_mm",
              "restitution", "bonds_broken", "energy", "wall_seconds", "engine_version", "parameters"):
        assert k in s
    assert s["parameters"] == PAPER_OPTIMUM
    h = res.history
    assert np.max(np.diff(h["t"])) <= max(1e-5, s["time_step_s"]) * (1 + 1e-9)
    # the instantaneous peak (every step) bounds every sampled value; stored samples on the 1e-4 s grid
    assert s["peak_force_N"] >= h["plate_force"].max() - 1e-12
    assert s["peak_force_stored_N"] <= s["peak_force_N"]
    tf = h["t_fall"][h["stored"] == 1].to_numpy()
    assert np.allclose(np.round(tf / 1e-4) * 1e-4, tf, atol=0.51 * s["time_step_s"])
    assert s["separated"] and s["contact_duration_s"] > 0 and 0 < s["restitution"] < 1


def test_plate_contacts_sum_to_plate_force(drop_run):
    res, out, _ = drop_run
    with np.load(out / "plate_contacts.npz") as c:
        off, fn, t = c["offsets"], c["normal_force"], c["time"]
        sums = np.array([fn[off[s]:off[s + 1]].sum() for s in range(len(t))])
    np.testing.assert_allclose(sums, res.history["plate_force"].to_numpy(), rtol=1e-9, atol=1e-12)


def test_impulse_momentum_and_energy(drop_run):
    """m (vz_end - vz_start) = int F_plate dt - m g T  (forces sampled every <= 1e-5 s); energy only lost."""
    res, _, _ = drop_run
    h = res.history
    m = res.summary["pot_mass_kg"]
    t = h["t"].to_numpy()
    f = h["plate_force"].to_numpy()
    impulse = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))
    dp = m * (h["com_vz"].iloc[-1] - h["com_vz"].iloc[0]) + m * 9.81 * t[-1]
    assert impulse == pytest.approx(dp, rel=0.02)
    e = res.summary["energy"]
    assert 0 < e["dissipated_J"] < e["start_J"]
    assert e["end_J"] == pytest.approx(e["start_J"] - e["dissipated_J"], rel=1e-12)
    # the rebound follows from what is left: rebound kinetic energy + lifted COM <= impact energy
    assert m * 9.81 * res.summary["rebound_height_mm"] * 1e-3 < e["impact_kinetic_J"]


def test_the_rebound_does_not_depend_on_the_hold(drop_run, tmp_path_factory):
    """After the pot leaves the plate only gravity acts on its centre of mass (the spheres' forces cancel
    in pairs), so its ballistic apex, and with it the restitution, is the same 0.5 ms or 2 ms after the
    separation; the force and the contact are the same run up to the separation, to the bit."""
    res, _, pot = drop_run
    assert res.summary["separated"]
    longer = run_drop(pot, params(), 0.35, scale_bond_radius=True, rayleigh_fraction=0.05,
                      separation_hold=2.0e-3)
    s, s2 = res.summary, longer.summary
    assert s2["steps"] > s["steps"]
    assert (s["separation_hold_s"], s2["separation_hold_s"]) == (SEPARATION_HOLD, 2.0e-3)
    assert SEPARATION_HOLD <= s["held_after_separation_s"] < SEPARATION_HOLD + 2 * s["history_interval_s"]
    assert s2["simulated_s"] - s["simulated_s"] == pytest.approx(1.5e-3, abs=2 * s["history_interval_s"])
    for k in ("peak_force_N", "peak_force_stored_N", "contact_duration_s", "first_contact_s"):
        assert s2[k] == s[k], k
    assert s2["restitution"] == pytest.approx(s["restitution"], rel=1e-9)
    # the apex is constant along the flight, row by row, in the longer run's history
    h = longer.history
    flight = h[h["t"] > s2["first_contact_s"] + s2["contact_duration_s"]]
    apex = flight["com_z"] + flight["com_vz"] ** 2 / (2 * 9.81)
    assert len(flight) > 50
    assert apex.max() - apex.min() < 1e-9 * apex.abs().max() + 1e-12


def test_a_sphere_heading_for_the_plate_keeps_the_drop_going():
    """heading_for_plate: a sphere that would reach the plate (z = 0) within the look-ahead at its present
    velocity, and only such a sphere (rising, or too far to arrive in time, is not)."""
    r = np.array([1.3e-3])
    def heading(gap, vz, lookahead=2e-3):
        return heading_for_plate(np.array([r[0] + gap]), np.array([vz]), r, lookahead)
    assert heading(0.1e-3, -0.1)                  # 0.2 mm of travel in 2 ms > its 0.1 mm gap
    assert not heading(0.1e-3, +0.1)              # rising
    assert not heading(0.3e-3, -0.1)              # arrives after the look-ahead
    assert heading(0.3e-3, -0.1, lookahead=4e-3)
    assert not heading(0.1e-3, 0.0)
    # any one sphere of many is enough
    z = np.array([5e-3, r[0] + 0.05e-3, 9e-3])
    assert heading_for_plate(z, np.array([0.0, -0.05, 0.0]), np.full(3, r[0]), 2e-3)
    assert not heading_for_plate(z, np.array([0.0, 0.05, -1.0]), np.full(3, r[0]), 2e-3)


def test_example_parameter_file_is_the_paper_optimum():
    from pathlib import Path
    path = Path(__file__).resolve().parents[2] / "examples" / "pot_drop" / "paper_optimum_params.yaml"
    paper, si = load_params(path)
    assert paper == PAPER_OPTIMUM
