"""Chung & Ooi (2011) particle-impact benchmarks against closed-form contact mechanics.

Parameters: /work/shared/references/chung_ooi_2011_tests.md.  The Hertz values are the closed forms
delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), F_max = 4/3 E* sqrt(R*) delta_max^(3/2),
t_c = 2.868 (m*^2 / (R* E*^2 v))^(1/5).
"""
import math

import numpy as np
import pytest
from dem_helpers import run_impact, simulation, two_material_impact

from dem.materials import hertz_impact, effective_youngs_modulus, hertz_restitution, edem_damping_ratio

GLASS = (4.8e10, 0.20, 2800.0)
LIMESTONE = (2.0e10, 0.25, 2500.0)
AL_ALLOY = (7.0e10, 0.33, 2699.0)
MG_ALLOY = (4.0e10, 0.35, 1800.0)
AL_OXIDE = (3.8e11, 0.23, 4000.0)
CAST_IRON = (1.0e11, 0.25, 7000.0)
STEEL = (2.08e11, 0.30, 7850.0)
POLYETHYLENE = (1.0e9, 0.40, 1400.0)
NYLON = (2.5e9, 0.40, 1000.0)
RIGID = (1.0e13, 0.30, 7850.0)  # the stiffest plausible SI material, standing in for a rigid plane


def test_hertz_closed_form_matches_published_glass_values():
    # Chung & Ooi test 1 (glass, R = 10 mm, +-10 m/s): about 10.7 kN, 0.274 mm, 40.3 us (published)
    e_star = effective_youngs_modulus(*GLASS[:2], *GLASS[:2])
    m = 4 / 3 * math.pi * 0.01 ** 3 * 2800.0
    d, f, t = hertz_impact(e_star, 0.005, m / 2, 20.0)
    assert f == pytest.approx(10.7e3, rel=0.01)
    assert d == pytest.approx(0.274e-3, rel=0.01)
    assert t == pytest.approx(40.3e-6, rel=0.01)


@pytest.mark.parametrize("mat", [GLASS, LIMESTONE], ids=["glass", "limestone"])
def test_1_elastic_sphere_sphere(mat):
    sc, (d, f, t), _ = two_material_impact(mat, mat, 0.01, 20.0, on_wall=False)
    _, sim = simulation(sc)
    out = run_impact(sim, 10000, on_wall=False)
    assert out["peak_force"] == pytest.approx(f, rel=0.01)
    assert out["peak_overlap"] == pytest.approx(d, rel=0.01)
    assert out["duration"] == pytest.approx(t, rel=0.01)
    # elastic: the spheres leave with the impact speeds reversed
    assert sim.v[0, 2] == pytest.approx(20.0 * 0.5, rel=1e-3)


@pytest.mark.parametrize("mat", [AL_ALLOY, MG_ALLOY], ids=["al_alloy", "mg_alloy"])
def test_2_elastic_sphere_plane(mat):
    sc, (d, f, t), _ = two_material_impact(mat, RIGID, 0.1, 0.2)
    _, sim = simulation(sc)
    out = run_impact(sim, 10000)
    assert out["peak_force"] == pytest.approx(f, rel=0.01)
    assert out["peak_overlap"] == pytest.approx(d, rel=0.01)
    assert out["duration"] == pytest.approx(t, rel=0.01)
    # against the fully rigid plane of the published values (Al: about 11.5 kN, 725 us)
    if mat is AL_ALLOY:
        assert out["peak_force"] == pytest.approx(11.5e3, rel=0.01)
        assert out["duration"] == pytest.approx(725e-6, rel=0.01)


def test_8_spheres_of_different_size():
    # R1 = 0.1 m Al alloy onto R2 = 0.5 m nylon, normal 0.2 m/s, elastic: Hertz with R* and m*
    sc, (d, f, t), _ = two_material_impact(AL_ALLOY, NYLON, 0.1, 0.2, on_wall=False, radius2=0.5)
    _, sim = simulation(sc)
    out = run_impact(sim, 10000, on_wall=False)
    assert out["peak_force"] == pytest.approx(f, rel=0.01)
    assert out["peak_overlap"] == pytest.approx(d, rel=0.01)
    assert out["duration"] == pytest.approx(t, rel=0.01)


@pytest.mark.parametrize("e", [0.05, 0.2, 0.4, 0.6, 0.8, 0.95, 1.0])
@pytest.mark.parametrize("target", [AL_OXIDE, CAST_IRON], ids=["al_oxide", "cast_iron"])
def test_3_restitution_equals_input(e, target):
    # sphere of the same material on a plane of it; R = 2.5 mm at 3.9 m/s
    sc, _, _ = two_material_impact(target, RIGID, 2.5e-3, 3.9, restitution=e)
    _, sim = simulation(sc)
    run_impact(sim, 20000)
    assert sim.v[0, 2] / 3.9 == pytest.approx(e, rel=0.01)


def test_edem_damping_gives_exact_restitution_in_the_continuous_limit():
    # independent check of the damping form: the dimensionless Hertz-damped ODE solved by scipy
    for e in (0.1, 0.5, 0.9):
        assert hertz_restitution(edem_damping_ratio(e)) == pytest.approx(e, rel=1e-6)


def _friction_impulse_factor(e):
    """Integral of |F_n| dt over m v for Hertz + EDEM damping (dimensionless ODE, scipy)."""
    from scipy.integrate import solve_ivp

    c = math.sqrt(5.0) * abs(edem_damping_ratio(e))

    def rhs(_t, s):
        y = max(s[0], 0.0)
        f = y ** 1.5 + c * y ** 0.25 * s[1]          # -y'' in units of m v / t*
        return [s[1], -f, abs(f)]

    def back(_t, s):
        return s[0]
    back.terminal, back.direction = True, -1
    sol = solve_ivp(rhs, (1e-9, 50.0), [1e-9, 1.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-13,
                    events=back)
    return float(sol.y_events[0][0][2])


@pytest.mark.parametrize("ratio", [8.0, 12.0, 20.0])
@pytest.mark.parametrize("case", ["test5_steel", "test5_polyethylene", "test4_al_oxide"])
def test_4_5_oblique_gross_sliding_closed_form(case, ratio):
    """vt > 3.5 mu (1+e) vn: vt' = vt - mu (1+e) vn and w' = 2.5 mu (1+e) vn / R  [2 %]."""
    mat, radius, vn, mu, e = {
        "test5_steel": (STEEL, 1e-5, 5.0, 0.3, 1.0),
        "test5_polyethylene": (POLYETHYLENE, 1e-5, 5.0, 0.3, 1.0),
        "test4_al_oxide": (AL_OXIDE, 2.5e-3, 3.9 * math.cos(math.radians(60)), 0.092, 0.98)}[case]
    vt = ratio * mu * vn
    sc, _, _ = two_material_impact(mat, RIGID, radius, vn, restitution=e, friction=mu, vt=vt)
    _, sim = simulation(sc)
    run_impact(sim, 20000)
    assert sim.v[0, 0] == pytest.approx(vt - mu * (1 + e) * vn, rel=0.02)
    assert sim.w[0, 1] == pytest.approx(2.5 * mu * (1 + e) * vn / radius, rel=0.02)
    assert sim.v[0, 2] == pytest.approx(e * vn, rel=0.01)
    rebound_angle = math.atan2(sim.v[0, 0], sim.v[0, 2])
    assert rebound_angle == pytest.approx(math.atan2(vt - mu * (1 + e) * vn, e * vn), rel=0.02)


@pytest.mark.parametrize("spin", [-5.0, 0.0, 5.0])
@pytest.mark.parametrize("mat", [AL_ALLOY, NYLON], ids=["al_alloy", "nylon"])
def test_6_sliding_with_spin_and_damping(mat, spin):
    """Test 6 (R = 0.1 m, vn = 0.2 m/s, mu = 0.4, e = 0.5) in gross sliding with initial spin.

    With damping and no tensile clamp the normal force turns tensile just before separation, so the
    friction impulse is mu * integral |F_n| dt = mu k(e) m vn with k(e) > 1 + e (k from the
    dimensionless Hertz ODE solved independently by scipy); for e = 0.5, k is 6.7 % above 1 + e.
    """
    radius, vn, mu, e = 0.1, 0.2, 0.4, 0.5
    vt = 12.0 * mu * vn
    sc, _, _ = two_material_impact(mat, RIGID, radius, vn, restitution=e, friction=mu, vt=vt,
                                   spin=(0.0, spin, 0.0))
    _, sim = simulation(sc)
    run_impact(sim, 20000)
    k = _friction_impulse_factor(e)
    assert k / (1 + e) - 1 == pytest.approx(0.067, abs=0.005)
    assert sim.v[0, 2] == pytest.approx(e * vn, rel=0.01)
    assert sim.v[0, 0] == pytest.approx(vt - mu * k * vn, rel=0.02)
    assert sim.w[0, 1] - spin == pytest.approx(2.5 * mu * k * vn / radius, rel=0.02)
