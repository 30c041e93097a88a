"""Parallel bonds: pair stiffnesses from oscillation periods, breaking at the strengths, cantilever."""
import math

import numpy as np
import pytest
from dem_helpers import simulation

from dem.bonds import bond_section, bond_stresses

R = 1.0e-3
RHO = 1000.0
GAP_DISTANCE = 2.2e-3
BOND_RADIUS = 0.8e-3
SN = 1.0e10
ST = 0.6e10
MASS = 4.0 / 3.0 * math.pi * R ** 3 * RHO
INERTIA = 0.4 * MASS * R ** 2


def pair_scenario(v=((0, 0, 0), (0, 0, 0)), w=((0, 0, 0), (0, 0, 0)), fixed=(False, False),
                  dt=1.0e-7, strength=1.0e12, shear_strength=1.0e12):
    return {
        "time_step": dt, "duration": 1e-3, "gravity": [0, 0, 0], "output_interval": 1e-5,
        "materials": {"m": {"density": RHO, "youngs_modulus": 1e7, "poisson": 0.3}},
        "interactions": [{"materials": ["m", "m"], "restitution": 0.5, "static_friction": 0.5,
                          "rolling_friction": 0.0}],
        "particles": [
            {"position": [0, 0, 0], "radius": R, "material": "m", "velocity": list(v[0]),
             "angular_velocity": list(w[0]), "fixed": fixed[0]},
            {"position": [GAP_DISTANCE, 0, 0], "radius": R, "material": "m", "velocity": list(v[1]),
             "angular_velocity": list(w[1]), "fixed": fixed[1]}],
        "bonds": {"materials": ["m", "m"], "radius": BOND_RADIUS, "formation_distance": 2.5e-3,
                  "normal_stiffness": SN, "shear_stiffness": ST, "normal_strength": strength,
                  "shear_strength": shear_strength},
    }


def measured_period(sim, signal, n_steps):
    """Period from the zero crossings of signal(sim) (linear interpolation), over n_steps steps."""
    crossings = []
    prev = signal(sim)
    for _ in range(n_steps):
        sim.run_steps(1)
        cur = signal(sim)
        if prev != 0.0 and (prev < 0.0) != (cur < 0.0):
            crossings.append((sim.step - 1 + prev / (prev - cur)) * sim.dt)
        prev = cur
    assert len(crossings) >= 5
    return 2.0 * (crossings[-1] - crossings[0]) / (len(crossings) - 1)


def test_bond_forms_stress_free():
    _, sim = simulation(pair_scenario())
    assert sim.bond_i.tolist() == [0] and sim.bond_j.tolist() == [1]
    sim.run_steps(100)
    assert np.all(sim.force == 0.0) and np.all(sim.v == 0.0)


def test_axial_stiffness_from_period():
    area, _ = bond_section(BOND_RADIUS)
    k = SN * area
    _, sim = simulation(pair_scenario(v=((-0.05, 0, 0), (0.05, 0, 0))))
    period = measured_period(sim, lambda s: s.v[1, 0], 4000)
    assert period == pytest.approx(2 * math.pi * math.sqrt(MASS / 2 / k), rel=0.01)


def test_shear_stiffness_from_period():
    area, _ = bond_section(BOND_RADIUS)
    k = ST * area
    _, sim = simulation(pair_scenario(v=((0, -0.05, 0), (0, 0.05, 0))))
    sim.inv_inertia[:] = 0.0   # suppress rotation: pure shear
    period = measured_period(sim, lambda s: s.v[1, 1], 5000)
    assert period == pytest.approx(2 * math.pi * math.sqrt(MASS / 2 / k), rel=0.01)


def test_bending_stiffness_from_period():
    _, polar = bond_section(BOND_RADIUS)
    k_bend = SN * polar / 2
    _, sim = simulation(pair_scenario(w=((0, -5.0, 0), (0, 5.0, 0))))
    period = measured_period(sim, lambda s: s.w[1, 1], 6000)
    # opposite rotations: I theta'' = -2 k_bend theta
    assert period == pytest.approx(2 * math.pi * math.sqrt(INERTIA / (2 * k_bend)), rel=0.01)
    assert np.allclose(sim.v, 0.0, atol=1e-12)   # no shear coupling in this mode


def test_twisting_stiffness_from_period():
    _, polar = bond_section(BOND_RADIUS)
    k_twist = ST * polar
    _, sim = simulation(pair_scenario(w=((-5.0, 0, 0), (5.0, 0, 0))))
    period = measured_period(sim, lambda s: s.w[1, 0], 6000)
    assert period == pytest.approx(2 * math.pi * math.sqrt(INERTIA / (2 * k_twist)), rel=0.01)


PULL_SPEED = 0.05


def _pull(strength, shear=False, steps=6000, speed=PULL_SPEED):
    v = ((0, -speed, 0), (0, speed, 0)) if shear else ((-speed, 0, 0), (speed, 0, 0))
    kw = {"shear_strength": strength, "strength": 1e12} if shear else {"strength": strength}
    _, sim = simulation(pair_scenario(v=v, fixed=(True, True), dt=1e-7, **kw))
    stresses = []
    for _ in range(steps):
        sim.run_steps(1)
        if not sim.intact[0]:
            break
        fn, ft, mn, mt = sim.bond_loads()
        sigma, tau = bond_stresses(fn[0], np.linalg.norm(ft[0]), abs(mn[0]), np.linalg.norm(mt[0]),
                                   BOND_RADIUS)
        stresses.append(tau if shear else sigma)
    return sim, np.array(stresses)


@pytest.mark.parametrize("shear", [False, True], ids=["tension", "shear"])
def test_bond_breaks_at_strength_and_not_below(shear):
    strength = 2.0e5
    sim, stresses = _pull(strength, shear)
    assert sim.intact[0] == 0 and sim.broken_at[0] > 0
    # the stress rises linearly (S * relative displacement) to the strength, then the bond is gone
    stiff = ST if shear else SN
    expected_last = stiff * 2 * PULL_SPEED * sim.dt * len(stresses)
    # (shear: the bond frame turns slightly as the particles pass each other; 1e-3)
    assert stresses[-1] == pytest.approx(expected_last, rel=1e-3)
    assert stresses[-1] <= strength
    assert stresses[-1] == pytest.approx(strength, rel=0.01)
    assert np.all(sim.force[:, :] == 0.0)     # a broken bond transmits nothing
    # the same pull with a strength just above the peak reached: never breaks
    sim2, stresses2 = _pull(1.01 * strength, shear, steps=len(stresses) + 1)
    assert sim2.intact[0] == 1
    assert stresses2.max() < 1.01 * strength


SPIN = 5.0


def _spin_apart(axis, k_step, normal_strength=1e12, shear_strength=1e12):
    """Two fixed spheres bonded along x, spun in opposite senses about `axis` (1: y, bending; 0: x,
    twisting) at SPIN each, with no relative translation at the bond point; returns (sim, the bond's
    |moment| after each step while intact)."""
    w = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    w[0][axis], w[1][axis] = -SPIN, SPIN
    _, sim = simulation(pair_scenario(w=w, fixed=(True, True), dt=1e-7, strength=normal_strength,
                                      shear_strength=shear_strength))
    moments = []
    for _ in range(k_step):
        sim.run_steps(1)
        if not sim.intact[0]:
            break
        _, _, mn, mt = sim.bond_loads()
        moments.append(abs(mn[0]) if axis == 0 else np.linalg.norm(mt[0]))
    return sim, np.array(moments)


@pytest.mark.parametrize("mode", ["bending", "twisting"])
def test_bond_breaks_in_bending_and_twisting_at_the_closed_form_moment(mode):
    """Opposite spins load the bond in pure bending (or pure twisting): after k steps the moment is
    the closed form k dt (2 SPIN) Sn J/2 (bending) or k dt (2 SPIN) St J (twisting), with no force.
    The disc-edge stress is sigma = |M_b| R_B/(J/2) in bending, tau = |M_t| R_B/J in twisting
    (J = pi R_B^4 / 2), so the bond must break at |M_b| = sigma_c J / (2 R_B) or |M_t| = tau_c J / R_B:
    the strength is set so that the critical moment falls half way between steps 1000 and 1001 (the
    bond holds at 0.9995 of it and is gone at 1.0005)."""
    _, polar = bond_section(BOND_RADIUS)
    assert polar == pytest.approx(math.pi * BOND_RADIUS ** 4 / 2, rel=1e-14)
    dt = 1e-7
    if mode == "bending":
        per_step = SN * polar / 2 * 2 * SPIN * dt
        strength = 1000.5 * per_step * 2 * BOND_RADIUS / polar     # |M_b| = sigma_c J/(2 R_B) at k = 1000.5
        kw, axis = {"normal_strength": strength}, 1
    else:
        per_step = ST * polar * 2 * SPIN * dt
        strength = 1000.5 * per_step * BOND_RADIUS / polar         # |M_t| = tau_c J / R_B at k = 1000.5
        kw, axis = {"shear_strength": strength}, 0
    sim, moments = _spin_apart(axis, 1000, **kw)
    assert sim.intact[0] == 1
    assert moments == pytest.approx(per_step * np.arange(1, 1001), rel=1e-6)
    fn, ft, _, _ = sim.bond_loads()
    tiny = 1e-12 * per_step / BOND_RADIUS      # no force: pure bending or twisting
    assert abs(fn[0]) < tiny and np.linalg.norm(ft[0]) < tiny
    sim.run_steps(1)
    assert sim.intact[0] == 0 and sim.broken_at[0] == 1001
    assert np.all(sim.torque == 0.0)          # a broken bond transmits nothing


def test_broken_bond_never_reforms():
    sim, _ = _pull(2.0e5, steps=3000)
    assert sim.intact[0] == 0
    sim.v[:] = -sim.v    # bring the particles back together
    sim.run_steps(3000)
    assert sim.intact[0] == 0 and sim.bond_loads()[0][0] == 0.0


def test_cantilever_euler_bernoulli():
    """A bonded chain clamped at one end under gravity: mean tip deflection vs Euler-Bernoulli [5 %]."""
    n = 10
    spacing = 2.2e-3
    g = 0.1
    rb = 0.5e-3
    sn = st = 1.0e9
    particles = [{"position": [k * spacing, 0, 0], "radius": R, "material": "m", "fixed": k == 0}
                 for k in range(n + 1)]
    scen = {
        "time_step": 1.0e-5, "duration": 1.0, "gravity": [0, 0, -g], "output_interval": 1e-3,
        "materials": {"m": {"density": RHO, "youngs_modulus": 1e7, "poisson": 0.3}},
        "interactions": [{"materials": ["m", "m"], "restitution": 0.5, "static_friction": 0.5,
                          "rolling_friction": 0.0}],
        "particles": particles,
        "bonds": {"materials": ["m", "m"], "radius": rb, "formation_distance": 1.5 * spacing,
                  "normal_stiffness": sn, "shear_stiffness": st, "normal_strength": 1e12,
                  "shear_strength": 1e12},
    }
    _, sim = simulation(scen)
    assert len(sim.bond_i) == n
    _, polar = bond_section(rb)
    ei = sn * polar / 2 * spacing          # bending spring Sn J/2 per bond length
    length = n * spacing
    xs = spacing * np.arange(1, n + 1)
    load = MASS * g
    tip = float(np.sum(load * xs ** 2 * (3 * length - xs) / (6 * ei)))
    mu_line = MASS / spacing
    period = 2 * math.pi / (1.875 ** 2 * math.sqrt(ei / (mu_line * length ** 4)))
    samples = []
    n_total = int(20 * period / sim.dt)
    for _ in range(n_total // 10):
        sim.run_steps(10)
        samples.append(-sim.x[n, 2])
    mean = float(np.mean(samples))
    assert tip / length < 0.01                   # small strain
    assert mean == pytest.approx(tip, rel=0.05)


# ----------------------------------------------------------------------------- contact while bonded
def _pressed_pair(contact_while_bonded, strength=1e12, steps=400, speed=0.05):
    """Two fixed spheres bonded while touching (centre distance 1.995 R), then pressed together at
    `speed` each: the force on each is the bond's, plus Hertz-Mindlin where both act."""
    sc = pair_scenario(v=((speed, 0, 0), (-speed, 0, 0)), fixed=(True, True), dt=1e-7, strength=strength)
    sc["particles"][1]["position"] = [1.995 * R, 0, 0]
    sc["bonds"]["contact_while_bonded"] = contact_while_bonded
    _, sim = simulation(sc)
    sim.run_steps(steps)
    return sim


def test_bond_alone_carries_a_bonded_pair_when_contact_while_bonded_is_false():
    """contact_while_bonded false: the force is the bond's closed form S_n A v_rel t alone; true: the
    difference is the Hertz force at the overlap plus EDEM's normal damping (closed forms)."""
    from dem.contact_laws import hertz_normal, viscous_damping_coefficient
    from dem.materials import edem_damping_ratio, effective_youngs_modulus
    speed, steps = 0.05, 400
    alone = _pressed_pair(False, steps=steps, speed=speed)
    both = _pressed_pair(True, steps=steps, speed=speed)
    area, _ = bond_section(BOND_RADIUS)
    # the bond force grows from the first step's relative velocity: S_n A (2 v) (steps) dt, compression
    bond = SN * area * 2 * speed * steps * alone.dt
    assert alone.force[1, 0] == pytest.approx(bond, rel=1e-9)      # pushes j away (+x)
    assert alone.pair_overlap.max() == 0.0 and alone.n_contacts() == 0
    overlap = 2 * R - (1.995 * R - 2 * speed * steps * alone.dt)
    e_star = effective_youngs_modulus(1e7, 0.3, 1e7, 0.3)
    f_hertz, s_n = hertz_normal(e_star, R / 2, overlap)
    m_star = MASS / 2.0    # two fixed spheres: m* from the masses
    damping = viscous_damping_coefficient(edem_damping_ratio(0.5), s_n, m_star) * 2 * speed
    assert both.force[1, 0] - alone.force[1, 0] == pytest.approx(f_hertz + damping, rel=1e-6)


def test_hertz_returns_once_the_bond_breaks():
    """The pair's contact reads the bond's intact flag each step: once the bond is broken (set here as
    the bond kernel does), Hertz-Mindlin acts at the next force evaluation."""
    sim = _pressed_pair(False, steps=200)
    assert sim.n_contacts() == 0
    sim.intact[0] = 0
    sim.run_steps(1)
    assert sim.pair_overlap.max() > 0 and sim.n_contacts() == 1


def test_contact_while_bonded_must_be_a_boolean():
    from dem.errors import ScenarioError
    sc = pair_scenario()
    sc["bonds"]["contact_while_bonded"] = "no"
    with pytest.raises(ScenarioError, match=r"bonds.contact_while_bonded: expected true or false"):
        simulation(sc)


# ----------------------------------------------------------------------------- yield in compression
def test_bond_yields_in_compression_and_unloads_elastically():
    """compressive_strength sigma_y: pressed at a constant closing speed the bond force is the closed
    form S_n A v_rel t until it reaches sigma_y A, and stays there however far it is pressed; pulled
    back, it falls from sigma_y A with the elastic stiffness (a permanent set: at the start distance
    it is in tension by what the plastic part of the pressing took)."""
    speed, dt = 0.05, 1e-7
    area, _ = bond_section(BOND_RADIUS)
    per_step = SN * area * 2 * speed * dt          # elastic increment per step at closing speed 2v
    n_yield = 250                                   # steps to reach the yield force
    sigma_y = per_step * n_yield / area
    sc = pair_scenario(v=((speed, 0, 0), (-speed, 0, 0)), fixed=(True, True), dt=dt)
    sc["particles"][1]["position"] = [1.995 * R, 0, 0]
    sc["bonds"]["contact_while_bonded"] = False
    sc["bonds"]["compressive_strength"] = sigma_y
    _, sim = simulation(sc)
    forces = []
    for _ in range(400):                            # press: 250 steps elastic, 150 plastic
        sim.run_steps(1)
        forces.append(sim.bond_loads()[0][0])
    forces = np.array(forces)
    k = np.arange(1, 401)
    assert forces[:n_yield - 1] == pytest.approx(per_step * k[:n_yield - 1], rel=1e-9)
    assert np.all(forces[n_yield:] == pytest.approx(sigma_y * area, rel=1e-12))
    sim.v[0, 0], sim.v[1, 0] = -speed, speed        # pull back over the same 400 steps
    for _ in range(400):
        sim.run_steps(1)
    # back at the start distance: sigma_y A - 400 increments = -(150 increments) of tension
    assert sim.bond_loads()[0][0] == pytest.approx(sigma_y * area - 400 * per_step, rel=1e-9)
    assert sim.bond_loads()[0][0] == pytest.approx(-150 * per_step, rel=1e-6)


def test_bond_compressive_strength_does_not_limit_tension():
    """A bond pulled apart is not capped by its compressive strength (only its tensile strength
    breaks it)."""
    speed, dt = 0.05, 1e-7
    area, _ = bond_section(BOND_RADIUS)
    sc = pair_scenario(v=((-speed, 0, 0), (speed, 0, 0)), fixed=(True, True), dt=dt)
    sc["bonds"]["compressive_strength"] = 1e-3   # far below the tension reached
    _, sim = simulation(sc)
    sim.run_steps(300)
    assert sim.bond_loads()[0][0] == pytest.approx(-SN * area * 2 * speed * dt * 300, rel=1e-9)


# ----------------------------------------------------------------------------- hysteresis in compression
def _hysteretic_pair(u, sigma_y=None, speed=0.05, dt=1e-7):
    sc = pair_scenario(v=((speed, 0, 0), (-speed, 0, 0)), fixed=(True, True), dt=dt)
    sc["particles"][1]["position"] = [1.995 * R, 0, 0]
    sc["bonds"]["contact_while_bonded"] = False
    sc["bonds"]["unloading_stiffness_ratio"] = u
    if sigma_y is not None:
        sc["bonds"]["compressive_strength"] = sigma_y
    _, sim = simulation(sc)
    return sim


def _steps(sim, n):
    out = []
    for _ in range(n):
        sim.run_steps(1)
        out.append(sim.bond_loads()[0][0])
    return np.array(out)


def test_hysteretic_bond_loads_at_sn_unloads_at_u_sn_and_keeps_its_set():
    """unloading_stiffness_ratio u (Walton-Braun in a bond): pressed, the force grows by the loading
    increment S_n A v_rel dt per step; pulled back it falls u times faster, to zero after 1/u of the
    pressing (the permanent set 1 - 1/u of it), and goes on into tension at u S_n A; pressed again it
    climbs the unloading line back to the loading line and then follows S_n A again. Closed forms."""
    u, speed, dt = 4.0, 0.05, 1e-7
    area, _ = bond_section(BOND_RADIUS)
    inc = SN * area * 2 * speed * dt               # loading increment per step at closing speed 2v
    sim = _hysteretic_pair(u, speed=speed, dt=dt)
    load = _steps(sim, 400)
    k = np.arange(1, 401)
    assert load == pytest.approx(inc * k, rel=1e-9)
    sim.v[0, 0], sim.v[1, 0] = -speed, speed       # pull back
    unload = _steps(sim, 200)
    assert unload == pytest.approx(400 * inc - u * inc * np.arange(1, 201), rel=1e-9, abs=1e-9 * 400 * inc)
    # zero after 400/u = 100 steps back: the set is 300 of the 400 steps pressed, (1 - 1/u)
    assert unload[99] == pytest.approx(0.0, abs=1e-9 * 400 * inc)
    sim.v[0, 0], sim.v[1, 0] = speed, -speed       # press again: up the unloading line, 200 steps to 400 inc
    reload = _steps(sim, 300)
    assert reload[:200] == pytest.approx(unload[-1] + u * inc * np.arange(1, 201), rel=1e-9, abs=1e-9 * 400 * inc)
    # then on along the loading line, at S_n A again
    assert reload[200:] == pytest.approx(400 * inc + inc * np.arange(1, 101), rel=1e-9)


def test_hysteretic_bond_dissipates_the_share_one_minus_one_over_u():
    """Pressed to a force F and let go back to zero force, the bond gives back F^2/(2 u S_n A) of the
    F^2/(2 S_n A) done on it: the work it returns, summed step by step from its force and the
    prescribed motion, is 1/u of the work done on it (the closed form of Walton and Braun's loop)."""
    u, speed, dt = 9.0, 0.05, 1e-7
    sim = _hysteretic_pair(u, speed=speed, dt=dt)
    press = _steps(sim, 900)
    sim.v[0, 0], sim.v[1, 0] = -speed, speed
    back = _steps(sim, 100)                         # 900 / u steps back to zero force
    step_length = 2 * speed * dt
    work_in = np.sum(press) * step_length           # force after each step times the step: same rule both ways
    work_out = np.sum(np.concatenate([[press[-1]], back[:-1]])) * step_length
    assert back[-1] == pytest.approx(0.0, abs=1e-9 * press[-1])
    assert work_out / work_in == pytest.approx(1.0 / u, rel=0.02)


def test_hysteretic_bond_caps_at_the_compressive_strength_too():
    """With both, the force follows the loading line up to sigma_y A, stays there, and unloads at
    u S_n A from it."""
    u, speed, dt = 3.0, 0.05, 1e-7
    area, _ = bond_section(BOND_RADIUS)
    inc = SN * area * 2 * speed * dt
    sim = _hysteretic_pair(u, sigma_y=inc * 200 / area, speed=speed, dt=dt)
    press = _steps(sim, 300)
    assert press[:199] == pytest.approx(inc * np.arange(1, 200), rel=1e-9)
    assert np.all(press[200:] == pytest.approx(inc * 200, rel=1e-12))
    sim.v[0, 0], sim.v[1, 0] = -speed, speed
    back = _steps(sim, 10)
    assert back == pytest.approx(200 * inc - u * inc * np.arange(1, 11), rel=1e-9)


def test_unloading_stiffness_ratio_below_one_is_refused():
    from dem.errors import ScenarioError
    sc = pair_scenario()
    sc["bonds"]["unloading_stiffness_ratio"] = 0.5
    with pytest.raises(ScenarioError, match=r"bonds.unloading_stiffness_ratio: 0.5 is out of range \(must be >= 1\)"):
        simulation(sc)


# ------------------------------------------------------------------ a rigidly moving pair carries its bond's state


def _carry(d_of, w_of, dv_of, fs, mb, n_steps, dt):
    """Step one bond with ``bond_update`` while the pair moves rigidly (no relative motion at the bond point:
    no increments), from the stored shear force ``fs`` and bending moment ``mb``; returns them after."""
    from dem.bonds import bond_update
    fs, mb = list(fs), list(mb)
    series = True
    for k in range(1, n_steps + 1):
        d, w, dv = d_of(k), w_of(k), dv_of(k)
        # stiffnesses 0: the increments' round-off (|v| ~ 100 m/s here) stays out of the carried vectors
        out = bond_update(*d, R, R, *dv, *w, *w, 0.0, *fs, 0.0, *mb, 0.0, 0.0, 0.0, 0.0, 0.0,
                          (math.inf, 1.0), dt, True)
        fs, mb = list(out[1:4]), list(out[5:8])
        series = series and out[-1]
    return np.array(fs), np.array(mb), series


@pytest.mark.parametrize("theta, n, series_expected", [(9.9e-4, 100_000, True), (0.3, 2_000, False)])
def test_a_pair_spun_about_its_bond_axis_turns_the_stored_vectors_with_it(theta, n, series_expected):
    """Both spheres spin at Omega about the line of centres: the stored shear force and bending moment turn
    by Omega t about it and keep their length to round-off: by the turn's series where |Omega dt| < 1e-3
    (over 1e5 steps; a term of the series off changes the length by 1e-10 or the angle by 1e-5), in full
    above (at 0.3 rad a step the series would be 1e-6 off a step)."""
    dt = 1.0e-7
    omega = theta / dt
    fs, mb, series = _carry(lambda k: (GAP_DISTANCE, 0.0, 0.0), lambda k: (omega, 0.0, 0.0),
                            lambda k: (0.0, 0.0, 0.0), (0.0, 2.0, 0.0), (0.0, 0.0, 3.0e-3), n, dt)
    turn = n * theta
    np.testing.assert_allclose(fs, [0.0, 2.0 * math.cos(turn), 2.0 * math.sin(turn)], rtol=0, atol=2.0 * 2e-11)
    np.testing.assert_allclose(mb, [0.0, -3.0e-3 * math.sin(turn), 3.0e-3 * math.cos(turn)], rtol=0,
                               atol=3.0e-3 * 2e-11)
    assert np.linalg.norm(fs) == pytest.approx(2.0, rel=2e-11)
    assert np.linalg.norm(mb) == pytest.approx(3.0e-3, rel=2e-11)
    assert series == series_expected


@pytest.mark.parametrize("in_plane", ["both", "shear", "bending"])
@pytest.mark.parametrize("theta, n, series_expected", [(8.0e-3, 20_000, True), (0.3, 2_000, False)])
def test_a_tumbling_pair_carries_the_stored_vectors_with_its_bond_frame(theta, n, series_expected, in_plane):
    """The pair turns rigidly at Omega about z, perpendicular to the bond: a stored vector in the plane of the
    turn stays perpendicular to the bond and keeps its length to round-off, one along z stays as it is: by
    the projection's rescaling series sqrt(1 + e) where e = tan^2(Omega dt) < 1e-4 (over 2e4 steps), in
    full above (at 0.3 rad a step, e = 0.096, the series would be 3e-6 off a step); the shear force and
    the bending moment each decide the series for themselves."""
    dt = 1.0e-7
    omega = theta / dt

    def d_of(k):
        return (GAP_DISTANCE * math.cos(k * theta), GAP_DISTANCE * math.sin(k * theta), 0.0)

    def dv_of(k):      # v_j - v_i = Omega x d
        x, y, _ = d_of(k)
        return (-omega * y, omega * x, 0.0)

    fs0 = (0.0, 2.0, 0.0) if in_plane in ("both", "shear") else (0.0, 0.0, 2.0)
    mb0 = (0.0, -3.0e-3, 0.0) if in_plane in ("both", "bending") else (0.0, 0.0, -3.0e-3)
    fs, mb, series = _carry(d_of, lambda k: (0.0, 0.0, omega), dv_of, fs0, mb0, n, dt)
    turn = n * theta
    tangent = np.array([-math.sin(turn), math.cos(turn), 0.0])
    z = np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(fs, 2.0 * (tangent if fs0[1] else z), rtol=0, atol=2.0 * 1e-10)
    np.testing.assert_allclose(mb, -3.0e-3 * (tangent if mb0[1] else z), rtol=0, atol=3.0e-3 * 1e-10)
    assert series == series_expected


def test_bond_stresses_at_the_disc_edge_by_hand():
    """sigma = -Fn/A + M_b R_B / I and tau = |F_s|/A + M_t R_B / J for a solid disc (I = pi R^4/4, J = 2 I),
    each load alone and all together (Fn > 0 compressive: sigma is tensile-positive)."""
    rb = BOND_RADIUS
    area, inertia = math.pi * rb ** 2, math.pi * rb ** 4 / 4.0
    assert bond_section(rb) == pytest.approx((area, 2.0 * inertia), rel=1e-15)
    assert bond_stresses(3.0, 0.0, 0.0, 0.0, rb) == pytest.approx((-3.0 / area, 0.0), rel=1e-14)
    assert bond_stresses(0.0, 2.0, 0.0, 0.0, rb) == pytest.approx((0.0, 2.0 / area), rel=1e-14)
    assert bond_stresses(0.0, 0.0, 5e-4, 0.0, rb) == pytest.approx((0.0, 5e-4 * rb / (2.0 * inertia)), rel=1e-14)
    assert bond_stresses(0.0, 0.0, 0.0, 7e-4, rb) == pytest.approx((7e-4 * rb / inertia, 0.0), rel=1e-14)
    sigma, tau = bond_stresses(-3.0, 2.0, 5e-4, 7e-4, rb)
    assert sigma == pytest.approx(3.0 / area + 7e-4 * rb / inertia, rel=1e-14)
    assert tau == pytest.approx(2.0 / area + 5e-4 * rb / (2.0 * inertia), rel=1e-14)


def test_a_bond_law_given_whole_is_the_law_of_its_keys():
    """bonds: {law: BondLaw} (how the drop hands the engine its law) parses to the scenario of the law's keys,
    its numbers checked as the keys are (named under bonds.law); a law with its keys as well, or another
    object, is refused."""
    from dem.bonds import BondLaw
    from dem.errors import ScenarioError
    from dem.scenario import parse_scenario
    keys = pair_scenario()
    law = BondLaw.of(normal_stiffness=SN, shear_stiffness=ST, radius=BOND_RADIUS, normal_strength=1e12,
                     shear_strength=1e12, unloading_stiffness_ratio=3)
    given = pair_scenario()
    given["bonds"] = {"materials": ["m", "m"], "law": law, "formation_distance": 2.5e-3}
    keys["bonds"]["unloading_stiffness_ratio"] = 3.0
    a, b = parse_scenario(keys), parse_scenario(given)
    assert a.bonds == b.bonds and b.bonds["law"] == law and isinstance(b.bonds["law"].unloading_stiffness_ratio, float)
    bad = pair_scenario()
    bad["bonds"] = {"materials": ["m", "m"], "law": law._replace(radius=-1.0)}
    with pytest.raises(ScenarioError, match="bonds.law"):
        parse_scenario(bad)
    bad["bonds"] = {"materials": ["m", "m"], "law": law, "radius": BOND_RADIUS}
    with pytest.raises(ScenarioError, match="radius"):
        parse_scenario(bad)
    bad["bonds"] = {"materials": ["m", "m"], "law": law._asdict()}
    with pytest.raises(ScenarioError, match="bonds.law: expected a dem.bonds.BondLaw, got dict"):
        parse_scenario(bad)
