"""The pot's impact on the plate as one effective contact: a one-degree-of-freedom emulator of the DEM.

The bonded pot's plate force over a drop follows, to a few per cent, the impact of a rigid mass on
one nonlinear contact.  This module integrates that contact, ``m x'' = -F(x, x', history)``, with

* elastic loading ``F_el = K x**n`` (Hertz: n = 3/2, K = 4/3 E* sqrt(R*)); K and n are fitted to the
  DEM's peak forces at the measured drop heights (:func:`fit_power_law`), so the emulator carries
  the calibrated DEM's height dependence;
* EDEM's viscous damping ``2 sqrt(5/6) |beta| sqrt(S m) x'`` with S = dF_el/dx the tangent
  stiffness (for any n it gives a restitution independent of the impact speed, like the DEM);
* optionally Kuwabara-Kono damping ``A S x'`` (A: dissipative time, s): restitution then falls as
  the impact speed rises (``rate_dependent_damping``);
* optionally Thornton's elastic-perfectly-plastic law generalised to any n (``plastic_yield``):
  beyond the yield force F_y the loading is linear with the tangent at yield, unloading follows
  ``F_max ((x - x_p)/(x_max - x_p))**n`` with the elastic tangent of x_max, so that for n = 3/2
  it is exactly Thornton (1997) (x_max - x_p = F_max / (K x_max**(n-1)) = 3 F_max / (4 E* a_max)).

and the sensor side of the measurement: the largest of the frames a scanning sensor takes of the
pulse (``sensor_sampling``), and per-sensel clipping at a saturation pressure
(``sensor_saturation``).  SI units throughout.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

N_STEPS = 2000          # integration steps over the elastic contact time: peak force to < 1e-4
SQRT_5_OVER_6 = 0.9128709291752769


@njit(cache=True)
def elastic_force(x, x_max, f_max, stiffness, exponent, yield_force):
    """(force, tangent stiffness) of the effective contact at overlap x, given the largest overlap
    x_max so far and the force f_max reached there (used only once yielded)."""
    if x <= 0.0:
        return 0.0, 0.0
    if yield_force <= 0.0:
        f = stiffness * x ** exponent
        return f, exponent * f / x
    x_y = (yield_force / stiffness) ** (1.0 / exponent)
    s_y = exponent * yield_force / x_y
    if x >= x_max:  # loading
        if x <= x_y:
            f = stiffness * x ** exponent
            return f, exponent * f / x
        return yield_force + s_y * (x - x_y), s_y
    if x_max <= x_y:  # unloading, never yielded
        f = stiffness * x ** exponent
        return f, exponent * f / x
    width = f_max / (stiffness * x_max ** (exponent - 1.0))  # x_max - x_p
    x_p = x_max - width
    if x <= x_p:
        return 0.0, 0.0
    r = (x - x_p) / width
    f = f_max * r ** exponent
    return f, exponent * f / (x - x_p)


@njit(cache=True)
def impact(mass, impact_velocity, stiffness, exponent, damping_ratio, damping_time, yield_force, pulse):
    """Integrate one impact.  pulse: preallocated array that receives the force at every step.

    Returns (peak_force, rebound_velocity, contact_duration, time_step, n_samples)."""
    x_ref = ((exponent + 1.0) * mass * impact_velocity ** 2 / (2.0 * stiffness)) ** (1.0 / (exponent + 1.0))
    dt = 3.0 * x_ref / impact_velocity / N_STEPS
    x = 0.0
    u = impact_velocity  # overlap rate (> 0: approaching)
    x_max = 0.0
    f_max = 0.0
    peak = 0.0
    n = 0
    c_edem = 2.0 * SQRT_5_OVER_6 * abs(damping_ratio)
    acc = 0.0
    while n < pulse.size:
        u_half = u + 0.5 * dt * acc
        x += dt * u_half
        if x > x_max:
            f_el, s = elastic_force(x, x, 0.0, stiffness, exponent, yield_force)
            x_max = x
            f_max = f_el
        else:
            f_el, s = elastic_force(x, x_max, f_max, stiffness, exponent, yield_force)
        if s > 0.0:
            f = f_el + (c_edem * math.sqrt(s * mass) + damping_time * s) * u_half
        else:
            f = 0.0
        if f > peak:
            peak = f
        pulse[n] = f
        n += 1
        acc = -f / mass
        u = u_half + 0.5 * dt * acc
        if n > 2 and s == 0.0 and u < 0.0:
            break
        if x <= 0.0 and u < 0.0:
            break
    return peak, -u, n * dt, dt, n


@njit(cache=True)
def sampled_peaks(pulse, n_samples, dt, scan_interval, n_phases, out):
    """Largest frame of a sensor that scans every scan_interval, for n_phases phases evenly spread
    over one interval, as a fraction of the pulse's peak (0 when every frame misses the pulse)."""
    peak = 0.0
    for i in range(n_samples):
        if pulse[i] > peak:
            peak = pulse[i]
    duration = n_samples * dt
    if scan_interval < dt:  # faster than the stored pulse resolves: reads the peak
        for k in range(n_phases):
            out[k] = 1.0
        return
    for k in range(n_phases):
        t = (k + 0.5) / n_phases * scan_interval
        best = 0.0
        while t < duration:
            s = t / dt - 1.0  # pulse[i] is the force at time (i + 1) dt
            i = int(math.floor(s))
            lam = s - i
            if i < 0:
                f = pulse[0] * (1.0 + s)
            elif i >= n_samples - 1:
                f = pulse[n_samples - 1]
            else:
                f = (1.0 - lam) * pulse[i] + lam * pulse[i + 1]
            if f > best:
                best = f
            t += scan_interval
        out[k] = best / peak if peak > 0.0 else 0.0


def saturated_fraction(force, sensel_fractions, sensel_area, saturation_pressure, threshold_pressure=0.0):
    """Fraction of the true force a mat reads when each sensel clips at saturation_pressure and
    reads 0 below threshold_pressure; sensel_fractions: the share of the force on each loaded
    sensel (sums to 1, from the DEM's plate contacts at the peak)."""
    w = np.asarray(sensel_fractions, float)
    load = force * w / sensel_area
    p = np.minimum(load, saturation_pressure)
    p = np.where(p < threshold_pressure, 0.0, p)
    return float(np.sum(p) * sensel_area / force) if force > 0 else 0.0


def drop_response(mass, drop_height, stiffness, exponent, damping_ratio, damping_time=0.0, yield_force=0.0,
                  scan_interval=0.0, n_phases=32, gravity=9.81):
    """One drop of the effective contact: dict with peak force, restitution, duration and, if
    scan_interval > 0, the sampled fractions of the peak over n_phases phases."""
    v0 = math.sqrt(2.0 * gravity * drop_height)
    pulse = np.empty(40 * N_STEPS)
    peak, v_r, duration, dt, n = impact(mass, v0, stiffness, exponent, damping_ratio, damping_time,
                                        yield_force, pulse)
    out = {"peak_force": peak, "restitution": max(v_r, 0.0) / v0, "contact_duration": duration,
           "impact_velocity": v0}
    if scan_interval > 0:
        fr = np.empty(n_phases)
        sampled_peaks(pulse, n, dt, scan_interval, n_phases, fr)
        out["sampled_fractions"] = fr
    out["pulse"] = pulse[:n].copy()
    out["time_step"] = dt
    return out


def fit_power_law(mass, drop_heights, peak_forces, damping_ratio, gravity=9.81):
    """Stiffness K and exponent n of the effective contact that reproduce peak forces measured in
    the DEM at the given drop heights (m), least squares in log force.  Returns (K, n, rel errors)."""
    from scipy.optimize import least_squares

    h = np.asarray(drop_heights, float)
    f = np.asarray(peak_forces, float)
    if h.size < 2 or np.unique(h).size < 2:
        raise ValueError("fit_power_law: peak forces at two or more drop heights are needed")
    # start from the elastic relation F = K^(1/(n+1)) ((n+1) m v^2 / 2)^(n/(n+1))
    b, _ = np.polyfit(np.log(h), np.log(f), 1)
    b = float(np.clip(b, 0.2, 0.9))
    # inside the fit's bounds on n (least_squares refuses a start outside them: forces whose log slope is below
    # 1/3 or above 0.8 stopped the fit with "Initial guess is outside of provided bounds")
    n0 = float(np.clip(b / (1.0 - b), 0.5, 4.0))
    e_ref = 0.5 * (n0 + 1.0) * mass * 2.0 * gravity * h.mean()
    k0 = (f.mean() / e_ref ** (n0 / (n0 + 1.0))) ** (n0 + 1.0)

    def resid(p):
        k, n = math.exp(p[0]), p[1]
        return [math.log(drop_response(mass, hi, k, n, damping_ratio)["peak_force"] / fi) for hi, fi in zip(h, f)]

    sol = least_squares(resid, [math.log(k0), n0], bounds=([-np.inf, 0.5], [np.inf, 4.0]))
    k, n = math.exp(sol.x[0]), float(sol.x[1])
    return k, n, np.expm1(np.asarray(resid(sol.x)))
