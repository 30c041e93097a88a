"""Parallel bonds (Potyondy & Cundall 2004), as in EDEM's "Hertz-Mindlin with bonding".

A bond is a disc of radius R_B (area A = pi R_B^2, polar moment J = pi R_B^4 / 2) between the
contact points of two spheres, stress-free when formed.  Per step, with the relative velocity v of j
w.r.t. i at the bond point and the relative angular velocity w = w_j - w_i, split into normal (n:
from i to j) and tangential parts:

    dFn = -vn Sn A dt     dFt = -vt St A dt     dMn = -wn St J dt     dMt = -wt Sn (J/2) dt

Sign convention: ``normal_force`` is the force on j along n, positive in compression (pushing j
away from i) and negative in tension; force on j = Fn n + Ft, on i the opposite; moment on j =
Mn n + Mt (plus the lever-arm moment of Ft), on i the opposite.  The stored shear force and
bending moment are kept in the rotating bond frame: each step they are projected onto the new
tangent plane (length kept) and turned about n by the mean spin of the two particles.

Optionally (beyond EDEM's documented model) a bond yields in compression: its normal force
stops at the yield force sigma_y A (``compressive_strength`` sigma_y, inf = off) and, the
increments being elastic, unloads from there with the elastic stiffness, so that a yielded bond
keeps a permanent set and the loop between loading and unloading is the energy it dissipated.

Optionally too, the normal force is hysteretic in compression (``unloading_stiffness_ratio`` u,
1 = off; Walton and Braun's linear loading and unloading, here in a bond): a bond loads along
the line of S_n A, unloads and reloads along lines of u S_n A (and is that stiff in tension),
and keeps the permanent set (1 - 1/u) of its largest compression, so that each loading to a
new largest compression dissipates the share 1 - 1/u of the work done on it.  The set is one
more state per bond, kept in force units (u S_n A times the set, ``P``): the loading line's
force at the set is P / (u - 1), and an elastic trial above it returns to it by moving the
share (1 - 1/u) of the excess into P.  With both, the plateau sigma_y A caps the force too.

The bond breaks, for good, when
    sigma = -Fn/A + 2 |Mt| R_B / J  > normal_strength   (tensile stress at the disc edge), or
    tau   =  |Ft|/A +  |Mn| R_B / J > shear_strength.
"""
import math
from typing import NamedTuple

import numpy as np
from numba import njit, prange

from .contacts import gather_earlier_chunks, scatter_i, scatter_item, scatter_j, store_item


class BondLaw(NamedTuple):
    """The bonds' law (SI), the one parameter set from the scenario to the kernels (numba takes it as one
    argument): normal and shear stiffness per unit area (Pa/m), the disc radius R_B (m), normal and shear
    strength (Pa); beyond EDEM's documented model, the compressive strength at which the normal force stops
    growing (Pa; inf: off) and the hysteretic normal force's unloading stiffness over its loading one
    (u >= 1; 1: off)."""
    normal_stiffness: float
    shear_stiffness: float
    radius: float
    normal_strength: float = math.inf
    shear_strength: float = math.inf
    compressive_strength: float = math.inf
    unloading_stiffness_ratio: float = 1.0

    @classmethod
    def of(cls, **values):
        """A law from keyword values, each made a float (one compiled kernel for every law)."""
        return cls(**{k: float(v) for k, v in values.items()})


@njit(cache=True)
def bond_section(bond_radius):
    """Cross-section area A = pi R_B^2 and polar moment J = pi R_B^4 / 2."""
    area = math.pi * bond_radius * bond_radius
    return area, 0.5 * math.pi * bond_radius ** 4


@njit(cache=True, inline="always")
def edge_stresses(normal_force, shear_magnitude, twisting_magnitude, bending_magnitude, inv_area,
                  edge_bend, edge_twist):
    """(sigma, tau) at the disc edge from the factors of :func:`bond_constants`; sigma is
    tensile-positive: sigma = -Fn/A + |Mt| 2 R_B/J, tau = |Ft|/A + |Mn| R_B/J."""
    return (-normal_force * inv_area + bending_magnitude * edge_bend,
            shear_magnitude * inv_area + twisting_magnitude * edge_twist)


@njit(cache=True)
def bond_stresses(normal_force, shear_magnitude, twisting_magnitude, bending_magnitude, bond_radius):
    """(sigma, tau) at the disc edge of a bond of radius bond_radius; sigma is tensile-positive."""
    area, polar = bond_section(bond_radius)
    return edge_stresses(normal_force, shear_magnitude, twisting_magnitude, bending_magnitude,
                         1.0 / area, 2.0 * bond_radius / polar, bond_radius / polar)


@njit(cache=True, inline="always")
def bond_constants(normal_stiffness, shear_stiffness, bond_radius, dt):
    """Per-step increments kn = Sn A dt, kt = St A dt, k_twist = St J dt, k_bend = Sn J/2 dt and the
    stress factors 1/A, 2 R_B/J (bending) and R_B/J (twisting) of :func:`bond_update`."""
    area, polar = bond_section(bond_radius)
    return (normal_stiffness * area * dt, shear_stiffness * area * dt, shear_stiffness * polar * dt,
            normal_stiffness * 0.5 * polar * dt, 1.0 / area, 2.0 * bond_radius / polar,
            bond_radius / polar)


@njit(cache=True, inline="always")
def bond_yield_force(compressive_strength, inv_area):
    """The compressive normal force (N) at which a bond yields: its compressive strength (Pa) times its
    area, from the 1/A of :func:`bond_constants` (inf: never)."""
    return compressive_strength / inv_area


@njit(cache=True, inline="always")
def bond_block_count(n_bonds):
    """Number of :func:`bond_block` blocks covering n_bonds bonds."""
    return (n_bonds + 63) // 64


def bond_state_array(n_bonds):
    """Zeroed bond state in blocks of 64 bonds: state[b // 64, f, b % 64] with rows f = normal
    force, shear force (3), twisting moment, bending moment (3), and the permanent set of the
    normal force in force units (u S_n A times the set; 0 unless the bond yields or its unloading
    stiffness ratio u exceeds 1) (see :func:`bond_block`)."""
    return np.zeros((bond_block_count(n_bonds), 9, 64))


def _flat_bond_state(state, n_bonds):
    """The state as one row of its 9 fields per bond (a copy)."""
    return state.transpose(0, 2, 1).reshape(-1, 9)[:n_bonds]


def unpack_bond_state(state, n_bonds):
    """(normal_force (n,), shear_force (n,3), twisting_moment (n,), bending_moment (n,3)) copies."""
    flat = _flat_bond_state(state, n_bonds)
    return flat[:, 0].copy(), flat[:, 1:4].copy(), flat[:, 4].copy(), flat[:, 5:8].copy()


def bond_permanent_set_force(state, n_bonds):
    """The permanent set of each bond's hysteretic normal force, in force units (row 8), a copy."""
    return _flat_bond_state(state, n_bonds)[:, 8].copy()


def pack_bond_state(normal_force, shear_force, twisting_moment, bending_moment, permanent_set_force=None):
    """Inverse of :func:`unpack_bond_state` (the permanent set 0 unless given)."""
    n = len(normal_force)
    state = bond_state_array(n)
    flat = np.zeros((state.shape[0] * 64, 9))
    flat[:n, 0] = normal_force
    flat[:n, 1:4] = shear_force
    flat[:n, 4] = twisting_moment
    flat[:n, 5:8] = bending_moment
    if permanent_set_force is not None:
        flat[:n, 8] = permanent_set_force
    state[:] = flat.reshape(-1, 64, 9).transpose(0, 2, 1)
    return state


@njit(cache=True, inline="always", error_model="numpy")
def _tangent_part(ux, uy, uz, nx, ny, nz):
    """(u minus its part along n, e = (normal part / tangential part)^2; 0 when nothing is left)."""
    un = ux * nx + uy * ny + uz * nz
    ux -= un * nx
    uy -= un * ny
    uz -= un * nz
    t2 = ux * ux + uy * uy + uz * uz
    e = un * un / t2 if t2 > 0.0 else 0.0
    return ux, uy, uz, e


@njit(cache=True, inline="always", error_model="numpy")
def bond_update(dx, dy, dz, ri, rj, dvx, dvy, dvz, wix, wiy, wiz, wjx, wjy, wjz,
                fn, fsx, fsy, fsz, mn, mbx, mby, mbz, plastic, kn, kt, k_twist, k_bend, compression,
                dt, exact):
    """One step of one bond from plain numbers (SI): centre distance (dx, dy, dz) from i to j,
    radii, v_j - v_i, w_i, w_j and the stored normal force fn, shear force fs, twisting moment mn
    and bending moment mb, and the permanent set ``plastic`` of the hysteretic normal force (force
    units: u S_n A times the set; it grows on the loading line and at the plateau, and is read only
    when the unloading ratio u > 1); kn is the loading increment
    S_n A dt; ``compression`` = (yield_force sigma_y A, inf: off; unloading_ratio u, 1: off), one
    tuple so that a call passes at most 30 arguments (more, and Python calls with a packed tuple,
    which numba cannot inline).

    The stored vectors are carried with the bond frame: projected onto the new tangent plane,
    rescaled to their old length by sqrt(1 + e), then turned about n by the mean spin times dt.
    sqrt(1 + e) and the turn's cos/sin use their series when e < 1e-4 and |twist| < 1e-3 (error
    below 5e-14 relative, i.e. within round-off); otherwise ``exact`` evaluates them in full and
    ``series_ok`` comes back False (``exact`` False: the series regardless, for the vectorised
    path, whose bond is then redone by the exact kernel).

    Returns (fn, fsx, fsy, fsz, mn, mbx, mby, mbz, plastic, force on j (3), torque on i (3),
    torque on j (3), series_ok).
    """
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    inv_d = 1.0 / d
    nx = dx * inv_d
    ny = dy * inv_d
    nz = dz * inv_d
    li = 0.5 * (d + ri - rj)  # centre of i to the bond point (middle of the gap/overlap)
    lj = d - li
    twist = 0.5 * ((wix + wjx) * nx + (wiy + wjy) * ny + (wiz + wjz) * nz) * dt
    fsx, fsy, fsz, e_f = _tangent_part(fsx, fsy, fsz, nx, ny, nz)
    mbx, mby, mbz, e_m = _tangent_part(mbx, mby, mbz, nx, ny, nz)
    series_ok = abs(twist) < 1.0e-3 and e_f < 1.0e-4 and e_m < 1.0e-4
    if exact and not series_ok:
        cos_t = math.cos(twist)
        sin_t = math.sin(twist)
        s_f = math.sqrt(1.0 + e_f)
        s_m = math.sqrt(1.0 + e_m)
    else:
        t2 = twist * twist
        cos_t = 1.0 - 0.5 * t2 * (1.0 - t2 * (1.0 / 12.0))
        sin_t = twist * (1.0 - t2 * (1.0 / 6.0))
        s_f = 1.0 + e_f * (0.5 - e_f * (0.125 - e_f * 0.0625))
        s_m = 1.0 + e_m * (0.5 - e_m * (0.125 - e_m * 0.0625))
    fsx *= s_f
    fsy *= s_f
    fsz *= s_f
    mbx *= s_m
    mby *= s_m
    mbz *= s_m
    cx = ny * fsz - nz * fsy
    cy = nz * fsx - nx * fsz
    cz = nx * fsy - ny * fsx
    fsx, fsy, fsz = fsx * cos_t + cx * sin_t, fsy * cos_t + cy * sin_t, fsz * cos_t + cz * sin_t
    cx = ny * mbz - nz * mby
    cy = nz * mbx - nx * mbz
    cz = nx * mby - ny * mbx
    mbx, mby, mbz = mbx * cos_t + cx * sin_t, mby * cos_t + cy * sin_t, mbz * cos_t + cz * sin_t
    # relative velocity of j w.r.t. i at the bond point
    vrx = dvx - (lj * (wjy * nz - wjz * ny) + li * (wiy * nz - wiz * ny))
    vry = dvy - (lj * (wjz * nx - wjx * nz) + li * (wiz * nx - wix * nz))
    vrz = dvz - (lj * (wjx * ny - wjy * nx) + li * (wix * ny - wiy * nx))
    vn = vrx * nx + vry * ny + vrz * nz
    wrx = wjx - wix
    wry = wjy - wiy
    wrz = wjz - wiz
    wn = wrx * nx + wry * ny + wrz * nz
    yield_force, unloading_ratio = compression
    if unloading_ratio > 1.0:   # hysteresis in compression: loads at kn, unloads at u kn (1: off)
        fn = fn - unloading_ratio * kn * vn   # elastic trial, on the unloading line
        envelope = plastic / (unloading_ratio - 1.0)   # the loading line's force at this set
        if fn > envelope:   # on the loading line: the set grows
            flow = (fn - envelope) * (1.0 - 1.0 / unloading_ratio)
            fn -= flow
            plastic += flow
    else:
        fn = fn - kn * vn
    if fn > yield_force:   # yields in compression: the force stays at its limit (inf: off), the set grows
        plastic += fn - yield_force
        fn = yield_force
    fsx -= kt * (vrx - vn * nx)
    fsy -= kt * (vry - vn * ny)
    fsz -= kt * (vrz - vn * nz)
    mn = mn - k_twist * wn
    mbx -= k_bend * (wrx - wn * nx)
    mby -= k_bend * (wry - wn * ny)
    mbz -= k_bend * (wrz - wn * nz)
    # lever-arm moment of the shear force: on j (-lj n) x Fs, on i (li n) x (-Fs)
    bx = ny * fsz - nz * fsy
    by = nz * fsx - nx * fsz
    bz = nx * fsy - ny * fsx
    mx = mn * nx + mbx
    my = mn * ny + mby
    mz = mn * nz + mbz
    return (fn, fsx, fsy, fsz, mn, mbx, mby, mbz, plastic,
            fn * nx + fsx, fn * ny + fsy, fn * nz + fsz,
            -mx - li * bx, -my - li * by, -mz - li * bz,
            mx - lj * bx, my - lj * by, mz - lj * bz, series_ok)


@njit(cache=True, inline="always", error_model="numpy")  # inlined: no per-call array refcounting
def bond_force(b, x, v, w, radius, bond_i, bond_j, intact, state, kn, kt, k_twist, k_bend,
               inv_area, edge_bend, edge_twist, normal_strength, shear_strength, yield_force, unloading_ratio, dt,
               step, broken_at,
               force_j, torque_i, torque_j):
    """Update bond b by one step, exactly (the reference kernel; see :func:`bond_update` and
    :func:`bond_constants`), and break it when an edge stress exceeds its strength."""
    if intact[b] == 0:
        store_item(b, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, force_j, torque_i, torque_j)
        return
    i = bond_i[b]
    j = bond_j[b]
    blk = b // 64
    q = b % 64
    (fn, fsx, fsy, fsz, mn, mbx, mby, mbz, plastic, fjx, fjy, fjz, tix, tiy, tiz, tjx, tjy, tjz,
     _) = bond_update(x[j, 0] - x[i, 0], x[j, 1] - x[i, 1], x[j, 2] - x[i, 2], radius[i], radius[j],
                      v[j, 0] - v[i, 0], v[j, 1] - v[i, 1], v[j, 2] - v[i, 2],
                      w[i, 0], w[i, 1], w[i, 2], w[j, 0], w[j, 1], w[j, 2],
                      state[blk, 0, q], state[blk, 1, q], state[blk, 2, q], state[blk, 3, q],
                      state[blk, 4, q], state[blk, 5, q], state[blk, 6, q], state[blk, 7, q],
                      state[blk, 8, q], kn, kt, k_twist, k_bend, (yield_force, unloading_ratio), dt, True)
    sigma, tau = edge_stresses(fn, math.sqrt(fsx * fsx + fsy * fsy + fsz * fsz), abs(mn),
                               math.sqrt(mbx * mbx + mby * mby + mbz * mbz), inv_area, edge_bend,
                               edge_twist)
    if sigma > normal_strength or tau > shear_strength:
        intact[b] = 0
        broken_at[b] = step
        for f in range(9):
            state[blk, f, q] = 0.0
        store_item(b, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, force_j, torque_i, torque_j)
        return
    state[blk, 0, q] = fn
    state[blk, 1, q] = fsx
    state[blk, 2, q] = fsy
    state[blk, 3, q] = fsz
    state[blk, 4, q] = mn
    state[blk, 5, q] = mbx
    state[blk, 6, q] = mby
    state[blk, 7, q] = mbz
    state[blk, 8, q] = plastic
    store_item(b, fjx, fjy, fjz, tix, tiy, tiz, tjx, tjy, tjz, force_j, torque_i, torque_j)


@njit(cache=True, parallel=True, error_model="numpy")   # parallel: see dem/__init__.py
def bond_run(lo, hi, listed, use_list, p_hi, to_sums, x, v, w, radius, bond_i, bond_j, intact,
             state, kn, kt, k_twist, k_bend, inv_area, edge_bend, edge_twist, normal_strength,
             shear_strength, yield_force, unloading_ratio, dt, step, broken_at, force_j, torque_i, torque_j, sums):
    """The bonds b = listed[e] (use_list) or b = e, lo <= e < hi, one by one by the exact kernel
    :func:`bond_force`, except those with bond_j[b] >= p_hi (done beforehand); with to_sums each
    is then added to sums (:func:`bond_to_sums`).  For the few bonds not done in whole blocks:
    one compiled copy of bond_force for all of them, called once per run of bonds."""
    for e in range(lo, hi):
        b = listed[e] if use_list else e
        if bond_j[b] < p_hi:
            bond_force(b, x, v, w, radius, bond_i, bond_j, intact, state, kn, kt, k_twist, k_bend,
                       inv_area, edge_bend, edge_twist, normal_strength, shear_strength,
                       yield_force, unloading_ratio, dt, step,
                       broken_at, force_j, torque_i, torque_j)
        if to_sums:
            bond_to_sums(b, p_hi, bond_i, bond_j, force_j, torque_i, torque_j, sums)


@njit(cache=True, inline="always", error_model="numpy")  # inlined into the parallel loop
def bond_block(block, p_hi, x, v, w, radius, bond_i, bond_j, intact, state, kn, kt, k_twist,
               k_bend, inv_area, edge_bend, edge_twist, normal_strength, shear_strength,
               yield_force, unloading_ratio, dt, step,
               broken_at, force_j, torque_i, torque_j, sums):
    """Bonds 64 block .. 64 block + 63 by one step, with the result of :func:`bond_force` to the
    last bit, about twice as fast.

    The per-bond arithmetic is latency-bound when done bond by bond; here it runs as three loops
    over a block: (A) gather each bond's particle data and state into the rows of a small
    scratch array, (B) :func:`bond_update` (series forms) and upper bounds of the edge stresses
    over contiguous rows, which the compiler vectorises, (C) write the results back, except for
    the bonds that are broken, may break (a bound reaches a strength: |u|_1 >= |u|) or need the
    exact forms, which :func:`bond_force` redoes from their untouched state.  The block length
    64 is a literal on purpose: with the scratch shape known at compile time the compiler can
    prove the rows disjoint, and vectorises loop B (a run-time length stops it; so does a loop C
    that starts anywhere but at the block's first bond, which is why a block is done whole).

    sums None: the results go to force_j, torque_i, torque_j (row b); p_hi must exceed every
    bond_j.  Otherwise they are added to the particles' rows of sums (:func:`bond_to_sums`) bond
    by bond in order, and a bond with bond_j[b] >= p_hi (its j in a later chunk, see
    ``engine.pair_and_bond_forces``) was done beforehand: its new state is kept and only its i's
    share is added, from its outputs.
    """
    n_bonds = bond_i.shape[0]
    n_particles = x.shape[0]
    b0 = 64 * block
    m = min(64, n_bonds - b0)
    off = m < 0   # False as a run-time value (a literal would compile bond_run once more)
    s = np.empty((32, 64))
    for k in range(m):   # A
        b = b0 + k
        i = bond_i[b]
        j = bond_j[b]
        for c in range(3):
            s[c, k] = x[j, c] - x[i, c]
            s[5 + c, k] = v[j, c] - v[i, c]
            s[8 + c, k] = w[i, c]
            s[11 + c, k] = w[j, c]
        s[3, k] = radius[i]
        s[4, k] = radius[j]
    for k in range(m, 64):   # the rest of a last, short block: a harmless dummy bond
        for f in range(14):
            s[f, k] = 0.0
        s[0, k] = 1.0
    for f in range(9):       # the block's state, row by row (its unused tail is 0)
        for k in range(64):
            s[14 + f, k] = state[block, f, k]
    for k in range(64):      # B
        (fn, fsx, fsy, fsz, mn, mbx, mby, mbz, plastic, fjx, fjy, fjz, tix, tiy, tiz, tjx, tjy, tjz,
         series_ok) = bond_update(s[0, k], s[1, k], s[2, k], s[3, k], s[4, k], s[5, k], s[6, k],
                                  s[7, k], s[8, k], s[9, k], s[10, k], s[11, k], s[12, k], s[13, k],
                                  s[14, k], s[15, k], s[16, k], s[17, k], s[18, k], s[19, k],
                                  s[20, k], s[21, k], s[22, k], kn, kt, k_twist, k_bend, (yield_force, unloading_ratio), dt, False)
        sigma_bound, tau_bound = edge_stresses(fn, abs(fsx) + abs(fsy) + abs(fsz), abs(mn),
                                               abs(mbx) + abs(mby) + abs(mbz), inv_area,
                                               edge_bend, edge_twist)
        exact = sigma_bound > normal_strength or tau_bound > shear_strength or not series_ok
        s[0, k] = 1.0 if exact else 0.0
        s[1, k] = fn
        s[2, k] = fsx
        s[3, k] = fsy
        s[4, k] = fsz
        s[5, k] = mn
        s[6, k] = mbx
        s[7, k] = mby
        s[8, k] = mbz
        s[9, k] = plastic
        s[23, k] = fjx
        s[24, k] = fjy
        s[25, k] = fjz
        s[26, k] = tix
        s[27, k] = tiy
        s[28, k] = tiz
        s[29, k] = tjx
        s[30, k] = tjy
        s[31, k] = tjz
    for f in range(9):       # C: the new state, row by row
        for k in range(m):
            state[block, f, k] = s[1 + f, k]
    for k in range(m):
        b = b0 + k
        if sums is not None and bond_j[b] >= p_hi:   # done beforehand: keep its new state
            for f in range(9):
                state[block, f, k] = s[14 + f, k]
            bond_to_sums(b, p_hi, bond_i, bond_j, force_j, torque_i, torque_j, sums)
            continue
        if s[0, k] != 0.0 or intact[b] == 0:
            for f in range(9):   # back to the old state, for the exact kernel
                state[block, f, k] = s[14 + f, k]
            bond_run(b, b + 1, bond_i, off, n_particles, off, x, v, w, radius, bond_i,
                     bond_j, intact, state, kn, kt, k_twist, k_bend, inv_area, edge_bend,
                     edge_twist, normal_strength, shear_strength, yield_force, unloading_ratio, dt, step, broken_at, force_j,
                     torque_i, torque_j, force_j)   # (the last: an unused stand-in for sums)
            if sums is not None:
                bond_to_sums(b, p_hi, bond_i, bond_j, force_j, torque_i, torque_j, sums)
            continue
        if sums is not None:
            scatter_item(bond_i[b], bond_j[b], 6, s[23, k], s[24, k], s[25, k], s[26, k], s[27, k],
                         s[28, k], s[29, k], s[30, k], s[31, k], sums)
            continue
        for c in range(3):
            force_j[b, c] = s[23 + c, k]
            torque_i[b, c] = s[26 + c, k]
            torque_j[b, c] = s[29 + c, k]


@njit(cache=True, inline="always")
def bond_to_sums(b, p_hi, bond_i, bond_j, force_j, torque_i, torque_j, sums):
    """Add bond b's outputs to its particles' sums (columns 6-8 the force, 9-11 the torque); only
    to i's when j >= p_hi (j in a later chunk, which gathers its share itself)."""
    scatter_i(bond_i[b], 6, force_j[b, 0], force_j[b, 1], force_j[b, 2], torque_i[b, 0],
              torque_i[b, 1], torque_i[b, 2], sums)
    j = bond_j[b]
    if j < p_hi:
        scatter_j(j, 6, force_j[b, 0], force_j[b, 1], force_j[b, 2], torque_j[b, 0],
                  torque_j[b, 1], torque_j[b, 2], sums)


@njit(cache=True, parallel=True, error_model="numpy")   # parallel: see dem/__init__.py
def bond_chunk(p_lo, p_hi, lo, hi, x, v, w, radius, bond_i, bond_j, incident_start, incident_pair,
               intact, state, kn, kt, k_twist, k_bend, inv_area, edge_bend, edge_twist,
               normal_strength, shear_strength, yield_force, unloading_ratio, dt, step, broken_at, force_j, torque_i, torque_j,
               sums):
    """The bonds of one chunk (particles p_lo <= p < p_hi, bonds lo <= b < hi, see
    ``engine.pair_and_bond_forces``) into the chunk's particles' sums (columns 6-11): first the
    shares of the earlier chunks' bonds, then the chunk's bonds in order (see
    :func:`bond_block`): the whole blocks by :func:`bond_block`, the bonds of blocks that [lo, hi)
    shares with a neighbouring chunk one by one by :func:`bond_force` (the same numbers)."""
    for p in range(p_lo, p_hi if lo > 0 else p_lo):   # the first chunk has no earlier items
        gather_earlier_chunks(p, lo, incident_start, incident_pair, None, force_j, torque_j, None, 6,
                              sums)
    n_bonds = bond_i.shape[0]
    first = (lo + 63) // 64            # the chunk's first whole block
    last = max(first, hi // 64 if hi < n_bonds else bond_block_count(n_bonds))   # one past its last
    head_end = min(64 * first, hi)     # [lo, head_end) and [tail_start, hi): bonds one by one
    tail_start = max(min(64 * last, hi), head_end)
    on = hi >= lo   # True and False as run-time values (literals: bond_run compiled again)
    bond_run(lo, head_end, bond_i, not on, p_hi, on, x, v, w, radius, bond_i, bond_j, intact,
             state, kn, kt, k_twist, k_bend, inv_area, edge_bend, edge_twist, normal_strength,
             shear_strength, yield_force, unloading_ratio, dt, step, broken_at, force_j, torque_i, torque_j, sums)
    for blk in range(first, last):
        bond_block(blk, p_hi, x, v, w, radius, bond_i, bond_j, intact, state, kn, kt, k_twist,
                   k_bend, inv_area, edge_bend, edge_twist, normal_strength, shear_strength, yield_force, unloading_ratio, dt,
                   step, broken_at, force_j, torque_i, torque_j, sums)
    bond_run(tail_start, hi, bond_i, not on, p_hi, on, x, v, w, radius, bond_i, bond_j,
             intact, state, kn, kt, k_twist, k_bend, inv_area, edge_bend, edge_twist,
             normal_strength, shear_strength, yield_force, unloading_ratio, dt, step, broken_at, force_j, torque_i, torque_j,
             sums)


@njit(cache=True, parallel=True, error_model="numpy")
def bond_forces(x, v, w, radius, bond_i, bond_j, intact, state, normal_stiffness, shear_stiffness,
                bond_radius, normal_strength, shear_strength, compressive_strength, unloading_ratio, dt, step, broken_at,
                force_j, torque_i, torque_j):
    """Update every intact bond by one step; write its force on j and moments on i and j.

    normal_stiffness, shear_stiffness are the per-area stiffnesses Sn, St (N/m^3); state is the
    bond state in blocks (:func:`bond_state_array`); compressive_strength (Pa): the compressive
    stress at which a bond's normal force stops growing (inf: off); unloading_ratio: the unloading
    stiffness over the loading one of the hysteretic normal force (1: off).
    A bond that breaks in this step transmits nothing from this step on; broken_at[b] = step.
    """
    kn, kt, k_twist, k_bend, inv_area, edge_bend, edge_twist = bond_constants(
        normal_stiffness, shear_stiffness, bond_radius, dt)
    yield_force = bond_yield_force(compressive_strength, inv_area)
    p_hi = x.shape[0]
    for blk in prange(bond_block_count(bond_i.shape[0])):
        bond_block(blk, p_hi, x, v, w, radius, bond_i, bond_j, intact, state, kn, kt, k_twist,
                   k_bend, inv_area, edge_bend, edge_twist, normal_strength, shear_strength, yield_force, unloading_ratio, dt,
                   step, broken_at, force_j, torque_i, torque_j, None)


@njit(cache=True, parallel=True, error_model="numpy")
def bond_forces_reference(x, v, w, radius, bond_i, bond_j, intact, state, normal_stiffness,
                          shear_stiffness, bond_radius, normal_strength, shear_strength,
                          compressive_strength, unloading_ratio, dt, step,
                          broken_at, force_j, torque_i, torque_j):
    """:func:`bond_forces` bond by bond with the exact kernel (for tests and benchmarks)."""
    kn, kt, k_twist, k_bend, inv_area, edge_bend, edge_twist = bond_constants(
        normal_stiffness, shear_stiffness, bond_radius, dt)
    yield_force = bond_yield_force(compressive_strength, inv_area)
    for b in prange(bond_i.shape[0]):
        bond_force(b, x, v, w, radius, bond_i, bond_j, intact, state, kn, kt, k_twist, k_bend,
                   inv_area, edge_bend, edge_twist, normal_strength, shear_strength, yield_force, unloading_ratio, dt, step,
                   broken_at, force_j, torque_i, torque_j)


def form_bonds(x, material, candidate_i, candidate_j, bonded_materials, formation_distance):
    """Bonds between candidate pairs of the bonded material pair closer than formation_distance.

    Returns (bond_i, bond_j) sorted by (i, j).
    """
    a, b = bonded_materials
    mi = material[candidate_i]
    mj = material[candidate_j]
    same = ((mi == a) & (mj == b)) | ((mi == b) & (mj == a))
    d = np.linalg.norm(x[candidate_j] - x[candidate_i], axis=1)
    keep = same & (d < formation_distance)
    return candidate_i[keep].copy(), candidate_j[keep].copy()
