"""The explicit step's stability limits (dem/stability.py, issue 38) against the formulas of its docstring
worked out here by hand: the approach speed (twice the fastest particle, the fastest wall, and what gravity
adds over the run or over the fall), the stiffest contact at the Hertz peak overlap of that speed, with
Kuwabara-Kono damping lowering the normal mode's limit, and the stiffest of a bond's axial, shear+bending
and twisting modes."""
import math

import numpy as np
import pytest

from dem.bonds import BondLaw
from dem.scenario import Scenario
from dem.stability import approach_speed_estimate, bond_time_step_limit, contact_time_step_limit

GLASS = dict(density=2800.0, youngs_modulus=4.8e10, poisson=0.2)
STEEL = dict(density=7850.0, youngs_modulus=2.0e11, poisson=0.3)


def _scenario(position, radius, material="glass", velocity=0.0, gravity=(0.0, 0.0, 0.0), duration=1e-3,
              walls=(), damping_time=None, materials=None):
    materials = materials or {"glass": GLASS, "steel": STEEL}
    names = list(materials)
    extra = {} if damping_time is None else {"damping_time": damping_time}
    inter = [dict(materials=[a, b], restitution=0.5, static_friction=0.3, rolling_friction=0.0, **extra)
             for i, a in enumerate(names) for b in names[i:]]
    settings = dict(time_step=1e-8, duration=duration, gravity=list(gravity), output_interval=duration,
                    materials=materials, interactions=inter, walls=list(walls))
    return Scenario.from_arrays(settings, position=position, radius=radius, material=material, velocity=velocity)


def _plate(z=0.0, velocity=(0.0, 0.0, 0.0), name="plate", material="steel"):
    return dict(name=name, point=[0.0, 0.0, z], normal=[0.0, 0.0, 1.0], material=material, velocity=list(velocity))


def _e_star(a, b):
    return 1.0 / ((1 - a["poisson"] ** 2) / a["youngs_modulus"] + (1 - b["poisson"] ** 2) / b["youngs_modulus"])


def _g_star(a, b):
    ga = a["youngs_modulus"] / (2 * (1 + a["poisson"]))
    gb = b["youngs_modulus"] / (2 * (1 + b["poisson"]))
    return 1.0 / ((2 - a["poisson"]) / ga + (2 - b["poisson"]) / gb)


def _limit(e_star, g_star, r_star, m_star, rot, speed, damping_time=0.0):
    """2 / omega_max at the Hertz peak overlap (15 m* v^2 / (16 E* sqrt(R*)))^(2/5)."""
    delta = (15 * m_star * speed ** 2 / (16 * e_star * math.sqrt(r_star))) ** 0.4
    kn = 2 * e_star * math.sqrt(r_star * delta)
    kt = 8 * g_star * math.sqrt(r_star * delta)
    normal, tangential = kn / m_star, kt * (1 / m_star + rot)
    if damping_time == 0.0:
        return 2 / math.sqrt(max(normal, tangential))
    zeta = damping_time * math.sqrt(normal) / 2
    return min(2 / math.sqrt(tangential), 2 / math.sqrt(normal) * (math.sqrt(1 + zeta ** 2) - zeta))


def _mass(r, rho):
    return 4 / 3 * math.pi * r ** 3 * rho


def test_the_approach_speed_without_gravity_is_twice_the_fastest_particle_and_the_fastest_wall():
    sc = _scenario([[0, 0, 0.1], [0.1, 0, 0.1], [0.2, 0, 0.1]], 0.01,
                   velocity=[[1.0, 0, 0], [0, -2.0, 0], [0, 1.0, 1.0]],
                   walls=[_plate(velocity=(0, 0, 0.3)), _plate(-0.5, (0.4, 0, 0), "floor")])
    assert approach_speed_estimate(sc) == pytest.approx(2 * 2.0 + 0.4, rel=1e-14)
    at_rest = _scenario([[0, 0, 0.1]], 0.01)
    assert approach_speed_estimate(at_rest) == 0.0
    assert contact_time_step_limit(at_rest) == (math.inf, "")


def test_without_gravity_no_direction_is_taken_from_it():
    # no gravity: no fall to add, and no division by |g| = 0 (numpy would warn of an invalid value)
    import warnings
    sc = _scenario([[0, 0, 0.1], [0.1, 0, 0.1]], 0.01, velocity=[[0.3, 0, 0], [0, 0, 0]], walls=[_plate()])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert approach_speed_estimate(sc) == pytest.approx(0.6, rel=1e-14)


def test_a_weak_gravity_counts_too():
    # 0.5 m/s^2 (under 1): the fall over 0.12 m (the cloud's height and a diameter) in a long run
    sc = _scenario([[0, 0, 0.0], [0.05, 0, 0.1]], 0.01, gravity=(0, 0, -0.5), duration=10.0)
    assert approach_speed_estimate(sc) == pytest.approx(math.sqrt(2 * 0.5 * 0.12), rel=1e-12)


def test_a_slow_approach_still_has_a_limit():
    # 0.1 m/s (approach 0.2 m/s, under 1): a finite limit, the Hertz peak overlap's at that speed
    r = 0.01
    sc = _scenario([[0, 0, 0.05]], r, velocity=[[0, 0, -0.1]], walls=[_plate()])
    m = _mass(r, GLASS["density"])
    limit, what = contact_time_step_limit(sc)
    assert limit == pytest.approx(_limit(_e_star(GLASS, STEEL), _g_star(GLASS, STEEL), r, m, 2.5 / m, 0.2),
                                  rel=1e-12)
    assert what == "glass on wall 'plate' at an approach speed of 0.2 m/s"


@pytest.mark.parametrize("duration", [1.0, 0.01])
def test_gravity_adds_the_fall_over_the_run_or_over_the_height_above_a_wall(duration):
    g = 9.81
    # two particles 0.1 m apart in height, a wall 0.5 m under the lower one
    sc = _scenario([[0, 0, 0.0], [0.05, 0, 0.1]], 0.01, gravity=(0, 0, -g), duration=duration,
                   walls=[_plate(-0.5, name="floor")])
    height = 0.1 + 0.5                             # the higher particle's height above the floor
    expected = min(g * duration, math.sqrt(2 * g * height))
    assert approach_speed_estimate(sc) == pytest.approx(expected, rel=1e-12)
    # no wall: the cloud's extent along gravity plus a diameter
    free = _scenario([[0, 0, 0.0], [0.05, 0, 0.1]], 0.01, gravity=(0, 0, -g), duration=duration)
    assert approach_speed_estimate(free) == pytest.approx(min(g * duration, math.sqrt(2 * g * (0.1 + 0.02))),
                                                          rel=1e-12)


def test_the_height_is_measured_along_gravity():
    g = 9.81
    # spread 0.1 m in z, none along x: with gravity along -x the fall is a diameter (0.03 m: the larger radius)
    sc = _scenario([[0, 0, 0.0], [0, 0, 0.1]], [0.01, 0.015], gravity=(-g, 0, 0), duration=1.0)
    assert approach_speed_estimate(sc) == pytest.approx(math.sqrt(2 * g * 0.03), rel=1e-12)
    # a wall below in z is not below along gravity: heights measured along its normal, 0.3 m above it
    walled = _scenario([[0, 0, 0.0], [0, 0, 0.1]], [0.01, 0.015], gravity=(-g, 0, 0), duration=1.0,
                       walls=[_plate(-0.2, name="floor")])
    assert approach_speed_estimate(walled) == pytest.approx(math.sqrt(2 * g * 0.3), rel=1e-12)


def test_the_stiffest_contact_is_the_smallest_particles_on_the_stiffest_partner():
    v = 2.0
    # glass spheres of 10 and 5 mm; a steel plate: the 5 mm sphere's contacts are the stiffest
    sc = _scenario([[0, 0, 0.05], [0.1, 0, 0.05]], [0.01, 0.005], velocity=[[0, 0, -v], [0, 0, 0]],
                   walls=[_plate()])
    speed = 2 * v
    r = 0.005
    m = _mass(r, GLASS["density"])
    inertia = 0.4 * m * r ** 2
    pair = _limit(_e_star(GLASS, GLASS), _g_star(GLASS, GLASS), r / 2, m / 2, 2 * r ** 2 / inertia, speed)
    wall = _limit(_e_star(GLASS, STEEL), _g_star(GLASS, STEEL), r, m, r ** 2 / inertia, speed)
    limit, what = contact_time_step_limit(sc)
    assert limit == pytest.approx(min(pair, wall), rel=1e-12)
    assert wall < pair and what == "glass on wall 'plate' at an approach speed of 4 m/s"
    # without the plate the pair of smallest spheres sets it
    bare = _scenario([[0, 0, 0.05], [0.1, 0, 0.05]], [0.01, 0.005], velocity=[[0, 0, -v], [0, 0, 0]])
    limit, what = contact_time_step_limit(bare)
    assert limit == pytest.approx(pair, rel=1e-12) and what == "glass-glass contact at an approach speed of 4 m/s"


def test_two_materials_each_with_its_smallest_particle():
    v = 1.5
    # steel's smallest (3 mm) against glass's smallest (4 mm): the three sphere pairs, no walls
    sc = _scenario([[0, 0, 0], [0.1, 0, 0], [0.2, 0, 0], [0.3, 0, 0]], [0.004, 0.008, 0.003, 0.006],
                   material=["glass", "glass", "steel", "steel"], velocity=[[v, 0, 0], [0, 0, 0], [0, 0, 0],
                                                                           [0, 0, 0]])
    speed = 2 * v
    rg, rs = 0.004, 0.003
    mg, ms = _mass(rg, GLASS["density"]), _mass(rs, STEEL["density"])
    ig, is_ = 0.4 * mg * rg ** 2, 0.4 * ms * rs ** 2
    cases = {
        "glass-glass": _limit(_e_star(GLASS, GLASS), _g_star(GLASS, GLASS), rg / 2, mg / 2, 2 * rg ** 2 / ig, speed),
        "steel-steel": _limit(_e_star(STEEL, STEEL), _g_star(STEEL, STEEL), rs / 2, ms / 2, 2 * rs ** 2 / is_, speed),
        "glass-steel": _limit(_e_star(GLASS, STEEL), _g_star(GLASS, STEEL), rg * rs / (rg + rs),
                              mg * ms / (mg + ms), rg ** 2 / ig + rs ** 2 / is_, speed)}
    label = min(cases, key=cases.get)
    limit, what = contact_time_step_limit(sc)
    assert limit == pytest.approx(cases[label], rel=1e-12)
    assert what == f"{label} contact at an approach speed of 3 m/s"


@pytest.mark.parametrize("damping_time", [1e-6, 1e-4])
def test_kuwabara_kono_damping_lowers_the_normal_modes_limit(damping_time):
    v = 1.0
    r = 0.01
    sc = _scenario([[0, 0, 0.05]], r, velocity=[[0, 0, -v]], walls=[_plate()], damping_time=damping_time)
    m = _mass(r, GLASS["density"])
    expected = _limit(_e_star(GLASS, STEEL), _g_star(GLASS, STEEL), r, m, r ** 2 / (0.4 * m * r ** 2), 2 * v,
                      damping_time)
    undamped = _limit(_e_star(GLASS, STEEL), _g_star(GLASS, STEEL), r, m, r ** 2 / (0.4 * m * r ** 2), 2 * v)
    limit, _ = contact_time_step_limit(sc)
    assert limit == pytest.approx(expected, rel=1e-12)
    if damping_time == 1e-4:     # damping ratio about 2.5: the damped normal mode sets the limit
        assert limit < 0.99 * undamped
    else:                        # about 0.03: the tangential mode, undamped, still does
        assert limit == pytest.approx(undamped, rel=1e-12)


def _bond_modes(sn, st, rb, u, li, lj, mi, mj, ii, ij):
    area, polar = math.pi * rb ** 2, math.pi * rb ** 4 / 2
    axial = sn * u * area * (1 / mi + 1 / mj)
    shear = st * area * (1 / mi + 1 / mj + li ** 2 / ii + lj ** 2 / ij) + sn * polar / 2 * (1 / ii + 1 / ij)
    twist = st * polar * (1 / ii + 1 / ij)
    return axial, shear, twist


def test_the_stiffest_bond_and_its_mode():
    sn, st, rb = 1.0e12, 4.0e11, 0.002
    radius = np.array([0.004, 0.001, 0.003, 0.0005])
    mass = np.array([2e-3, 5e-4, 1e-3, 3e-4])
    inertia = np.array([4e-9, 1e-10, 2e-9, 1e-13])
    pairs = [(0, 1), (2, 0), (1, 3)]
    bi, bj = np.array([p[0] for p in pairs]), np.array([p[1] for p in pairs])
    for u in (1.0, 50.0, 1.0e4):
        law = BondLaw.of(normal_stiffness=sn, shear_stiffness=st, radius=rb, unloading_stiffness_ratio=u)
        omega2 = [max(_bond_modes(sn, st, rb, u, radius[i], radius[j], mass[i], mass[j], inertia[i], inertia[j]))
                  for i, j in pairs]
        k = int(np.argmax(omega2))
        limit, got = bond_time_step_limit(radius, mass, inertia, bi, bj, law)
        assert got == k and limit == pytest.approx(2 / math.sqrt(omega2[k]), rel=1e-12)


@pytest.mark.parametrize("mode", ["axial", "shear", "twist"])
def test_each_of_a_bonds_modes_sets_the_limit_where_it_is_the_stiffest(mode):
    # one bond, asymmetric, with numbers chosen so that the named mode is the stiffest (checked here)
    li, lj, mi, mj = 0.003, 0.001, 1e-3, 4e-4
    sn, st, rb, u, ii, ij = {"axial": (1e12, 1e9, 0.001, 1e3, 1e-8, 2e-9),
                             "shear": (1e12, 1e12, 0.001, 1.0, 1e-8, 2e-9),
                             "twist": (1e6, 1e12, 0.01, 1.0, 1e-12, 3e-12)}[mode]
    modes = dict(zip(("axial", "shear", "twist"), _bond_modes(sn, st, rb, u, li, lj, mi, mj, ii, ij)))
    assert max(modes, key=modes.get) == mode
    law = BondLaw.of(normal_stiffness=sn, shear_stiffness=st, radius=rb, unloading_stiffness_ratio=u)
    limit, k = bond_time_step_limit(np.array([li, lj]), np.array([mi, mj]), np.array([ii, ij]),
                                    np.array([0]), np.array([1]), law)
    assert k == 0 and limit == pytest.approx(2 / math.sqrt(modes[mode]), rel=1e-12)
    # the same bond with its ends swapped: the same limit
    swapped, _ = bond_time_step_limit(np.array([li, lj]), np.array([mi, mj]), np.array([ii, ij]),
                                      np.array([1]), np.array([0]), law)
    assert swapped == pytest.approx(limit, rel=1e-12)


def test_no_bonds_no_limit():
    law = BondLaw.of(normal_stiffness=1e12, shear_stiffness=1e12, radius=0.001)
    empty = np.zeros(0, np.int64)
    assert bond_time_step_limit(np.ones(2), np.ones(2), np.ones(2), empty, empty, law) == (math.inf, -1)
