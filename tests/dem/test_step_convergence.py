"""How each contact and bond law converges with the time step, one law alone, against closed forms.

The pot's drop at the study's step (docs/timestep.md) is only as good as the laws it is made of; each is
run here alone at N steps per contact (or per loading half-period) for several N, and its error against
the closed form gives the observed order of convergence:

* Hertz, elastic: the peak force converges at the integrator's second order, the restitution faster;
* Hertz with EDEM's viscous damping: first order (the damping force ~ d^(1/4) v is cut where the contact
  ends inside a step, at a phase the step sets, so the error scatters under a 1/N envelope; predicting the
  damping velocity at the end of the step does not remove it);
* Thornton's (1997) limited contact pressure: second order in the peak force (the plastic branch meets
  Hertz with the same slope, and unloading starts at zero velocity), the restitution within 1e-5 at 200;
* the hysteretic bond (loading at S_n A, unloading at u S_n A, u = 36 as in the default study): second
  order in peak force and restitution (the switch to unloading happens at zero relative velocity);
* EDEM's constant directional rolling torque: applied per contact, capped at I |w| / dt, a sphere that a
  torque below its rolling resistance should hold creeps at w = T dt / (2 I), and uncapped (as EDEM
  documents it) it chatters; either way its turn scales with the step, which made the pot's rebound depend
  on the step.  Applied implicitly per sphere (:func:`dem.integrator.rolling_resisted_spin`, the default
  study's) it holds the sphere at w = 0 exactly, and a spinning sphere stops at the closed-form time.
"""
import math

import numpy as np
import pytest
from dem_helpers import simulation

from dem.bonds import bond_section
from dem.materials import edem_damping_ratio, effective_youngs_modulus, hertz_impact, hertz_restitution

E, NU, RHO, R = 1.0e8, 0.3, 1000.0, 1.0e-3
E_STAR = effective_youngs_modulus(E, NU, E, NU)
MASS = 4.0 / 3.0 * math.pi * R ** 3 * RHO
K_HERTZ = 4.0 / 3.0 * E_STAR * math.sqrt(R)
SPEED = 1.0   # m/s


def orders(errors):
    """Observed orders log2(e(N) / e(2N)) of successive errors at N, 2N, 4N, ..."""
    e = np.abs(np.asarray(errors, float))
    return np.log2(e[:-1] / e[1:])


def plate_impact(speed, steps_per_contact, restitution=1.0, yield_pressure=None, damping_prediction=0.0):
    """A sphere hitting the plane z = 0 head on (no gravity, no friction), the step the Hertz contact
    duration over ``steps_per_contact``; returns (the plate's peak force, the rebound velocity / the
    impact velocity) once the sphere has left the plate."""
    _, _, t_hertz = hertz_impact(E_STAR, R, MASS, speed)
    dt = t_hertz / steps_per_contact
    inter = {"materials": ["ball", "plate"], "restitution": restitution, "static_friction": 0.0,
             "rolling_friction": 0.0}
    if yield_pressure is not None:
        inter["yield_pressure"] = yield_pressure
    sc = {"time_step": dt, "duration": 5 * t_hertz, "gravity": [0, 0, 0], "output_interval": 5 * t_hertz,
          "materials": {"ball": {"density": RHO, "youngs_modulus": E, "poisson": NU},
                        "plate": {"density": 7800.0, "youngs_modulus": E, "poisson": NU}},
          "interactions": [inter],
          # the contact starts half way through a step at every step size
          "particles": [{"position": [0, 0, R + 0.5 * speed * dt], "radius": R, "material": "ball",
                         "velocity": [0, 0, -speed]}],
          "walls": [{"name": "plate", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "plate"}]}
    _, sim = simulation(sc)
    sim.damping_prediction = damping_prediction
    touched = False
    for _ in range(20 * steps_per_contact):
        sim.run_steps(1)
        if sim.wall_overlap[0, 0] > 0:
            touched = True
        elif touched:
            return float(sim.wall_peak[0]), float(sim.v[0, 2]) / speed
    raise AssertionError("the sphere did not leave the plate")


def test_hertz_elastic_impact_converges_at_second_order():
    _, peak, _ = hertz_impact(E_STAR, R, MASS, SPEED)
    runs = [plate_impact(SPEED, n) for n in (100, 200, 400)]
    peak_errors = [p / peak - 1.0 for p, _ in runs]
    rebound_errors = [e - 1.0 for _, e in runs]
    assert np.all(orders(peak_errors) > 1.9) and np.all(orders(peak_errors) < 2.1), peak_errors
    assert abs(peak_errors[0]) < 2e-4
    assert np.all(orders(rebound_errors) > 3.0), rebound_errors    # energy is conserved to O(dt^3.5)


def test_hertz_with_edem_damping_converges_at_first_order():
    e_closed = hertz_restitution(edem_damping_ratio(0.5))
    ns = np.unique(np.round(np.geomspace(50, 1600, 13)).astype(int))
    for prediction in (0.0, 1.0):
        err = np.array([plate_impact(SPEED, int(n), restitution=0.5, damping_prediction=prediction)[1] - e_closed
                        for n in ns])
        slope = np.polyfit(np.log(ns), np.log(np.abs(err)), 1)[0]
        assert slope < -0.85, (prediction, err)               # at least first order, in the envelope
        assert np.all(np.abs(err) * ns < 0.25), (prediction, err)   # |error| < 0.25 / N
        assert np.all(np.abs(err[ns >= 400]) < 5e-4)


def thornton_peak_force(speed, yield_pressure):
    """Thornton's (1997) closed-form peak force: the loading work (Hertz to the yield overlap d_y, then
    F_y + pi p_y R (d - d_y)) equals the impact energy."""
    d_y = (math.pi * yield_pressure / (2.0 * E_STAR)) ** 2 * R
    f_y = K_HERTZ * d_y ** 1.5
    k_p = math.pi * yield_pressure * R
    left = 0.5 * MASS * speed ** 2 - K_HERTZ * d_y ** 2.5 / 2.5
    x = (-f_y + math.sqrt(f_y * f_y + 2.0 * k_p * left)) / k_p
    return f_y + k_p * x


def thornton_restitution(ratio):
    """Thornton (1997) for V_i / V_y = ratio >= 1 (tests/dem/test_plastic_viscous.py checks it against the
    law's own energy balance)."""
    r = 1.0 / ratio
    return (math.sqrt(6.0 * math.sqrt(3.0) / 5.0) * math.sqrt(1.0 - r * r / 6.0)
            * (r / (r + 2.0 * math.sqrt(6.0 / 5.0 - r * r / 5.0))) ** 0.25)


def test_thornton_limited_pressure_converges_at_second_order():
    p_y = 2.0e6
    v_y = math.pi ** 2 / math.sqrt(40.0) * math.sqrt(p_y ** 5 / (E_STAR ** 4 * RHO))
    speed = 10.0 * v_y
    peak = thornton_peak_force(speed, p_y)
    runs = [plate_impact(speed, n, yield_pressure=p_y) for n in (100, 200, 400)]
    peak_errors = [p / peak - 1.0 for p, _ in runs]
    assert np.all(orders(peak_errors) > 1.8), peak_errors
    assert abs(peak_errors[0]) < 1e-4
    assert all(abs(e - thornton_restitution(10.0)) < 3e-5 for _, e in runs)
    assert abs(runs[-1][1] - thornton_restitution(10.0)) < 2e-6


BOND_RADIUS = 0.8e-3
BOND_STIFFNESS = 1.0e10   # Pa/m


def hysteretic_bond_impact(steps_per_half_period, unloading_ratio, speed=0.05):
    """Two spheres joined by a bond, approaching head on at 2 speed, no contact between them: (peak bond
    force / v sqrt(k m*) - 1, rebound velocity / impact velocity - 1/sqrt(u)), the closed forms of a
    linear loading line k = S_n A and an unloading line u k."""
    area, _ = bond_section(BOND_RADIUS)
    k = BOND_STIFFNESS * area
    m_red = MASS / 2.0
    dt = math.pi * math.sqrt(m_red / k) / steps_per_half_period
    sc = {"time_step": dt, "duration": 1.0, "gravity": [0, 0, 0], "output_interval": 1.0,
          "materials": {"m": {"density": RHO, "youngs_modulus": 1e7, "poisson": 0.3}},
          "interactions": [{"materials": ["m", "m"], "restitution": 0.5, "static_friction": 0.5,
                            "rolling_friction": 0.0}],
          "particles": [{"position": [0, 0, 0], "radius": R, "material": "m", "velocity": [speed, 0, 0]},
                        {"position": [2.2e-3, 0, 0], "radius": R, "material": "m", "velocity": [-speed, 0, 0]}],
          "bonds": {"materials": ["m", "m"], "radius": BOND_RADIUS, "formation_distance": 2.5e-3,
                    "normal_stiffness": BOND_STIFFNESS, "shear_stiffness": BOND_STIFFNESS,
                    "normal_strength": 1e12, "shear_strength": 1e12, "contact_while_bonded": False,
                    "unloading_stiffness_ratio": unloading_ratio}}
    _, sim = simulation(sc)
    impact = 2.0 * speed
    peak = rebound = 0.0
    for _ in range(3 * steps_per_half_period):
        sim.run_steps(1)
        fn = float(sim.bond_loads()[0][0])
        peak = max(peak, fn)
        rebound = max(rebound, float(sim.v[1, 0] - sim.v[0, 0]))
        if fn < -0.5 * peak:   # well into tension: the rebound's largest speed (at zero force) is past
            break
    return peak / (impact * math.sqrt(k * m_red)) - 1.0, rebound / impact - 1.0 / math.sqrt(unloading_ratio)


def test_hysteretic_bond_converges_at_second_order():
    runs = [hysteretic_bond_impact(n, 36.0) for n in (100, 200, 400)]
    for errors in zip(*runs):
        assert np.all(orders(errors) > 1.9) and np.all(orders(errors) < 2.1), runs
    assert abs(runs[0][0]) < 2e-4 and abs(runs[0][1]) < 2e-3


# ----------------------------------------------------------------------------- rolling friction
MU_R = 0.3
TILT = 1.0 / math.sqrt(2.0)   # gravity along (-1, 0, -1)/sqrt 2: the sphere rests in the corner of two walls


def spinning_in_a_corner(scheme, dt, spin=50.0, side_friction=0.0):
    """A sphere spinning about the corner's line (y) while gravity presses it on the plate z = 0 and the wall
    x = 0, with rolling friction at both contacts and no sliding friction but ``side_friction`` at the side
    wall: (simulation, the closed-form stop time of its spin, the static normal force on each wall)."""
    g = 9.81
    contact = {"restitution": 0.3, "rolling_friction": MU_R, "rolling_torque": scheme}
    f_static = MASS * g * TILT   # on each wall
    overlap = (f_static / K_HERTZ) ** (2.0 / 3.0)
    wall = {"density": 7800.0, "youngs_modulus": E, "poisson": NU}
    sc = {"time_step": dt, "duration": 1.0, "gravity": [-g * TILT, 0, -g * TILT], "output_interval": 1.0,
          "materials": {"ball": {"density": RHO, "youngs_modulus": E, "poisson": NU}, "plate": wall, "side": wall},
          "interactions": [dict(contact, materials=["ball", "plate"], static_friction=0.0),
                           dict(contact, materials=["ball", "side"], static_friction=side_friction)],
          "particles": [{"position": [R - overlap, 0, R - overlap], "radius": R, "material": "ball",
                         "angular_velocity": [0, spin, 0]}],
          "walls": [{"name": "plate", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "plate"},
                    {"name": "side", "point": [0, 0, 0], "normal": [1, 0, 0], "material": "side"}]}
    _, sim = simulation(sc)
    inertia = 0.4 * MASS * R * R
    torque = 2.0 * MU_R * f_static * (R - 0.5 * overlap)
    return sim, inertia * spin / torque, f_static


def spin_history(sim, t_end):
    out = []
    while sim.time < t_end:
        sim.run_steps(1)
        out.append((sim.time, float(np.linalg.norm(sim.w[0]))))
    return np.array(out)


@pytest.mark.parametrize("dt", [2e-6, 1e-6, 5e-7])
def test_implicit_rolling_torque_stops_the_spin_at_the_closed_form_time_and_holds_it(dt):
    sim, t_stop, _ = spinning_in_a_corner("implicit", dt)
    hist = spin_history(sim, 3.0 * t_stop)
    stopped = hist[hist[:, 1] == 0.0]
    assert stopped.size, "the spin never stopped"
    first = stopped[0, 0]
    assert abs(first - t_stop) <= 0.02 * t_stop + 2 * dt, (first, t_stop)
    assert np.all(hist[hist[:, 0] >= first, 1] == 0.0)   # and never turns again
    # before it stops, the spin falls along the closed-form line
    before = hist[hist[:, 0] < 0.9 * t_stop]
    spin = 50.0 * (1.0 - before[:, 0] / t_stop)
    np.testing.assert_allclose(before[:, 1], spin, rtol=0.03, atol=0.02 * 50.0)


def held_by_a_sliding_wall(scheme, dt, side_friction=0.1):
    """The sphere of :func:`spinning_in_a_corner` at rest, while the side wall slides up past it: sliding
    friction there turns it with the torque mu_s F l, below its rolling resistance 2 mu_r F l, so that the
    exact solution does not turn.  Returns (its spin over 2 ms, the torque mu_s F l)."""
    sim, _, f_side = spinning_in_a_corner(scheme, dt, spin=0.0, side_friction=side_friction)
    sim.wall_velocity[1] = [0.0, 0.0, 0.01]
    overlap = (f_side / K_HERTZ) ** (2.0 / 3.0)
    return spin_history(sim, 2e-3), side_friction * f_side * (R - 0.5 * overlap)


def test_per_contact_rolling_torque_creeps_where_the_implicit_one_holds():
    """Below the rolling resistance a sphere must not turn.  The explicit per-contact torque (capped at
    I |w| / dt) lets it creep at w = T dt / I, proportional to the step (what made the pot's rebound depend on
    the step); the implicit one holds it at w = 0 exactly."""
    inertia = 0.4 * MASS * R * R
    for dt in (1e-6, 5e-7):
        hist, torque = held_by_a_sliding_wall("capped", dt)
        late = hist[hist[:, 0] > 1e-3, 1]   # the creep's steady state: w = T dt / (2 I) at the full steps
        np.testing.assert_allclose(late, 0.5 * torque * dt / inertia, rtol=1e-6)
        hist, torque = held_by_a_sliding_wall("uncapped", dt)   # EDEM's as documented: it chatters
        assert np.mean(hist[hist[:, 0] > 1e-3, 1]) > 0.5 * torque * dt / inertia
        hist, _ = held_by_a_sliding_wall("implicit", dt)
        assert np.all(hist[:, 1] == 0.0)
