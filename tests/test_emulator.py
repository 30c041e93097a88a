"""The discrepancy stage's emulator: the effective contact fitted to DEM runs recovers the contact that made
them, and it fits the force reading the calibration used (each run's impact_force_N)."""
import pytest

from potcal.discrepancy import build_emulator, damping_for_restitution
from potcal.model.effective_contact import drop_response

MASS, K, N, E = 0.015, 1000.0, 1.2, 0.3
HEIGHTS_MM = (50.0, 150.0, 250.0, 350.0)


def _runs(every_step_factor=1.0, with_impact=True):
    """Summaries of drops of a known effective contact: its peak as impact_force_N (the save-grid reading,
    say) and peak_force_N that many times larger (the every-step peak)."""
    beta = damping_for_restitution(E, N, MASS, K)
    out = []
    for h in HEIGHTS_MM:
        r = drop_response(MASS, h * 1e-3, K, N, beta)
        s = {"drop_height_mm": h, "peak_force_N": every_step_factor * r["peak_force"], "restitution": r["restitution"],
             "contact_duration_s": r["contact_duration"], "pot_mass_kg": MASS}
        if with_impact:
            s.update(impact_force_N=r["peak_force"], impact_force_definition="peak_force_stored_N")
        out.append(s)
    return out, beta


def test_the_emulator_recovers_the_contact_that_made_the_runs():
    runs, beta = _runs()
    em = build_emulator(runs)
    assert em.stiffness == pytest.approx(K, rel=1e-3)
    assert em.exponent == pytest.approx(N, rel=1e-4)
    assert em.damping_ratio == pytest.approx(beta, rel=1e-3)
    assert em.pot_mass_kg == MASS and em.reference_height_m == pytest.approx(0.35)
    assert em.source["emulator_peak_force_N"] == pytest.approx([s["impact_force_N"] for s in runs], rel=1e-4)
    assert em.source["emulator_restitution"] == pytest.approx(E, abs=1e-3)


def test_the_emulator_fits_the_force_the_calibration_used():
    """With the every-step peak 30 % above the calibrated (save-grid) reading, the emulator still fits the
    calibrated one; a record without impact_force_N falls back to peak_force_N."""
    runs, _ = _runs(every_step_factor=1.3)
    em = build_emulator(runs)
    assert em.source["dem_peak_force_N"] == pytest.approx([s["impact_force_N"] for s in runs])
    assert em.stiffness == pytest.approx(K, rel=1e-3)
    assert em.source["dem_force_definition"] == ["peak_force_stored_N"]
    old, _ = _runs(every_step_factor=1.3, with_impact=False)
    em_old = build_emulator(old)
    assert em_old.source["dem_peak_force_N"] == pytest.approx([s["peak_force_N"] for s in old])
    assert em_old.source["dem_force_definition"] == ["peak_force_N"]
    assert em_old.stiffness > 1.5 * K   # a stiffer contact for the larger forces


# --- issue 38: the mutation run's survivors and untested mutants ------------------------------------------------

def test_the_load_shares_are_the_sensels_at_the_peak_sample():
    import numpy as np
    from potcal.model.sensor import SensorSpec
    spec = SensorSpec(side=0.04, sensels_per_cm2=1.0)          # 4 x 4 sensels of 1 cm
    c = lambda i: (i + 0.5) * 0.01 - 0.02                       # noqa: E731  (sensel centres)
    # sample 0: 1 N; sample 1 (the peak, 6 N): 3, 2 and 1 N on three sensels and a tensile contact; sample 2: 2 N
    x = [c(0), c(0), c(1), c(2), c(3), c(1)]
    y = [c(0), c(0), c(0), c(3), c(3), c(2)]
    fn = [1.0, 3.0, 2.0, 1.0, -4.0, 2.0]
    contacts = {"offsets": np.array([0, 1, 5, 6]), "x": np.array(x), "y": np.array(y), "normal_force": np.array(fn),
                "time": np.array([0.0, 1e-3, 2e-3])}
    runs, _ = _runs()
    em = build_emulator(runs, contacts, spec)
    assert em.sensel_fractions == pytest.approx([0.5, 1 / 3, 1 / 6], rel=1e-12)
    assert em.sensel_area_m2 == pytest.approx(1e-4)
    assert build_emulator(runs).sensel_fractions == [1.0]


def test_a_pot_that_does_not_rebound_is_fitted_at_the_least_restitution():
    runs, _ = _runs()
    for s in runs:
        s["restitution"] = 0.0
    em = build_emulator(runs)
    assert em.source["dem_restitution"] == 0.02
    assert em.damping_ratio == pytest.approx(damping_for_restitution(0.02, em.exponent), rel=1e-9)
    assert em.source["n_runs"] == 4 and em.source["heights_mm"] == pytest.approx(list(HEIGHTS_MM))


def test_runs_at_one_height_are_refused():
    from potcal.errors import InputError
    runs, _ = _runs()
    with pytest.raises(InputError, match="config key 'validation.drop_heights_mm': expected DEM validation runs at "
                                         "two or more drop heights"):
        build_emulator([runs[0], dict(runs[0])])


def test_to_dict_from_dict_and_read(tmp_path):
    import json
    from potcal.discrepancy.emulator import Emulator
    from potcal.errors import InputError
    em = Emulator(1000.0, 1.2, -0.3, 0.015, [0.75, 0.25], 3e-5, 0.3, {"path": "x"})
    d = em.to_dict()
    assert d == {"stiffness_N_per_m_n": 1000.0, "exponent": 1.2, "damping_ratio": -0.3, "pot_mass_kg": 0.015,
                 "sensel_fractions": [0.75, 0.25], "sensel_area_m2": 3e-5, "reference_height_m": 0.3,
                 "source": {"path": "x"}}
    assert Emulator.from_dict(d) == em
    (tmp_path / "e.json").write_text(json.dumps({k: v for k, v in d.items() if k not in ("reference_height_m",
                                                                                         "source")}))
    back = Emulator.read(tmp_path / "e.json")
    assert back.reference_height_m == 0.35 and back.source == {} and back.sensel_fractions == [0.75, 0.25]
    assert type(back.stiffness) is float
    with pytest.raises(InputError) as err:
        Emulator.from_dict({k: v for k, v in d.items() if k != "exponent"}, "my.json")
    assert str(err.value) == "my.json, config key 'exponent': expected an emulator with the key 'exponent'"
    with pytest.raises(InputError, match=r"missing.json: expected a readable emulator JSON \(written by the "
                                         r"discrepancy_emulator rule\), got"):
        Emulator.read(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("{x")
    with pytest.raises(InputError, match="bad.json: expected a readable emulator JSON"):
        Emulator.read(tmp_path / "bad.json")
