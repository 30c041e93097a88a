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
