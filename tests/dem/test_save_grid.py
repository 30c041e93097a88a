"""The peak read on EDEM's 1e-4 s save grid against a sampled reference pulse (issue 13, item 1).

EDEM writes a geometry's force at the data save interval only, so the paper's "peak" is the largest of
the forces written on that grid and an impact shorter than the interval can go unseen.  Here one elastic
sphere falls on the plate (restitution 1: no damping, so the force is Hertz's and nothing else).  The
reference is Hertz's impact pulse, m d'' = -(4/3) E* sqrt(R) d^(3/2) integrated by scipy to 1e-11, the
contact starting at t = sqrt(2 h / g) after the release; sampling it at the grid points k * 1e-4 s gives
the stored peak the drop must report.  The fall height sets where the grid falls on the pulse (its
phase), and so how much of the peak is seen: the test spans phases where the grid lands near the apex
and where it straddles it.
"""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from potcal.model.drop import (GRAVITY, PAPER_OPTIMUM, STEEL, STORAGE_INTERVAL, run_drop, storage_step_after,
                               stored_peak_over_phases, stored_peaks_by_phase, validate_params)

RADIUS = 1.3e-3                  # m, the paper's sphere
DENSITY = 357.0                  # kg/m^3, Table 1's bulk density
FIRST_GRID_POINT = 2675          # the contact starts shortly before the 2675th grid point (h near 351 mm)


def hertz_pulse(params):
    """(force(tau), duration, peak) of the undamped Hertz impact of one pot sphere on the steel plate."""
    si = validate_params(params)
    e_pot = 2 * si["shear_modulus"] * (1 + si["poisson"])
    e_steel = 2 * STEEL["shear_modulus"] * (1 + STEEL["poisson"])
    e_star = 1.0 / ((1 - si["poisson"] ** 2) / e_pot + (1 - STEEL["poisson"] ** 2) / e_steel)
    k = 4.0 / 3.0 * e_star * math.sqrt(RADIUS)
    m = DENSITY * 4.0 / 3.0 * math.pi * RADIUS ** 3
    return k, m


def reference(params, v):
    k, m = hertz_pulse(params)

    def rhs(_, y):
        return [y[1], -k / m * max(y[0], 0.0) ** 1.5]

    def leave(_, y):
        return y[0]
    leave.terminal, leave.direction = True, -1
    sol = solve_ivp(rhs, (0.0, 1.0), [0.0, v], method="DOP853", rtol=1e-11, atol=1e-16,
                    dense_output=True, events=leave, first_step=1e-9)
    duration = float(sol.t_events[0][0])
    # Hertz's closed forms for the same impact: the largest overlap and force
    d_max = (5.0 * m * v ** 2 / (4.0 * k)) ** 0.4
    return (lambda tau: k * np.clip(sol.sol(tau)[0], 0.0, None) ** 1.5), duration, k * d_max ** 1.5


def drop_height_for(phase):
    """The fall height (m) whose contact starts ``phase`` of a grid interval before a grid point."""
    t_contact = (FIRST_GRID_POINT - phase) * STORAGE_INTERVAL
    return 0.5 * GRAVITY * t_contact ** 2


def one_sphere_drop(h):
    params = dict(PAPER_OPTIMUM, restitution_pot_steel=1.0)
    pot = (np.array([[0.0, 0.0, RADIUS]]), RADIUS, {"particle_density_kg_m3": DENSITY})
    return params, run_drop(pot, params, h, history_interval=1e-6)


@pytest.mark.parametrize("phase", [0.05, 0.3, 0.5, 0.7, 0.95])
def test_stored_peak_is_the_sampled_hertz_pulse(phase):
    h = drop_height_for(phase)
    params, res = one_sphere_drop(h)
    s, hist = res.summary, res.history
    v = math.sqrt(2 * GRAVITY * h)
    force, duration, f_max = reference(params, v)
    t_contact = math.sqrt(2 * h / GRAVITY)
    # the step-by-step peak is Hertz's closed form
    assert s["peak_force_N"] == pytest.approx(f_max, rel=2e-3)
    # the grid points inside the contact, and the reference sampled there
    k = np.arange(math.ceil(t_contact / STORAGE_INTERVAL), math.floor((t_contact + duration) / STORAGE_INTERVAL) + 1)
    expected = float(np.max(force(k * STORAGE_INTERVAL - t_contact))) if k.size else 0.0
    # the engine writes at the step nearest each grid point: at most dt/2 away, where the pulse's slope is
    # at most about pi F_max / T (a half-sine's)
    dt = s["time_step_s"]
    tol = math.pi * f_max / duration * dt / 2 + 2e-3 * f_max
    assert s["peak_force_stored_N"] == pytest.approx(expected, abs=tol)
    # each stored sample is the pulse at its own time
    st = hist[hist["stored"] == 1]
    tau = st["t_fall"].to_numpy() - t_contact
    np.testing.assert_allclose(st["plate_force"].to_numpy(), np.where((tau > 0) & (tau < duration), force(tau), 0.0),
                               atol=2e-3 * f_max + math.pi * f_max / duration * 1e-3 * dt)
    # phase 0 of the grid over phases is the drop's own grid (its grid steps are rows of the history), and
    # the summary's phase statistics bracket it
    by_phase = stored_peaks_by_phase(hist["t_fall"].to_numpy(), hist["plate_force"].to_numpy())
    assert by_phase[0] == s["peak_force_stored_N"]
    assert s["peak_force_stored_phase_min_N"] <= s["peak_force_stored_N"] <= s["peak_force_stored_phase_max_N"]
    assert s["peak_force_stored_phase_mean_N"] == pytest.approx(float(np.mean(by_phase)), rel=1e-12)
    # every phase's stored peak is Hertz's pulse sampled on that phase's grid (so the mean over phases,
    # unlike one phase, does not depend on where the fall height puts the grid)
    phases = np.arange(by_phase.size) * STORAGE_INTERVAL / by_phase.size
    expected_by_phase = []
    for ph in phases:
        kk = np.arange(math.ceil((t_contact - ph) / STORAGE_INTERVAL),
                       math.floor((t_contact + duration - ph) / STORAGE_INTERVAL) + 1)
        tau_k = ph + kk * STORAGE_INTERVAL - t_contact
        tau_k = tau_k[(tau_k > 0) & (tau_k < duration)]
        expected_by_phase.append(float(np.max(force(tau_k))) if tau_k.size else 0.0)
    # a history row is at most half a row (1e-6 s here) from each grid point
    row_tol = math.pi * f_max / duration * 0.5e-6 + 2e-3 * f_max
    np.testing.assert_allclose(by_phase, expected_by_phase, atol=row_tol)


def PHASE_MEAN_FRACTION(duration, interval=STORAGE_INTERVAL):
    """The stored peak of a half-sine pulse of this duration, as a fraction of its peak, averaged over a
    uniformly distributed phase of the grid (closed forms; see stored_peak_over_phases)."""
    if duration >= interval:
        return 2 * duration / (math.pi * interval) * math.sin(math.pi * interval / (2 * duration))
    return 2 * duration / (math.pi * interval)


@pytest.mark.parametrize("duration", [3.0e-5, 7.0e-5, 1.5e-4, 3.0e-4, 1.1e-2])
def test_stored_peak_over_phases_of_a_half_sine(duration):
    """A half-sine pulse (peak 1) sampled every 1e-7 s, starting off the grid: the stored peak's mean over
    the grid's phases is the closed form (2T/(pi D)) sin(pi D/(2T)) for T >= D (the grid point nearest the
    apex is uniformly within D/2 of it) and 2T/(pi D) for T < D (at most one grid point in the pulse, at a
    uniform place in it, or none); the min is cos(pi D/(2T)) for T >= D and 0 for T < D; the max 1."""
    t0 = 0.2673219
    t = t0 - 2e-4 + np.arange(int((duration + 4e-4) / 1e-7)) * 1e-7
    f = np.where((t > t0) & (t < t0 + duration), np.sin(np.pi * (t - t0) / duration), 0.0)
    mean, lo, hi = stored_peak_over_phases(t, f, n_phases=256)
    assert mean == pytest.approx(PHASE_MEAN_FRACTION(duration), rel=2e-3)
    assert hi == pytest.approx(1.0, abs=1e-5 + (np.pi * STORAGE_INTERVAL / 256 / duration) ** 2)
    assert lo == pytest.approx(math.cos(math.pi * STORAGE_INTERVAL / (2 * duration)) if duration >= STORAGE_INTERVAL
                               else 0.0, abs=2e-3)
    # one ulp on the start moves no phase's reading by more than the sampling allows
    f1 = np.where((t > np.nextafter(t0, 1)) & (t < t0 + duration),
                  np.sin(np.pi * (t - np.nextafter(t0, 1)) / duration), 0.0)
    assert stored_peak_over_phases(t, f1, n_phases=256)[0] == pytest.approx(mean, abs=1e-9)


def test_stored_peaks_by_phase_refuses_bad_input():
    with pytest.raises(ValueError, match="one length"):
        stored_peaks_by_phase(np.arange(3.0), np.arange(4.0))
    with pytest.raises(ValueError, match="interval > 0"):
        stored_peaks_by_phase(np.arange(3.0), np.arange(3.0), interval=0.0)
    # a history shorter than the interval, off every grid point of some phases: those store nothing
    peaks = stored_peaks_by_phase(np.array([0.00011, 0.00012]), np.array([1.0, 2.0]), n_phases=10)
    assert peaks[0] == 0.0 and peaks.max() == 2.0


def test_the_grid_can_miss_most_of_a_short_impact():
    """A pulse of about 1.3 save intervals: the grid sees almost all of it at one phase and less than
    half of it at another; the step-by-step peak does not depend on the phase."""
    seen = {}
    for phase in (0.6, 0.05):
        params, res = one_sphere_drop(drop_height_for(phase))
        seen[phase] = res.summary["peak_force_stored_N"] / res.summary["peak_force_N"]
        _, duration, _ = reference(params, math.sqrt(2 * GRAVITY * drop_height_for(phase)))
        assert 1.0 < duration / STORAGE_INTERVAL < 2.0
    assert max(seen.values()) > 0.9 and min(seen.values()) < 0.5


@pytest.mark.parametrize("dt, t_off", [(7.3e-7, 0.2675), (1e-5, 0.0), (3.3e-5, 1.23456e-5), (9.9e-5, 0.5)])
def test_every_grid_point_gets_its_nearest_step(dt, t_off):
    steps, s = [], -1
    for _ in range(200):
        s = storage_step_after(s, dt, t_off)
        steps.append(s)
    steps = np.array(steps)
    assert np.all(np.diff(steps) > 0)
    t = t_off + steps * dt
    grid = np.round(t / STORAGE_INTERVAL)
    assert np.all(np.abs(t - grid * STORAGE_INTERVAL) <= dt / 2 * (1 + 1e-9))
    # no grid point after the first is skipped
    assert np.all(np.diff(grid) == 1)
