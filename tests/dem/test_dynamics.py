"""Rolling friction closed form, energy and momentum conservation, reproducibility, neighbour search."""
import math

import numba
import numpy as np
import pytest
from dem_helpers import simulation

from dem import run_scenario
from dem.neighbours import brute_force_pairs, build_pair_list


def test_rolling_friction_deceleration_and_stop():
    """A rolling sphere: a = 5/7 mu_r g (I = 2/5 m R^2), stops after v0^2 / (2a)  [2 %]."""
    radius, v0, mu_r, g = 0.01, 0.2, 0.05, 9.81
    e_young, rho = 1.0e7, 1000.0
    m = 4 / 3 * math.pi * radius ** 3 * rho
    e_star = 1 / ((1 - 0.3 ** 2) / e_young + (1 - 0.3 ** 2) / 1e13)
    sink = (3 * m * g / (4 * e_star * math.sqrt(radius))) ** (2 / 3)   # static Hertz overlap
    scen = {
        "time_step": 2e-5, "duration": 0.8, "gravity": [0, 0, -g], "output_interval": 1e-3,
        "materials": {"ball": {"density": rho, "youngs_modulus": e_young, "poisson": 0.3},
                      "floor": {"density": 7800.0, "youngs_modulus": 1e13, "poisson": 0.3}},
        "interactions": [{"materials": ["ball", "floor"], "restitution": 0.5, "static_friction": 0.5,
                          "rolling_friction": mu_r}],
        "particles": [{"position": [0, 0, radius - sink], "radius": radius, "material": "ball",
                       "velocity": [v0, 0, 0], "angular_velocity": [0, v0 / radius, 0]}],
        "walls": [{"name": "floor", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "floor"}],
    }
    _, sim = simulation(scen)
    a = 5 / 7 * mu_r * g
    t_stop = v0 / a
    ts, vs = [], []
    while sim.time < 0.8:
        sim.run_steps(50)
        ts.append(sim.time)
        vs.append(sim.v[0, 0])
    ts, vs = np.array(ts), np.array(vs)
    window = (vs < 0.9 * v0) & (vs > 0.1 * v0)
    slope = np.polyfit(ts[window], vs[window], 1)[0]
    assert -slope == pytest.approx(a, rel=0.02)
    stopped = ts[np.argmax(vs < 1e-3 * v0)]
    assert stopped == pytest.approx(t_stop, rel=0.02)
    assert sim.x[0, 0] == pytest.approx(v0 ** 2 / (2 * a), rel=0.02)
    assert abs(sim.v[0, 0]) < 1e-3 * v0 and abs(sim.w[0, 1]) * radius < 1e-3 * v0


def _gas(n_side=3, restitution=1.0, friction=0.0, seed=1, walls=True, duration=4e-3):
    rng = np.random.default_rng(seed)
    r = 1e-3
    pts = []
    for i in range(n_side):
        for j in range(n_side):
            for k in range(n_side):
                pts.append([i * 3e-3, j * 3e-3, k * 3e-3])
    pts = np.array(pts) + 2e-3
    vel = rng.normal(0, 0.5, pts.shape)
    spin = rng.normal(0, 100.0, pts.shape)
    box = n_side * 3e-3 + 1e-3
    scen = {
        "time_step": 2e-7, "duration": duration, "gravity": [0, 0, 0], "output_interval": 1e-5,
        "materials": {"g": {"density": 2500.0, "youngs_modulus": 1e8, "poisson": 0.25}},
        "interactions": [{"materials": ["g", "g"], "restitution": restitution,
                          "static_friction": friction, "rolling_friction": 0.0}],
        "particles": [{"position": p.tolist(), "radius": r, "material": "g", "velocity": v.tolist(),
                       "angular_velocity": w.tolist()} for p, v, w in zip(pts, vel, spin)],
    }
    if walls:
        scen["walls"] = [{"name": f"w{q}", "point": pt, "normal": nrm, "material": "g"} for q, (pt, nrm) in
                         enumerate([([0, 0, 0], [1, 0, 0]), ([box, 0, 0], [-1, 0, 0]),
                                    ([0, 0, 0], [0, 1, 0]), ([0, box, 0], [0, -1, 0]),
                                    ([0, 0, 0], [0, 0, 1]), ([0, 0, box], [0, 0, -1])])]
    return scen


def test_elastic_frictionless_impacts_conserve_energy():
    scen = _gas()
    res = run_scenario(scen)
    h = res.history
    e = h.kinetic_energy + h.rotational_energy
    free = h.n_contacts == 0
    assert free.sum() > 20
    collisions = np.sum(np.diff(h.n_contacts.values) > 0)
    assert collisions > 20                          # many impacts happened
    assert np.max(np.abs(e[free] / e.iloc[0] - 1)) < 1e-3
    # frictionless: spins never change
    assert np.allclose(res.simulation.w, np.array([p["angular_velocity"] for p in scen["particles"]]),
                       rtol=0, atol=1e-9)


def test_collisions_conserve_linear_and_angular_momentum():
    scen = _gas(restitution=0.3, friction=0.5, walls=False, duration=8e-3)
    # aim the particles at the centre so that they collide
    for p in scen["particles"]:
        p["velocity"] = (-(np.array(p["position"]) - 5e-3) * 300.0).tolist()
    _, sim = simulation(scen)
    p0 = (sim.mass[:, None] * sim.v).sum(axis=0)
    l0 = (sim.inertia[:, None] * sim.w + sim.mass[:, None] * np.cross(sim.x, sim.v)).sum(axis=0)
    scale = np.sum(sim.mass * np.linalg.norm(sim.v, axis=1))
    lscale = np.sum(sim.mass * np.linalg.norm(np.cross(sim.x, sim.v), axis=1)
                    + sim.inertia * np.linalg.norm(sim.w, axis=1))
    ke0 = sim.kinetic_energy()
    contacts = 0
    for _ in range(400):
        sim.run_steps(100)
        contacts = max(contacts, sim.n_contacts())
        p = (sim.mass[:, None] * sim.v).sum(axis=0)
        assert np.max(np.abs(p - p0)) / scale < 1e-12
    assert contacts > 10
    # angular momentum (the leapfrog pairing of x and v makes it conserved to O(dt^2))
    l1 = (sim.inertia[:, None] * sim.w + sim.mass[:, None] * np.cross(sim.x, sim.v)).sum(axis=0)
    assert np.max(np.abs(l1 - l0)) / lscale < 1e-6
    # the inelastic, frictional collisions did dissipate energy
    assert sim.kinetic_energy() < 0.9 * ke0


def test_single_thread_bitwise_reproducible_and_threads_agree():
    scen = _gas(restitution=0.5, friction=0.4, duration=1e-3)
    a = run_scenario(scen).simulation
    b = run_scenario(scen).simulation
    assert np.array_equal(a.x, b.x) and np.array_equal(a.v, b.v) and np.array_equal(a.w, b.w)
    if numba.config.NUMBA_NUM_THREADS >= 2:
        c = run_scenario(scen, threads=2)
        assert c.summary["threads"] == 2
        # per-pair results gathered per particle in a fixed order: identical for any thread count
        assert np.array_equal(a.x, c.simulation.x) and np.array_equal(a.v, c.simulation.v)


def test_pair_list_matches_brute_force():
    rng = np.random.default_rng(3)
    x = rng.uniform(0, 0.02, (400, 3))
    x[0] = [5.0, 5.0, 5.0]          # a far-flung particle must not break the grid
    r = rng.uniform(0.5e-3, 1.5e-3, 400)
    pi, pj, _ = build_pair_list(x, r, 1.0, 2e-4)
    assert list(zip(pi.tolist(), pj.tolist())) == brute_force_pairs(x, r, 1.0, 2e-4)


def test_neighbour_search_cost_linear_in_n():
    """Distance checks per particle stay constant as N grows 8x at fixed density (O(N), not O(N^2))."""
    per_particle = []
    for side in (10, 20):
        rng = np.random.default_rng(side)
        g = np.stack(np.meshgrid(*[np.arange(side)] * 3, indexing="ij"), -1).reshape(-1, 3) * 2.2e-3
        x = g + rng.uniform(-1e-4, 1e-4, g.shape)
        r = np.full(len(x), 1e-3)
        _, _, checks = build_pair_list(x, r, 1.0, 2e-4)
        per_particle.append(checks / len(x))
    assert per_particle[1] == pytest.approx(per_particle[0], rel=0.3)
    assert per_particle[1] < 100                    # a handful of cells, not all N particles


def test_gravity_on_heavy_free_spheres_and_none_on_fixed_ones():
    """Free fall is exact under velocity Verlet (z = z0 - g t^2 / 2, v = -g t) for a sphere of any mass, a
    heavy one (5 kg) as a light one, and a fixed sphere carries no gravity force (its force is 0)."""
    g, dt, n = 9.81, 1.0e-5, 5000
    spheres = [("heavy", 0.05, 9549.3), ("light", 1.0e-3, 1000.0), ("fixed", 1.0e-3, 1000.0)]
    scenario = {
        "time_step": dt, "duration": 1.0, "gravity": [0, 0, -g], "output_interval": 1.0,
        "materials": {m: {"density": rho, "youngs_modulus": 1e7, "poisson": 0.3} for m, _, rho in spheres},
        "interactions": [{"materials": [a, b], "restitution": 0.5, "static_friction": 0.5, "rolling_friction": 0.0}
                         for k, (a, _, _) in enumerate(spheres) for (b, _, _) in spheres[k:]],
        "particles": [{"position": [1.0 * k, 0.0, 1.0], "radius": r, "material": m, "fixed": m == "fixed"}
                      for k, (m, r, _) in enumerate(spheres)],
    }
    _, sim = simulation(scenario)
    assert sim.mass[0] == pytest.approx(5.0, rel=1e-4) and 0.0 < sim.inv_mass[0] < 1.0   # heavy: 1/m below 1
    sim.run_steps(n)
    t = n * dt
    for k in (0, 1):
        assert sim.x[k, 2] == pytest.approx(1.0 - 0.5 * g * t * t, rel=1e-11)
        assert sim.v[k, 2] == pytest.approx(-g * t, rel=1e-11)
    assert sim.x[2].tolist() == [2.0, 0.0, 1.0] and not np.any(sim.v[2])
    assert not np.any(sim.force[2]) and np.any(sim.force[0])
