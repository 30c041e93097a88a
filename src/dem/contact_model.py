"""The one chain of contact sub-models that every contact, sphere-sphere or sphere-wall, goes through.

A contact is given by its geometry (unit normal n, overlap, effective radius R* and mass m*) and its
kinematics (the tangential relative velocity, on which the spring grows, and the normal and
tangential velocities the damping acts on); the chain composes the small laws of
:mod:`dem.contact_laws` in one order:

1. normal elastic force: Hertz, or Thornton's (1997) elastic-perfectly-plastic law where the
   material pair has a limiting pressure ``yield_pressure`` > 0 (history: the largest overlap);
2. normal damping: EDEM's viscous damping, plus Kuwabara-Kono rate-dependent damping where the
   pair has ``damping_time`` A > 0;
3. tangential force: Mindlin's no-slip spring with history, EDEM's damping and the Coulomb limit.

Rolling friction is applied by the caller (each side of a contact has its own lever arm).  The
material-pair laws travel as one stacked table, ``laws[row, a, b]``, rows in ``LAW_TABLE`` order;
``material_pair`` is the one place that reads it.  With ``yield_pressure`` and ``damping_time`` 0
(off) the chain is, to the last bit, Hertz-Mindlin with EDEM damping.
"""
from numba import njit

from .contact_laws import (hertz_normal, kuwabara_kono_damping_coefficient, mindlin_tangential_stiffness,
                           tangential_force_damped, thornton_normal, viscous_damping_coefficient)

# rows of the stacked material-pair table (Simulation.laws); material_pair reads them in this order
LAW_TABLE = ("youngs_star", "shear_star", "damping_ratio", "static_friction", "rolling_friction",
             "yield_pressure", "damping_time", "rolling_torque_cap")
# optional rows and the value they take when a scenario does not set them
LAW_TABLE_DEFAULTS = {"yield_pressure": 0.0, "damping_time": 0.0, "rolling_torque_cap": 1.0}
# contact history slots: tangential displacement (0-2), largest overlap (3, Thornton's law)
HISTORY_WIDTH = 4
# the rolling-friction torque's schemes (the ``rolling_torque_cap`` row of LAW_TABLE): EDEM's constant torque
# -mu_r |F_n| R w/|w| applied explicitly per contact, uncapped (0, as EDEM documents it) or capped at I |w| / dt
# per contact (1, our default); or applied implicitly per particle (2): the particle's contacts' rolling
# resistances are summed and the torque that the half kick sees is the one that stops the spin, not more
# (:func:`dem.integrator.rolling_resisted_kick`), so that a sphere whose other torques stay below its rolling
# resistance keeps w = 0 exactly, whatever the step, instead of creeping at O(dt) (docs/dem.md, time step)
ROLLING_UNCAPPED = 0.0
ROLLING_CAPPED = 1.0
ROLLING_IMPLICIT = 2.0


@njit(cache=True, inline="always")
def material_pair(laws, a, b):
    """The laws of material pair (a, b): (E*, G*, damping ratio beta, static friction, rolling
    friction, yield pressure p_y (0 = Hertz), Kuwabara-Kono damping time A (0 = off), the rolling
    torque's scheme (:data:`ROLLING_CAPPED`, our default: each contact's torque capped at I |w| / dt;
    :data:`ROLLING_UNCAPPED`: EDEM's constant torque as documented; :data:`ROLLING_IMPLICIT`: per particle,
    in the half kicks))."""
    return (laws[0, a, b], laws[1, a, b], laws[2, a, b], laws[3, a, b], laws[4, a, b],
            laws[5, a, b], laws[6, a, b], laws[7, a, b])


@njit(cache=True, inline="always")
def contact_response(nx, ny, nz, overlap, r_star, m_star, vtx, vty, vtz, dtx, dty, dtz, pn,
                     h0, h1, h2, max_overlap, youngs_star, shear_star, damping_ratio, static_friction,
                     yield_pressure, damping_time, spring_limit, dt):
    """Normal and tangential force of one contact in contact (overlap > 0), on the body the normal
    points to (particle j of a pair; the particle of a wall contact).

    (vtx, vty, vtz): tangential relative velocity at the contact (increments the spring);
    (dtx, dty, dtz), pn: tangential and normal relative velocity the damping acts on;
    (h0, h1, h2), max_overlap: the contact's history.
    Returns (fn, f_elastic, ftx, fty, ftz, new h0, h1, h2, new max_overlap): fn the normal force
    along n (elastic + damping, not clamped), f_elastic its elastic part (rolling friction's load)."""
    if yield_pressure > 0.0:
        f_el, s_n, new_max = thornton_normal(youngs_star, r_star, yield_pressure, overlap, max_overlap)
    else:   # Hertz: thornton_normal's own path for p_y <= 0, without its tests
        f_el, s_n = hertz_normal(youngs_star, r_star, overlap)
        new_max = overlap if overlap > max_overlap else max_overlap
    fn = f_el - viscous_damping_coefficient(damping_ratio, s_n, m_star) * pn
    if damping_time > 0.0:   # Kuwabara-Kono on top of EDEM's damping (off: bitwise unchanged)
        fn -= kuwabara_kono_damping_coefficient(damping_time, s_n) * pn
    s_t = mindlin_tangential_stiffness(shear_star, r_star, overlap)
    c_t = viscous_damping_coefficient(damping_ratio, s_t, m_star)
    ftx, fty, ftz, hx, hy, hz = tangential_force_damped(
        nx, ny, nz, h0, h1, h2, vtx, vty, vtz, dtx, dty, dtz, dt, s_t, c_t,
        static_friction * abs(fn), spring_limit)
    return fn, f_el, ftx, fty, ftz, hx, hy, hz, new_max
