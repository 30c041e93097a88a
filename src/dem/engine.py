"""The time loop: structure-of-arrays state, neighbour-list upkeep, and the numba step kernel.

``advance`` (numba) runs up to n steps of kick-drift-force-kick and returns early when the Verlet
list must be rebuilt (a particle moved more than half the skin since the last build), or when the
state stops being finite.  ``Simulation`` (Python) owns the arrays, rebuilds the list, carries the
tangential history over and records samples.
"""
from __future__ import annotations

import math
from collections import namedtuple

import numba
import numpy as np
from numba import njit, prange

from .bonds import (BondLaw, bond_chunk, bond_constants, bond_run, bond_state_array, bond_yield_force,
                    unpack_bond_state)
from .contact_model import HISTORY_WIDTH, LAW_TABLE, LAW_TABLE_DEFAULTS
from .contacts import ROLLING_COLUMN, pair_chunk
from .integrator import (kick_drift_particle, kick_drift_predict, predict_velocities, reset_forces,
                         rolling_resisted_spin)
from .neighbours import (build_pair_list, carry_history, incident_lists, item_chunks,
                         max_displacement_squared)
from .walls import move_walls, particle_wall_forces, sum_wall_forces

STATUS_DONE = 0
STATUS_REBUILD = 1
STATUS_NOT_FINITE = 2
STATUS_TOO_FAST = 3

# The state the kernels take, grouped (numba passes a namedtuple of arrays as one argument; the kernels
# unpack it into local names once, so the compiled loops are those of the flat arguments).
#: the particles (N rows): positions, velocities and spins, the damping's predicted velocities, force and
#: torque, the implicit rolling resistance, and their constants
ParticleArrays = namedtuple("ParticleArrays", "x v w vp wp force torque rolling_resistance radius mass inv_mass "
                                              "inertia inv_inertia material")
#: the Verlet list's rebuild check: the positions at the last build, the common shift (3,) and the particle
#: it follows, (skin / 2)^2
VerletCheck = namedtuple("VerletCheck", "x_ref shift shift_particle half_skin_sq")
#: the candidate pairs (M rows): their particles, bond (-1: none), incident lists, chunks, the tangential
#: history and per-item outputs
PairArrays = namedtuple("PairArrays", "i j bond start index chunks cross todo history f ti tj rolling overlap "
                                      "normal")
#: the bonds (B rows): their particles, incident lists, chunks, intact flags, state, breaking step and
#: per-item outputs (their law: bonds.BondLaw)
BondArrays = namedtuple("BondArrays", "i j start index chunks cross intact state broken_at f ti tj")
#: the plane walls (W rows) and their contacts with every particle (W, N): history, force, overlap, normal
#: force; per wall the total force, its peak and the peak's step
WallArrays = namedtuple("WallArrays", "point normal velocity material history force overlap fn total peak "
                                      "peak_step")


@njit(cache=True, parallel=True, error_model="numpy")
def pair_and_bond_forces(particles, predicted, pairs, laws, spring_limit, dt, bonds, bond_increments, bond_law,
                         yield_force, step, sums):
    """Every candidate pair and every bond by one step, their forces and torques summed per
    particle into sums (n, 13), zero on entry: pairs in columns 0-5, bonds in 6-11, the pairs'
    implicit rolling resistance in 12 (contacts.ROLLING_COLUMN).

    Each particle's sums are taken in its items' order, so that the result does not depend on
    the number of threads, to the last bit.  The items are split into chunks of consecutive
    particles (``neighbours.item_chunks``, pair_chunks / bond_chunks), one per thread; a chunk
    owns the items whose i it owns.  (1) The items whose j lies in a later chunk (pair_cross,
    bond_cross) are done first, with per-item outputs (pair_f, pair_ti, pair_tj; bond_f, bond_ti,
    bond_tj).  (2) Per chunk: each particle's shares of the earlier chunks' items, which come
    first in its order, are gathered from those outputs; then the chunk's items in order, each
    added to its particles' sums as it is done (the bonds in blocks of 64).  With one chunk
    that is a single pass over the items, without storing and gathering per-item results.
    The bonds' per-item outputs are written only for the cross items and the bonds that the
    exact kernel redid.

    error_model="numpy": no zero-division checks, which would stop the bond block vectorising
    (a pair at zero distance is caught before; a bond at zero distance turns non-finite, which
    the step's blow-up check reports).  predicted: damping velocities vp, wp differ from v, w.
    ``bond_increments``: :func:`bonds.bond_constants` at this step's dt; ``bond_law``: a :class:`bonds.BondLaw`."""
    x, v, w, vp, wp = particles.x, particles.v, particles.w, particles.vp, particles.wp
    radius, mass, inv_mass, inertia, material = (particles.radius, particles.mass, particles.inv_mass,
                                                 particles.inertia, particles.material)
    pair_i, pair_j, pair_bond, pair_start, pair_index = pairs.i, pairs.j, pairs.bond, pairs.start, pairs.index
    pair_chunks, pair_cross, pair_todo, history = pairs.chunks, pairs.cross, pairs.todo, pairs.history
    pair_f, pair_ti, pair_tj, pair_rolling = pairs.f, pairs.ti, pairs.tj, pairs.rolling
    pair_overlap, pair_normal = pairs.overlap, pairs.normal
    bond_i, bond_j, bond_start, bond_index, bond_chunks = bonds.i, bonds.j, bonds.start, bonds.index, bonds.chunks
    bond_cross, intact, bond_state, broken_at = bonds.cross, bonds.intact, bonds.state, bonds.broken_at
    bond_f, bond_ti, bond_tj = bonds.f, bonds.ti, bonds.tj
    kn, kt, k_twist, k_bend, inv_area, edge_bend, edge_twist = bond_increments
    normal_strength, shear_strength = bond_law.normal_strength, bond_law.shear_strength
    unloading_ratio = bond_law.unloading_stiffness_ratio
    n_chunks = pair_chunks.shape[1] - 1
    n_pair_cross = pair_cross.shape[0]
    n_bond_cross = bond_cross.shape[0]
    zero = pair_chunks[0, 0]   # 0 and True as run-time values (literals: a second compilation)
    listed = zero == 0
    # two rounds of one parallel loop (one compiled loop body, two regions): (1) the cross
    # items, shared out evenly, skipped when there are none; (2) the chunks.  (Round bounds and
    # loop length in arithmetic: with a conditional expression as its bound, numba silently ran
    # a prange serially.)
    for r in range(1 - min(1, n_pair_cross + n_bond_cross), 2):
        cross = r == 0
        for t in prange(n_chunks):
            if cross:
                p_lo = zero
                p_hi = zero
                k_lo = t * n_pair_cross // n_chunks
                k_hi = (t + 1) * n_pair_cross // n_chunks
                pair_listing = pair_cross
            else:
                pair_listing = pair_index
                p_lo = pair_chunks[0, t]
                p_hi = pair_chunks[0, t + 1]
                k_lo = pair_chunks[1, t]
                k_hi = pair_chunks[1, t + 1]
            pair_chunk(p_lo, p_hi, k_lo, k_hi, cross, x, v, w, vp, wp, predicted, radius, mass,
                       inv_mass, inertia, material, pair_i, pair_j, pair_bond, intact, pair_start,
                       pair_listing, pair_todo, history, laws, spring_limit, dt, pair_f, pair_ti,
                       pair_tj, pair_rolling, pair_overlap, pair_normal, sums)
            if cross:
                bond_run(t * n_bond_cross // n_chunks, (t + 1) * n_bond_cross // n_chunks,
                         bond_cross, listed, x.shape[0], not listed, x, v, w, radius, bond_i,
                         bond_j, intact, bond_state, kn, kt, k_twist, k_bend, inv_area, edge_bend,
                         edge_twist, normal_strength, shear_strength, yield_force, unloading_ratio, dt, step,
                         broken_at, bond_f,
                         bond_ti, bond_tj, sums)
            else:
                bond_chunk(bond_chunks[0, t], bond_chunks[0, t + 1], bond_chunks[1, t],
                           bond_chunks[1, t + 1], x, v, w, radius, bond_i, bond_j, bond_start,
                           bond_index, intact, bond_state, kn, kt, k_twist, k_bend, inv_area,
                           edge_bend, edge_twist, normal_strength, shear_strength, yield_force, unloading_ratio, dt, step,
                           broken_at, bond_f, bond_ti, bond_tj, sums)


@njit(cache=True, parallel=True)
def finish_and_start(kick, start_next, dt, gravity, particles, verlet, sums, walls, laws, spring_limit, dt_inc,
                     damping_prediction):
    """One parallel region per particle: its pair and bond sums (:func:`pair_and_bond_forces`)
    added to its force and torque and zeroed, its wall contacts, the closing half kick and the
    blow-up checks; with start_next also the next step's half kick, drift, velocity prediction
    and force reset, and the Verlet-list displacement check: a particle is beyond half the skin
    when its displacement since the last build, less the common shift (3,), is.
    Returns (particles that failed the checks, particles beyond half the skin)."""
    x, v, w, vp, wp = particles.x, particles.v, particles.w, particles.vp, particles.wp
    force, torque, rolling_resistance = particles.force, particles.torque, particles.rolling_resistance
    radius, mass, inv_mass, inertia = particles.radius, particles.mass, particles.inv_mass, particles.inertia
    inv_inertia, material = particles.inv_inertia, particles.material
    x_ref, shift, half_skin_sq = verlet.x_ref, verlet.shift, verlet.half_skin_sq
    wall_point, wall_normal, wall_velocity, wall_material = walls.point, walls.normal, walls.velocity, walls.material
    wall_history, wall_force, wall_overlap, wall_fn = walls.history, walls.force, walls.overlap, walls.fn
    n = x.shape[0]
    n_walls = wall_point.shape[0]
    half_dt = 0.5 * dt
    c_pred = damping_prediction * half_dt
    n_bad = 0
    n_far = 0
    for p in prange(n):
        for c in range(3):   # the pairs' sums, then the bonds'
            force[p, c] += sums[p, c]
            torque[p, c] += sums[p, 3 + c]
        for c in range(3):
            force[p, c] += sums[p, 6 + c]
            torque[p, c] += sums[p, 9 + c]
        for c in range(12):
            sums[p, c] = 0.0
        if sums[p, ROLLING_COLUMN] != 0.0:   # the pairs' implicit rolling resistance, then the walls'
            rolling_resistance[p] += sums[p, ROLLING_COLUMN]
            sums[p, ROLLING_COLUMN] = 0.0
        if n_walls > 0:
            particle_wall_forces(p, x, v, w, vp, wp, radius, mass, inertia, material, wall_point,
                                 wall_normal, wall_velocity, wall_material, wall_history, laws,
                                 spring_limit, dt_inc, force, torque, rolling_resistance, wall_force,
                                 wall_overlap, wall_fn)
        if kick:
            a = inv_mass[p] * half_dt
            b = inv_inertia[p] * half_dt
            for c in range(3):
                v[p, c] += force[p, c] * a
                w[p, c] += torque[p, c] * b
            if rolling_resistance[p] != 0.0:   # the implicit rolling resistance (kept for the opening kick)
                w[p, 0], w[p, 1], w[p, 2] = rolling_resisted_spin(w[p, 0], w[p, 1], w[p, 2],
                                                                  rolling_resistance[p] * b)
            s = 0.0
            v2 = 0.0
            for c in range(3):
                s += x[p, c] + v[p, c] + w[p, c]
                v2 += v[p, c] * v[p, c]
            if not math.isfinite(s) or v2 * dt * dt > radius[p] * radius[p]:
                n_bad += 1
            elif start_next:
                kick_drift_particle(p, x, v, w, vp, wp, force, torque, rolling_resistance, inv_mass, inv_inertia,
                                    mass, gravity, dt, c_pred)
                d2 = 0.0
                for c in range(3):
                    d = x[p, c] - x_ref[p, c] - shift[c]
                    d2 += d * d
                if d2 > half_skin_sq:
                    n_far += 1
    return n_bad, n_far


@njit(cache=True)
def kinetic_energies(mass, inertia, fixed, v, w):
    """(sum m v^2 / 2, sum I w^2 / 2) over the particles that are not fixed."""
    translational = 0.0
    rotational = 0.0
    for p in range(v.shape[0]):
        if not fixed[p]:
            translational += mass[p] * (v[p, 0] * v[p, 0] + v[p, 1] * v[p, 1] + v[p, 2] * v[p, 2])
            rotational += inertia[p] * (w[p, 0] * w[p, 0] + w[p, 1] * w[p, 1] + w[p, 2] * w[p, 2])
    return 0.5 * translational, 0.5 * rotational


@njit(cache=True)
def _first_bad(x, v, w, radius, dt):
    """(status, particle) of the first particle failing the blow-up checks."""
    for p in range(x.shape[0]):
        s = 0.0
        for c in range(3):
            s += x[p, c] + v[p, c] + w[p, c]
        if not math.isfinite(s):
            return STATUS_NOT_FINITE, p
        v2 = v[p, 0] * v[p, 0] + v[p, 1] * v[p, 1] + v[p, 2] * v[p, 2]
        if v2 * dt * dt > radius[p] * radius[p]:
            return STATUS_TOO_FAST, p
    return STATUS_NOT_FINITE, -1


@njit(cache=True)
def advance(n_steps, resume, forces_only, step0, dt, gravity, particles, verlet, pairs, laws, spring_limit, bonds,
            bond_law, walls, work, damping_prediction, sums):
    """Run up to n_steps steps.  Returns (steps_done, status, particle).

    Three parallel regions per step (two when there are no cross items, as on one thread): all
    pair and bond forces and their per-particle sums (:func:`pair_and_bond_forces`), then per
    particle the sums, wall contacts, closing half kick and the next step's opening half kick and
    drift.
    resume: the first step's half kick and drift were already done (after a rebuild).
    forces_only: evaluate the forces at the current state without moving (history increments 0).
    work[0] accumulates the work done by moving walls on the particles.
    The state comes grouped (:data:`ParticleArrays`, :data:`VerletCheck`, :data:`PairArrays`,
    :data:`BondArrays`, :data:`WallArrays`), the bonds' law as a :class:`bonds.BondLaw`.
    """
    x, v, w, vp, wp = particles.x, particles.v, particles.w, particles.vp, particles.wp
    force, torque, rolling_resistance = particles.force, particles.torque, particles.rolling_resistance
    radius, mass, inv_mass, inv_inertia = particles.radius, particles.mass, particles.inv_mass, particles.inv_inertia
    x_ref, shift, shift_particle, half_skin_sq = verlet.x_ref, verlet.shift, verlet.shift_particle, verlet.half_skin_sq
    wall_point, wall_normal, wall_velocity = walls.point, walls.normal, walls.velocity
    wall_force, wall_overlap, wall_total = walls.force, walls.overlap, walls.total
    wall_peak, wall_peak_step = walls.peak, walls.peak_step
    n_walls = wall_point.shape[0]
    dt_inc = 0.0 if forces_only else dt
    bond_increments = bond_constants(bond_law.normal_stiffness, bond_law.shear_stiffness, bond_law.radius, dt_inc)
    yield_force = bond_yield_force(bond_law.compressive_strength, bond_increments[4])
    if forces_only:
        predict_velocities(v, w, vp, wp, force, torque, inv_mass, inv_inertia, 0.0)
        reset_forces(force, torque, rolling_resistance, mass, inv_mass, gravity)
    elif n_steps <= 0:
        return 0, STATUS_DONE, -1
    elif not resume:
        # half kick, drift, end-of-step velocity prediction, force = m g: one parallel region
        kick_drift_predict(x, v, w, vp, wp, force, torque, rolling_resistance, inv_mass, inv_inertia, mass,
                           gravity, dt, damping_prediction)
        move_walls(wall_point, wall_velocity, dt)
        if max_displacement_squared(x, x_ref, shift) > half_skin_sq:
            return 0, STATUS_REBUILD, -1
    # on resume (after a rebuild) the kick, drift and force reset were done before returning
    done = 0
    while forces_only or done < n_steps:
        step = step0 + done + 1
        pair_and_bond_forces(particles, damping_prediction != 0.0, pairs, laws, spring_limit, dt_inc, bonds,
                             bond_increments, bond_law, yield_force, step, sums)
        start_next = (not forces_only) and done + 1 < n_steps
        n_bad, n_far = finish_and_start(not forces_only, start_next, dt, gravity, particles, verlet, sums, walls,
                                        laws, spring_limit, dt_inc, damping_prediction)
        if n_walls > 0:
            sum_wall_forces(wall_force, wall_overlap, wall_total)
            for q in range(n_walls):
                normal_load = -(wall_total[q, 0] * wall_normal[q, 0] + wall_total[q, 1] * wall_normal[q, 1]
                                + wall_total[q, 2] * wall_normal[q, 2])
                if normal_load > wall_peak[q]:
                    wall_peak[q] = normal_load
                    wall_peak_step[q] = step if not forces_only else 0
                work[0] -= dt_inc * (wall_total[q, 0] * wall_velocity[q, 0] + wall_total[q, 1] * wall_velocity[q, 1]
                                     + wall_total[q, 2] * wall_velocity[q, 2])
        if forces_only:
            return 0, STATUS_DONE, -1
        done += 1
        if n_bad > 0:
            status, p = _first_bad(x, v, w, radius, dt)
            return done, status, p
        if start_next:
            move_walls(wall_point, wall_velocity, dt)
            if n_far > 0:
                return done, STATUS_REBUILD, -1
        # the next check's common shift (any will do): the reference particle's displacement, after every
        # step, so that a run advanced a step at a time (a probe at every step) rebuilds no more often
        for c in range(3 if x.shape[0] > 0 else 0):
            shift[c] = x[shift_particle, c] - x_ref[shift_particle, c]
    return done, STATUS_DONE, -1


def pair_bonds(pair_i, pair_j, bond_i, bond_j, n, look_up):
    """For each candidate pair, the index of the bond joining it, or -1 (all -1 unless look_up)."""
    out = np.full(pair_i.shape[0], -1, np.int64)
    if not look_up or bond_i.shape[0] == 0 or pair_i.shape[0] == 0:
        return out
    lo = np.minimum(bond_i, bond_j).astype(np.int64)
    hi = np.maximum(bond_i, bond_j).astype(np.int64)
    keys = lo * n + hi
    order = np.argsort(keys, kind="stable")
    sorted_keys = keys[order]
    want = np.minimum(pair_i, pair_j).astype(np.int64) * n + np.maximum(pair_i, pair_j)
    pos = np.minimum(np.searchsorted(sorted_keys, want), sorted_keys.shape[0] - 1)
    hit = sorted_keys[pos] == want
    out[hit] = order[pos[hit]]
    return out


class Simulation:
    """State and parameters of one run (SI units), advanced by :meth:`run_steps`.

    Arrays (structure of arrays): position, velocity, angular_velocity (N,3); radius, mass,
    inertia (N,); material (N,) int; fixed (N,) bool (velocity prescribed).
    Material-pair tables (n_mat, n_mat): youngs_star, shear_star, damping_ratio, static_friction,
    rolling_friction; optional (0 = off), for sphere pairs and walls alike: yield_pressure
    (Thornton's limiting contact pressure, Pa) and damping_time (Kuwabara-Kono A, s), and
    rolling_torque_cap (1, default: capped at I |w| / dt per contact; 0: uncapped); kept
    stacked in ``laws`` (contact_model.LAW_TABLE), ``tables`` names its rows.  Walls: wall_point, wall_normal, wall_velocity (W,3); wall_material (W,).
    Bonds: bond_i, bond_j and their law ``bond_law`` (:class:`bonds.BondLaw`: stiffnesses, radius,
    strengths, and the compressive strength and unloading stiffness ratio beyond EDEM's model, off by
    default).
    """

    def __init__(self, position, velocity, angular_velocity, radius, mass, inertia, material, fixed,
                 tables, dt, gravity=(0.0, 0.0, 0.0), walls=None, bonds=None, bond_law=None,
                 skin=None, contact_while_bonded=True):
        f64 = np.float64
        self.x = np.ascontiguousarray(position, dtype=f64).reshape(-1, 3).copy()
        n = self.x.shape[0]
        self.n = n
        self.v = np.ascontiguousarray(velocity, dtype=f64).reshape(n, 3).copy()
        self.w = np.ascontiguousarray(angular_velocity, dtype=f64).reshape(n, 3).copy()
        self.radius = np.ascontiguousarray(radius, dtype=f64).copy()
        self.mass = np.ascontiguousarray(mass, dtype=f64).copy()
        self.inertia = np.ascontiguousarray(inertia, dtype=f64).copy()
        self.material = np.ascontiguousarray(material, dtype=np.int64).copy()
        self.fixed = np.zeros(n, bool) if fixed is None else np.asarray(fixed, bool).copy()
        self.inv_mass = np.where(self.fixed, 0.0, 1.0 / self.mass)
        self.inv_inertia = np.where(self.fixed, 0.0, 1.0 / self.inertia)
        self.dt = float(dt)
        self.gravity = np.asarray(gravity, dtype=f64).copy()
        # the material-pair laws stacked in one table (contact_model.LAW_TABLE rows); self.tables
        # holds views of its rows by name (writing into a view changes the laws the kernels see).
        # Optional rows (0 = off): Thornton's limiting pressure (Pa), Kuwabara-Kono A (s)
        n_mat = np.shape(tables["youngs_star"])[0]
        self.laws = np.zeros((len(LAW_TABLE), n_mat, n_mat))
        for row, k in enumerate(LAW_TABLE):
            if k in tables:
                self.laws[row] = np.asarray(tables[k], dtype=f64).reshape(n_mat, n_mat)
            elif k in LAW_TABLE_DEFAULTS:
                self.laws[row] = LAW_TABLE_DEFAULTS[k]
            else:
                raise KeyError(f"material-pair table {k!r} missing")
        walls = walls or {}
        n_walls = len(walls.get("point", []))
        self.wall_point = np.asarray(walls.get("point", np.zeros((0, 3))), f64).reshape(n_walls, 3).copy()
        normal = np.asarray(walls.get("normal", np.zeros((0, 3))), f64).reshape(n_walls, 3)
        self.wall_normal = (normal / np.linalg.norm(normal, axis=1)[:, None]) if n_walls else normal.copy()
        self.wall_velocity = np.asarray(walls.get("velocity", np.zeros((n_walls, 3))), f64).reshape(n_walls, 3).copy()
        self.wall_material = np.asarray(walls.get("material", np.zeros(0)), np.int64).copy()
        self.wall_history = np.zeros((n_walls, n, HISTORY_WIDTH))   # tangential displacement, largest overlap
        self.wall_force = np.zeros((n_walls, n, 3))
        self.wall_overlap = np.zeros((n_walls, n))
        self.wall_fn = np.zeros((n_walls, n))
        self.wall_total = np.zeros((n_walls, 3))
        self.wall_peak = np.full(n_walls, -np.inf)
        self.wall_peak_step = np.zeros(n_walls, np.int64)
        self.work = np.zeros(1)
        # bonds
        if bonds is None:
            bonds = (np.zeros(0, np.int64), np.zeros(0, np.int64))
        self.bond_i = np.asarray(bonds[0], np.int64).copy()
        self.bond_j = np.asarray(bonds[1], np.int64).copy()
        nb = self.bond_i.shape[0]
        # the bonds' law (bonds.BondLaw), built once; no bonds: a law that no bond uses
        self.bond_law = bond_law if bond_law is not None else BondLaw(0.0, 0.0, 1.0)
        self.bond_start, self.bond_index = incident_lists(n, self.bond_i, self.bond_j)
        # False: a sphere pair joined by an intact bond has no Hertz-Mindlin contact (the bond alone
        # carries it; EDEM leaves this unstated); True (default): both act
        self.contact_while_bonded = bool(contact_while_bonded)
        self.intact = np.ones(nb, np.uint8)
        self.bond_state = bond_state_array(nb)   # normal, shear force, twisting, bending moment
        self.broken_at = np.full(nb, -1, np.int64)
        self.bond_f = np.zeros((nb, 3))
        self.bond_ti = np.zeros((nb, 3))
        self.bond_tj = np.zeros((nb, 3))
        # contacts
        self.skin = float(skin) if skin is not None else 0.2 * float(np.mean(self.radius)) if n else 0.0
        self.pair_i = np.zeros(0, np.int64)
        self.pair_j = np.zeros(0, np.int64)
        self.history = np.zeros((0, HISTORY_WIDTH))
        self.force = np.zeros((n, 3))
        self.torque = np.zeros((n, 3))
        # the rolling resistance (N m) of each particle's contacts with the implicit scheme
        # (contact_model.ROLLING_IMPLICIT), applied in its half kicks (integrator.rolling_resisted_spin)
        self.rolling_resistance = np.zeros(n)
        # velocities the contact damping acts on: v + damping_prediction * F dt / (2m); 0 (default)
        # damps the mid-step velocity (LAMMPS, LIGGGHTS); 1 extrapolates to the end of the step
        # (tried: better for one contact at coarse steps, not for the pot drop; docs/dem.md)
        self.damping_prediction = 0.0
        # Coulomb limit on the tangential force: 0 (default) caps spring + damping at mu |Fn|; 1 caps the
        # spring alone and drops the tangential damping while sliding (LIGGGHTS' tangential history model)
        self.spring_limit = 0
        # per-particle sums of the pair (columns 0-5) and bond (6-11) forces and torques, and of the pairs'
        # implicit rolling resistance (12), filled
        # item by item and emptied each step; items split into chunks of consecutive particles,
        # one per thread unless n_chunks says otherwise (pair_and_bond_forces); the results do
        # not depend on the split
        self.particle_sums = np.zeros((n, 13))
        self.n_chunks = None
        self.bond_chunks = None
        self.pair_chunks = None
        self.vp = np.zeros((n, 3))
        self.wp = np.zeros((n, 3))
        self.step = 0
        self.n_rebuilds = 0
        self.n_distance_checks = 0
        self.rebuild()
        self._forces_ready = False

    # ------------------------------------------------------------------ neighbour list
    def rebuild(self):
        new_i, new_j, checks = build_pair_list(self.x, self.radius, 1.0, self.skin)
        # the tangential history and the last overlap travel together: a pair with overlap 0 has
        # all its outputs and history 0 (contacts.pair_force relies on it)
        old = np.empty((self.pair_i.shape[0], HISTORY_WIDTH + 1))
        old[:, :HISTORY_WIDTH] = self.history
        old[:, HISTORY_WIDTH] = self.pair_overlap if self.pair_i.shape[0] else 0.0
        carried = carry_history(self.pair_i, self.pair_j, old, new_i, new_j)
        self.history = np.ascontiguousarray(carried[:, :HISTORY_WIDTH])
        self.pair_overlap = np.ascontiguousarray(carried[:, HISTORY_WIDTH])
        self.pair_i, self.pair_j = new_i, new_j
        self.pair_bond = pair_bonds(new_i, new_j, self.bond_i, self.bond_j, self.n,
                                    not self.contact_while_bonded)
        self.pair_start, self.pair_index = incident_lists(self.n, new_i, new_j)
        m = new_i.shape[0]
        self.pair_f = np.zeros((m, 3))
        self.pair_ti = np.zeros((m, 3))
        self.pair_tj = np.zeros((m, 3))
        self.pair_rolling = np.zeros((m, 2))   # i's and j's implicit rolling resistance (N m)
        self.pair_normal = np.zeros(m)
        self.pair_todo = np.empty(m, np.int64)   # scratch of contacts.pair_chunk
        self.pair_chunks = None   # split again before the next step
        self.x_ref = self.x.copy()
        # the list stays valid while no particle's displacement less a common shift exceeds
        # half the skin; the shift is the displacement of the particle nearest the centre, so
        # that a body moving as a whole needs no rebuild (advance)
        self.reference_shift = np.zeros(3)
        self.shift_particle = (int(np.argmin(np.sum((self.x - self.x.mean(axis=0)) ** 2, axis=1)))
                               if self.n else 0)
        self.n_rebuilds += 1
        self.n_distance_checks += checks

    # ------------------------------------------------------------------ stepping
    def _split(self):
        """(Re)split pairs and bonds into one chunk per thread (engine.pair_and_bond_forces)."""
        chunks = self.n_chunks or numba.get_num_threads()
        if self.bond_chunks is None or self.bond_chunks.shape[1] != chunks + 1:
            self.bond_chunks, self.bond_cross = item_chunks(self.bond_i, self.bond_j, self.n, chunks)
        if self.pair_chunks is None or self.pair_chunks.shape[1] != chunks + 1:
            self.pair_chunks, self.pair_cross = item_chunks(self.pair_i, self.pair_j, self.n, chunks)

    def _advance(self, n_steps, resume=False, forces_only=False):
        self._split()
        return advance(n_steps, resume, forces_only, self.step, self.dt, self.gravity, self.particle_arrays(),
                       VerletCheck(self.x_ref, self.reference_shift, self.shift_particle, 0.25 * self.skin ** 2),
                       self.pair_arrays(), self.laws, self.spring_limit, self.bond_arrays(), self.bond_law,
                       self.wall_arrays(), self.work, self.damping_prediction, self.particle_sums)

    def particle_arrays(self):
        return ParticleArrays(self.x, self.v, self.w, self.vp, self.wp, self.force, self.torque,
                              self.rolling_resistance, self.radius, self.mass, self.inv_mass, self.inertia,
                              self.inv_inertia, self.material)

    def pair_arrays(self):
        return PairArrays(self.pair_i, self.pair_j, self.pair_bond, self.pair_start, self.pair_index,
                          self.pair_chunks, self.pair_cross, self.pair_todo, self.history, self.pair_f, self.pair_ti,
                          self.pair_tj, self.pair_rolling, self.pair_overlap, self.pair_normal)

    def bond_arrays(self):
        return BondArrays(self.bond_i, self.bond_j, self.bond_start, self.bond_index, self.bond_chunks,
                          self.bond_cross, self.intact, self.bond_state, self.broken_at, self.bond_f, self.bond_ti,
                          self.bond_tj)

    def wall_arrays(self):
        return WallArrays(self.wall_point, self.wall_normal, self.wall_velocity, self.wall_material,
                          self.wall_history, self.wall_force, self.wall_overlap, self.wall_fn, self.wall_total,
                          self.wall_peak, self.wall_peak_step)

    def compute_initial_forces(self):
        self._advance(0, forces_only=True)
        self._forces_ready = True

    def run_steps(self, n_steps):
        """Advance n_steps; returns (status, particle) with status STATUS_DONE on success."""
        if not self._forces_ready:
            self.compute_initial_forces()
        remaining = int(n_steps)
        resume = False
        while remaining > 0 or resume:
            done, status, particle = self._advance(remaining, resume)
            self.step += done
            remaining -= done
            if status == STATUS_REBUILD:
                self.rebuild()
                resume = True
                continue
            if status != STATUS_DONE:
                return status, particle
            resume = False
        return STATUS_DONE, -1

    # ------------------------------------------------------------------ observables
    @property
    def tables(self):
        """The material-pair laws by name: views of the rows of ``laws`` (writing into one changes
        what the kernels see)."""
        return {k: self.laws[row] for row, k in enumerate(LAW_TABLE)}

    @property
    def time(self):
        return self.step * self.dt

    def kinetic_energies(self):
        """(translational, rotational) kinetic energy of the free particles (J)."""
        return kinetic_energies(self.mass, self.inertia, self.fixed, self.v, self.w)

    def kinetic_energy(self):
        """Translational kinetic energy of the free particles (J)."""
        return self.kinetic_energies()[0]

    def rotational_energy(self):
        """Rotational kinetic energy of the free particles (J)."""
        return self.kinetic_energies()[1]

    def n_contacts(self):
        return int(np.count_nonzero(self.pair_overlap > 0.0) + np.count_nonzero(self.wall_overlap > 0.0))

    def bond_loads(self):
        """(normal force (n,), shear force (n,3), twisting moment (n,), bending moment (n,3)) of
        every bond, SI, normal force positive in compression: copies of the block state."""
        return unpack_bond_state(self.bond_state, self.bond_i.shape[0])

    def n_intact_bonds(self):
        return int(np.count_nonzero(self.intact))

    def wall_forces(self):
        """(W,3) force of the particles on each wall at the last force evaluation."""
        return self.wall_total.copy()
