"""Neighbour search: a cell list feeding a Verlet (skin) pair list; cost linear in N.

Particles are binned into cubic cells of edge >= the largest cut-off (counting sort); each particle
is compared with the particles of its own and the 26 surrounding cells.  The list holds pairs
(i < j) whose centre distance is below ``radius_factor * (r_i + r_j) + extra`` and is kept sorted
by (i, j), so that contact history can be carried over to a rebuilt list by a linear merge.
"""

import numpy as np
from numba import njit


@njit(cache=True)
def build_pair_list(x, radius, radius_factor, extra):
    """Pairs (i<j) with |x_j - x_i| < radius_factor*(r_i + r_j) + extra.

    Returns (pair_i, pair_j, n_distance_checks); pairs sorted by (i, j).
    """
    n = x.shape[0]
    if n < 2:
        return np.zeros(0, np.int64), np.zeros(0, np.int64), 0
    r_max = 0.0
    lo = np.empty(3)
    hi = np.empty(3)
    for c in range(3):
        lo[c] = x[0, c]
        hi[c] = x[0, c]
    for p in range(n):
        if radius[p] > r_max:
            r_max = radius[p]
        for c in range(3):
            if x[p, c] < lo[c]:
                lo[c] = x[p, c]
            if x[p, c] > hi[c]:
                hi[c] = x[p, c]
    cell = 2.0 * radius_factor * r_max + extra
    # limit the number of cells to a few per particle (a far-flung particle must not blow the grid)
    max_cells = 4 * n + 64
    dims = np.empty(3, np.int64)
    while True:
        total = 1
        for c in range(3):
            dims[c] = max(1, int((hi[c] - lo[c]) / cell))
            total *= dims[c]
        if total <= max_cells:
            break
        cell *= 1.26
    # cells are at least `cell` wide: use dims cells spanning [lo, hi]
    width = np.empty(3)
    for c in range(3):
        width[c] = max((hi[c] - lo[c]) / dims[c], cell) if dims[c] > 1 else (hi[c] - lo[c]) + cell
    n_cells = dims[0] * dims[1] * dims[2]
    cell_of = np.empty(n, np.int64)
    count = np.zeros(n_cells + 1, np.int64)
    for p in range(n):
        cidx = 0
        for c in range(3):
            k = int((x[p, c] - lo[c]) / width[c])
            if k >= dims[c]:
                k = dims[c] - 1
            cidx = cidx * dims[c] + k
        cell_of[p] = cidx
        count[cidx + 1] += 1
    for cc in range(n_cells):
        count[cc + 1] += count[cc]
    start = count.copy()
    members = np.empty(n, np.int64)
    fill = count[:-1].copy()
    for p in range(n):
        members[fill[cell_of[p]]] = p
        fill[cell_of[p]] += 1
    # one pass in particle order, so each particle's pairs are contiguous; the buffers grow
    # by doubling (a first guess of 8 pairs per particle fits dense packings)
    n_checks = 0
    per = np.zeros(n + 1, np.int64)
    capacity = 8 * n
    pair_i = np.empty(capacity, np.int64)
    pair_j = np.empty(capacity, np.int64)
    m = 0
    for p in range(n):
        cp = cell_of[p]
        cz = cp % dims[2]
        cy = (cp // dims[2]) % dims[1]
        cx = cp // (dims[2] * dims[1])
        xp = x[p, 0]
        yp = x[p, 1]
        zp = x[p, 2]
        rp = radius[p]
        x0 = max(cx - 1, 0)
        x1 = min(cx + 2, dims[0])
        y0 = max(cy - 1, 0)
        y1 = min(cy + 2, dims[1])
        z0 = max(cz - 1, 0)
        z1 = min(cz + 2, dims[2])
        room = 0   # at most every particle of the 27 cells
        for ax in range(x0, x1):
            for ay in range(y0, y1):
                q = (ax * dims[1] + ay) * dims[2]
                room += start[q + z1] - start[q + z0]
        if m + room > capacity:
            capacity = max(2 * capacity, m + room)
            grown_i = np.empty(capacity, np.int64)
            grown_j = np.empty(capacity, np.int64)
            for e in range(m):   # (a loop, not a slice assignment: less to compile)
                grown_i[e] = pair_i[e]
                grown_j[e] = pair_j[e]
            pair_i = grown_i
            pair_j = grown_j
        for ax in range(x0, x1):
            for ay in range(y0, y1):
                q = (ax * dims[1] + ay) * dims[2]
                for e in range(start[q + z0], start[q + z1]):   # cells z0 .. z1-1 are contiguous
                    o = members[e]
                    if o <= p:
                        continue
                    n_checks += 1
                    dx = x[o, 0] - xp
                    dy = x[o, 1] - yp
                    dz = x[o, 2] - zp
                    cut = radius_factor * (rp + radius[o]) + extra
                    if dx * dx + dy * dy + dz * dz < cut * cut:
                        pair_i[m] = p
                        pair_j[m] = o
                        m += 1
        per[p + 1] = m
    pair_i = pair_i[:m].copy()
    pair_j = pair_j[:m].copy()
    # sort j within each i (short runs: insertion sort)
    for p in range(n):
        a = per[p]
        b = per[p + 1]
        for e in range(a + 1, b):
            val = pair_j[e]
            f = e - 1
            while f >= a and pair_j[f] > val:
                pair_j[f + 1] = pair_j[f]
                f -= 1
            pair_j[f + 1] = val
    return pair_i, pair_j, n_checks


@njit(cache=True)
def incident_lists(n, pair_i, pair_j):
    """CSR of the pairs touching each particle, in increasing pair index: (start[n+1], index).

    index holds k where the particle is pair k's i and -(k + 1) where it is its j, so that a
    gather knows the side without loading pair_i."""
    m = pair_i.shape[0]
    start = np.zeros(n + 1, np.int64)
    for k in range(m):
        start[pair_i[k] + 1] += 1
        start[pair_j[k] + 1] += 1
    for p in range(n):
        start[p + 1] += start[p]
    cursor = start[:-1].copy()
    index = np.empty(2 * m, np.int64)
    for k in range(m):
        index[cursor[pair_i[k]]] = k
        cursor[pair_i[k]] += 1
        index[cursor[pair_j[k]]] = -(k + 1)
        cursor[pair_j[k]] += 1
    return start, index


@njit(cache=True)
def item_chunks(item_i, item_j, n_particles, n_chunks):
    """Split items (pairs or bonds, sorted by i, i < j) into n_chunks chunks of consecutive
    particles with about equal numbers of items, for ``engine.pair_and_bond_forces``.

    Chunk t owns particles bounds[0, t] <= p < bounds[0, t + 1] and the items whose i it owns,
    bounds[1, t] <= k < bounds[1, t + 1].  Returns (bounds (2, n_chunks + 1) int64, cross): cross
    lists, in order, the items whose j lies in a later chunk than their i.
    """
    m = item_i.shape[0]
    before = np.zeros(n_particles + 1, np.int64)   # before[p]: items whose i is below p
    for k in range(m):
        if item_i[k] >= item_j[k] or (k > 0 and item_i[k] < item_i[k - 1]):
            raise ValueError("item_chunks: items must be sorted by i, with i < j")
        before[item_i[k] + 1] += 1
    for p in range(n_particles):
        before[p + 1] += before[p]
    bounds = np.empty((2, n_chunks + 1), np.int64)
    p = 0
    for t in range(n_chunks + 1):
        target = (t * m + n_chunks - 1) // n_chunks
        while p < n_particles and before[p] < target:
            p += 1
        bounds[0, t] = p
    bounds[0, 0] = 0
    bounds[0, n_chunks] = n_particles
    for t in range(n_chunks + 1):
        bounds[1, t] = before[bounds[0, t]]
    cross = np.empty(m, np.int64)
    n_cross = 0
    for t in range(n_chunks):
        for k in range(bounds[1, t], bounds[1, t + 1]):
            if item_j[k] >= bounds[0, t + 1]:
                cross[n_cross] = k
                n_cross += 1
    return bounds, cross[:n_cross].copy()


@njit(cache=True)
def carry_history(old_i, old_j, old_history, new_i, new_j):
    """History of the new (sorted) pair list, copied from the old (sorted) list by a linear merge."""
    m = new_i.shape[0]
    width = old_history.shape[1]
    out = np.zeros((m, width))
    a = 0
    n_old = old_i.shape[0]
    for k in range(m):
        while a < n_old and (old_i[a] < new_i[k] or (old_i[a] == new_i[k] and old_j[a] < new_j[k])):
            a += 1
        if a < n_old and old_i[a] == new_i[k] and old_j[a] == new_j[k]:
            for c in range(width):
                out[k, c] = old_history[a, c]
    return out


@njit(cache=True)
def max_displacement_squared(x, x_ref, shift):
    """Largest |x - x_ref - shift|^2 over the particles: the displacements since the last build
    less a common shift (3,).  The list stays valid while this is below (skin / 2)^2, for any
    shift: two particles then moved by at most the skin relative to each other."""
    best = 0.0
    for p in range(x.shape[0]):
        dx = x[p, 0] - x_ref[p, 0] - shift[0]
        dy = x[p, 1] - x_ref[p, 1] - shift[1]
        dz = x[p, 2] - x_ref[p, 2] - shift[2]
        d2 = dx * dx + dy * dy + dz * dz
        if d2 > best:
            best = d2
    return best


def brute_force_pairs(x, radius, radius_factor, extra):
    """O(N^2) reference for tests."""
    n = len(x)
    out = []
    for i in range(n):
        d = np.linalg.norm(x[i + 1:] - x[i], axis=1)
        cut = radius_factor * (radius[i] + radius[i + 1:]) + extra
        for j in np.nonzero(d < cut)[0]:
            out.append((i, i + 1 + j))
    return out


