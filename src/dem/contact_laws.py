"""Contact laws as small numba kernels over scalars (SI units).

Each law is a separate function, composable like LAMMPS GRANULAR sub-models:

* ``hertz_normal``                 - Hertz elastic normal force and the normal stiffness S_n
* ``thornton_normal``              - Thornton (1997) elastic-perfectly-plastic normal force (history:
                                     the largest overlap of the contact)
* ``kuwabara_kono_damping_coefficient`` - rate-dependent (viscoelastic) damping A S_n
* ``mindlin_tangential_stiffness`` - Mindlin (no-slip) tangential stiffness S_t
* ``viscous_damping_coefficient``  - EDEM's damping coefficient 2 sqrt(5/6) |beta| sqrt(S m*)
* ``tangential_force_damped``      - history-dependent tangential force with Coulomb limit
* ``rolling_friction_torque``      - EDEM's constant directional torque (CDT) model

Sign conventions: the contact normal n points from particle i to particle j (from the wall to the
particle for a wall contact); the overlap is positive in contact; forces returned are those acting
on particle j.  Relative velocities are those of j with respect to i at the contact point.
"""
import math

from numba import njit

SQRT_5_OVER_6 = 0.9128709291752769  # sqrt(5/6); literal inside kernels (no globals in kernels)


@njit(cache=True)
def hertz_normal(effective_youngs_modulus, effective_radius, overlap):
    """Hertz normal force F = 4/3 E* sqrt(R*) d^1.5 and stiffness S_n = 2 E* sqrt(R* d).

    Returns (elastic_force, normal_stiffness); both 0 for overlap <= 0.
    """
    if overlap <= 0.0:
        return 0.0, 0.0
    root = math.sqrt(effective_radius * overlap)
    return (4.0 / 3.0) * effective_youngs_modulus * root * overlap, 2.0 * effective_youngs_modulus * root


@njit(cache=True)
def thornton_unloading_curve(effective_youngs_modulus, effective_radius, yield_pressure, max_overlap):
    """Thornton's (1997) elastic unloading curve after plastic loading to ``max_overlap`` (> d_y).

    F_max = F_y + pi p_y R* (d_max - d_y), a_max^2 = (2 F_max + F_y) / (2 pi p_y),
    R_p = 4 E* a_max^3 / (3 F_max), d_p = d_max - (3 F_max / (4 E* sqrt(R_p)))^(2/3).
    Returns (R_p, d_p, F_max): unloading is F = 4/3 E* sqrt(R_p) (d - d_p)^1.5.
    """
    e = effective_youngs_modulus
    r = effective_radius
    c = math.pi * yield_pressure / (2.0 * e)
    d_y = c * c * r
    f_y = (4.0 / 3.0) * e * math.sqrt(r * d_y) * d_y
    f_max = f_y + math.pi * yield_pressure * r * (max_overlap - d_y)
    a_max = math.sqrt((2.0 * f_max + f_y) / (2.0 * math.pi * yield_pressure))
    r_p = 4.0 * e * a_max * a_max * a_max / (3.0 * f_max)
    d_p = max_overlap - (3.0 * f_max / (4.0 * e * math.sqrt(r_p))) ** (2.0 / 3.0)
    return r_p, d_p, f_max


@njit(cache=True)
def thornton_normal(effective_youngs_modulus, effective_radius, yield_pressure, overlap, max_overlap):
    """Thornton (1997) elastic-perfectly-plastic normal contact with limiting pressure p_y.

    Hertz up to the yield overlap d_y = (pi p_y / (2 E*))^2 R*; beyond it, on loading (overlap at
    its largest so far) F = F_y + pi p_y R* (d - d_y) with F_y the Hertz force at d_y; below the
    largest overlap d_max the contact follows the elastic unloading (and reloading) curve of
    :func:`thornton_unloading_curve`, zero force below the plastic overlap d_p.
    ``yield_pressure`` <= 0 means off: exactly :func:`hertz_normal` (bitwise).
    Returns (elastic_force, tangent_stiffness, new_max_overlap); (0, 0, max_overlap) for overlap <= 0.
    """
    if overlap <= 0.0:
        return 0.0, 0.0, max_overlap
    new_max = overlap if overlap > max_overlap else max_overlap
    if yield_pressure <= 0.0:
        f_el, s_n = hertz_normal(effective_youngs_modulus, effective_radius, overlap)
        return f_el, s_n, new_max
    c = math.pi * yield_pressure / (2.0 * effective_youngs_modulus)
    d_y = c * c * effective_radius
    if new_max <= d_y:  # never yielded: Hertz
        f_el, s_n = hertz_normal(effective_youngs_modulus, effective_radius, overlap)
        return f_el, s_n, new_max
    if overlap >= new_max:  # plastic loading
        root = math.sqrt(effective_radius * d_y)
        f_y = (4.0 / 3.0) * effective_youngs_modulus * root * d_y
        k_p = math.pi * yield_pressure * effective_radius
        return f_y + k_p * (overlap - d_y), k_p, new_max
    r_p, d_p, _ = thornton_unloading_curve(effective_youngs_modulus, effective_radius, yield_pressure,
                                           new_max)
    if overlap <= d_p:
        return 0.0, 0.0, new_max
    root = math.sqrt(r_p * (overlap - d_p))
    return ((4.0 / 3.0) * effective_youngs_modulus * root * (overlap - d_p),
            2.0 * effective_youngs_modulus * root, new_max)


@njit(cache=True)
def kuwabara_kono_damping_coefficient(damping_time, normal_stiffness):
    """Kuwabara-Kono / Brilliantov et al. (1996) viscoelastic damping coefficient A S_n.

    With S_n = dF_el/dd = 2 E* sqrt(R* d) the force -A S_n v_n is Brilliantov's
    3/2 A (4/3 E* sqrt(R*)) d^0.5 d_dot: restitution then falls with impact speed
    (1 - e ~ v^(1/5) for small A), unlike EDEM's speed-independent damping.  ``damping_time`` A in s.
    The damping force is minus this coefficient times the normal relative velocity.
    """
    return damping_time * normal_stiffness


@njit(cache=True)
def mindlin_tangential_stiffness(effective_shear_modulus, effective_radius, overlap):
    """Mindlin no-slip tangential stiffness S_t = 8 G* sqrt(R* d)."""
    if overlap <= 0.0:
        return 0.0
    return 8.0 * effective_shear_modulus * math.sqrt(effective_radius * overlap)


@njit(cache=True)
def viscous_damping_coefficient(damping_ratio, stiffness, effective_mass):
    """EDEM's viscous damping coefficient -2 sqrt(5/6) beta sqrt(S m*) (>= 0 since beta <= 0).

    The damping force is minus this coefficient times the relative velocity component.
    """
    return -2.0 * 0.9128709291752769 * damping_ratio * math.sqrt(stiffness * effective_mass)


@njit(cache=True)
def tangential_force_damped(nx, ny, nz, hx, hy, hz, vtx, vty, vtz, dx, dy, dz, dt,
                            tangential_stiffness, tangential_damping, friction_limit, spring_limit):
    """Mindlin tangential force with displacement history and Coulomb limit.

    (hx, hy, hz): tangential displacement kept for this contact, first rotated into the current
    tangent plane (normal component removed, length kept), then incremented with the mid-step vt*dt;
    force on j: F = -S_t h - c_t d, the damping acting on (dx, dy, dz), the tangential velocity
    predicted at the end of the step (or vt itself).  Beyond the limit (= mu_s |F_n|) the force is
    scaled down to it and the history reset to h = -F/S_t (gross sliding).

    ``spring_limit`` = 0: |spring + damping| is capped at friction_limit (our default). 1: the spring
    force alone is compared with the limit; when it exceeds it the spring is scaled to the limit and
    no tangential damping acts (sliding), otherwise spring + damping act uncapped (LIGGGHTS' model).
    Returns (fx, fy, fz, hx, hy, hz)."""
    hn = hx * nx + hy * ny + hz * nz
    old2 = hx * hx + hy * hy + hz * hz
    hx -= hn * nx
    hy -= hn * ny
    hz -= hn * nz
    new2 = hx * hx + hy * hy + hz * hz
    if new2 > 0.0:
        scale = math.sqrt(old2 / new2)
        hx *= scale
        hy *= scale
        hz *= scale
    hx += vtx * dt
    hy += vty * dt
    hz += vtz * dt
    fx = -tangential_stiffness * hx
    fy = -tangential_stiffness * hy
    fz = -tangential_stiffness * hz
    if spring_limit == 0:  # the limit applies to spring + damping
        fx -= tangential_damping * dx
        fy -= tangential_damping * dy
        fz -= tangential_damping * dz
    f2 = fx * fx + fy * fy + fz * fz
    if f2 > friction_limit * friction_limit:  # sliding: scale to the limit, the spring carries it all
        scale = friction_limit / math.sqrt(f2)
        fx *= scale
        fy *= scale
        fz *= scale
        if tangential_stiffness > 0.0:
            hx = -fx / tangential_stiffness
            hy = -fy / tangential_stiffness
            hz = -fz / tangential_stiffness
        return fx, fy, fz, hx, hy, hz
    if spring_limit != 0:  # the spring alone was within the limit: damping acts on top, uncapped
        fx -= tangential_damping * dx
        fy -= tangential_damping * dy
        fz -= tangential_damping * dz
    return fx, fy, fz, hx, hy, hz


@njit(cache=True)
def rolling_resistance_moment(rolling_friction, normal_force, lever_arm):
    """The magnitude mu_r |F_n| R_i (N m) of EDEM's constant directional rolling torque at one contact."""
    return rolling_friction * abs(normal_force) * lever_arm


@njit(cache=True)
def rolling_friction_torque(wx, wy, wz, rolling_friction, normal_force, lever_arm, inertia, dt):
    """EDEM constant directional torque: tau = -mu_r |F_n| R_i w/|w| on the particle.

    R_i is the distance from the particle centre to the contact point and w the particle's own
    angular velocity.  The magnitude is capped at I |w| / dt so that the torque alone cannot
    reverse the spin within one step (the model's chatter at rest is removed); dt = 0: no cap
    (EDEM's model as documented; callers pass dt times the pair's rolling_torque_cap, 1 or 0).
    The cap is per contact: a sphere with n contacts can still receive up to n I |w| / dt.
    """
    if rolling_friction == 0.0:
        return 0.0, 0.0, 0.0
    wm = math.sqrt(wx * wx + wy * wy + wz * wz)
    if wm == 0.0:
        return 0.0, 0.0, 0.0
    magnitude = rolling_friction * abs(normal_force) * lever_arm
    if dt > 0.0:
        cap = inertia * wm / dt
        if magnitude > cap:
            magnitude = cap
    s = -magnitude / wm
    return s * wx, s * wy, s * wz
