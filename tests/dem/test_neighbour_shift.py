"""The Verlet list's rebuild check (engine.advance): a particle counts as moved too far when its
displacement since the last build, less a common shift (the displacement of the particle nearest
the centre), exceeds half the skin.  Any common shift keeps the list valid, so a body moving as a
whole needs no rebuilds; contacts must still be found when particles move relative to each other,
and the results must not depend on when the list is rebuilt."""
import math

import numpy as np
import pytest

from dem.neighbours import max_displacement_squared
from dem.runner import build_simulation
from dem.scenario import parse_scenario

from dem_helpers import base_scenario
from test_chunks import _bonded_lattice

RADIUS = 0.01
SKIN = 1.0e-4


def test_max_displacement_squared_subtracts_the_shift():
    rng = np.random.default_rng(2)
    x_ref = rng.normal(size=(50, 3))
    x = x_ref + rng.normal(scale=0.1, size=(50, 3))
    shift = np.array([0.3, -0.2, 0.05])
    expected = np.max(np.sum((x - x_ref - shift) ** 2, axis=1))
    assert max_displacement_squared(x, x_ref, shift) == expected
    assert max_displacement_squared(x, x_ref, np.zeros(3)) == np.max(np.sum((x - x_ref) ** 2, axis=1))


def _head_on(common_velocity, steps=4000):
    """Two spheres 3 skins apart (not in the first list) closing at 1 m/s, all moving with
    common_velocity; returns (largest pair normal force, relative velocity after, rebuilds)."""
    gap = 3.0 * SKIN
    u = np.asarray(common_velocity, float)
    particles = [{"position": [0.0, 0.0, 0.0], "radius": RADIUS, "material": "a",
                  "velocity": list(u + [0.5, 0.0, 0.0])},
                 {"position": [2 * RADIUS + gap, 0.0, 0.0], "radius": RADIUS, "material": "a",
                  "velocity": list(u - [0.5, 0.0, 0.0])}]
    sc = base_scenario(particles=particles, neighbour_skin=SKIN)
    sim = build_simulation(parse_scenario(sc))
    assert sim.pair_i.size == 0          # not a candidate at the start
    peak = 0.0
    for _ in range(steps // 20):
        sim.run_steps(20)
        if sim.pair_normal.size:
            peak = max(peak, float(np.max(sim.pair_normal)))
    return peak, sim.v[1] - sim.v[0], sim.n_rebuilds


def test_a_common_velocity_changes_neither_the_collision_nor_the_rebuilds():
    peak_rest, dv_rest, rebuilds_rest = _head_on([0.0, 0.0, 0.0])
    fast = 20.0 * np.array([1.0, 2.0, -0.5]) / math.sqrt(5.25)   # 20 m/s, 2e-6 m per step
    peak_fast, dv_fast, rebuilds_fast = _head_on(fast)
    assert peak_rest > 0.0                                      # they collided
    assert dv_rest[0] > 0.9                                     # and separate again (e = 1)
    assert abs(peak_fast - peak_rest) <= 1e-6 * peak_rest        # Galilean invariance
    assert np.allclose(dv_fast, dv_rest, rtol=0.0, atol=1e-6)
    # without the shift, 20 m/s would rebuild every 25 steps (half the skin / 2e-6 m)
    assert rebuilds_fast == rebuilds_rest < 20


def test_results_do_not_depend_on_the_rebuild_schedule_bitwise():
    """The bonded lattice of test_chunks hitting the plate, with two skins: different rebuild
    schedules (and candidate lists), the same numbers."""
    runs = []
    for skin in (5.0e-5, 4.0e-4):
        sc = _bonded_lattice(2.0e4)
        sc["neighbour_skin"] = skin
        sim = build_simulation(parse_scenario(sc), check_time_step=False)
        sim.most_pair_contacts = 0
        for _ in range(8):
            sim.run_steps(50)
            sim.most_pair_contacts = max(sim.most_pair_contacts, np.count_nonzero(sim.pair_overlap))
        runs.append(sim)
    a, b = runs
    assert a.n_rebuilds > b.n_rebuilds > 1
    assert a.most_pair_contacts > 20 and np.count_nonzero(a.intact == 0) > 0
    for name in ("x", "v", "w", "bond_state", "intact", "broken_at", "wall_peak"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_rebuild_exactly_when_a_particle_passes_half_the_skin():
    """Three spheres far apart on a line, the middle one (nearest the centre: the reference of the
    common shift) and the first at rest, the last moving at u with u dt = skin / 101: its displacement
    after k steps is k skin / 101, which passes skin / 2 during step 51 (50.5 steps), not before.  A
    list valid to a full skin would wait until step 102."""
    dt = 1.0e-7
    u = SKIN / 101 / dt
    particles = [{"position": [x, 0.0, 0.0], "radius": RADIUS, "material": "a",
                  "velocity": [u if x > 0 else 0.0, 0.0, 0.0]} for x in (-0.1, 0.0, 0.1)]
    sim = build_simulation(parse_scenario(base_scenario(particles=particles, neighbour_skin=SKIN, time_step=dt)))
    assert sim.skin == SKIN and sim.shift_particle == 1
    n0 = sim.n_rebuilds
    sim.run_steps(50)
    assert sim.n_rebuilds == n0 and sim.x[2, 0] - 0.1 == pytest.approx(50 * SKIN / 101, rel=1e-9)
    sim.run_steps(1)
    assert sim.n_rebuilds == n0 + 1
    sim.run_steps(50)                       # 50 steps from the new reference: 50/101 of the skin
    assert sim.n_rebuilds == n0 + 1
    sim.run_steps(1)
    assert sim.n_rebuilds == n0 + 2
