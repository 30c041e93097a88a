"""Plane walls: sphere-plane Hertz-Mindlin contact (a wall has infinite radius and mass).

A wall is a point, an outward unit normal (pointing to the side where particles live), a material
and a prescribed velocity.  The contact normal is the wall normal; the overlap is
radius - (x - point).n.  The per-(wall, particle) history is kept in ``history[w, p]``: the
tangential displacement in slots 0-2 and the largest overlap of the contact (Thornton's plastic
normal law) in slot 3; all reset when the particle leaves the wall.

The forces come from the contact chain that sphere pairs use too (:mod:`dem.contact_model`):
Hertz-Mindlin with EDEM damping, and, per material pair, Thornton's (1997) elastic-perfectly-plastic
law (``yield_pressure`` > 0) and Kuwabara-Kono rate-dependent damping (``damping_time`` A > 0).
For a wall R* is the sphere's radius and m* its mass.
"""

from numba import njit

from .contact_laws import rolling_friction_torque, rolling_resistance_moment
from .contact_model import ROLLING_IMPLICIT, contact_response, material_pair


@njit(cache=True, inline="always")  # inlined: no per-call array refcounting
def particle_wall_forces(p, x, v, w, vp, wp, radius, mass, inertia, material, wall_point, wall_normal,
                         wall_velocity, wall_material, history, laws, spring_limit, dt, force, torque,
                         rolling_resistance, wall_force, wall_overlap, wall_normal_force):
    """Wall contacts of particle p: force and torque added to force[p]/torque[p], the force on the particle
    per wall in wall_force[q, p]; a contact's rolling resistance mu_r |F_n| R goes to rolling_resistance[p]
    instead of the torque where its scheme is the implicit one (contact_model.ROLLING_IMPLICIT)."""
    n_walls = wall_point.shape[0]
    for q in range(n_walls):
        nx = wall_normal[q, 0]
        ny = wall_normal[q, 1]
        nz = wall_normal[q, 2]
        dist = ((x[p, 0] - wall_point[q, 0]) * nx + (x[p, 1] - wall_point[q, 1]) * ny
                + (x[p, 2] - wall_point[q, 2]) * nz)
        r = radius[p]
        overlap = r - dist
        if overlap <= 0.0:
            # out of contact; an overlap of 0 from the last evaluation means all is 0 already
            if wall_overlap[q, p] != 0.0:
                history[q, p, 0] = 0.0
                history[q, p, 1] = 0.0
                history[q, p, 2] = 0.0
                history[q, p, 3] = 0.0
                wall_force[q, p, 0] = 0.0
                wall_force[q, p, 1] = 0.0
                wall_force[q, p, 2] = 0.0
                wall_overlap[q, p] = 0.0
                wall_normal_force[q, p] = 0.0
            continue
        mp = material[p]
        mw = wall_material[q]
        lever = r - 0.5 * overlap
        # particle velocity at the contact point: v + w x (-lever n), relative to the wall
        vrx = v[p, 0] - lever * (w[p, 1] * nz - w[p, 2] * ny) - wall_velocity[q, 0]
        vry = v[p, 1] - lever * (w[p, 2] * nx - w[p, 0] * nz) - wall_velocity[q, 1]
        vrz = v[p, 2] - lever * (w[p, 0] * ny - w[p, 1] * nx) - wall_velocity[q, 2]
        vn = vrx * nx + vry * ny + vrz * nz
        vtx = vrx - vn * nx
        vty = vry - vn * ny
        vtz = vrz - vn * nz
        # predicted end-of-step velocity for the damping (see contacts.sphere_contact_forces)
        px = vp[p, 0] - lever * (wp[p, 1] * nz - wp[p, 2] * ny) - wall_velocity[q, 0]
        py = vp[p, 1] - lever * (wp[p, 2] * nx - wp[p, 0] * nz) - wall_velocity[q, 1]
        pz = vp[p, 2] - lever * (wp[p, 0] * ny - wp[p, 1] * nx) - wall_velocity[q, 2]
        pn = px * nx + py * ny + pz * nz
        youngs, shear, beta, mu_s, mu_r, p_y, a_kk, cap = material_pair(laws, mp, mw)
        fn, f_el, ftx, fty, ftz, hx, hy, hz, max_overlap = contact_response(
            nx, ny, nz, overlap, r, mass[p], vtx, vty, vtz, px - pn * nx, py - pn * ny, pz - pn * nz,
            pn, history[q, p, 0], history[q, p, 1], history[q, p, 2], history[q, p, 3], youngs, shear,
            beta, mu_s, p_y, a_kk, spring_limit, dt)
        history[q, p, 0] = hx
        history[q, p, 1] = hy
        history[q, p, 2] = hz
        history[q, p, 3] = max_overlap
        fx = fn * nx + ftx
        fy = fn * ny + fty
        fz = fn * nz + ftz
        if cap == ROLLING_IMPLICIT:   # summed per particle, applied in its half kicks
            rolling_resistance[p] += rolling_resistance_moment(mu_r, f_el, lever)
            rx = 0.0
            ry = 0.0
            rz = 0.0
        else:   # per contact: capped at I |w| / dt (cap 1) or not (0)
            rx, ry, rz = rolling_friction_torque(w[p, 0], w[p, 1], w[p, 2], mu_r, f_el, lever, inertia[p],
                                                 dt * cap)
        force[p, 0] += fx
        force[p, 1] += fy
        force[p, 2] += fz
        torque[p, 0] += -lever * (ny * ftz - nz * fty) + rx
        torque[p, 1] += -lever * (nz * ftx - nx * ftz) + ry
        torque[p, 2] += -lever * (nx * fty - ny * ftx) + rz
        wall_force[q, p, 0] = fx
        wall_force[q, p, 1] = fy
        wall_force[q, p, 2] = fz
        wall_overlap[q, p] = overlap
        wall_normal_force[q, p] = fn


@njit(cache=True)
def sum_wall_forces(wall_force, wall_overlap, out):
    """out[q] = force of the particles ON wall q = -sum of wall forces on the particles (fixed order).
    Particles off the wall (overlap 0: force exactly 0, see particle_wall_forces) are skipped,
    which leaves the sum unchanged."""
    n_walls = wall_force.shape[0]
    n = wall_force.shape[1]
    for q in range(n_walls):
        sx = 0.0
        sy = 0.0
        sz = 0.0
        for p in range(n):
            if wall_overlap[q, p] != 0.0:
                sx += wall_force[q, p, 0]
                sy += wall_force[q, p, 1]
                sz += wall_force[q, p, 2]
        out[q, 0] = -sx
        out[q, 1] = -sy
        out[q, 2] = -sz


@njit(cache=True)
def move_walls(wall_point, wall_velocity, dt):
    for q in range(wall_point.shape[0]):
        for c in range(3):
            wall_point[q, c] += wall_velocity[q, c] * dt
