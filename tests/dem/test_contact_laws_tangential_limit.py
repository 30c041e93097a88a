"""The two Coulomb-limit conventions of the tangential kernel, checked with scalars."""

import math

import numpy as np
import pytest

from dem.contact_laws import tangential_force_damped

N = (0.0, 0.0, 1.0)


def call(h, vt, limit, spring_limit, k=1000.0, c=2.0, dt=1e-4):
    return tangential_force_damped(*N, h, 0.0, 0.0, vt, 0.0, 0.0, vt, 0.0, 0.0, dt, k, c, limit, spring_limit)


@pytest.mark.parametrize("spring_limit", [0, 1])
def test_sticking_below_the_limit_is_spring_plus_damping(spring_limit):
    fx, _, _, hx, _, _ = call(1e-3, 0.1, 100.0, spring_limit)
    assert hx == pytest.approx(1e-3 + 0.1 * 1e-4)
    assert fx == pytest.approx(-1000.0 * hx - 2.0 * 0.1)


def test_total_convention_caps_spring_plus_damping():
    # spring 1.01 N + damping 0.2 N = 1.21 N > limit 1.1 N: the total is scaled to 1.1 N
    fx, _, _, hx, _, _ = call(1e-3, 0.1, 1.1, 0)
    assert abs(fx) == pytest.approx(1.1)
    assert hx == pytest.approx(-fx / 1000.0)


def test_spring_convention_caps_the_spring_and_drops_damping_when_sliding():
    # spring 1.01 N < 1.1 N: not sliding, so spring + damping act uncapped (1.21 N > the limit)
    fx, _, _, _, _, _ = call(1e-3, 0.1, 1.1, 1)
    assert abs(fx) == pytest.approx(1.21)
    # spring 1.01 N > 0.9 N: sliding, force = the limit exactly, no damping, spring reset to the limit
    fx, _, _, hx, _, _ = call(1e-3, 0.1, 0.9, 1)
    assert abs(fx) == pytest.approx(0.9) and hx == pytest.approx(0.9 / 1000.0)
    assert math.copysign(1.0, fx) == -1.0


def test_scenario_key_is_checked_and_reaches_the_simulation():
    from dem_helpers import base_scenario

    from dem import ScenarioError
    from dem.runner import build_simulation
    from dem.scenario import parse_scenario

    sc = base_scenario()
    sc["tangential_limit"] = "spring"
    assert build_simulation(parse_scenario(sc)).spring_limit == 1
    assert build_simulation(parse_scenario(base_scenario())).spring_limit == 0
    sc["tangential_limit"] = "springs"
    with pytest.raises(ScenarioError, match="tangential_limit: expected 'total' or 'spring'"):
        parse_scenario(sc)


@pytest.mark.parametrize("spring_limit", [0, 1])
@pytest.mark.parametrize("h, limit, sliding", [(0.05, 60.0, False), (8e-5, 0.06, True),
                                               (0.05, 49.0, True), (8e-5, 0.09, False)],
                         ids=["50N-under-60N", "0.08N-over-0.06N", "50N-over-49N", "0.08N-under-0.09N"])
def test_coulomb_limit_compares_magnitudes_far_from_one_newton(spring_limit, h, limit, sliding):
    """|F| against mu |F_n| with forces far from 1 N, where |F| and |F|^2 lie on different sides of
    the limit (2500 > 60 although 50 < 60; 0.0064 < 0.06 although 0.08 > 0.06).  No damping (vt = 0):
    the spring force is S_t h = 1000 h; sticking keeps it and the history, sliding caps it at the
    limit and resets the history to limit / S_t."""
    fx, fy, fz, hx, _, _ = call(h, 0.0, limit, spring_limit)
    assert fy == 0.0 and fz == 0.0
    if sliding:
        assert fx == pytest.approx(-limit, rel=1e-12) and hx == pytest.approx(limit / 1000.0, rel=1e-12)
    else:
        assert fx == pytest.approx(-1000.0 * h, rel=1e-12) and hx == h


def test_the_history_is_turned_into_the_tangent_plane_with_its_length():
    """A stored tangential displacement off the current tangent plane (the contact normal turned) is
    projected onto it and rescaled to its old length before the step's increment: h' = |h| h_t / |h_t|."""
    n = np.array([0.36, -0.48, 0.8])                      # a unit normal with no zero component
    h = np.array([2.0e-5, 1.5e-5, -0.7e-5])
    t = h - np.dot(h, n) * n
    expected = np.linalg.norm(h) * t / np.linalg.norm(t)
    k = 1000.0
    fx, fy, fz, hx, hy, hz = tangential_force_damped(*n, *h, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1e-4, k, 2.0,
                                                     1.0e3, 0)
    np.testing.assert_allclose([hx, hy, hz], expected, rtol=1e-13, atol=0)
    assert abs(np.dot([hx, hy, hz], n)) < 1e-18
    np.testing.assert_allclose([fx, fy, fz], -k * expected, rtol=1e-13, atol=0)
    # with a tangential velocity (in the plane) the increment vt dt comes after the turn, not before it:
    # turned first, h' = |h| h_t/|h_t| + vt dt; the damping -c vt acts on top of the spring
    vt = np.array([0.8, 0.6, 0.0])                        # vt . n = 0
    dt, c = 1e-5, 2.0
    fx, fy, fz, hx, hy, hz = tangential_force_damped(*n, *h, *vt, *vt, dt, k, c, 1.0e3, 0)
    turned_first = expected + vt * dt
    np.testing.assert_allclose([hx, hy, hz], turned_first, rtol=1e-13, atol=0)
    incremented_first = h + vt * dt
    t2 = incremented_first - np.dot(incremented_first, n) * n
    assert np.linalg.norm(turned_first - np.linalg.norm(incremented_first) * t2 / np.linalg.norm(t2)) > 1e-8
    np.testing.assert_allclose([fx, fy, fz], -k * turned_first - c * vt, rtol=1e-13, atol=0)
