"""Velocity-Verlet (kick-drift-kick) integration of translation and rotation of spheres.

A step is: half kick (v += F/m dt/2, w += T/I dt/2), drift (x += v dt), force evaluation with the
new positions and half-step velocities, half kick.  Particles with prescribed velocity ("fixed")
have inverse mass and inverse inertia 0, so their velocities never change.
"""
import math

from numba import njit, prange


@njit(cache=True, inline="always")
def rolling_resisted_spin(wx, wy, wz, resistance_impulse):
    """The spin after a half kick (wx, wy, wz) with the rolling resistance applied implicitly: its impulse
    ``resistance_impulse`` = R dt / (2 I) (R, N m: the summed -mu_r |F_n| R_contact of the particle's contacts
    with the implicit scheme, ``contact_model.ROLLING_IMPLICIT``) takes |w| down along w, and stops it at 0
    rather than reversing it (Coulomb's law for the spin: a sphere whose other torques are below R does not
    turn).  Returns the new (wx, wy, wz); unchanged for an impulse of 0."""
    if resistance_impulse > 0.0:
        s = math.sqrt(wx * wx + wy * wy + wz * wz)
        if s <= resistance_impulse:
            return 0.0, 0.0, 0.0
        f = 1.0 - resistance_impulse / s
        return wx * f, wy * f, wz * f
    return wx, wy, wz


@njit(cache=True, inline="always")  # inlined: no per-call array refcounting
def kick_drift_particle(p, x, v, w, vp, wp, force, torque, rolling_resistance, inv_mass, inv_inertia, mass,
                        gravity, dt, c_pred):
    """Particle p: opening half kick (the rolling resistance applied implicitly, see
    :func:`rolling_resisted_spin`), drift, damping velocity vp = v + F dt c_pred / m, force = m g,
    torque = 0, rolling resistance = 0."""
    half_dt = 0.5 * dt
    a = inv_mass[p] * half_dt
    b = inv_inertia[p] * half_dt
    g = mass[p] if inv_mass[p] > 0.0 else 0.0
    for c in range(3):
        v[p, c] += force[p, c] * a
        w[p, c] += torque[p, c] * b
    if rolling_resistance[p] != 0.0:
        w[p, 0], w[p, 1], w[p, 2] = rolling_resisted_spin(w[p, 0], w[p, 1], w[p, 2], rolling_resistance[p] * b)
        rolling_resistance[p] = 0.0
    for c in range(3):
        x[p, c] += v[p, c] * dt
        vp[p, c] = v[p, c] + force[p, c] * inv_mass[p] * c_pred
        wp[p, c] = w[p, c] + torque[p, c] * inv_inertia[p] * c_pred
        force[p, c] = g * gravity[c]
        torque[p, c] = 0.0


@njit(cache=True, parallel=True)
def reset_forces(force, torque, rolling_resistance, mass, inv_mass, gravity):
    """force = m g for free particles (0 for fixed ones), torque = 0, rolling resistance = 0."""
    for p in prange(force.shape[0]):
        g = mass[p] if inv_mass[p] > 0.0 else 0.0
        rolling_resistance[p] = 0.0
        for c in range(3):
            force[p, c] = g * gravity[c]
            torque[p, c] = 0.0


@njit(cache=True, parallel=True)
def kick_drift_predict(x, v, w, vp, wp, force, torque, rolling_resistance, inv_mass, inv_inertia, mass,
                       gravity, dt, damping_prediction):
    """One parallel region for the start of a step: half kick, drift, the damping velocity
    vp = v + damping_prediction F_old dt/(2m) (0: the mid-step velocity, as LAMMPS/LIGGGHTS;
    1: predicted at the end of the step), then force = m g, torque = 0."""
    c_pred = damping_prediction * (0.5 * dt)
    for p in prange(v.shape[0]):
        kick_drift_particle(p, x, v, w, vp, wp, force, torque, rolling_resistance, inv_mass, inv_inertia, mass,
                            gravity, dt, c_pred)


@njit(cache=True, parallel=True)
def predict_velocities(v, w, vp, wp, force, torque, inv_mass, inv_inertia, half_dt):
    """vp = v + F dt/(2m), wp = w + T dt/(2I) (F, T from the last force evaluation)."""
    for p in prange(v.shape[0]):
        a = inv_mass[p] * half_dt
        b = inv_inertia[p] * half_dt
        for c in range(3):
            vp[p, c] = v[p, c] + force[p, c] * a
            wp[p, c] = w[p, c] + torque[p, c] * b
