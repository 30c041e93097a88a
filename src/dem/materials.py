"""Material properties, mixing rules, characteristic time steps and the restitution mapping."""
from __future__ import annotations

import math
import numpy as np


def shear_from_youngs(youngs_modulus, poisson):
    return youngs_modulus / (2.0 * (1.0 + poisson))


def youngs_from_shear(shear_modulus, poisson):
    return 2.0 * shear_modulus * (1.0 + poisson)


def effective_youngs_modulus(e1, nu1, e2, nu2):
    """E* = 1 / ((1 - nu1^2)/E1 + (1 - nu2^2)/E2)."""
    return 1.0 / ((1.0 - nu1 ** 2) / e1 + (1.0 - nu2 ** 2) / e2)


def effective_shear_modulus(g1, nu1, g2, nu2):
    """G* = 1 / ((2 - nu1)/G1 + (2 - nu2)/G2)."""
    return 1.0 / ((2.0 - nu1) / g1 + (2.0 - nu2) / g2)


def sphere_mass(radius, density):
    return 4.0 / 3.0 * math.pi * np.asarray(radius) ** 3 * density


def sphere_inertia(mass, radius):
    return 0.4 * np.asarray(mass) * np.asarray(radius) ** 2


def rayleigh_time_step(radius, density, shear_modulus, poisson):
    """T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766)."""
    return math.pi * radius * math.sqrt(density / shear_modulus) / (0.1631 * poisson + 0.8766)


def edem_damping_ratio(restitution):
    """beta = ln e / sqrt(ln^2 e + pi^2)."""
    if restitution >= 1.0:
        return 0.0
    le = math.log(restitution)
    return le / math.sqrt(le * le + math.pi ** 2)


def hertz_impact(effective_youngs, effective_radius, effective_mass, speed):
    """Closed-form elastic Hertz impact: (peak_overlap, peak_force, contact_duration)."""
    delta = (15.0 * effective_mass * speed ** 2 / (16.0 * effective_youngs * math.sqrt(effective_radius))) ** 0.4
    force = 4.0 / 3.0 * effective_youngs * math.sqrt(effective_radius) * delta ** 1.5
    duration = 2.868265699 * (effective_mass ** 2 / (effective_radius * effective_youngs ** 2 * speed)) ** 0.2
    return delta, force, duration


def hertz_restitution(damping_ratio):
    """Restitution coefficient that Hertz + EDEM damping actually produces for a given beta.

    In units of the Hertz overlap and time scales the normal impact obeys
    y'' = -y^(3/2) - sqrt(5) |beta| y^(1/4) y',  y(0) = 0, y'(0) = 1, independent of speed, size and
    stiffness; e is -y' when y returns to 0 (with no tensile clamp).  Integrated with scipy's DOP853.
    """
    from scipy.integrate import solve_ivp

    b = abs(float(damping_ratio))
    if b == 0.0:
        return 1.0
    c = math.sqrt(5.0) * b

    def rhs(_t, s):
        y, yd = s
        yp = max(y, 0.0)
        return [yd, -yp ** 1.5 - c * yp ** 0.25 * yd]

    def back(_t, s):
        return s[0]
    back.terminal = True
    back.direction = -1
    # start slightly inside to avoid the event at t = 0
    t0 = 1e-9
    sol = solve_ivp(rhs, (t0, 50.0), [t0, 1.0], method="DOP853", rtol=1e-11, atol=1e-13, events=back)
    if sol.t_events[0].size == 0:
        return 0.0
    return float(-sol.y_events[0][0][1])
