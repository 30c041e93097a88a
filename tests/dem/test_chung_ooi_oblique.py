"""Chung & Ooi (2011) oblique impacts beyond gross sliding: tests 4, 5 (sticking / micro-slip) and 7.

Parameters: /work/shared/references/chung_ooi_2011_tests.md (cross-checked against the PySPH and
Kratos reproductions of the paper).

Maw-Barber-Fawcett (MBF) normalisation for a sphere on a rigid plane, no initial spin:
kappa = S_t / S_n = 4 G*/E* (= 2(1-nu)/(2-nu) against a rigid plane),
psi1 = kappa V_ct / (mu V_cn)       (normalised incidence angle, V_ct = incident tangential velocity)
psi2 = kappa V'_ct / (mu e V_cn)    (normalised recoil angle of the *contact point*,
                                     V'_ct = v'_t - R w'_y after the impact)
Gross sliding (psi1 > 3.5 (1+e) kappa): psi2 = psi1 - 3.5 (1+e) kappa (closed form).
Sticking / micro-slip (smaller psi1): psi2 rises, turns, crosses zero and goes negative (the contact
point reverses: tangential restitution V'_ct/V_ct < 0), with a minimum near psi1 = 4, and joins the
sliding line.  For e = 1 the engine's contact law (Hertz, S_t = kappa S_n on the tangential
displacement, Coulomb cap mu F_n with the spring reset) reduces to the dimensionless system
  y'' = -y^1.5;  stick: xi' = u, u' = -3.5 c y^0.5 xi;  slip: xi = s mu y / c, u' = -3.5 s mu y^1.5
(c = 1.5 kappa, y and xi in units of the Hertz overlap scale, u = contact-point velocity / V_cn),
which ``mbf_reference`` integrates with scipy (stick/slip switching by events), independently of
the engine.  It is the MBF analysis for this contact law, not for the full Mindlin-Deresiewicz
micro-slip law of MBF's paper: the shapes agree, the numbers only roughly (MBF's minimum is
about -1; ours about -1.2).
"""
import math

import numpy as np
import pytest
from dem_helpers import simulation, two_material_impact

from dem.materials import (edem_damping_ratio, effective_shear_modulus, effective_youngs_modulus,
                           hertz_impact, shear_from_youngs, sphere_mass)

AL_OXIDE = (3.8e11, 0.23, 4000.0)
AL_ALLOY = (7.0e10, 0.33, 2700.0)
COPPER = (1.2e11, 0.35, 8900.0)
STEEL = (2.08e11, 0.30, 7850.0)
POLYETHYLENE = (1.0e9, 0.40, 1400.0)
RIGID = (1.0e13, 0.30, 7850.0)  # stiffest plausible SI material, standing in for a rigid plane


def stiffness_ratio(mat, other=RIGID):
    """kappa = S_t/S_n = 4 G*/E* for the pair."""
    es = effective_youngs_modulus(mat[0], mat[1], other[0], other[1])
    gs = effective_shear_modulus(shear_from_youngs(mat[0], mat[1]), mat[1],
                                 shear_from_youngs(other[0], other[1]), other[1])
    return 4.0 * gs / es


def friction_impulse_factor(e):
    """k(e) = integral |F_n| dt / (m v) for Hertz + EDEM damping (= 1 + e for e = 1); scipy."""
    from scipy.integrate import solve_ivp

    c = math.sqrt(5.0) * abs(edem_damping_ratio(e))

    def rhs(_t, s):
        y = max(s[0], 0.0)
        f = y ** 1.5 + c * y ** 0.25 * s[1]
        return [s[1], -f, abs(f)]

    def back(_t, s):
        return s[0]
    back.terminal, back.direction = True, -1
    sol = solve_ivp(rhs, (1e-9, 50.0), [1e-9, 1.0, 0.0], method="DOP853", rtol=1e-11, atol=1e-13,
                    events=back)
    return float(sol.y_events[0][0][2])


def mbf_reference(psi1, mu, kappa):
    """(psi2, R w'/(mu V_cn)) of the e = 1 stick/slip system of the module docstring (scipy)."""
    from scipy.integrate import solve_ivp

    c, a = 1.5 * kappa, 3.5
    u0 = psi1 * mu / kappa
    t = 1e-9
    y, yd, xi, u, jt = t, 1.0, u0 * t, u0, 0.0
    slip = c * abs(u0) > mu          # initial Ft/Fn = c u0 against mu
    s = math.copysign(1.0, u0)

    def sep(_t, q):
        return q[0]
    sep.terminal, sep.direction = True, -1
    for _ in range(100):
        if slip:
            def rhs(_t, q, s=s):
                yy = max(q[0], 0.0)
                return [q[1], -yy ** 1.5, -a * s * mu * yy ** 1.5, s * mu * yy ** 1.5]

            def stick(_t, q, s=s):        # the free spring rate u falls below the cap rate
                return s * q[2] - mu * q[1] / c
            stick.terminal, stick.direction = True, -1
            sol = solve_ivp(rhs, (t, 20.0), [y, yd, u, jt], method="DOP853", rtol=1e-11,
                            atol=1e-14, events=[stick, sep])
            t = sol.t[-1]
            y, yd, u, jt = sol.y[:, -1]
            if sol.t_events[1].size:
                break
            xi = s * mu * y / c
            slip = False
        else:
            def rhs(_t, q):
                yy = max(q[0], 0.0)
                ft = c * yy ** 0.5 * q[2]
                return [q[1], -yy ** 1.5, q[3], -a * ft, ft]

            def limit(_t, q):
                return c * abs(q[2]) - mu * max(q[0], 0.0)
            limit.terminal, limit.direction = True, 1
            sol = solve_ivp(rhs, (t, 20.0), [y, yd, xi, u, jt], method="DOP853", rtol=1e-11,
                            atol=1e-14, events=[limit, sep])
            t = sol.t[-1]
            y, yd, xi, u, jt = sol.y[:, -1]
            if sol.t_events[1].size:
                break
            s = math.copysign(1.0, xi)
            slip = True
    else:
        raise RuntimeError("no separation")
    return kappa * u / mu, 2.5 * jt / mu


def wall_impact(mat, radius, vn, vt, mu, e, steps_per_contact=1000):
    """Sphere on the rigid plane; returns (v', w') after separation."""
    sc, (_, _, tc), _ = two_material_impact(mat, RIGID, radius, vn, restitution=e, friction=mu,
                                            vt=vt, steps_per_contact=steps_per_contact)
    _, sim = simulation(sc)
    sim.run_steps(int(1.3 * steps_per_contact))
    assert sim.wall_overlap[0, 0] <= 0.0, "still in contact"
    return sim.v[0].copy(), sim.w[0].copy()


def mbf_curve(mat, radius, vn, mu, e, psi1_values):
    kappa = stiffness_ratio(mat)
    out = []
    for psi1 in psi1_values:
        vt = psi1 * mu * vn / kappa
        v, w = wall_impact(mat, radius, vn, vt, mu, e)
        vct = v[0] - radius * w[1]
        out.append((kappa * vct / (mu * v[2]), radius * w[1] / (mu * vn), vct / vt))
    return np.array(out)


# ---------------------------------------------------------------------------------- reference itself
def test_mbf_reference_reproduces_the_sliding_closed_form():
    kappa, mu = stiffness_ratio(STEEL), 0.3
    for psi1 in (7.0, 10.0):
        psi2, spin = mbf_reference(psi1, mu, kappa)
        assert psi2 == pytest.approx(psi1 - 7.0 * kappa, abs=1e-6)
        assert spin == pytest.approx(5.0, rel=1e-6)      # 2.5 (1 + e)


# ---------------------------------------------------------------------------------- test 5, e = 1
PSI1 = [0.05, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0]


@pytest.fixture(scope="module")
def steel_curve():
    return mbf_curve(STEEL, 1e-5, 5.0, 0.3, 1.0, PSI1)


def test_5_steel_recoil_angle_and_spin_follow_the_stick_slip_reference(steel_curve):
    """Whole psi1 range, sticking, micro-slip and sliding: psi2 within 2 % of psi1 (it is a velocity
    error of 2 % of the incident tangential velocity) and R w'/(mu vn) within 2 % of its sliding
    value 5 of the independent scipy solution."""
    kappa = stiffness_ratio(STEEL)
    for psi1, (psi2, spin, _) in zip(PSI1, steel_curve):
        ref_psi2, ref_spin = mbf_reference(psi1, 0.3, kappa)
        assert psi2 == pytest.approx(ref_psi2, abs=0.02 * psi1), psi1
        assert spin == pytest.approx(ref_spin, abs=0.02 * 5.0), psi1


@pytest.mark.parametrize("mat", [STEEL, POLYETHYLENE], ids=["steel", "polyethylene"])
def test_5_mbf_qualitative_shape(mat, steel_curve):
    """MBF behaviour: psi2 ~ +psi1 at grazing stick, turns, crosses zero and goes negative (contact
    point reversed: V'_ct / V_ct < 0), minimum near psi1 = 4, rejoins the sliding line."""
    curve = steel_curve if mat is STEEL else mbf_curve(mat, 1e-5, 5.0, 0.3, 1.0, PSI1)
    kappa = stiffness_ratio(mat)
    psi2, spin, et = curve[:, 0], curve[:, 1], curve[:, 2]
    p = np.array(PSI1)
    # grazing stick: psi2/psi1 is the no-slip ratio (0.95 steel, 0.80 polyethylene) [5 %]
    assert psi2[0] / p[0] == pytest.approx(mbf_reference(p[0], 0.3, kappa)[0] / p[0], rel=0.05)
    assert psi2[0] > 0.0
    assert psi2[1] > 0.0 and psi2[3] < 0.0             # crosses zero between psi1 = 0.5 and 2
    neg = (p >= 2.0) & (p <= 5.0)
    assert np.all(psi2[neg] < 0.0) and np.all(et[neg] < 0.0)   # reversal
    assert -1.6 < psi2.min() < -0.8 and 3.0 <= p[np.argmin(psi2)] <= 4.0
    slide = p > 7.0 * kappa * 1.05
    assert np.allclose(psi2[slide], p[slide] - 7.0 * kappa, atol=0.02 * p[slide])
    assert np.allclose(spin[slide], 5.0, rtol=0.02)
    assert np.all(np.diff(spin) > -1e-9) and np.all(spin <= 5.0 * 1.02)   # spin grows to the limit


# ---------------------------------------------------------------------------------- test 4
ANGLES = [5.0, 10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0]


@pytest.mark.parametrize("mat", [AL_OXIDE, AL_ALLOY], ids=["al_oxide", "al_alloy"])
def test_4_constant_speed_varying_angle(mat):
    """R = 2.5 mm, |v| = 3.9 m/s, mu = 0.092, e = 0.98, incidence theta from the normal.

    Sliding (tan theta > 3.5 mu k(e), k the friction-impulse factor, = 1 + e for e = 1):
    rebound angle atan((vt - mu k vn)/(e vn)), tangential restitution of the contact point
    V'_ct/V_ct = 1 - 3.5 mu k vn / vt and w' = 2.5 mu k vn / R  [2 %].
    Sticking (small theta): the contact point reverses (V'_ct/V_ct < 0) and the spin stays below
    the sliding value.
    """
    radius, speed, mu, e = 2.5e-3, 3.9, 0.092, 0.98
    k = friction_impulse_factor(e)
    limit = math.degrees(math.atan(3.5 * mu * k))
    for theta in ANGLES:
        vn, vt = speed * math.cos(math.radians(theta)), speed * math.sin(math.radians(theta))
        v, w = wall_impact(mat, radius, vn, vt, mu, e)
        et = (v[0] - radius * w[1]) / vt
        assert v[2] == pytest.approx(e * vn, rel=0.01)
        if theta > 1.1 * limit:
            assert math.atan2(v[0], v[2]) == pytest.approx(math.atan2(vt - mu * k * vn, e * vn), rel=0.02)
            assert et == pytest.approx(1.0 - 3.5 * mu * k * vn / vt, abs=0.02)
            assert w[1] == pytest.approx(2.5 * mu * k * vn / radius, rel=0.02)
        elif theta < 0.7 * limit and theta >= 10.0:
            assert et < 0.0, theta
            assert w[1] < 2.5 * mu * k * vn / radius
        assert 0.0 < w[1] <= 2.5 * mu * k * vn / radius * 1.02


# ---------------------------------------------------------------------------------- test 7
def two_sphere_spin_impact(mat, omega, steps_per_contact=1000):
    """Two identical spheres, R = 0.1 m, +-0.2 m/s along z, both with spin omega about y (same sense:
    surface slip 2 omega R at the contact; opposite senses would give no slip), mu = 0.4, e = 0.5."""
    radius, v = 0.1, 0.2
    es = effective_youngs_modulus(mat[0], mat[1], mat[0], mat[1])
    m = float(sphere_mass(radius, mat[2]))
    tc = hertz_impact(es, radius / 2, m / 2, 2 * v)[2]
    dt = tc / steps_per_contact
    sc = {"time_step": dt, "duration": 3 * tc, "gravity": [0.0, 0.0, 0.0], "output_interval": dt,
          "materials": {"s": {"youngs_modulus": mat[0], "poisson": mat[1], "density": mat[2]}},
          "interactions": [{"materials": ["s", "s"], "restitution": 0.5, "static_friction": 0.4,
                            "rolling_friction": 0.0}],
          "particles": [
              {"position": [0, 0, radius], "radius": radius, "material": "s",
               "velocity": [0, 0, -v], "angular_velocity": [0, omega, 0]},
              {"position": [0, 0, -radius], "radius": radius, "material": "s",
               "velocity": [0, 0, v], "angular_velocity": [0, omega, 0]}]}
    _, sim = simulation(sc)
    sim.run_steps(int(1.5 * steps_per_contact))
    assert sim.pair_overlap.size == 0 or float(sim.pair_overlap.max()) <= 0.0
    return sim, m


@pytest.mark.parametrize("mat", [AL_ALLOY, COPPER], ids=["al_alloy", "copper"])
def test_7_two_spheres_with_spin(mat):
    radius, v, mu, e = 0.1, 0.2, 0.4, 0.5
    k = friction_impulse_factor(e)
    dv = mu * k * v                       # |tangential impulse| / m in sliding (m* = m/2, v_rel = 2v)
    omega_c = 3.5 * dv / radius           # sliding throughout above this spin (4.5 rad/s)
    for omega in (0.175, 0.5, 2.0, 9.0, 22.0):
        sim, m = two_sphere_spin_impact(mat, omega)
        I = 0.4 * m * radius ** 2
        # conservation: linear momentum, angular momentum about the origin; mirror symmetry
        p = m * (sim.v[0] + sim.v[1])
        L = I * (sim.w[0] + sim.w[1]) + m * (np.cross(sim.x[0], sim.v[0]) + np.cross(sim.x[1], sim.v[1]))
        assert np.abs(p).max() <= 1e-12 * m * v
        assert L[1] == pytest.approx(2 * I * omega, rel=1e-9)
        assert sim.v[0, 2] == pytest.approx(e * v, rel=0.01)
        slip_in = -2 * omega * radius
        slip_out = (sim.v[0, 0] - radius * sim.w[0, 1]) - (sim.v[1, 0] + radius * sim.w[1, 1])
        if omega > 1.5 * omega_c:        # gross sliding: closed form [2 %]
            assert sim.v[0, 0] == pytest.approx(dv, rel=0.02)
            assert sim.w[0, 1] == pytest.approx(omega - 2.5 * dv / radius, rel=0.02)
            assert slip_out == pytest.approx(slip_in + 7 * dv, rel=0.02)
        else:                            # sticking: the slip is mostly stopped, impulse below Coulomb
            # (no closed form here: the tangential spring reverses part of the slip, MBF-like; measured
            # |slip_out / slip_in| = 0.20 for Al alloy at 0.175 rad/s, so the bound is 0.3, not a fit)
            assert abs(slip_out) < 0.3 * abs(slip_in)
            assert 0.0 < sim.v[0, 0] < dv
            assert sim.w[0, 1] < omega
