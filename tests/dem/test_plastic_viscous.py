"""Contact mechanisms beyond Hertz + EDEM damping, for sphere-wall and sphere-sphere contacts (one
contact chain, dem.contact_model), each against an analytical or independent result:

* Kuwabara-Kono (rate-dependent) damping: restitution vs impact speed against a scipy solve_ivp
  integration of m x'' = -(K x^1.5 + 1.5 A K x^0.5 x'), and the 1 - e ~ v^(1/5) trend;
* Thornton (1997) elastic-perfectly-plastic contact: restitution of a sphere on a plane against
  Thornton's closed form, exactly Hertz below yield;
* the same two laws on a head-on collision of two spheres, against the same closed forms with the
  pair's effective radius and mass;
* added mass on the pot's top layer: total mass, centre of mass, free fall and momentum.
Defaults leave results bitwise unchanged (tested here and by the other files).
"""
import math

import numpy as np
import pytest

from dem import run_scenario
from dem.contact_laws import hertz_normal, kuwabara_kono_damping_coefficient, thornton_normal
from dem.errors import ScenarioError
from dem.materials import effective_youngs_modulus, hertz_impact

E, NU, RHO, R = 1.0e8, 0.3, 1000.0, 1.0e-3
E_STAR = effective_youngs_modulus(E, NU, E, NU)
MASS = 4.0 / 3.0 * math.pi * R ** 3 * RHO
K = 4.0 / 3.0 * E_STAR * math.sqrt(R)
STEPS_PER_CONTACT = 2000


def impact_settings(speed, r_star, m_star, materials, restitution, yield_pressure, damping_time, gap):
    """(time step, duration, interaction) of a frictionless normal impact: the run covers the contact
    (about 3 Hertz durations, STEPS_PER_CONTACT steps per duration); the optional laws only when given."""
    _, _, t_hertz = hertz_impact(E_STAR, r_star, m_star, speed)
    inter = {"materials": list(materials), "restitution": restitution, "static_friction": 0.0,
             "rolling_friction": 0.0}
    if yield_pressure is not None:
        inter["yield_pressure"] = yield_pressure
    if damping_time is not None:
        inter["damping_time"] = damping_time
    return t_hertz / STEPS_PER_CONTACT, 3.0 * t_hertz + gap * R / speed, inter


def sphere_on_plate(speed, yield_pressure=None, damping_time=None, restitution=1.0, gap=1e-4):
    """Scenario dict: one sphere moving at `speed` towards a plane wall from `gap` R above it,
    no gravity, no friction; the run covers the contact (about 3 Hertz durations)."""
    dt, duration, inter = impact_settings(speed, R, MASS, ("ball", "plate"), restitution, yield_pressure,
                                          damping_time, gap)
    return {"time_step": dt, "duration": duration, "gravity": [0.0, 0.0, 0.0], "output_interval": duration,
            "materials": {"ball": {"density": RHO, "youngs_modulus": E, "poisson": NU},
                          "plate": {"density": 7800.0, "youngs_modulus": E, "poisson": NU}},
            "interactions": [inter],
            "particles": [{"position": [0.0, 0.0, R * (1.0 + gap)], "radius": R, "material": "ball",
                           "velocity": [0.0, 0.0, -speed]}],
            "walls": [{"name": "plate", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "plate"}]}


def engine_restitution(speed, **kw):
    res = run_scenario(sphere_on_plate(speed, **kw))
    assert res.simulation.wall_overlap[0, 0] == 0.0   # left the plate
    return float(res.final_particles["vz"].iloc[0]) / speed, res


# ----------------------------------------------------------------------------- Kuwabara-Kono
def kk_restitution_ode(speed, damping_time, r_star=R, m_star=MASS):
    """Independent: scipy DOP853 on m* x'' = -(K x^1.5 + 1.5 A K x^0.5 x'), K = 4/3 E* sqrt(R*),
    from x = 0, x' = v until x returns to 0 (no tensile clamp, as in the engine)."""
    from scipy.integrate import solve_ivp
    _, _, t_hertz = hertz_impact(E_STAR, r_star, m_star, speed)
    k = 4.0 / 3.0 * E_STAR * math.sqrt(r_star)

    def rhs(_t, s):
        x, xd = s
        xp = max(x, 0.0)
        return [xd, -(k * xp ** 1.5 + 1.5 * damping_time * k * math.sqrt(xp) * xd) / m_star]

    def back(_t, s):
        return s[0]
    back.terminal = True
    back.direction = -1
    t0 = 1e-9 * t_hertz
    sol = solve_ivp(rhs, (t0, 10 * t_hertz), [speed * t0, speed], method="DOP853", rtol=1e-11,
                    atol=1e-14 * speed * t_hertz, events=back)
    return float(-sol.y_events[0][0][1]) / speed


def test_kk_kernel_is_a_times_hertz_stiffness():
    d = 1e-5
    _, s_n = hertz_normal(E_STAR, R, d)
    assert kuwabara_kono_damping_coefficient(2e-7, s_n) == 2e-7 * s_n
    # A S_n v = Brilliantov's 3/2 A K d^0.5 v
    assert kuwabara_kono_damping_coefficient(2e-7, s_n) == pytest.approx(1.5 * 2e-7 * K * math.sqrt(d), rel=1e-14)
    assert kuwabara_kono_damping_coefficient(0.0, s_n) == 0.0


KK_A = 1.0e-7      # s; the Hertz contact lasts 2e-5 - 1.1e-4 s over these speeds
KK_SPEEDS = (0.01, 0.1, 1.0, 10.0)


@pytest.fixture(scope="module")
def kk_runs():
    return {v: engine_restitution(v, damping_time=KK_A)[0] for v in KK_SPEEDS}


def test_kk_restitution_matches_ode(kk_runs):
    for v, e in kk_runs.items():
        e_ode = kk_restitution_ode(v, KK_A)
        assert e == pytest.approx(e_ode, rel=0.01)
        assert 1.0 - e == pytest.approx(1.0 - e_ode, rel=0.01)   # the loss itself, not only e
        assert e < 1.0


def test_kk_restitution_falls_as_v_to_the_fifth(kk_runs):
    v = np.array(KK_SPEEDS)
    loss = 1.0 - np.array([kk_runs[s] for s in KK_SPEEDS])
    assert np.all(np.diff(loss) > 0)                    # e falls as the speed rises (EDEM's does not)
    slope = np.polyfit(np.log(v), np.log(loss), 1)[0]
    assert slope == pytest.approx(0.2, abs=0.01)


def test_kk_adds_to_edem_damping():
    """With EDEM's damping (e = 0.5) on, A > 0 lowers the restitution further; A = 0 is bitwise off."""
    e_edem, r0 = engine_restitution(1.0, restitution=0.5)
    e_zero, r1 = engine_restitution(1.0, restitution=0.5, damping_time=0.0)
    e_both, _ = engine_restitution(1.0, restitution=0.5, damping_time=KK_A)
    assert e_edem == pytest.approx(0.5, rel=0.01)
    assert e_zero == e_edem
    np.testing.assert_array_equal(r0.history.to_numpy(), r1.history.to_numpy())
    assert e_both < e_edem - 1e-3
    assert "contact_laws" not in r1.summary


# ----------------------------------------------------------------------------- Thornton
PY = 2.0e6   # Pa


def yield_velocity(py, density=RHO):
    """V_y = pi^2/sqrt(40) (p_y^5 / (E*^4 rho))^0.5 (Thornton's 1.56): the Hertz impact that just
    reaches a peak pressure p_y.  For a pair, rho = 3 m* / (4 pi R*^3)."""
    return math.pi ** 2 / math.sqrt(40.0) * math.sqrt(py ** 5 / (E_STAR ** 4 * density))


def thornton_restitution(ratio):
    """Thornton (1997) for V_i / V_y = ratio >= 1 (exact for this force law: energy balance)."""
    r = 1.0 / ratio
    return (math.sqrt(6.0 * math.sqrt(3.0) / 5.0) * math.sqrt(1.0 - r * r / 6.0)
            * (r / (r + 2.0 * math.sqrt(6.0 / 5.0 - r * r / 5.0))) ** 0.25)


def test_thornton_formula_is_the_energy_balance_of_the_law():
    """The closed form equals the energy balance of the kernel's loading/unloading curves (checks
    the formula as quoted and the kernel's curves together), integrated numerically."""
    from scipy.integrate import quad
    from dem.contact_laws import thornton_unloading_curve
    vy = yield_velocity(PY)
    d_y = (math.pi * PY / (2 * E_STAR)) ** 2 * R

    def loading_work(d):
        if d <= d_y:
            return quad(lambda u: thornton_normal(E_STAR, R, PY, u, u)[0], 0, d, epsabs=0, epsrel=1e-12)[0]
        return (quad(lambda u: thornton_normal(E_STAR, R, PY, u, u)[0], 0, d_y, epsabs=0, epsrel=1e-12)[0]
                + quad(lambda u: thornton_normal(E_STAR, R, PY, u, u)[0], d_y, d, epsabs=0, epsrel=1e-12)[0])

    for ratio in (1.5, 4.0, 30.0):
        vi = ratio * vy
        energy = 0.5 * MASS * vi ** 2
        lo, hi = d_y, 2 * d_y
        while loading_work(hi) < energy:
            hi *= 2
        for _ in range(100):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if loading_work(mid) < energy else (lo, mid)
        d_max = 0.5 * (lo + hi)
        d_p = thornton_unloading_curve(E_STAR, R, PY, d_max)[1]
        back = quad(lambda d: thornton_normal(E_STAR, R, PY, d, d_max)[0], d_p, d_max, epsabs=0, epsrel=1e-12)[0]
        assert math.sqrt(back / energy) == pytest.approx(thornton_restitution(ratio), rel=1e-6)


def test_thornton_kernel_below_yield_is_hertz_and_off_is_hertz():
    d_y = (math.pi * PY / (2 * E_STAR)) ** 2 * R
    for d in (1e-3 * d_y, 0.5 * d_y, d_y):
        f, s, dm = thornton_normal(E_STAR, R, PY, d, 0.0)
        assert (f, s) == hertz_normal(E_STAR, R, d) and dm == d
        f, s, dm = thornton_normal(E_STAR, R, 0.0, d, 0.0)   # p_y = 0: off
        assert (f, s) == hertz_normal(E_STAR, R, d)
    f, s, dm = thornton_normal(E_STAR, R, 0.0, 50 * d_y, 0.0)
    assert (f, s) == hertz_normal(E_STAR, R, 50 * d_y)
    # above yield: continuous at d_y, linear slope pi p_y R, unloading back through (d_max, F_max)
    f_y = hertz_normal(E_STAR, R, d_y)[0]
    f2, s2, dm2 = thornton_normal(E_STAR, R, PY, 3 * d_y, 3 * d_y)
    assert f2 == pytest.approx(f_y + math.pi * PY * R * 2 * d_y, rel=1e-12) and s2 == math.pi * PY * R
    fu, _, dmu = thornton_normal(E_STAR, R, PY, 3 * d_y * (1 - 1e-9), 3 * d_y)
    assert fu == pytest.approx(f2, rel=1e-6) and dmu == 3 * d_y
    assert thornton_normal(E_STAR, R, PY, 0.3 * d_y, 3 * d_y)[0] == 0.0   # below the plastic overlap
    assert thornton_normal(E_STAR, R, PY, -1e-9, 3 * d_y) == (0.0, 0.0, 3 * d_y)


@pytest.mark.parametrize("ratio", [1.5, 3.0, 10.0, 30.0, 100.0])
def test_thornton_restitution_through_the_engine(ratio):
    vi = ratio * yield_velocity(PY)
    e, res = engine_restitution(vi, yield_pressure=PY)
    assert e == pytest.approx(thornton_restitution(ratio), rel=1e-3)   # measured: 1e-7
    assert res.summary["contact_laws"] == [{"materials": ["ball", "plate"], "yield_pressure": PY,
                                                 "damping_time": 0.0}]


def test_thornton_below_yield_is_exactly_hertz():
    vi = 0.8 * yield_velocity(PY)
    e_h, rh = engine_restitution(vi)
    e_t, rt = engine_restitution(vi, yield_pressure=PY)
    assert e_t == e_h and e_h == pytest.approx(1.0, abs=1e-6)
    np.testing.assert_array_equal(rh.history.to_numpy(), rt.history.to_numpy())
    np.testing.assert_array_equal(rh.simulation.x, rt.simulation.x)


def test_thornton_peak_force_below_hertz_and_energy_lost():
    vi = 10 * yield_velocity(PY)
    sc = sphere_on_plate(vi, yield_pressure=PY)
    _, _, t_h = hertz_impact(E_STAR, R, MASS, vi)
    sc["output_interval"] = t_h / 200
    res = run_scenario(sc)
    _, f_hertz, _ = hertz_impact(E_STAR, R, MASS, vi)
    peak = res.summary["peak_force"]["plate"]["peak_normal_force"]
    assert peak < 0.8 * f_hertz
    ke = res.history["kinetic_energy"].to_numpy()
    assert ke[-1] == pytest.approx(ke[0] * thornton_restitution(10.0) ** 2, rel=0.02)


# ----------------------------------------------------------------------------- scenario keys
@pytest.mark.parametrize("change, match", [
    ({"yield_pressure": 0.0}, r"interactions\[0\]\.yield_pressure: 0 Pa is out of range \(must be > 0\)"),
    ({"yield_pressure": 5.0}, r"interactions\[0\]\.yield_pressure: 5 Pa is an implausible magnitude"),
    ({"damping_time": -1e-7}, r"interactions\[0\]\.damping_time: -1e-07 s is out of range \(must be >= 0\)"),
    ({"damping_time": 1.0}, r"interactions\[0\]\.damping_time: 1 s is an implausible magnitude"),
    ({"yeild_pressure": 1e6}, r"interactions\[0\]\.yeild_pressure: unknown key \(did you mean 'yield_pressure'"),
    ({"damping_time": "1e-7x"}, r"interactions\[0\]\.damping_time: expected a number"),
])
def test_scenario_keys_validated(change, match):
    sc = sphere_on_plate(1.0)
    sc["interactions"][0].update(change)
    with pytest.raises(ScenarioError, match=match):
        run_scenario(sc)


# ----------------------------------------------------------------------------- sphere pairs
PAIR_R_STAR, PAIR_M_STAR = R / 2.0, MASS / 2.0   # two equal spheres
PAIR_DENSITY = 3.0 * PAIR_M_STAR / (4.0 * math.pi * PAIR_R_STAR ** 3)


def two_spheres(speed, yield_pressure=None, damping_time=None, restitution=1.0, gap=1e-4):
    """Scenario dict: two equal spheres approaching head-on at relative speed `speed` (each at
    speed/2), no gravity, no friction, no walls; the run covers the contact."""
    dt, duration, inter = impact_settings(speed, PAIR_R_STAR, PAIR_M_STAR, ("ball", "ball"), restitution,
                                          yield_pressure, damping_time, gap)
    half = R * (1.0 + 0.5 * gap)
    return {"time_step": dt, "duration": duration, "gravity": [0.0, 0.0, 0.0], "output_interval": duration,
            "materials": {"ball": {"density": RHO, "youngs_modulus": E, "poisson": NU}},
            "interactions": [inter],
            "particles": [{"position": [0.0, 0.0, -half], "radius": R, "material": "ball",
                           "velocity": [0.0, 0.0, 0.5 * speed]},
                          {"position": [0.0, 0.0, half], "radius": R, "material": "ball",
                           "velocity": [0.0, 0.0, -0.5 * speed]}]}


def pair_restitution(speed, **kw):
    res = run_scenario(two_spheres(speed, **kw))
    z = res.final_particles["z"].to_numpy()
    assert z[1] - z[0] > 2 * R and not np.any(res.simulation.pair_overlap)   # apart again
    vz = res.final_particles["vz"].to_numpy()
    return float(vz[1] - vz[0]) / speed, res


def test_kk_on_a_sphere_pair_matches_ode():
    for v in (0.1, 10.0):
        e, _ = pair_restitution(v, damping_time=KK_A)
        e_ode = kk_restitution_ode(v, KK_A, PAIR_R_STAR, PAIR_M_STAR)
        assert 1.0 - e == pytest.approx(1.0 - e_ode, rel=0.01) and e < 1.0


@pytest.mark.parametrize("ratio", [3.0, 30.0])
def test_thornton_on_a_sphere_pair(ratio):
    vi = ratio * yield_velocity(PY, PAIR_DENSITY)
    e, res = pair_restitution(vi, yield_pressure=PY)
    assert e == pytest.approx(thornton_restitution(ratio), rel=1e-3)
    assert res.summary["contact_laws"] == [{"materials": ["ball", "ball"], "yield_pressure": PY,
                                            "damping_time": 0.0}]
    assert not np.any(res.simulation.history)   # the contact's history (the dent) forgotten


def test_sphere_pair_laws_off_are_bitwise_hertz():
    """yield_pressure below the impact's peak pressure and damping_time 0 change nothing, to the bit."""
    vi = 0.8 * yield_velocity(PY, PAIR_DENSITY)
    e_h, rh = pair_restitution(vi)
    e_t, rt = pair_restitution(vi, yield_pressure=PY, damping_time=0.0)
    assert e_t == e_h and e_h == pytest.approx(1.0, abs=1e-6)
    np.testing.assert_array_equal(rh.history.to_numpy(), rt.history.to_numpy())
    np.testing.assert_array_equal(rh.simulation.x, rt.simulation.x)


def test_thornton_pair_energy_is_the_unloading_curve():
    """Through the contact, kinetic + the runner's elastic energy (Thornton's recoverable energy for
    a plastic pair) never rises and ends at e^2 of the start (the plastic work is the loss)."""
    from dem.runner import build_simulation, contact_elastic_energy
    from dem.scenario import parse_scenario
    vi = 10 * yield_velocity(PY, PAIR_DENSITY)
    sim = build_simulation(parse_scenario(two_spheres(vi, yield_pressure=PY)))
    sim.compute_initial_forces()
    total = []
    for _ in range(3 * STEPS_PER_CONTACT // 20):
        sim.run_steps(20)
        total.append(sum(sim.kinetic_energies()) + contact_elastic_energy(sim))
    total = np.array(total)
    start = 0.5 * PAIR_M_STAR * vi ** 2
    assert np.all(np.diff(total) <= 1e-3 * start)          # loading and unloading: no energy gain
    assert total.max() <= start * (1 + 1e-3)
    assert total[-1] == pytest.approx(start * thornton_restitution(10.0) ** 2, rel=0.01)


def test_kk_lowers_the_stability_limit():
    from dem.runner import build_simulation
    from dem.scenario import parse_scenario
    base = build_simulation(parse_scenario(sphere_on_plate(1.0))).stability_limit
    damped = build_simulation(parse_scenario(sphere_on_plate(1.0, damping_time=1e-4))).stability_limit
    assert damped < base


# ----------------------------------------------------------------------------- added mass (drop)
def test_add_top_mass_total_and_centre_of_mass(tmp_path_factory):
    from potcal.model.drop import add_top_mass
    from dem.materials import sphere_inertia, sphere_mass
    from pot_helpers import small_pot
    _, (x, radius, info) = small_pot(tmp_path_factory)
    r = np.full(len(x), radius)
    m = sphere_mass(r, float(info["particle_density_kg_m3"]))
    inertia = sphere_inertia(m, r)
    added = 0.005
    m2, i2, sel = add_top_mass(x, r, m, inertia, added)
    assert m2.sum() == pytest.approx(m.sum() + added, rel=1e-12)
    fill = np.max(x[:, 2] + r) - np.min(x[:, 2] - r)
    z_cut = np.min(x[:, 2] - r) + 0.8 * fill
    np.testing.assert_array_equal(sel, np.nonzero(x[:, 2] >= z_cut)[0])
    assert 0 < sel.size < len(x) / 2
    rest = np.setdiff1d(np.arange(len(x)), sel)
    np.testing.assert_array_equal(m2[rest], m[rest])
    np.testing.assert_array_equal(i2[rest], inertia[rest])
    np.testing.assert_allclose(i2, 0.4 * m2 * r ** 2, rtol=1e-12)        # inertia consistent
    # centre of mass: the pot's, moved towards the top layer's by added / total
    com0 = m @ x[:, 2] / m.sum()
    expected = (m.sum() * com0 + added * np.mean(x[sel, 2])) / (m.sum() + added)
    assert m2 @ x[:, 2] / m2.sum() == pytest.approx(expected, rel=1e-12)
    assert expected > com0
    # zero: unchanged arrays; negative: refused
    m0, i0, s0 = add_top_mass(x, r, m, inertia, 0.0)
    np.testing.assert_array_equal(m0, m)
    np.testing.assert_array_equal(i0, inertia)
    assert s0.size == 0
    with pytest.raises(ScenarioError, match="added_mass"):
        add_top_mass(x, r, m, inertia, -1e-3)


@pytest.fixture(scope="module")
def heavy_drop(tmp_path_factory):
    """CLI drop of the coarse test pot with 5 g added and both pot-plate mechanisms on."""
    import json
    from potcal.cli import main
    from potcal.model.drop import PAPER_OPTIMUM
    from pot_helpers import small_pot
    d, pot = small_pot(tmp_path_factory)
    p = dict(PAPER_OPTIMUM, yield_pressure_pot_steel_MPa=0.5, damping_time_pot_steel_s=1e-6)
    pfile = tmp_path_factory.mktemp("heavy") / "p.json"
    pfile.write_text(json.dumps(p))
    out = pfile.parent / "out"
    assert main(["drop", "--pot", d, "--params", str(pfile), "--drop-height-mm", "50", "-o", str(out),
                 "--model", "touching_spheres", "--scale-bond-radius", "--rayleigh-fraction", "0.05", "--start-gap-mm", "3",
                 "--after-contact-ms", "15", "--added-mass-g", "5"]) == 0
    import pandas as pd
    return json.loads((out / "summary.json").read_text()), pd.read_csv(out / "force_history.csv"), pot, p


def test_added_mass_drop_summary(heavy_drop):
    s, h, (x, radius, info), p = heavy_drop
    assert s["added_mass_kg"] == pytest.approx(0.005, rel=1e-12)
    assert s["total_mass_kg"] == pytest.approx(s["pot_mass_kg"] + 0.005, rel=1e-12)
    assert s["pot_mass_kg"] == pytest.approx(info["mass_kg"], rel=1e-9)
    assert s["added_mass_particles"] > 0
    assert s["yield_pressure_pot_steel_MPa"] == 0.5 and s["damping_time_pot_steel_s"] == 1e-6
    assert s["parameters"] == p
    # centre of mass at the start: the pot's (bottom 3 mm above the plate) raised by the top layer
    r = radius
    z = x[:, 2] - np.min(x[:, 2] - r) + 3e-3
    top = z >= 3e-3 + 0.8 * (np.max(z + r) - np.min(z - r))
    m_p = s["pot_mass_kg"] / len(x)
    com = (m_p * z.sum() + 0.005 * z[top].mean()) / s["total_mass_kg"]
    assert h["com_z"].iloc[0] == pytest.approx(com, rel=1e-9)


def test_added_mass_free_fall_and_momentum(heavy_drop):
    """Before contact the heavier pot falls exactly as g says; over the run the plate's impulse is
    the change of the total (pot + added) momentum plus its weight (2 %)."""
    s, h, _, _ = heavy_drop
    v0 = math.sqrt(2 * 9.81 * (0.05 - 3e-3))
    t = h["t"].to_numpy()
    fall = t < s["first_contact_s"] - 1e-12
    assert fall.sum() > 10
    np.testing.assert_allclose(h["com_vz"].to_numpy()[fall], -v0 - 9.81 * t[fall], rtol=0, atol=1e-9)
    np.testing.assert_allclose(h["com_z"].to_numpy()[fall],
                               h["com_z"].iloc[0] - v0 * t[fall] - 0.5 * 9.81 * t[fall] ** 2, rtol=0, atol=1e-10)
    m = s["total_mass_kg"]
    f = h["plate_force"].to_numpy()
    impulse = float(np.sum(0.5 * (f[1:] + f[:-1]) * np.diff(t)))
    dp = m * (h["com_vz"].iloc[-1] - h["com_vz"].iloc[0]) + m * 9.81 * t[-1]
    assert impulse == pytest.approx(dp, rel=0.02)
    assert s["separated"] and 0 < s["energy"]["dissipated_J"] < s["energy"]["start_J"]


def test_drop_optional_parameters_validated():
    from potcal.model.drop import PAPER_OPTIMUM, validate_params
    si = validate_params(dict(PAPER_OPTIMUM))
    assert "yield_pressure_ps" not in si and "damping_time_ps" not in si   # absent: off, SI set unchanged
    si = validate_params(dict(PAPER_OPTIMUM, yield_pressure_pot_steel_MPa=2.0, damping_time_pot_steel_s=0.0))
    assert si["yield_pressure_ps"] == 2.0e6 and si["damping_time_ps"] == 0.0
    for change, match in [({"yield_pressure_pot_steel_MPa": 0.0}, "yield_pressure_pot_steel_MPa: 0 MPa must be positive"),
                          ({"yield_pressure_pot_steel_MPa": 5e6}, "yield_pressure_pot_steel_MPa: 5e\\+06 MPa is an implausible"),
                          ({"damping_time_pot_steel_s": -1e-6}, "damping_time_pot_steel_s: -1e-06 s must be >= 0"),
                          ({"damping_time_pot_steel_s": 0.5}, "damping_time_pot_steel_s: 0.5 s is implausibly long"),
                          ({"damping_time_pot_steel": 1e-6}, "did you mean 'damping_time_pot_steel_s'")]:
        with pytest.raises(ScenarioError, match=match):
            validate_params(dict(PAPER_OPTIMUM, **change))


def test_cli_negative_added_mass_refused(tmp_path_factory, tmp_path):
    from potcal.cli import main
    from pot_helpers import small_pot
    d, _ = small_pot(tmp_path_factory)
    params = tmp_path / "p.yaml"
    from potcal.model.drop import PAPER_OPTIMUM
    params.write_text("".join(f"{k}: {v}\n" for k, v in PAPER_OPTIMUM.items()))
    out = tmp_path / "out"
    assert main(["drop", "--pot", d, "--params", str(params), "--drop-height-mm", "50", "-o", str(out),
                 "--added-mass-g", "-1"]) == 2
    assert "--added-mass-g" in (out / "run_failed.txt").read_text()


@pytest.mark.parametrize("branch", ["hertz", "plastic loading", "unloading"])
def test_thornton_stiffness_is_the_slope_of_its_force(branch):
    """The tangent stiffness thornton_normal returns is dF/d(overlap) of the force it returns, on each
    branch (central differences; on plastic loading each point at its own largest overlap, elsewhere at a
    fixed one; the damping laws read this stiffness)."""
    p_y = 2.0e6
    d_y = (math.pi * p_y / (2.0 * E_STAR)) ** 2 * R
    d, d_max = {"hertz": (0.5 * d_y, 0.0), "plastic loading": (3.0 * d_y, 3.0 * d_y),
                "unloading": (2.6 * d_y, 3.0 * d_y)}[branch]
    h = 1e-6 * d

    f, s_n, _ = thornton_normal(E_STAR, R, p_y, d, d_max)
    assert f > 0.0 and s_n > 0.0
    if branch == "plastic loading":   # the largest overlap moves with the overlap: the loading line
        assert s_n == pytest.approx(math.pi * p_y * R, rel=1e-12)
        slope = (thornton_normal(E_STAR, R, p_y, d + h, d + h)[0]
                 - thornton_normal(E_STAR, R, p_y, d - h, d - h)[0]) / (2.0 * h)
    else:
        slope = (thornton_normal(E_STAR, R, p_y, d + h, d_max)[0]
                 - thornton_normal(E_STAR, R, p_y, d - h, d_max)[0]) / (2.0 * h)
    assert s_n == pytest.approx(slope, rel=1e-6)
