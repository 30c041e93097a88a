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

The bond breaks, for good, when
    sigma = -Fn/A + 2 |Mt| R_B / J  > normal_strength   (tensile stress at the disc edge), or
    tau   =  |Ft|/A +  |Mn| R_B / J > shear_strength.
"""
import math

import numpy as np
from numba import njit, prange


@njit(cache=True)
def bond_section(bond_radius):
    """Cross-section area A = pi R_B^2 and polar moment J = pi R_B^4 / 2."""
    area = math.pi * bond_radius * bond_radius
    return area, 0.5 * math.pi * bond_radius ** 4


@njit(cache=True)
def bond_stresses(normal_force, shear_magnitude, twisting_magnitude, bending_magnitude, bond_radius):
    """(sigma, tau) at the disc edge; sigma is tensile-positive."""
    area, polar = bond_section(bond_radius)
    sigma = -normal_force / area + 2.0 * bending_magnitude * bond_radius / polar
    tau = shear_magnitude / area + twisting_magnitude * bond_radius / polar
    return sigma, tau


@njit(cache=True)
def _to_bond_frame(ux, uy, uz, nx, ny, nz, cos_t, sin_t):
    """Project u onto the plane normal to n keeping |u|, then rotate it about n by the twist angle."""
    un = ux * nx + uy * ny + uz * nz
    old2 = ux * ux + uy * uy + uz * uz
    ux -= un * nx
    uy -= un * ny
    uz -= un * nz
    new2 = ux * ux + uy * uy + uz * uz
    if new2 > 0.0:
        s = math.sqrt(old2 / new2)
        ux *= s
        uy *= s
        uz *= s
    cx = ny * uz - nz * uy
    cy = nz * ux - nx * uz
    cz = nx * uy - ny * ux
    return ux * cos_t + cx * sin_t, uy * cos_t + cy * sin_t, uz * cos_t + cz * sin_t


@njit(cache=True, inline="always")  # inlined: no per-call array refcounting
def bond_force(b, x, v, w, radius, bond_i, bond_j, intact, normal_force, shear_force,
               twisting_moment, bending_moment, area, polar, kn, kt, k_twist, k_bend, bond_radius,
               normal_strength, shear_strength, dt, step, broken_at, force_j, torque_i, torque_j):
    """Update bond b by one step (see :func:`bond_forces`); kn = Sn A dt, kt = St A dt,
    k_twist = St J dt, k_bend = Sn J/2 dt."""
    if intact[b] == 0:
        for c in range(3):
            force_j[b, c] = 0.0
            torque_i[b, c] = 0.0
            torque_j[b, c] = 0.0
        return
    i = bond_i[b]
    j = bond_j[b]
    dx = x[j, 0] - x[i, 0]
    dy = x[j, 1] - x[i, 1]
    dz = x[j, 2] - x[i, 2]
    d = math.sqrt(dx * dx + dy * dy + dz * dz)
    nx = dx / d
    ny = dy / d
    nz = dz / d
    ri = radius[i]
    rj = radius[j]
    li = 0.5 * (d + ri - rj)  # centre of i to the bond point (middle of the gap/overlap)
    lj = d - li
    # rotate stored vectors with the bond frame
    twist = 0.5 * ((w[i, 0] + w[j, 0]) * nx + (w[i, 1] + w[j, 1]) * ny + (w[i, 2] + w[j, 2]) * nz) * dt
    if abs(twist) < 1.0e-3:   # series to machine precision (|error| < t^4/24 < 5e-14), no cos/sin
        t2 = twist * twist
        cos_t = 1.0 - 0.5 * t2 * (1.0 - t2 / 12.0)
        sin_t = twist * (1.0 - t2 / 6.0)
    else:
        cos_t = math.cos(twist)
        sin_t = math.sin(twist)
    fsx, fsy, fsz = _to_bond_frame(shear_force[b, 0], shear_force[b, 1], shear_force[b, 2],
                                   nx, ny, nz, cos_t, sin_t)
    mbx, mby, mbz = _to_bond_frame(bending_moment[b, 0], bending_moment[b, 1], bending_moment[b, 2],
                                   nx, ny, nz, cos_t, sin_t)
    # relative velocity of j w.r.t. i at the bond point
    vrx = v[j, 0] - v[i, 0] - (lj * (w[j, 1] * nz - w[j, 2] * ny) + li * (w[i, 1] * nz - w[i, 2] * ny))
    vry = v[j, 1] - v[i, 1] - (lj * (w[j, 2] * nx - w[j, 0] * nz) + li * (w[i, 2] * nx - w[i, 0] * nz))
    vrz = v[j, 2] - v[i, 2] - (lj * (w[j, 0] * ny - w[j, 1] * nx) + li * (w[i, 0] * ny - w[i, 1] * nx))
    vn = vrx * nx + vry * ny + vrz * nz
    wrx = w[j, 0] - w[i, 0]
    wry = w[j, 1] - w[i, 1]
    wrz = w[j, 2] - w[i, 2]
    wn = wrx * nx + wry * ny + wrz * nz
    fn = normal_force[b] - kn * vn
    fsx -= kt * (vrx - vn * nx)
    fsy -= kt * (vry - vn * ny)
    fsz -= kt * (vrz - vn * nz)
    mn = twisting_moment[b] - k_twist * wn
    mbx -= k_bend * (wrx - wn * nx)
    mby -= k_bend * (wry - wn * ny)
    mbz -= k_bend * (wrz - wn * nz)
    sigma = -fn / area + 2.0 * math.sqrt(mbx * mbx + mby * mby + mbz * mbz) * bond_radius / polar
    tau = math.sqrt(fsx * fsx + fsy * fsy + fsz * fsz) / area + abs(mn) * bond_radius / polar
    if sigma > normal_strength or tau > shear_strength:
        intact[b] = 0
        broken_at[b] = step
        normal_force[b] = 0.0
        twisting_moment[b] = 0.0
        for c in range(3):
            shear_force[b, c] = 0.0
            bending_moment[b, c] = 0.0
            force_j[b, c] = 0.0
            torque_i[b, c] = 0.0
            torque_j[b, c] = 0.0
        return
    normal_force[b] = fn
    shear_force[b, 0] = fsx
    shear_force[b, 1] = fsy
    shear_force[b, 2] = fsz
    twisting_moment[b] = mn
    bending_moment[b, 0] = mbx
    bending_moment[b, 1] = mby
    bending_moment[b, 2] = mbz
    force_j[b, 0] = fn * nx + fsx
    force_j[b, 1] = fn * ny + fsy
    force_j[b, 2] = fn * nz + fsz
    # lever-arm moment of the shear force: on j (-lj n) x Fs, on i (li n) x (-Fs)
    bx = ny * fsz - nz * fsy
    by = nz * fsx - nx * fsz
    bz = nx * fsy - ny * fsx
    mx = mn * nx + mbx
    my = mn * ny + mby
    mz = mn * nz + mbz
    torque_j[b, 0] = mx - lj * bx
    torque_j[b, 1] = my - lj * by
    torque_j[b, 2] = mz - lj * bz
    torque_i[b, 0] = -mx - li * bx
    torque_i[b, 1] = -my - li * by
    torque_i[b, 2] = -mz - li * bz


@njit(cache=True, parallel=True)
def bond_forces(x, v, w, radius, bond_i, bond_j, intact, normal_force, shear_force,
                twisting_moment, bending_moment, normal_stiffness, shear_stiffness, bond_radius,
                normal_strength, shear_strength, dt, step, broken_at,
                force_j, torque_i, torque_j):
    """Update every intact bond by one step; write its force on j and moments on i and j.

    normal_stiffness, shear_stiffness are the per-area stiffnesses Sn, St (N/m^3).
    A bond that breaks in this step transmits nothing from this step on; broken_at[b] = step.
    """
    area, polar = bond_section(bond_radius)
    kn = normal_stiffness * area * dt
    kt = shear_stiffness * area * dt
    k_twist = shear_stiffness * polar * dt
    k_bend = normal_stiffness * 0.5 * polar * dt
    n_bonds = bond_i.shape[0]
    for b in prange(n_bonds):
        bond_force(b, x, v, w, radius, bond_i, bond_j, intact, normal_force, shear_force,
                   twisting_moment, bending_moment, area, polar, kn, kt, k_twist, k_bend, bond_radius,
                   normal_strength, shear_strength, dt, step, broken_at, force_j, torque_i, torque_j)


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
