"""Pairs and bonds split into chunks of consecutive particles (engine.pair_and_bond_forces): the
result must not depend on the split, to the last bit, and must equal what the per-item outputs
give when gathered per particle in item order (the engine's earlier scheme)."""
import math

import numba
import numpy as np
import pytest

from dem.bonds import bond_chunk, bond_constants, bond_forces, bond_run, pack_bond_state
from dem.contacts import gather_pair_forces, pair_chunk, sphere_contact_forces
from dem.neighbours import build_pair_list, incident_lists, item_chunks
from dem.runner import build_simulation
from dem.scenario import parse_scenario

from test_bond_block import BOND_RADIUS, DT, SN, ST, random_bonds

R = 1.3e-3


def test_item_chunks_partition_and_cross_items():
    rng = np.random.default_rng(5)
    n = 300
    x = rng.uniform(0.0, 0.03, (n, 3))
    i, j, _ = build_pair_list(x, np.full(n, 1.0e-3), 1.0, 3.0e-3)
    assert i.size > 500
    for chunks in (1, 2, 3, 8):
        bounds, cross = item_chunks(i, j, n, chunks)
        p, k = bounds
        assert p[0] == 0 and p[-1] == n and np.all(np.diff(p) >= 0)
        owner = np.searchsorted(p, i, side="right") - 1       # the chunk of each item's i
        assert np.array_equal(k, np.searchsorted(i, p, side="left"))   # items of chunk t: its i's
        assert np.array_equal(owner, np.searchsorted(k, np.arange(i.size), side="right") - 1)
        j_chunk = np.searchsorted(p, j, side="right") - 1
        assert np.array_equal(cross, np.flatnonzero(j_chunk > owner))
        counts = np.diff(k)
        assert counts.max() - counts.min() <= 2 * np.bincount(i).max()   # about equal
        if chunks == 1:
            assert cross.size == 0


@pytest.mark.parametrize("i, j", [([0, 2, 1], [1, 3, 2]), ([0, 1], [1, 1]), ([2], [1])])
def test_item_chunks_rejects_unsorted_items(i, j):
    with pytest.raises(ValueError, match="sorted by i, with i < j"):
        item_chunks(np.array(i, np.int64), np.array(j, np.int64), 4, 2)


def _bonded_lattice(strength):
    """A 4 x 4 x 4 FCC cell block (256 spheres, bonded within 3.9 mm) hitting a plane at 2.6 m/s,
    with bonds weak enough that some break."""
    a = 2.62e-3 * math.sqrt(2.0)
    basis = [(0, 0, 0), (0.5, 0.5, 0), (0.5, 0, 0.5), (0, 0.5, 0.5)]
    pts = [((ix + b[0]) * a, (iy + b[1]) * a, (iz + b[2]) * a + R + 1.0e-5)
           for ix in range(4) for iy in range(4) for iz in range(4) for b in basis]
    return {
        "time_step": 2.0e-6, "duration": 1.0, "gravity": [0, 0, -9.81], "output_interval": 1.0,
        "materials": {"pot": {"density": 630.0, "youngs_modulus": 3.836e6, "poisson": 0.37},
                      "steel": {"density": 7850.0, "shear_modulus": 7.0e10, "poisson": 0.3}},
        "interactions": [
            {"materials": ["pot", "pot"], "restitution": 0.3, "static_friction": 0.8,
             "rolling_friction": 0.05},
            {"materials": ["pot", "steel"], "restitution": 0.3, "static_friction": 0.8,
             "rolling_friction": 0.05}],
        "particles": [{"position": list(p), "radius": R, "material": "pot",
                       "velocity": [0.3, 0.1, -2.6]} for p in pts],
        "walls": [{"name": "plate", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "steel"}],
        "bonds": {"materials": ["pot", "pot"], "radius": R, "formation_distance": 3.9e-3,
                  "normal_stiffness": 1.46e9, "shear_stiffness": 1.46e9,
                  "normal_strength": strength, "shear_strength": strength},
    }


def _run(n_chunks, steps=400, rolling_torque=None):
    sc = _bonded_lattice(2.0e4)
    if rolling_torque:
        for entry in sc["interactions"]:
            entry["rolling_torque"] = rolling_torque
    sim = build_simulation(parse_scenario(sc), check_time_step=False)
    sim.n_chunks = n_chunks
    sim.most_pair_contacts = 0
    for _ in range(steps // 50):
        sim.run_steps(50)
        sim.most_pair_contacts = max(sim.most_pair_contacts, np.count_nonzero(sim.pair_overlap))
    return sim


def test_results_do_not_depend_on_the_split_bitwise():
    ref = _run(1)
    assert 0 < np.count_nonzero(ref.intact == 0) < ref.intact.size   # bonds broke, not all
    assert ref.most_pair_contacts > 20                               # pairs in contact
    assert ref.wall_peak[0] > 0.0 and ref.n_rebuilds > 1
    for n_chunks in (2, 3, 7):
        sim = _run(n_chunks)
        assert sim.bond_cross.size > 0 and sim.pair_cross.size > 0    # the cross path was taken
        for name in ("x", "v", "w", "bond_state", "intact", "broken_at", "wall_peak",
                     "history"):
            assert np.array_equal(getattr(sim, name), getattr(ref, name)), (n_chunks, name)
    if numba.config.NUMBA_NUM_THREADS >= 2:
        numba.set_num_threads(2)
        sim = _run(None)                  # one chunk per thread
        assert sim.bond_chunks.shape[1] == 3
        for name in ("x", "v", "w", "bond_state", "intact"):
            assert np.array_equal(getattr(sim, name), getattr(ref, name)), name


def test_the_implicit_rolling_resistance_does_not_depend_on_the_split_bitwise():
    """Rolling resistance summed per particle and applied in its half kicks ("implicit"): a pair whose j lies in a
    later chunk adds i's share of it when i's chunk gathers, and the result is the one-chunk run's to the bit."""
    ref = _run(1, rolling_torque="implicit")
    assert ref.most_pair_contacts > 20 and not np.array_equal(ref.w, _run(1).w)   # the scheme acts
    for n_chunks in (2, 7):
        sim = _run(n_chunks, rolling_torque="implicit")
        assert sim.pair_cross.size > 0
        for name in ("x", "v", "w", "history"):
            assert np.array_equal(getattr(sim, name), getattr(ref, name)), (n_chunks, name)


def chain_bonds():
    """Four spheres in a bent chain, bonded 0-1, 1-2, 2-3 and loaded: in three chunks the second starts at
    bond 1, so its first particle must gather the share of bond 0, owned by the first chunk."""
    rng = np.random.default_rng(11)
    x = np.array([[0.0, 0.0, 0.0], [2.1 * R, 0.0, 0.0], [3.0 * R, 1.9 * R, 0.0], [3.5 * R, 3.0 * R, 1.2 * R]])
    i, j = np.array([0, 1, 2]), np.array([1, 2, 3])
    nrm = (x[j] - x[i]) / np.linalg.norm(x[j] - x[i], axis=1)[:, None]
    ft, mt = rng.normal(0.0, 0.3, (3, 3)), rng.normal(0.0, 1e-4, (3, 3))
    ft -= np.sum(ft * nrm, axis=1)[:, None] * nrm
    mt -= np.sum(mt * nrm, axis=1)[:, None] * nrm
    return dict(x=x, v=rng.normal(0.0, 0.5, (4, 3)), w=rng.normal(0.0, 50.0, (4, 3)), radius=np.full(4, R),
                bond_i=i, bond_j=j, intact=np.ones(3, np.uint8), fn=rng.normal(0.0, 1.0, 3), ft=ft,
                mn=rng.normal(0.0, 1e-4, 3), mt=mt, strength=1e12)


@pytest.mark.parametrize("bonds, n_chunks", [("random", 1), ("random", 3), ("dense", 1), ("dense", 3), ("chain", 3)])
def test_bond_chunks_equal_the_gathered_per_bond_outputs(bonds, n_chunks):
    """bond_chunk's sums (whole blocks, single bonds at chunk edges, cross bonds done first)
    against bond_forces' per-bond outputs gathered per particle, to the last bit; the state too.
    dense: 30 particles, so that runs of bonds with the same i (about 16 in a pot) hold broken,
    breaking and exactly redone bonds, and cross bonds: what a kernel that kept i's sums from one
    bond to the next would have to get right (benchmarks/dem/bench_bond_variants.py)."""
    st = {"random": lambda: random_bonds(3), "dense": lambda: random_bonds(3, n_particles=30),
          "chain": chain_bonds}[bonds]()
    if bonds == "dense":
        runs = np.diff(np.flatnonzero(np.diff(np.r_[-1, st["bond_i"], -1])))
        assert runs.max() >= 16 and st["intact"].sum() < st["intact"].size
    n, nb = st["x"].shape[0], st["bond_i"].shape[0]
    start, index = incident_lists(n, st["bond_i"], st["bond_j"])
    if bonds == "chain":
        assert item_chunks(st["bond_i"], st["bond_j"], n, n_chunks)[0][1].tolist() == [0, 1, 2, 3]

    def fresh():
        return (st["intact"].copy(), pack_bond_state(st["fn"], st["ft"], st["mn"], st["mt"]),
                np.full(nb, -1, np.int64), np.zeros((nb, 3)), np.zeros((nb, 3)), np.zeros((nb, 3)))

    intact, state, broken, f, ti, tj = fresh()
    bond_forces(st["x"], st["v"], st["w"], st["radius"], st["bond_i"], st["bond_j"], intact, state,
                SN, ST, BOND_RADIUS, st["strength"], 1e12, math.inf, 1.0, DT, 7, broken, f, ti, tj)
    force, torque = np.zeros((n, 3)), np.zeros((n, 3))
    gather_pair_forces(start, index, None, f, ti, tj, force, torque)

    intact2, state2, broken2, f2, ti2, tj2 = fresh()
    consts = bond_constants(SN, ST, BOND_RADIUS, DT)
    (bounds, k), cross = item_chunks(st["bond_i"], st["bond_j"], n, n_chunks)
    common = (st["x"], st["v"], st["w"], st["radius"], st["bond_i"], st["bond_j"])
    sums = np.zeros((n, 13))
    bond_run(0, cross.size, cross, True, n, False, *common, intact2, state2, *consts,
             st["strength"], 1e12, math.inf, 1.0, DT, 7, broken2, f2, ti2, tj2, sums)
    for t in range(n_chunks):
        bond_chunk(bounds[t], bounds[t + 1], k[t], k[t + 1], *common, start, index, intact2, state2,
                   *consts, st["strength"], 1e12, math.inf, 1.0, DT, 7, broken2, f2, ti2, tj2, sums)
    assert np.array_equal(sums[:, 6:9], force) and np.array_equal(sums[:, 9:12], torque)
    assert np.array_equal(state2, state) and np.array_equal(intact2, intact)
    assert np.array_equal(broken2, broken)
    assert not np.any(sums[:, :6])


def test_pair_chunk_equals_the_gathered_per_pair_outputs():
    sim = build_simulation(parse_scenario(_bonded_lattice(2.0e4)), check_time_step=False)
    while np.count_nonzero(sim.pair_overlap) <= 20:  # bonds broken, spheres in contact
        sim.run_steps(10)
        assert sim.step < 400
    s = sim
    head = (s.x, s.v, s.w, s.vp, s.wp)
    mid = (s.radius, s.mass, s.inv_mass, s.inertia, s.material, s.pair_i, s.pair_j, s.pair_bond, s.intact)
    laws = (s.laws, s.spring_limit, s.dt)

    def outputs():
        m = s.pair_i.size
        return s.history.copy(), np.zeros((m, 3)), np.zeros((m, 3)), np.zeros((m, 3)), np.zeros((m, 2)), \
            s.pair_overlap.copy(), np.zeros(m)

    h, f, ti, tj, rr, ov, fn = outputs()
    sphere_contact_forces(*head, *mid, h, *laws, f, ti, tj, rr, ov, fn)
    force, torque = np.zeros((s.n, 3)), np.zeros((s.n, 3))
    gather_pair_forces(s.pair_start, s.pair_index, ov, f, ti, tj, force, torque)
    assert np.count_nonzero(ov) > 20

    h2, f2, ti2, tj2, rr2, ov2, fn2 = outputs()
    sums = np.zeros((s.n, 13))
    pair_chunk(0, s.n, 0, s.pair_i.size, False, *head, True, *mid, s.pair_start, s.pair_index,
               np.empty(s.pair_i.size, np.int64), h2,
               *laws, f2, ti2, tj2, rr2, ov2, fn2, sums)
    assert np.array_equal(sums[:, 0:3], force) and np.array_equal(sums[:, 3:6], torque)
    assert np.array_equal(h2, h) and np.array_equal(ov2, ov) and np.array_equal(fn2, fn)
