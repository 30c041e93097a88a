"""The effective-contact emulator (potcal.model.effective_contact) against analytical contact mechanics and
against the engine's own kernels, so that the discrepancy stage's forward model is the engine's
physics: Hertz impact (peak force, duration), EDEM damping (speed-independent restitution),
Thornton's closed-form restitution, Kuwabara-Kono against an independent ODE integration, the
sampled peak of a scanning sensor and per-sensel saturation."""
import math

import numpy as np
import pytest

from potcal.model.effective_contact import drop_response, elastic_force, fit_power_law, saturated_fraction
from dem.materials import hertz_impact

E_STAR, R, MASS = 5.0e7, 2.0e-3, 0.015
K_HERTZ = 4.0 / 3.0 * E_STAR * math.sqrt(R)


def height_for(speed):
    return speed ** 2 / (2 * 9.81)


@pytest.mark.parametrize("speed", [0.5, 2.6])
def test_hertz_peak_and_duration(speed):
    r = drop_response(MASS, height_for(speed), K_HERTZ, 1.5, 0.0)
    _, f_max, t_c = hertz_impact(E_STAR, R, MASS, speed)
    assert r["peak_force"] == pytest.approx(f_max, rel=1e-4)
    assert r["contact_duration"] == pytest.approx(t_c, rel=2e-3)
    assert r["restitution"] == pytest.approx(1.0, abs=1e-6)   # energy conserved


@pytest.mark.parametrize("exponent", [1.0, 1.5, 1.9])
def test_edem_damping_gives_speed_independent_restitution(exponent):
    e = [drop_response(MASS, height_for(v), K_HERTZ, exponent, -0.3)["restitution"] for v in (0.3, 1.0, 3.0)]
    assert max(e) - min(e) < 1e-4
    assert 0.2 < e[0] < 0.9


def test_linear_spring_restitution_is_edem_formula():
    """n = 1 with EDEM's coefficient 2 sqrt(5/6) beta sqrt(k m): a linear dashpot with damping ratio
    zeta = sqrt(5/6)|beta|... whose restitution is exp(-zeta pi / sqrt(1 - zeta^2)) (no tensile clamp)."""
    beta = -0.2
    zeta = math.sqrt(5.0 / 6.0) * abs(beta)
    r = drop_response(MASS, 0.1, 1.0e5, 1.0, beta)
    # the contact ends when x returns to 0 (the dashpot is tensile before): the classic formula
    assert r["restitution"] == pytest.approx(math.exp(-zeta * math.pi / math.sqrt(1 - zeta ** 2)), rel=2e-3)


def thornton_restitution(vi_over_vy):
    """Thornton (1997), J. Appl. Mech. 64, eq. for e of an elastic-perfectly-plastic sphere."""
    a = 1.0 / vi_over_vy
    return math.sqrt(6.0 * math.sqrt(3.0) / 5.0) * math.sqrt(1.0 - a * a / 6.0) * \
        (a / (a + 2.0 * math.sqrt(6.0 / 5.0 - a * a / 5.0))) ** 0.25


@pytest.mark.parametrize("ratio", [2.0, 10.0, 50.0])
def test_thornton_restitution_closed_form(ratio):
    """n = 3/2 with a yield force: Thornton's law; the yield speed from (1/2) m V_y^2 = 2/5 K d_y^2.5."""
    f_y = 0.5
    d_y = (f_y / K_HERTZ) ** (2.0 / 3.0)
    v_y = math.sqrt(4.0 * K_HERTZ * d_y ** 2.5 / (5.0 * MASS))
    r = drop_response(MASS, height_for(ratio * v_y), K_HERTZ, 1.5, 0.0, yield_force=f_y)
    assert r["restitution"] == pytest.approx(thornton_restitution(ratio), rel=2e-3)


def test_thornton_law_matches_engine_kernel():
    """The generalised law at n = 3/2 is the engine's thornton_normal, point by point."""
    from dem.contact_laws import thornton_normal

    p_y = 2.0e5
    d_y = (math.pi * p_y / (2.0 * E_STAR)) ** 2 * R
    f_y = K_HERTZ * d_y ** 1.5
    x_max = 8.0 * d_y
    f_max, _, _ = thornton_normal(E_STAR, R, p_y, x_max, x_max)
    for x in np.linspace(0.0, x_max, 25)[1:]:
        f_load, s_load, _ = thornton_normal(E_STAR, R, p_y, x, x)
        ours, s_ours = elastic_force(x, x, 0.0, K_HERTZ, 1.5, f_y)
        assert ours == pytest.approx(f_load, rel=1e-9, abs=1e-12)
        f_un, _, _ = thornton_normal(E_STAR, R, p_y, x, x_max)
        ours_un, _ = elastic_force(x, x_max, f_max, K_HERTZ, 1.5, f_y)
        assert ours_un == pytest.approx(f_un, rel=1e-7, abs=1e-9 * f_max)


def kk_ode(speed, a_time, k=K_HERTZ, m=MASS):
    from scipy.integrate import solve_ivp

    def rhs(t, y):
        x, v = y
        xs = max(x, 0.0)
        return [v, -(k * xs ** 1.5 + 1.5 * a_time * k * math.sqrt(xs) * v) / m]

    hit = lambda t, y: y[0]  # noqa: E731
    hit.terminal, hit.direction = True, -1
    _, _, t_c = hertz_impact(E_STAR, R, m, speed)
    sol = solve_ivp(rhs, (0, 10 * t_c), [1e-15, speed], method="DOP853", rtol=1e-10, atol=1e-16, events=hit)
    return -sol.y_events[0][0][1] / speed


@pytest.mark.parametrize("speed", [0.3, 3.0])
def test_kuwabara_kono_against_ode(speed):
    a_time = 2.0e-5
    r = drop_response(MASS, height_for(speed), K_HERTZ, 1.5, 0.0, damping_time=a_time)
    assert r["restitution"] == pytest.approx(kk_ode(speed, a_time), rel=2e-3)


def test_kuwabara_kono_restitution_falls_with_speed():
    e = [drop_response(MASS, height_for(v), K_HERTZ, 1.5, -0.2, damping_time=2e-5)["restitution"] for v in (0.3, 3.0)]
    assert e[1] < e[0]


def test_sampled_peak_deficit_small_interval():
    """For a short scan interval the mean deficit of the largest frame is (S/m) D^2 / 24 (the pulse is a
    parabola about its peak, F'' = -S F / m with S the tangent stiffness, the phase uniform)."""
    v = 2.0
    r0 = drop_response(MASS, height_for(v), K_HERTZ, 1.5, 0.0)
    f_max = r0["peak_force"]
    x_max = (f_max / K_HERTZ) ** (2 / 3)
    s = 1.5 * f_max / x_max
    interval = 0.08 * r0["contact_duration"]
    r = drop_response(MASS, height_for(v), K_HERTZ, 1.5, 0.0, scan_interval=interval, n_phases=400)
    deficit = 1.0 - r["sampled_fractions"].mean()
    assert deficit == pytest.approx(s / MASS * interval ** 2 / 24.0, rel=0.05)
    assert r["sampled_fractions"].max() <= 1.0 + 1e-12


def test_sampling_misses_pulses_shorter_than_the_interval():
    r = drop_response(MASS, 0.35, K_HERTZ, 1.5, 0.0)
    r2 = drop_response(MASS, 0.35, K_HERTZ, 1.5, 0.0, scan_interval=3.0 * r["contact_duration"], n_phases=90)
    missed = np.mean(r2["sampled_fractions"] == 0.0)
    assert missed == pytest.approx(1.0 - r["contact_duration"] / (3.0 * r["contact_duration"]), abs=0.03)


def test_saturated_fraction():
    w = np.full(10, 0.1)
    assert saturated_fraction(10.0, w, 1.0, 2.0) == pytest.approx(1.0)        # 1 N per sensel < 2
    assert saturated_fraction(10.0, w, 1.0, 0.5) == pytest.approx(0.5)        # all clipped at 0.5
    assert saturated_fraction(10.0, w, 1.0, 2.0, threshold_pressure=1.5) == 0.0


def test_fit_power_law_recovers_the_contact():
    h = np.array([0.05, 0.15, 0.25, 0.35])
    k, n = 3.0e5, 1.8
    f = [drop_response(MASS, hh, k, n, -0.25)["peak_force"] for hh in h]
    k_fit, n_fit, rel = fit_power_law(MASS, h, f, -0.25)
    assert n_fit == pytest.approx(n, rel=1e-4)
    assert k_fit == pytest.approx(k, rel=1e-3)
    assert np.max(np.abs(rel)) < 1e-6


# --- issue 38: the mutation run's survivors -----------------------------------------------------------------------

def test_the_fit_starts_inside_its_bounds_and_takes_two_heights():
    """Forces whose log slope in the height lies outside what n in [0.5, 4] gives (1/3 to 0.8) are fitted at the
    bound, not refused by the optimiser for a start outside it; two heights are enough."""
    h = np.array([0.05, 0.35])
    for slope, bound in ((0.95, 4.0), (0.25, 0.5)):
        k, n, rel = fit_power_law(0.015, h, [1.0, 7.0 ** slope], -0.3)
        assert n == pytest.approx(bound) and k > 0 and rel.shape == (2,)
    f = [drop_response(0.015, x, 1000.0, 1.2, -0.3)["peak_force"] for x in h]
    k, n, rel = fit_power_law(0.015, h, f, -0.3)
    assert n == pytest.approx(1.2, rel=1e-6) and k == pytest.approx(1000.0, rel=1e-5)
    with pytest.raises(ValueError, match="two or more drop heights"):
        fit_power_law(0.015, [0.1, 0.1], [1.0, 1.0], -0.3)


def test_a_drops_pulse_is_sampled_at_its_time_step():
    r = drop_response(0.015, 0.35, 1000.0, 1.2, -0.3)
    assert r["contact_duration"] == pytest.approx(len(r["pulse"]) * r["time_step"], rel=1e-12)
    assert r["peak_force"] == pytest.approx(r["pulse"].max(), rel=1e-12)


def test_saturated_fraction_in_pressure_units():
    # two sensels of 1e-4 m^2 sharing 10 N as 0.7 / 0.3: 70 and 30 kPa; clipped at 50 kPa the mat reads 8 N
    assert saturated_fraction(10.0, [0.7, 0.3], 1e-4, 5e4) == pytest.approx(0.8, rel=1e-12)
    assert saturated_fraction(10.0, [0.7, 0.3], 1e-4, 5e4, threshold_pressure=4e4) == pytest.approx(0.5, rel=1e-12)
    assert saturated_fraction(0.0, [1.0], 1e-4, 5e4) == 0.0
