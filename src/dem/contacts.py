"""Sphere-sphere contacts: the geometry and kinematics of a pair, its forces from the contact chain.

The forces come from :func:`dem.contact_model.contact_response`, the chain that wall contacts
(``walls.py``) use too: Hertz-Mindlin (no slip) with EDEM damping, Thornton's plastic law and
Kuwabara-Kono damping where the material pair sets them, and rolling friction.

``sphere_contact_forces`` loops over the candidate pairs of the neighbour list (in parallel) and
writes, per pair, the force on j and the torques on i and j; ``gather_pair_forces`` then sums them
per particle in a fixed order, so that the result does not depend on the number of threads.  The
engine instead adds each pair to its particles' sums as it is done (``pair_chunk``, in chunks of
particles, see ``engine.pair_and_bond_forces``), which gives the gather's numbers to the last bit.
"""
import math


from numba import njit, prange

from .contact_laws import rolling_friction_torque, rolling_resistance_moment
from .contact_model import ROLLING_IMPLICIT, contact_response, material_pair

# the column of the per-particle sums (engine.pair_and_bond_forces) that holds the pairs' implicit rolling
# resistance (columns 0-5: the pairs' force and torque, 6-11: the bonds')
ROLLING_COLUMN = 12


@njit(cache=True, inline="always")  # inlined: no per-call array refcounting
def pair_force(k, x, v, w, vp, wp, predicted, radius, mass, inv_mass, inertia, material, pair_i,
               pair_j, pair_bond, intact, history, laws, spring_limit, dt, store, force_j, torque_i,
               torque_j, rolling_out, overlap_out, normal_out):
    """Hertz-Mindlin force of candidate pair k (see :func:`sphere_contact_forces`).  predicted
    False: vp, wp equal v, w (``Simulation.damping_prediction`` 0, the default) and are not read.

    history[k]: tangential displacement (0-2), largest overlap (3; kept only where the pair has a
    yield pressure, the one law that reads it; see the README's issue-15 timings); laws: the
    stacked material-pair table (``contact_model.LAW_TABLE``).
    Returns (in contact, force on j (3), torque on i (3), torque on j (3), rolling resistance of i and
    of j), all 0 out of contact; the rolling resistances mu_r |F_n| l (N m) are non-zero only where the
    pair's rolling torque is implicit (``contact_model.ROLLING_IMPLICIT``: summed per particle and
    applied in its half kicks, not in the torques).
    The history, overlap_out[k] and normal_out[k] are always updated; force_j, torque_i,
    torque_j[k] and rolling_out[k] (i's and j's rolling resistance) only with store (otherwise, for a
    pair in contact, they are left stale: the caller uses the returned numbers)."""
    i = pair_i[k]
    j = pair_j[k]
    dx = x[j, 0] - x[i, 0]
    dy = x[j, 1] - x[i, 1]
    dz = x[j, 2] - x[i, 2]
    ri = radius[i]
    rj = radius[j]
    sum_r = ri + rj
    d2 = dx * dx + dy * dy + dz * dz
    d = 0.0
    overlap = 0.0
    if d2 < sum_r * sum_r and d2 != 0.0:
        d = math.sqrt(d2)
        overlap = sum_r - d
        b = pair_bond[k]
        if b >= 0 and intact[b] != 0:   # the bond alone carries the pair
            overlap = 0.0
    if overlap <= 0.0:
        # no contact.  Invariant: overlap_out[k] == 0 means every output and the history of k
        # are already 0 (zero-initialised, zeroed here, or carried so by Simulation.rebuild), so
        # an idle pair costs a few loads and no stores
        if overlap_out[k] != 0.0:
            history[k, 0] = 0.0
            history[k, 1] = 0.0
            history[k, 2] = 0.0
            history[k, 3] = 0.0
            store_item(k, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, force_j, torque_i, torque_j)
            rolling_out[k, 0] = 0.0
            rolling_out[k, 1] = 0.0
            overlap_out[k] = 0.0
            normal_out[k] = 0.0
        return False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
    nx = dx / d
    ny = dy / d
    nz = dz / d
    mi = material[i]
    mj = material[j]
    r_star = ri * rj / sum_r
    inv_sum = inv_mass[i] + inv_mass[j]
    if inv_sum > 0.0:
        m_star = 1.0 / inv_sum
    else:
        m_star = mass[i] * mass[j] / (mass[i] + mass[j])
    # lever arms from the centres to the contact point (middle of the overlap)
    li = ri - 0.5 * overlap
    lj = rj - 0.5 * overlap
    # relative velocity of j w.r.t. i at the contact point: v_j + w_j x (-lj n) - v_i - w_i x (li n)
    cx = -(lj * (w[j, 1] * nz - w[j, 2] * ny) + li * (w[i, 1] * nz - w[i, 2] * ny))
    cy = -(lj * (w[j, 2] * nx - w[j, 0] * nz) + li * (w[i, 2] * nx - w[i, 0] * nz))
    cz = -(lj * (w[j, 0] * ny - w[j, 1] * nx) + li * (w[i, 0] * ny - w[i, 1] * nx))
    vrx = v[j, 0] - v[i, 0] + cx
    vry = v[j, 1] - v[i, 1] + cy
    vrz = v[j, 2] - v[i, 2] + cz
    vn = vrx * nx + vry * ny + vrz * nz
    vtx = vrx - vn * nx
    vty = vry - vn * ny
    vtz = vrz - vn * nz
    # predicted end-of-step relative velocity (damping)
    if predicted:
        px = vp[j, 0] - vp[i, 0] - (lj * (wp[j, 1] * nz - wp[j, 2] * ny) + li * (wp[i, 1] * nz - wp[i, 2] * ny))
        py = vp[j, 1] - vp[i, 1] - (lj * (wp[j, 2] * nx - wp[j, 0] * nz) + li * (wp[i, 2] * nx - wp[i, 0] * nz))
        pz = vp[j, 2] - vp[i, 2] - (lj * (wp[j, 0] * ny - wp[j, 1] * nx) + li * (wp[i, 0] * ny - wp[i, 1] * nx))
        pn = px * nx + py * ny + pz * nz
    else:   # the same numbers, not computed twice
        px = vrx
        py = vry
        pz = vrz
        pn = vn
    youngs, shear, beta, mu_s, mu_r, p_y, a_kk, cap = material_pair(laws, mi, mj)
    fn, f_el, ftx, fty, ftz, hx, hy, hz, max_overlap = contact_response(
        nx, ny, nz, overlap, r_star, m_star, vtx, vty, vtz, px - pn * nx, py - pn * ny, pz - pn * nz,
        pn, history[k, 0], history[k, 1], history[k, 2], history[k, 3], youngs, shear, beta, mu_s,
        p_y, a_kk, spring_limit, dt)
    history[k, 0] = hx
    history[k, 1] = hy
    history[k, 2] = hz
    if p_y > 0.0:   # Thornton's largest overlap: only its law reads it
        history[k, 3] = max_overlap
    fjx = fn * nx + ftx
    fjy = fn * ny + fty
    fjz = fn * nz + ftz
    # torque on j: (-lj n) x Ft ; on i: (li n) x (-Ft)  (both equal -l (n x Ft))
    bx = ny * ftz - nz * fty
    by = nz * ftx - nx * ftz
    bz = nx * fty - ny * ftx
    if cap == ROLLING_IMPLICIT:   # summed per particle, applied in its half kicks
        res_i = rolling_resistance_moment(mu_r, f_el, li)
        res_j = rolling_resistance_moment(mu_r, f_el, lj)
        rix = riy = riz = rjx = rjy = rjz = 0.0
    else:   # per contact: capped at I |w| / dt (cap 1) or not (0)
        res_i = 0.0
        res_j = 0.0
        rix, riy, riz = rolling_friction_torque(w[i, 0], w[i, 1], w[i, 2], mu_r, f_el, li, inertia[i],
                                                dt * cap)
        rjx, rjy, rjz = rolling_friction_torque(w[j, 0], w[j, 1], w[j, 2], mu_r, f_el, lj, inertia[j],
                                                dt * cap)
    tix = -li * bx + rix
    tiy = -li * by + riy
    tiz = -li * bz + riz
    tjx = -lj * bx + rjx
    tjy = -lj * by + rjy
    tjz = -lj * bz + rjz
    if store:
        store_item(k, fjx, fjy, fjz, tix, tiy, tiz, tjx, tjy, tjz, force_j, torque_i, torque_j)
        rolling_out[k, 0] = res_i
        rolling_out[k, 1] = res_j
    overlap_out[k] = overlap
    normal_out[k] = fn
    return True, fjx, fjy, fjz, tix, tiy, tiz, tjx, tjy, tjz, res_i, res_j


@njit(cache=True, parallel=True)
def sphere_contact_forces(x, v, w, vp, wp, radius, mass, inv_mass, inertia, material, pair_i, pair_j,
                          pair_bond, intact, history, laws, spring_limit, dt, force_j, torque_i, torque_j,
                          rolling_out, overlap_out, normal_out):
    """Per-pair contact forces.  history[k]: the tangential displacement and largest overlap of pair k.

    v, w: mid-step velocities (they increment the tangential spring); vp, wp: velocities predicted
    at the end of the step, v + F_old dt / (2m), on which the damping acts (second-order accurate
    damping instead of the first-order error of damping the mid-step velocity)."""
    for k in prange(pair_i.shape[0]):
        pair_force(k, x, v, w, vp, wp, True, radius, mass, inv_mass, inertia, material, pair_i,
                   pair_j, pair_bond, intact, history, laws, spring_limit, dt, True, force_j,
                   torque_i, torque_j, rolling_out, overlap_out, normal_out)


@njit(cache=True, inline="always")
def store_item(k, fjx, fjy, fjz, tix, tiy, tiz, tjx, tjy, tjz, force_j, torque_i, torque_j):
    """Write an item's (pair's or bond's) outputs to row k: force on j, torques on i and j."""
    force_j[k, 0] = fjx
    force_j[k, 1] = fjy
    force_j[k, 2] = fjz
    torque_i[k, 0] = tix
    torque_i[k, 1] = tiy
    torque_i[k, 2] = tiz
    torque_j[k, 0] = tjx
    torque_j[k, 1] = tjy
    torque_j[k, 2] = tjz


@njit(cache=True, inline="always")
def scatter_i(i, col, fjx, fjy, fjz, tix, tiy, tiz, sums):
    """Add an item's (pair's or bond's) share of its particle i to i's running sums: minus the
    force on j, and the torque on i (columns col..col+2 the force, col+3..col+5 the torque)."""
    sums[i, col] -= fjx
    sums[i, col + 1] -= fjy
    sums[i, col + 2] -= fjz
    sums[i, col + 3] += tix
    sums[i, col + 4] += tiy
    sums[i, col + 5] += tiz


@njit(cache=True, inline="always")
def scatter_j(j, col, fjx, fjy, fjz, tjx, tjy, tjz, sums):
    """Add an item's share of its particle j to j's running sums: the force and torque on j."""
    sums[j, col] += fjx
    sums[j, col + 1] += fjy
    sums[j, col + 2] += fjz
    sums[j, col + 3] += tjx
    sums[j, col + 4] += tjy
    sums[j, col + 5] += tjz


@njit(cache=True, inline="always")
def scatter_item(i, j, col, fjx, fjy, fjz, tix, tiy, tiz, tjx, tjy, tjz, sums):
    """:func:`scatter_i` and :func:`scatter_j` of one item.  Done item by item in item order into
    sums that start at 0, this is :func:`gather_particle`'s arithmetic, operation for
    operation: the same numbers to the last bit."""
    scatter_i(i, col, fjx, fjy, fjz, tix, tiy, tiz, sums)
    scatter_j(j, col, fjx, fjy, fjz, tjx, tjy, tjz, sums)


@njit(cache=True, inline="always")  # inlined: no per-call array refcounting
def gather_particle(p, incident_start, incident_pair, active, force_j, torque_i, torque_j, force,
                    torque, rolling_items, rolling_resistance):
    """Add particle p's per-item (pair or bond) results to force[p], torque[p] in its fixed order
    (incident_pair from ``neighbours.incident_lists``: k where p is item k's i, -(k + 1) where p
    is its j).

    Items with active[k] == 0 are skipped: their outputs are 0 by construction (a pair out of
    contact, active = its overlap, see :func:`pair_force`), so the sums are those over all
    items, in the same order, without the loads.  active None: no test (bonds, nearly all
    intact; a broken bond's outputs are 0 as well).  rolling_items (per item: i's and j's rolling
    resistance, :func:`pair_force`) and rolling_resistance (per particle) None for bonds; for pairs
    the non-zero resistances are added to rolling_resistance[p]."""
    rr = 0.0
    fx = 0.0
    fy = 0.0
    fz = 0.0
    tx = 0.0
    ty = 0.0
    tz = 0.0
    for e in range(incident_start[p], incident_start[p + 1]):
        k = incident_pair[e]
        if k >= 0:   # p is the pair's i
            if active is not None and active[k] == 0:
                continue
            fx -= force_j[k, 0]
            fy -= force_j[k, 1]
            fz -= force_j[k, 2]
            tx += torque_i[k, 0]
            ty += torque_i[k, 1]
            tz += torque_i[k, 2]
            if rolling_items is not None and rolling_items[k, 0] != 0.0:
                rr += rolling_items[k, 0]
        else:        # p is its j: k = -(pair + 1)
            k = -k - 1
            if active is not None and active[k] == 0:
                continue
            fx += force_j[k, 0]
            fy += force_j[k, 1]
            fz += force_j[k, 2]
            tx += torque_j[k, 0]
            ty += torque_j[k, 1]
            tz += torque_j[k, 2]
            if rolling_items is not None and rolling_items[k, 1] != 0.0:
                rr += rolling_items[k, 1]
    if rolling_resistance is not None and rr != 0.0:
        rolling_resistance[p] += rr
    force[p, 0] += fx
    force[p, 1] += fy
    force[p, 2] += fz
    torque[p, 0] += tx
    torque[p, 1] += ty
    torque[p, 2] += tz


@njit(cache=True, inline="always")
def gather_earlier_chunks(p, first_item, incident_start, incident_pair, active, force_j, torque_j,
                          rolling_items, col, sums):
    """Add to sums[p] (columns col..col+5) the shares of particle p in the items before
    first_item, the first item of p's chunk: p is their j (items sorted by i, i < j), and they
    come first in p's incident list, which is in item order.  active as in
    :func:`gather_particle`; rolling_items (pairs: j's rolling resistance in column 1) or None
    (bonds): a non-zero resistance goes to sums[p, ROLLING_COLUMN]."""
    for e in range(incident_start[p], incident_start[p + 1]):
        k = -incident_pair[e] - 1
        if k < 0 or k >= first_item:   # p is the item's i, or the item is of p's chunk
            break
        if active is not None and active[k] == 0:
            continue
        scatter_j(p, col, force_j[k, 0], force_j[k, 1], force_j[k, 2], torque_j[k, 0],
                  torque_j[k, 1], torque_j[k, 2], sums)
        if rolling_items is not None and rolling_items[k, 1] != 0.0:
            sums[p, ROLLING_COLUMN] += rolling_items[k, 1]


@njit(cache=True, parallel=True, error_model="numpy")   # parallel: see dem/__init__.py
def pair_chunk(p_lo, p_hi, k_lo, k_hi, listed, x, v, w, vp, wp, predicted, radius, mass, inv_mass,
               inertia, material, pair_i, pair_j, pair_bond, intact, incident_start, incident_pair, todo,
               history, laws, spring_limit, dt, force_j, torque_i, torque_j, rolling_out, overlap_out,
               normal_out, sums):
    """The pairs of one chunk (particles p_lo <= p < p_hi, pairs k_lo <= k < k_hi, see
    ``engine.pair_and_bond_forces``) into the chunk's particles' sums (columns 0-5): first the
    shares of the earlier chunks' pairs, then the chunk's pairs in order, each added as it is
    done; a pair whose j is beyond p_hi was done beforehand and only its i's share is added.

    listed True: instead, the pairs incident_pair[e] for k_lo <= e < k_hi (there a list of pair
    indices) are only done, with their per-pair outputs (p_lo = p_hi; nothing is added to sums).
    One function for both, so that pair_force is compiled once.  todo: int64 scratch with a slot
    per pair (chunks use disjoint slots; unused when listed)."""
    for p in range(p_lo, p_hi if k_lo > 0 else p_lo):   # the first chunk has no earlier items
        gather_earlier_chunks(p, k_lo, incident_start, incident_pair, overlap_out, force_j,
                              torque_j, rolling_out, 0, sums)
    # chunk: (a) a branch-free pre-pass lists in todo[k_lo:] (scratch, one slot per pair) the
    # pairs that may touch, were touching at the last evaluation (to be zeroed if they left) or
    # were done beforehand and touch; (b) those are done in order.  listed: the pairs
    # incident_pair[k_lo:k_hi].  One loop calls pair_force (compiled once).
    e_hi = k_hi
    if not listed:
        e_hi = k_lo
        for k in range(k_lo, k_hi):
            i = pair_i[k]
            j = pair_j[k]
            dx = x[j, 0] - x[i, 0]
            dy = x[j, 1] - x[i, 1]
            dz = x[j, 2] - x[i, 2]
            sum_r = radius[i] + radius[j]
            near = dx * dx + dy * dy + dz * dz < sum_r * sum_r
            todo[e_hi] = k
            e_hi += (near and j < p_hi) or overlap_out[k] != 0.0
    listing = incident_pair if listed else todo
    for e in range(k_lo, e_hi):
        k = listing[e]
        j = pair_j[k]
        if listed or j < p_hi:   # listed: stored, nothing added; else added, not stored
            (touching, fjx, fjy, fjz, tix, tiy, tiz, tjx, tjy, tjz, res_i, res_j) = pair_force(
                k, x, v, w, vp, wp, predicted, radius, mass, inv_mass, inertia, material, pair_i,
                pair_j, pair_bond, intact, history, laws, spring_limit, dt, listed, force_j,
                torque_i, torque_j, rolling_out, overlap_out, normal_out)
            if touching and not listed:
                scatter_item(pair_i[k], j, 0, fjx, fjy, fjz, tix, tiy, tiz, tjx, tjy, tjz, sums)
                if res_i != 0.0 or res_j != 0.0:   # the implicit rolling resistance (0 otherwise)
                    sums[pair_i[k], ROLLING_COLUMN] += res_i
                    sums[j, ROLLING_COLUMN] += res_j
        else:   # done beforehand, j in a later chunk, touching: i's share only
            scatter_i(pair_i[k], 0, force_j[k, 0], force_j[k, 1], force_j[k, 2], torque_i[k, 0],
                      torque_i[k, 1], torque_i[k, 2], sums)
            if rolling_out[k, 0] != 0.0:
                sums[pair_i[k], ROLLING_COLUMN] += rolling_out[k, 0]


@njit(cache=True, parallel=True)
def gather_pair_forces(incident_start, incident_pair, overlap, force_j, torque_i, torque_j, force,
                       torque, rolling_items=None, rolling_resistance=None):
    """Add the per-pair results to the particles, each particle in its own fixed pair order (with
    rolling_items and rolling_resistance, also the implicit rolling resistances)."""
    n = incident_start.shape[0] - 1
    for p in prange(n):
        gather_particle(p, incident_start, incident_pair, overlap, force_j, torque_i, torque_j, force,
                        torque, rolling_items, rolling_resistance)
