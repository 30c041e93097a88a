"""Shared helpers for the DEM engine tests."""
import copy
import math
import textwrap

import numpy as np

from dem.runner import build_simulation
from dem.scenario import parse_scenario


# a valid scenario file (one glass sphere dropped on a steel plate): the scenario tests edit it; the line numbers
# their expected messages name are those of this text
GOOD = textwrap.dedent("""\
    time_step: 1e-7
    duration: 2.0e-5
    gravity: [0.0, 0.0, -9.81]
    output_interval: 1e-6
    threads: 1
    materials:
      glass: {density: 2800.0, youngs_modulus: 4.8e10, poisson: 0.2}
      steel: {density: 7850.0, shear_modulus: 7.0e10, poisson: 0.3}
    interactions:
      - {materials: [glass, steel], restitution: 0.5, static_friction: 0.3, rolling_friction: 0.0}
    particles:
      - {position: [0, 0, 0.0101], radius: 0.01, material: glass, velocity: [0, 0, -0.2], angular_velocity: [0, 0, 0]}
    walls:
      - {name: plate, point: [0, 0, 0], normal: [0, 0, 1], material: steel}
    """)


def base_scenario(**overrides):
    sc = {
        "time_step": 1.0e-7,
        "duration": 1.0e-4,
        "gravity": [0.0, 0.0, 0.0],
        "output_interval": 1.0e-5,
        "materials": {"a": {"density": 2800.0, "youngs_modulus": 4.8e10, "poisson": 0.2},
                      "b": {"density": 7850.0, "youngs_modulus": 2.0e11, "poisson": 0.3}},
        "interactions": [
            {"materials": ["a", "a"], "restitution": 1.0, "static_friction": 0.0, "rolling_friction": 0.0},
            {"materials": ["a", "b"], "restitution": 1.0, "static_friction": 0.0, "rolling_friction": 0.0}],
        "particles": [{"position": [0.0, 0.0, 0.0], "radius": 0.01, "material": "a"}],
    }
    sc = copy.deepcopy(sc)
    sc.update(overrides)
    return sc


def simulation(scenario_dict, **kw):
    """(Scenario, Simulation) for a scenario dict, with initial forces computed."""
    sc = parse_scenario(scenario_dict)
    sim = build_simulation(sc, **kw)
    sim.compute_initial_forces()
    return sc, sim


def two_material_impact(mat_sphere, mat_other, radius, speed, restitution=1.0, friction=0.0,
                        on_wall=True, radius2=None, vt=0.0, spin=(0.0, 0.0, 0.0), rolling=0.0,
                        steps_per_contact=2000):
    """Scenario for one sphere hitting a plane (z=0) or a second sphere, with the Hertz time step.

    The bodies start just touching; the sphere moves with (vt, 0, -speed) (w = spin).
    Returns (scenario dict, hertz tuple (overlap, force, duration), effective mass).
    """
    from dem.materials import effective_youngs_modulus, hertz_impact, sphere_mass

    mats = {"s": dict(zip(("youngs_modulus", "poisson", "density"), mat_sphere)),
            "o": dict(zip(("youngs_modulus", "poisson", "density"), mat_other))}
    e_star = effective_youngs_modulus(mat_sphere[0], mat_sphere[1], mat_other[0], mat_other[1])
    m1 = float(sphere_mass(radius, mat_sphere[2]))
    inter = [{"materials": ["s", "o"], "restitution": restitution, "static_friction": friction,
              "rolling_friction": rolling}]
    if on_wall:
        r_star, m_star = radius, m1
        particles = [{"position": [0.0, 0.0, radius], "radius": radius, "material": "s",
                      "velocity": [vt, 0.0, -speed], "angular_velocity": list(spin)}]
        walls = [{"name": "plate", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "o"}]
    else:
        r2 = radius if radius2 is None else radius2
        m2 = float(sphere_mass(r2, mat_other[2]))
        r_star, m_star = radius * r2 / (radius + r2), m1 * m2 / (m1 + m2)
        # sphere 2 below at rest frame: relative approach speed `speed` split by momentum (centre-of-mass frame)
        v1 = speed * m2 / (m1 + m2)
        v2 = -speed * m1 / (m1 + m2)
        particles = [{"position": [0.0, 0.0, radius], "radius": radius, "material": "s",
                      "velocity": [vt * m2 / (m1 + m2), 0.0, -v1], "angular_velocity": list(spin)},
                     {"position": [0.0, 0.0, -r2], "radius": r2, "material": "o",
                      "velocity": [-vt * m1 / (m1 + m2), 0.0, -v2]}]
        walls = []
    hertz = hertz_impact(e_star, r_star, m_star, speed)
    dt = hertz[2] / steps_per_contact
    sc = {"time_step": dt, "duration": 3 * hertz[2], "gravity": [0.0, 0.0, 0.0],
          "output_interval": dt, "materials": mats, "interactions": inter,
          "particles": particles, "walls": walls}
    return sc, hertz, m_star


def run_impact(sim, max_steps, on_wall=True):
    """Step until separation; returns dict(peak_force, peak_overlap, duration, sim)."""
    peak_f = 0.0
    peak_d = 0.0
    prev = 0.0
    duration = None
    for k in range(max_steps):
        sim.run_steps(1)
        if on_wall:
            d = float(sim.wall_overlap[0, 0])
            f = float(sim.wall_fn[0, 0])
        else:
            d = float(sim.pair_overlap[0]) if sim.pair_overlap.size else 0.0
            f = float(sim.pair_normal[0]) if sim.pair_normal.size else 0.0
        peak_f = max(peak_f, f)
        peak_d = max(peak_d, d)
        if d <= 0.0 and prev > 0.0:
            # linear interpolation of the overlap to zero within the last step
            duration = (sim.step - 1 + prev / (prev - d)) * sim.dt
            break
        prev = d
    return {"peak_force": peak_f, "peak_overlap": peak_d, "duration": duration}


__all__ = ["GOOD", "base_scenario", "simulation", "two_material_impact", "run_impact", "math", "np"]
