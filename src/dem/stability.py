"""Stability limits of the explicit (velocity-Verlet) step: 2 / omega_max of the stiffest contact or bond.

Contacts: Hertz stiffness grows with overlap, so the stiffest contact is estimated at the peak
overlap of an impact at the largest plausible approach speed (twice the fastest initial particle
speed plus the fastest wall plus the speed gravity can add over the run, capped by the fall over the
particle cloud).  The tangential mode couples translation and rotation:
omega^2 = S_t (1/m* + l_i^2/I_i + l_j^2/I_j).

Bonds: the stiffest of the axial (Sn A / m_red), shear+bending (S_t A (1/m_red + l^2/I...) + Sn J/2
(1/I_i + 1/I_j)) and twisting (St J (1/I_i + 1/I_j)) modes of a bonded pair.
These are per-contact / per-bond limits (the standard criterion); collective modes of a dense
packing can be somewhat stiffer, which the run's blow-up detection catches.
"""
from __future__ import annotations

import math

import numpy as np

from .bonds import bond_section
from .materials import hertz_impact


def approach_speed_estimate(sc):
    v = float(np.max(np.linalg.norm(sc.velocity, axis=1))) if len(sc.velocity) else 0.0
    vw = float(np.max(np.linalg.norm(sc.wall_velocity, axis=1))) if len(sc.wall_velocity) else 0.0
    g = float(np.linalg.norm(sc.gravity))
    if g > 0 and len(sc.position):
        gdir = sc.gravity / g
        h = float(np.ptp(sc.position @ gdir)) + 2.0 * float(np.max(sc.radius))
        if len(sc.wall_point):
            # largest height of a particle above a wall
            above = [float(np.max((sc.position - p) @ nrm)) for p, nrm in zip(sc.wall_point, sc.wall_normal)]
            h = max(h, max(above))
        vg = min(g * sc.duration, math.sqrt(2.0 * g * h))
    else:
        vg = 0.0
    return 2.0 * v + vw + vg


def contact_time_step_limit(sc):
    """(limit_seconds, description) for the stiffest contact; (inf, '') if nothing can touch."""
    speed = approach_speed_estimate(sc)
    if speed <= 0.0:
        return math.inf, ""
    best = (math.inf, "")
    names = sc.material_names
    used = sorted(set(sc.material.tolist()))
    smallest = {m: int(np.argmin(np.where(sc.material == m, sc.radius, np.inf))) for m in used}
    pairs = []
    for a in used:
        for b in used:
            if a <= b:
                pairs.append((smallest[a], smallest[b], None))
        for q in range(len(sc.wall_names)):
            pairs.append((smallest[a], None, q))
    for i, j, q in pairs:
        ri, mi, Ii = sc.radius[i], sc.mass[i], sc.inertia[i]
        ma = sc.material[i]
        if j is not None:
            rj, mj, Ij = sc.radius[j], sc.mass[j], sc.inertia[j]
            mb = sc.material[j]
            r_star = ri * rj / (ri + rj)
            m_star = mi * mj / (mi + mj)
            rot = ri ** 2 / Ii + rj ** 2 / Ij
            label = f"{names[ma]}-{names[mb]} contact"
        else:
            mb = sc.wall_material[q]
            r_star, m_star, rot = ri, mi, ri ** 2 / Ii
            label = f"{names[ma]} on wall '{sc.wall_names[q]}'"
        e_star = sc.tables["youngs_star"][ma, mb]
        g_star = sc.tables["shear_star"][ma, mb]
        delta, _, _ = hertz_impact(e_star, r_star, m_star, speed)
        sn = 2.0 * e_star * math.sqrt(r_star * delta)
        st = 8.0 * g_star * math.sqrt(r_star * delta)
        omega2 = max(sn / m_star, st * (1.0 / m_star + rot))
        limit = 2.0 / math.sqrt(omega2)
        a_kk = float(sc.tables["damping_time"][ma, mb]) if "damping_time" in sc.tables else 0.0
        if a_kk > 0.0:
            # Kuwabara-Kono damping: damping ratio zeta = A omega_n / 2 lowers the
            # normal mode's limit to 2/omega_n (sqrt(1 + zeta^2) - zeta)
            omega_n = math.sqrt(sn / m_star)
            zeta = 0.5 * a_kk * omega_n
            limit = min(2.0 / math.sqrt(st * (1.0 / m_star + rot)),
                        2.0 / omega_n * (math.sqrt(1.0 + zeta * zeta) - zeta))
        if limit < best[0]:
            best = (limit, f"{label} at an approach speed of {speed:.3g} m/s")
    return best


def bond_time_step_limit(radius, mass, inertia, bond_i, bond_j, law):
    """(limit_seconds, index of the stiffest bond) for the bonded pairs of the law ``law``
    (:class:`dem.bonds.BondLaw`); (inf, -1) without bonds."""
    if len(bond_i) == 0:
        return math.inf, -1
    area, polar = bond_section(law.radius)
    sn, st = law.normal_stiffness, law.shear_stiffness
    mi, mj = mass[bond_i], mass[bond_j]
    ii, ij = inertia[bond_i], inertia[bond_j]
    m_red_inv = 1.0 / mi + 1.0 / mj
    i_inv = 1.0 / ii + 1.0 / ij
    li = radius[bond_i]
    lj = radius[bond_j]
    axial = sn * law.unloading_stiffness_ratio * area * m_red_inv   # its stiffest line
    shear = st * area * (m_red_inv + li ** 2 / ii + lj ** 2 / ij) + sn * 0.5 * polar * i_inv
    twist = st * polar * i_inv
    omega2 = np.maximum(np.maximum(axial, shear), twist)
    k = int(np.argmax(omega2))
    return 2.0 / math.sqrt(omega2[k]), k
