"""Drop-impact test: a packed, bonded pot released above a steel plate (Zeng et al. 2022).

``load_params`` reads a parameter set in the paper's names and units (YAML or JSON) and converts
it to SI once; ``run_drop(pot_dir_or_arrays, params, drop_height)`` runs one drop and returns a
:class:`DropResult`; ``write_drop(result, outdir)`` writes it atomically.  ``potcal drop``
does both.

The pot starts ``start_gap`` (default 0.5 mm) above the plate with the analytic free-fall
velocity sqrt(2 g (h - gap)): in free fall under uniform gravity nothing inside the pot changes,
so skipping the fall leaves the impact the same (tested against the full fall).  Times are also
given in the frame of the full fall (``t_fall`` = t + sqrt(2 (h - gap) / g)): the paper's EDEM
saved the state every 1e-4 s from the release, so the stored-interval peak uses that grid.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from dem import __version__
from dem.atomic import publish, write_text
from dem.errors import BlowUpError, ScenarioError
from dem.runner import Probe
from dem.scenario import Scenario
from dem.vtk import frame_of, write_series

from . import params as params_table
from .presets import PRESETS, TIME_STEP_STUDY

GRAVITY = 9.81
STEEL = {"density": 7850.0, "shear_modulus": 7.0e10, "poisson": 0.3}   # plate, 5 mm, modelled as a plane
STORAGE_INTERVAL = 1.0e-4      # s, the paper's data storage interval
HISTORY_INTERVAL = 1.0e-5      # s, at most this between rows of force_history.csv
DEFAULT_RAYLEIGH_FRACTION = 0.01   # converged step: see benchmarks/dem/results/timestep.json (bench_timestep.py)
DEFAULT_START_GAP = 5.0e-4     # m
# s the run goes on after the pot has left the plate: after it only gravity acts on the centre of mass, whose
# ballistic apex gives the rebound.  2 ms until 2026-12-21: in the 123 drops of the default study run so (bda2f33)
# none touched the plate again within 2 ms, and the apex 0.25-1 ms after the separation gave each run's
# restitution to 4e-8 (benchmarks/separation_hold.py, benchmarks/results/separation_hold.json).  The hold is
# prolonged, up to SEPARATION_LOOKAHEAD, while a sphere is heading for the plate (:func:`heading_for_plate`).
SEPARATION_HOLD = 5.0e-4
SEPARATION_LOOKAHEAD = 2.0e-3  # s: the old hold; a sphere that would reach the plate within it keeps the run going
ROLLING_TORQUES = ("capped", "uncapped", "implicit")   # dem.scenario's interaction key rolling_torque

# the parameters: potcal/model/params.py (one table)
PARAMS = params_table.REQUIRED
OPTIONAL_PARAMS = params_table.OPTIONAL
ADDED_MASS_TOP_FRACTION = 0.2  # added mass goes to the spheres whose centre is in the top 20 % of the fill

# the paper's optimum (Section 3.4): X5, X9, X11 from the Box-Behnken, the rest at their means
PAPER_OPTIMUM = {
    "pot_poisson_ratio": 0.37, "pot_shear_modulus_MPa": 1.4, "restitution_pot_pot": 0.37,
    "static_friction_pot_pot": 0.84, "rolling_friction_pot_pot": 0.35, "restitution_pot_steel": 0.21,
    "static_friction_pot_steel": 0.79, "rolling_friction_pot_steel": 0.28,
    "bond_stiffness_MN_per_m3": 0.53, "ultimate_stress_MPa": 0.11, "bond_radius_mm": 1.97,
}


# ----------------------------------------------------------------------------- parameters
def validate_params(paper: dict, source="parameters") -> dict:
    """Check a parameter set in paper names/units; return it converted to SI (:func:`params.to_si`)."""
    return params_table.to_si(paper, source)


def load_params(spec) -> tuple[dict, "params_table.PotModel"]:
    """(paper-unit dict, the checked SI parameter set :class:`~potcal.model.params.PotModel`) from a YAML/JSON
    file path or a dict."""
    if isinstance(spec, dict):
        paper = dict(spec)
        source = "parameters"
    else:
        path = Path(spec)
        try:
            text = path.read_text()
        except OSError as exc:
            raise ScenarioError(f"{path}: cannot read parameter file: {exc.strerror or exc}") from None
        if path.suffix.lower() == ".json":
            try:
                paper = json.loads(text)
            except json.JSONDecodeError as exc:
                raise ScenarioError(f"{path}: not valid JSON: {exc}") from None
        else:
            from dem.yaml12 import load_yaml
            paper = load_yaml(text, str(path))
        paper = dict(paper) if isinstance(paper, dict) else paper
        source = str(path)
    return paper, params_table.pot_model(paper, source)


# ----------------------------------------------------------------------------- scenario
def drop_scenario(x, radius, density, model, drop_height, start_gap=DEFAULT_START_GAP,
                  rayleigh_fraction=DEFAULT_RAYLEIGH_FRACTION, duration=0.05, threads=1,
                  time_step=None, bond_formation_distance=None, contact_while_bonded=True,
                  rolling_torque="capped", plate_material=None):
    """The drop's :class:`~dem.scenario.Scenario` (SI): the pot x (bottom at z = 0) placed start_gap above
    the plate at z = 0, falling at the analytic velocity, of the parameter set ``model``
    (:class:`~potcal.model.params.PotModel`, whose bond law goes to the engine whole); returns
    (scenario, v0, gap).

    Two conventions EDEM leaves unstated (issue 13): ``bond_formation_distance`` (m), the centre
    distance below which two spheres bond (None: 2 R_B, the bond disc's diameter, our default; EDEM
    judges it by a contact radius it says must exceed the physical one); ``contact_while_bonded``:
    whether spheres joined by an intact bond also push through Hertz-Mindlin (True, our default);
    ``rolling_torque``: how EDEM's constant directional rolling torque is applied (``dem.scenario``'s
    interaction key): ``capped`` at I |w| / dt per contact (the engine's default), ``uncapped`` (EDEM's torque
    as documented) or ``implicit`` (summed per sphere and applied in its half kicks, so that it stops a spin
    without reversing it: the one of the three that converges with the time step, docs/timestep.md).  ``plate_material``: the plate's
    density, shear_modulus (SI) and poisson (default :data:`STEEL`, the paper's steel)."""
    if not drop_height > 0:
        raise ScenarioError(f"drop height must be positive, got {drop_height * 1e3:g} mm")
    gap = min(float(start_gap), float(drop_height))
    if gap < 0:
        raise ScenarioError(f"start gap must be >= 0, got {start_gap * 1e3:g} mm")
    if model.bond_radius < radius * (1 - 1e-12):
        raise ScenarioError(f"bond_radius_mm: {model.bond_radius * 1e3:g} mm is smaller than the particle "
                            f"radius {radius * 1e3:g} mm")
    v0 = math.sqrt(2.0 * GRAVITY * (drop_height - gap))
    z0 = float(np.min(x[:, 2] - radius))
    pos = x.copy()
    pos[:, 2] += gap - z0
    settings = {
        "time_step": time_step if time_step is not None else {"rayleigh_fraction": rayleigh_fraction},
        "duration": duration,
        "gravity": [0.0, 0.0, -GRAVITY],
        "output_interval": 1.0,
        "threads": threads,
        "materials": {"pot": {"density": density, "shear_modulus": model.shear_modulus, "poisson": model.poisson},
                      "steel": dict(STEEL if plate_material is None else plate_material)},
        "interactions": [
            {"materials": ["pot", "pot"], "restitution": model.restitution_pp,
             "static_friction": model.static_friction_pp, "rolling_friction": model.rolling_friction_pp},
            dict({"materials": ["pot", "steel"], "restitution": model.restitution_ps,
                  "static_friction": model.static_friction_ps, "rolling_friction": model.rolling_friction_ps},
                 **_plate_contact_extras(model))],
        "walls": [{"name": "plate", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "steel"}],
        "bonds": {"materials": ["pot", "pot"], "law": model.bond_law(),
                  "contact_while_bonded": bool(contact_while_bonded)},
    }
    if rolling_torque not in ROLLING_TORQUES:
        raise ScenarioError(f"rolling torque: expected one of {', '.join(ROLLING_TORQUES)}, got {rolling_torque!r}")
    if rolling_torque != "capped":   # (capped: the scenario as it always was)
        for inter in settings["interactions"]:
            inter["rolling_torque"] = rolling_torque
    if bond_formation_distance is not None:
        if not bond_formation_distance > 0:
            raise ScenarioError(f"bond formation distance must be positive, got {bond_formation_distance * 1e3:g} mm")
        settings["bonds"]["formation_distance"] = float(bond_formation_distance)
    sc = Scenario.from_arrays(settings, position=pos, radius=radius, material="pot",
                              velocity=np.array([0.0, 0.0, -v0]), source="drop")
    return sc, v0, gap


def _plate_contact_extras(model):
    """Scenario interaction keys of the optional pot-plate mechanisms (only those switched on)."""
    out = {}
    if (model.yield_pressure_ps or 0.0) > 0.0:
        out["yield_pressure"] = model.yield_pressure_ps
    if (model.damping_time_ps or 0.0) > 0.0:
        out["damping_time"] = model.damping_time_ps
    return out


FASTEST_SPHERE_STEP = 3.0e-7   # s per sphere and step: a quarter of the fastest drop measured on one core
SHORTEST_CONTACT = 3.0e-3      # s: no drop of a pot ends sooner after its first touch (about 7 ms measured)


def check_declared_runtime(shortest_run, dt, n_spheres):
    """Before the run: refuse a drop that cannot finish within the runtime its rule declares
    (potcal.limits.declared_runtime), from the fewest steps it can take (``shortest_run`` over ``dt``) at the
    fastest a sphere-step can go (:data:`FASTEST_SPHERE_STEP`); outside a rule with a runtime, nothing."""
    from ..limits import declared_runtime
    what, runtime_min = declared_runtime()
    if not runtime_min:
        return
    steps = shortest_run / dt
    seconds = steps * n_spheres * FASTEST_SPHERE_STEP
    if seconds > 60.0 * runtime_min:
        raise ScenarioError(
            f"{what}: this drop takes at least {steps:.3g} steps of {n_spheres} spheres (time step {dt:.3g} s), "
            f"at least {seconds / 60:.3g} min at the fastest measured speed, more than the {runtime_min:g} min "
            "its rule declares (resources: runtime): raise the time step (dem.rayleigh_fraction) or the runtime")


MAX_VTK_FRAME_VALUES = 1_500_000   # spheres x frames held until written (a frame holds about 1.2 kB a sphere: 1.8 GB)


def vtk_frame_steps(vtk_interval, dt, longest_run, n_spheres):
    """Steps between ParaView frames for a frame every ``vtk_interval`` s (None: no frames), refused before
    the run where the interval is not a positive number or the frames the run can take (its longest
    simulated time over the interval, times the spheres) would pass :data:`MAX_VTK_FRAME_VALUES`."""
    if vtk_interval is None:
        return None
    if not (math.isfinite(vtk_interval) and vtk_interval > 0):
        raise ScenarioError(f"--vtk-ms (paraview.vtk_frame_interval_ms): a frame interval > 0, got "
                            f"{vtk_interval * 1e3:g} ms")
    steps = max(1, int(round(vtk_interval / dt)))
    frames = longest_run / (steps * dt) + 2
    if frames * n_spheres > MAX_VTK_FRAME_VALUES:
        raise ScenarioError(
            f"--vtk-ms (paraview.vtk_frame_interval_ms): {vtk_interval * 1e3:g} ms would hold up to {frames:.3g} "
            f"frames of {n_spheres} spheres in memory, more than the limit of {MAX_VTK_FRAME_VALUES:.3g} sphere "
            f"frames; at least {longest_run * n_spheres / (MAX_VTK_FRAME_VALUES - 2 * n_spheres) * 1e3:.3g} ms")
    return steps


def add_top_mass(position, radius, mass, inertia, added_mass, top_fraction=ADDED_MASS_TOP_FRACTION):
    """Distribute ``added_mass`` (kg) over the spheres whose centre lies in the top ``top_fraction``
    of the fill height (lowest sphere bottom to highest sphere top), in proportion to their masses:
    each selected mass and inertia is scaled by 1 + added_mass / (their total mass), so the total
    becomes sum(mass) + added_mass and I = 2/5 m R^2 stays consistent.
    Returns (mass, inertia, selected indices); the input arrays are not modified."""
    mass = np.array(mass, dtype=float)
    inertia = np.array(inertia, dtype=float)
    added_mass = float(added_mass)
    if not (math.isfinite(added_mass) and added_mass >= 0.0):
        raise ScenarioError(f"added_mass: must be a finite mass >= 0 kg, got {added_mass!r}")
    if added_mass == 0.0:
        return mass, inertia, np.zeros(0, np.int64)
    z = np.asarray(position, dtype=float)[:, 2]
    r = np.broadcast_to(np.asarray(radius, dtype=float), z.shape)
    bottom = float(np.min(z - r))
    top = float(np.max(z + r))
    sel = np.nonzero(z >= bottom + (1.0 - top_fraction) * (top - bottom))[0]
    if sel.size == 0:   # (cannot happen: the highest sphere's centre is within R of the top)
        sel = np.array([int(np.argmax(z))])
    factor = 1.0 + added_mass / float(np.sum(mass[sel]))
    mass[sel] *= factor
    inertia[sel] *= factor
    return mass, inertia, sel


@dataclass
class DropResult:
    history: pd.DataFrame
    summary: dict
    plate_contacts: dict
    final_particles: pd.DataFrame
    frames: list = field(default_factory=list)   # optional VTK frames (dem.vtk.Frame)


def storage_step_after(step, dt, t_off, interval=STORAGE_INTERVAL):
    """The smallest step after ``step`` whose time (``t_off`` + step * dt, s since the release) is the
    nearest step to a point of the save grid (multiples of ``interval``): where EDEM would write the
    geometry's force.  Every grid point after ``step`` gets its own step while dt < interval."""
    k = math.ceil(((step + 0.5) * dt + t_off) / interval)
    s = int(round((k * interval - t_off) / dt))
    while s <= step:
        k += 1
        s = int(round((k * interval - t_off) / dt))
    return s


STORAGE_PHASES = 64            # phases of the save grid over which the stored peak is averaged


def stored_peaks_by_phase(t, force, interval=STORAGE_INTERVAL, n_phases=STORAGE_PHASES):
    """The peak a save grid of ``interval`` would store, at each of ``n_phases`` evenly spaced phases of
    the grid (phase m: grid points m * interval / n_phases + k * interval, k integer; phase 0 is the
    drop's own grid, multiples of the interval from the release): an array of n_phases peaks.

    ``t`` (s, increasing) and ``force`` are a finely sampled force history; each grid point takes the
    nearest sample, as EDEM writes the force of the step nearest its save time (a drop's history holds
    its grid steps, so phase 0 is ``peak_force_stored_N`` exactly).  A phase whose grid has no point
    inside the history stores nothing (0).
    """
    t = np.asarray(t, dtype=float)
    force = np.asarray(force, dtype=float)
    if t.ndim != 1 or t.shape != force.shape or t.size == 0:
        raise ValueError(f"stored_peaks_by_phase: t and force must be 1-D of one length, got {t.shape} "
                         f"and {force.shape}")
    if not (interval > 0 and int(n_phases) >= 1):
        raise ValueError(f"stored_peaks_by_phase: interval > 0 and n_phases >= 1 expected, got {interval!r}, "
                         f"{n_phases!r}")
    peaks = np.zeros(int(n_phases))
    for m in range(int(n_phases)):
        phase = m * interval / n_phases
        k = np.arange(math.ceil((t[0] - phase) / interval), math.floor((t[-1] - phase) / interval) + 1)
        if k.size == 0:
            continue
        grid = phase + k * interval
        right = np.minimum(np.searchsorted(t, grid), t.size - 1)
        left = np.maximum(right - 1, 0)
        nearest = np.where(np.abs(t[left] - grid) <= np.abs(t[right] - grid), left, right)
        peaks[m] = float(np.max(force[nearest]))
    return peaks


def stored_peak_over_phases(t, force, interval=STORAGE_INTERVAL, n_phases=STORAGE_PHASES):
    """(mean, min, max) over the grid's phases of the stored peak (:func:`stored_peaks_by_phase`).

    Where the grid falls on an impact is set by the release time and the fall height, which the paper
    does not tie to its save grid, so the stored peak of one run is one draw; the mean over phases is
    what the grid stores in expectation, and it does not jump with the height as one phase does (a
    spike shorter than the interval, such as the bottom layer's 0.1 ms first touch, is caught at some
    phases only).  For a half-sine pulse of duration T >= interval the mean is
    (2 T / (pi interval)) sin(pi interval / (2 T)) of its peak and the min cos(pi interval / (2 T)).
    """
    peaks = stored_peaks_by_phase(t, force, interval, n_phases)
    return float(np.mean(peaks)), float(np.min(peaks)), float(np.max(peaks))


def heading_for_plate(z, vz, radius, lookahead):
    """Whether a sphere (centre height z, vertical velocity vz, radius; the plate at z = 0, SI) would reach
    the plate within ``lookahead`` seconds at its present velocity: the drop then runs on after the pot
    has left the plate, so that a second touch is seen (the rebound would otherwise be read off a flight
    that is about to end)."""
    return bool(np.any(z - radius + np.minimum(vz, 0.0) * lookahead < 0.0))


class PlateContactTimes:
    """When the pot's first sphere touches the plate (z = 0) and when the last one leaves it, each between two
    steps: the overlap r - z of each sphere that touches (or leaves) is interpolated linearly between the step
    before and the step after, which is second-order accurate in the step where a step-quantised time would
    be first-order (the contact duration then converges with the step like the forces do).

    ``observe(z, overlap, t)`` at every step (the spheres' heights and plate overlaps at time t) returns
    whether any sphere touches; ``first_contact`` (s) and ``last_release`` (s, the latest time a sphere left
    the plate so far) are None until they happen."""

    def __init__(self, z, radius, t):
        self.radius = np.asarray(radius, dtype=float)
        self.z_before = np.array(z, dtype=float)
        self.t_before = float(t)
        self.touching = np.zeros(len(self.z_before), bool)
        self.first_contact = None
        self.last_release = None

    def observe(self, z, overlap, t):
        touching = np.asarray(overlap) > 0.0
        now = self.radius - np.asarray(z)            # the overlap (negative: the gap) at t
        before = self.radius - self.z_before         # and at the step before
        dt = t - self.t_before
        if self.first_contact is None and touching.any():
            came = touching & ~self.touching
            self.first_contact = float(np.min(self.t_before + dt * _crossing(before[came], now[came])))
        left = self.touching & ~touching
        if left.any():
            t_left = float(np.max(self.t_before + dt * _crossing(before[left], now[left])))
            self.last_release = t_left if self.last_release is None else max(self.last_release, t_left)
        self.touching = touching
        self.z_before = np.array(z, dtype=float)
        self.t_before = float(t)
        return bool(touching.any())


def _crossing(before, after):
    """Where between two steps (0..1) an overlap going from ``before`` to ``after`` crosses 0 (linear)."""
    span = after - before
    frac = np.where(span != 0.0, -before / np.where(span != 0.0, span, 1.0), 1.0)
    return np.clip(frac, 0.0, 1.0)


def run_drop(pot, params, drop_height, *, start_gap=DEFAULT_START_GAP,
             rayleigh_fraction=DEFAULT_RAYLEIGH_FRACTION, time_step=None, after_contact=0.03,
             separation_hold=SEPARATION_HOLD, threads=1, scale_bond_radius=False, vtk_interval=None,
             history_interval=HISTORY_INTERVAL, max_time=None, added_mass=0.0,
             bond_formation_distance=None, contact_while_bonded=True, rolling_torque="capped",
             label=None, plate_material=None, scale_formation_distance=True):
    """One drop.  pot: folder (particles.csv, pot.json) or (x, radius, info); params: file or dict
    in paper units; drop_height in m.  The run stops ``separation_hold`` after the pot has left the
    plate (no plate contact; the rebound then follows from the ballistic flight of the centre of
    mass) or ``after_contact`` after the first contact.  ``added_mass`` (kg): the stem and leaves of a
    whole seedling, carried by the spheres in the top 20 % of the fill (:func:`add_top_mass`).
    ``bond_formation_distance`` (m; None = 2 R_B), ``contact_while_bonded``, ``rolling_torque``,
    ``plate_material``: see :func:`drop_scenario`;
    with ``scale_bond_radius`` the formation distance scales with the bond radius (unless
    ``scale_formation_distance`` is False: a distance fitted on this very packing).  ``label`` names the
    run in its progress bar and log lines (:class:`dem.progress.RunProgress`).

    The steps: the parameters and the pot read (:func:`load_params`, :func:`_read_pot`), the bond radius
    scaled to a coarse pot (:func:`scaled_bonds`), the drop's scenario (:func:`drop_scenario`) and its
    simulation with the added mass (:func:`_start`), the time loop with the drop's probe
    (:class:`DropRecorder`), then what the run measured (:func:`_outcome`) and its summary
    (:func:`_summary`)."""
    t_start = time.perf_counter()
    paper, model = load_params(params)
    x, radius, info = _read_pot(pot)
    drop_height = float(drop_height)
    model, bond_formation_distance = scaled_bonds(model, radius, scale_bond_radius, bond_formation_distance,
                                                  scale_formation_distance)
    fall_time = math.sqrt(2.0 * max(drop_height - min(start_gap, drop_height), 0.0) / GRAVITY)
    est = (math.sqrt(2 * min(start_gap, drop_height) / GRAVITY) if drop_height > 0 else 0) + after_contact + 0.01
    sc, v0, gap = drop_scenario(x, radius, float(info["particle_density_kg_m3"]), model, drop_height, start_gap,
                                rayleigh_fraction, duration=est, threads=threads, time_step=time_step,
                                bond_formation_distance=bond_formation_distance,
                                contact_while_bonded=contact_while_bonded,
                                rolling_torque=rolling_torque, plate_material=plate_material)
    sim, threads_used, pot_mass, top = _start(sc, threads, added_mass)
    setup_seconds = time.perf_counter() - t_start

    hard_end = max_time if max_time is not None else (
        math.sqrt(2 * gap / GRAVITY) + 5.0 * gap / max(v0, 1e-3) + after_contact + 0.05)
    recorder = DropRecorder(sim, fall_time, history_interval, vtk_interval, separation_hold, after_contact,
                            hard_end)
    check_declared_runtime(gap / max(v0, 1e-3) + SHORTEST_CONTACT, sim.dt, sim.n)
    t_loop = time.perf_counter()
    recorder.run(sc, label or f"{drop_height * 1e3:g} mm")
    loop_seconds = time.perf_counter() - t_loop

    hist = recorder.history()
    outcome = _outcome(recorder, hist, gap, v0, drop_height)
    summary = _summary(paper, model, sc, sim, recorder, outcome, info, radius, drop_height, gap,
                       scale_bond_radius=scale_bond_radius, contact_while_bonded=contact_while_bonded,
                       rolling_torque=rolling_torque, added_mass=added_mass, top=top, pot_mass=pot_mass,
                       separation_hold=separation_hold, threads_used=threads_used)
    summary.update({"setup_seconds": setup_seconds, "loop_seconds": loop_seconds,
                    "wall_seconds": time.perf_counter() - t_start,
                    "particle_steps_per_second": sim.n * sim.step / loop_seconds if loop_seconds > 0 else None,
                    "neighbour_rebuilds": int(sim.n_rebuilds), "peak_rss_mb": _peak_rss_mb()})
    return DropResult(history=hist, summary=summary, plate_contacts=recorder.plate_contacts(),
                      final_particles=_final_particles(sim), frames=recorder.frames)


def _read_pot(pot):
    """(positions, radius, info) of a pot folder, or the triple itself."""
    from .pot import read_pot
    if isinstance(pot, (str, os.PathLike)):
        return read_pot(pot)
    return pot


def scaled_bonds(model, radius, scale_bond_radius, bond_formation_distance, scale_formation_distance=True):
    """(parameter set, formation distance) with the bond radius, and the formation distance where it is not
    one fitted on this packing, scaled by the pot's sphere radius / 1.3 mm where ``scale_bond_radius``."""
    from .pot import PAPER_RADIUS
    if scale_bond_radius:
        model = model.with_bond_radius(model.bond_radius * radius / PAPER_RADIUS)
        if bond_formation_distance is not None and scale_formation_distance:
            bond_formation_distance = bond_formation_distance * radius / PAPER_RADIUS
    return model, bond_formation_distance


def _start(sc, threads, added_mass):
    """(simulation with its forces at the start, threads used, pot mass, the spheres carrying the added
    mass) of the drop's scenario; the plate's peak is counted from here."""
    from dem.runner import build_simulation, set_threads
    threads_used = set_threads(threads)
    pot_mass = float(np.sum(sc.mass))
    sc.mass, sc.inertia, top = add_top_mass(sc.position, sc.radius, sc.mass, sc.inertia, added_mass)
    sim = build_simulation(sc)
    sim.compute_initial_forces()
    sim.wall_peak[:] = 0.0
    return sim, threads_used, pot_mass, top


HISTORY_COLUMNS = ["t", "t_fall", "plate_force", "stored", "n_plate_contacts", "n_contacts", "n_bonds",
                   "kinetic_energy", "rotational_energy", "com_z", "com_vz"]


class DropRecorder(Probe):
    """The drop's probe: a history row every ``history_interval`` and at the steps nearest the paper's 1e-4 s
    storage grid (from the release, ``fall_time`` before the run's t = 0), VTK frames every
    ``vtk_interval``, the plate contacts at each row; at every step the plate contacts' start and end
    (:class:`PlateContactTimes`); stop rules: ``separation_hold`` after the pot has left the plate (longer,
    up to SEPARATION_LOOKAHEAD, while a sphere heads for it), ``after_contact`` after the first contact;
    a pot that has not reached the plate by ``hard_end`` is refused.  Its energies and centre of mass at
    the start are kept for the summary."""

    def __init__(self, sim, fall_time, history_interval, vtk_interval, separation_hold, after_contact, hard_end):
        self.sim = sim
        self.t_off = fall_time
        self.m_tot = float(np.sum(sim.mass))
        self.every = max(1, int(math.floor(history_interval / sim.dt + 1e-9)))
        self.separation_hold, self.after_contact, self.hard_end = separation_hold, after_contact, hard_end
        self.longest_hold = max(separation_hold, SEPARATION_LOOKAHEAD)
        self.rows, self.recs, self.sample_times, self.frames = [], [], [], []
        self.energies_start = self.energies()
        self.elastic_start = self.elastic()
        self.com_start = self.mass_mean(sim.x[:, 2])
        self.sample(False)
        self.frames_every = vtk_frame_steps(vtk_interval, sim.dt, hard_end, sim.n)
        if self.frames_every:
            self.frames.append(frame_of(sim))
        self.next_hist = self.every
        self.next_st = storage_step_after(0, sim.dt, self.t_off)
        self.next_vtk = self.frames_every
        self.times = PlateContactTimes(sim.x[:, 2], sim.radius, sim.time)
        self.separated_at = None
        self.held = None
        self.next_step = sim.step + 1   # every step: the contact's start and end are tracked at each

    # what is measured of the state
    def mass_mean(self, values):
        # np.sum of the products, not mass @ values: the BLAS dot's rounding depends on the CPU
        return float(np.sum(self.sim.mass * values)) / self.m_tot

    def elastic(self):
        from dem.runner import bond_elastic_energy, contact_elastic_energy
        return contact_elastic_energy(self.sim) + bond_elastic_energy(self.sim)

    def energies(self):
        ke, re = self.sim.kinetic_energies()
        pe = float(np.sum(self.sim.mass * GRAVITY * self.sim.x[:, 2]))
        return ke, re, pe

    def sample(self, stored):
        sim = self.sim
        on = np.nonzero(sim.wall_overlap[0] > 0)[0]
        load = float(-sim.wall_total[0, 2])
        com_z = self.mass_mean(sim.x[:, 2])
        com_vz = self.mass_mean(sim.v[:, 2])
        ke, re, pe = self.energies()
        self.rows.append((sim.time, sim.time + self.t_off, load, int(stored), on.size, sim.n_contacts(),
                          sim.n_intact_bonds(), ke, re, com_z, com_vz))
        if on.size:
            ov = sim.wall_overlap[0][on]
            pt = sim.x[on].copy()
            pt[:, 2] = 0.0
            self.recs.append((len(self.sample_times), on, pt, sim.wall_fn[0][on].copy(),
                              np.sqrt(sim.radius[on] * ov), ov))
        self.sample_times.append(sim.time)
        return on.size

    @property
    def first_contact(self):
        return self.times.first_contact

    @property
    def last_contact(self):
        return self.times.last_release

    def observe(self, sim):
        self.next_step = sim.step + 1
        in_contact = self.times.observe(sim.x[:, 2], sim.wall_overlap[0], sim.time)
        stored = sim.step == self.next_st
        if stored or sim.step >= self.next_hist:
            self.sample(stored)
            if stored:
                self.next_st = storage_step_after(sim.step, sim.dt, self.t_off)
            if sim.step >= self.next_hist:
                self.next_hist += self.every
        if self.next_vtk and sim.step >= self.next_vtk:
            self.frames.append(frame_of(sim))
            self.next_vtk += self.frames_every
        return self._stop(sim, in_contact)

    def _stop(self, sim, in_contact):
        if in_contact:
            self.separated_at = None
        elif self.first_contact is not None and self.separated_at is None:
            self.separated_at = sim.time
        held = None if self.separated_at is None else sim.time - self.separated_at
        if held is not None and held >= self.separation_hold and (held >= self.longest_hold or not heading_for_plate(
                sim.x[:, 2], sim.v[:, 2], sim.radius, SEPARATION_LOOKAHEAD)):
            self.held = held
            return True
        if self.first_contact is not None and sim.time - self.first_contact >= self.after_contact:
            return True
        if self.first_contact is None and sim.time > self.hard_end:
            raise ScenarioError(f"drop: the pot did not reach the plate within {self.hard_end:.3g} s")
        if not np.all(np.isfinite(sim.x)):
            raise BlowUpError(f"drop: non-finite state at t = {sim.time:.4g} s")
        return False

    def run(self, sc, label):
        """The time loop with this probe, a progress bar named ``label``."""
        from dem.progress import RunProgress
        from dem.runner import run_loop
        progress = RunProgress(f"drop {label}", total_steps=None)
        try:
            run_loop(self.sim, [self], sc, progress)
        finally:
            progress.close(f"peak force {float(self.sim.wall_peak[0]):.4g} N")

    # what the run recorded
    def history(self):
        return pd.DataFrame(self.rows, columns=HISTORY_COLUMNS)

    def plate_contacts(self):
        return _pack_plate_contacts(self.recs, np.array(self.sample_times), self.t_off)


def _outcome(recorder, hist, gap, v0, drop_height):
    """What the drop measured: the rebound from the centre of mass's ballistic apex after the separation,
    the impact and rebound speeds, the peaks (every step, on the save grid, over its phases), the contact's
    duration and pulse width, and the energies at the start and at the end."""
    sim = recorder.sim
    first_contact, last_contact, separated_at = recorder.first_contact, recorder.last_contact, recorder.separated_at
    ke1, re1, pe1 = recorder.energies()
    el1 = recorder.elastic()
    com_z = recorder.mass_mean(sim.x[:, 2])
    com_vz = recorder.mass_mean(sim.v[:, 2])
    com_touch = recorder.com_start - gap          # centre-of-mass height when the bottom touches
    separated = separated_at is not None
    if separated and com_vz > 0:
        apex = com_z + com_vz ** 2 / (2 * GRAVITY)
    else:
        apex = max(com_z, float(hist["com_z"][hist["t"] >= (first_contact or 0)].max()))
    rebound = max(apex - com_touch, 0.0) if separated else 0.0
    v_impact = math.sqrt(v0 ** 2 + 2 * GRAVITY * gap)
    # velocity of the centre of mass when it passes its touch height going up (ballistic)
    v_up = math.sqrt(2 * GRAVITY * rebound) if rebound > 0 else 0.0
    stored_rows = hist[hist["stored"] == 1]
    peak_inst = float(sim.wall_peak[0])
    peak_stored = float(stored_rows["plate_force"].max()) if len(stored_rows) else 0.0
    phase_mean, phase_min, phase_max = stored_peak_over_phases(hist["t_fall"].to_numpy(),
                                                               hist["plate_force"].to_numpy())
    i_peak = int(np.argmax(hist["plate_force"].to_numpy()))
    duration = (last_contact - first_contact) if (first_contact is not None and separated) else None
    f = hist["plate_force"].to_numpy()
    above = hist["t"].to_numpy()[f > 0.1 * max(peak_inst, 1e-300)]
    ke0, re0, pe0 = recorder.energies_start
    el0 = recorder.elastic_start
    e_start = ke0 + re0 + pe0 + el0
    e_end = ke1 + re1 + pe1 + el1
    m_tot = recorder.m_tot
    return {
        "peak_force_N": peak_inst,
        "peak_force_stored_N": peak_stored,
        "peak_force_stored_phase_mean_N": phase_mean,
        "peak_force_stored_phase_min_N": phase_min,
        "peak_force_stored_phase_max_N": phase_max,
        "storage_interval_s": STORAGE_INTERVAL,
        "storage_phases": STORAGE_PHASES,
        "peak_time_s": float(sim.wall_peak_step[0] * sim.dt),
        "peak_time_fall_s": float(sim.wall_peak_step[0] * sim.dt + recorder.t_off),
        "peak_force_sampled_N": float(f[i_peak]),
        "first_contact_s": first_contact,
        "contact_duration_s": duration,
        "pulse_width_10pct_s": float(above[-1] - above[0]) if above.size else None,
        "separated": separated,
        "held_after_separation_s": recorder.held,
        "rebound_height_mm": rebound * 1e3,
        "restitution": math.sqrt(rebound / drop_height) if drop_height > 0 else None,
        "restitution_velocity": v_up / v_impact if v_impact > 0 else None,
        "impact_velocity_m_s": v_impact,
        "energy": {"start_J": e_start, "end_J": e_end,
                   "kinetic_start_J": ke0 + re0, "kinetic_end_J": ke1 + re1,
                   "potential_start_J": pe0, "potential_end_J": pe1,
                   "elastic_start_J": el0, "elastic_end_J": el1,
                   "impact_kinetic_J": 0.5 * m_tot * v_impact ** 2,
                   "dissipated_J": e_start - e_end,
                   "dissipated_fraction_of_impact": (e_start - e_end) / (0.5 * m_tot * v_impact ** 2)},
    }


def _summary(paper, model, sc, sim, recorder, outcome, info, radius, drop_height, gap, *, scale_bond_radius,
             contact_while_bonded, rolling_torque, added_mass, top, pot_mass, separation_hold, threads_used):
    """The drop's summary.json (less its timings): the model dropped, the pot, what the run measured
    (``outcome``) and the numerics."""
    n_bonds = int(sim.bond_i.shape[0])
    o = outcome
    return {
        "engine_version": __version__,
        "parameters": {k: paper[k] for k in list(PARAMS) + list(OPTIONAL_PARAMS) if k in paper},
        "yield_pressure_pot_steel_MPa": (model.yield_pressure_ps * 1e-6
                                         if (model.yield_pressure_ps or 0.0) > 0 else None),
        "damping_time_pot_steel_s": model.damping_time_ps or 0.0,
        "bond_compressive_strength_MPa": (model.bond_compressive_strength * 1e-6
                                          if model.bond_compressive_strength is not None else None),
        "bond_unloading_stiffness_ratio": (1.0 if model.bond_unloading_stiffness_ratio is None
                                           else model.bond_unloading_stiffness_ratio),
        "added_mass_kg": float(added_mass),
        "added_mass_particles": int(top.size),
        "bond_radius_used_mm": model.bond_radius * 1e3,
        "bond_radius_scaled": bool(scale_bond_radius),
        "bond_formation_distance_mm": (sc.bonds["formation_distance"] * 1e3),
        "contact_while_bonded": bool(contact_while_bonded),
        "rolling_torque_cap": rolling_torque == "capped",
        "rolling_torque": rolling_torque,
        "drop_height_mm": drop_height * 1e3,
        "start_gap_mm": gap * 1e3,
        "impact_velocity_m_s": o["impact_velocity_m_s"],
        "seed": info.get("seed"),
        "n_particles": int(sim.n),
        "particle_radius_mm": radius * 1e3,
        "pot_mass_kg": pot_mass,
        "total_mass_kg": recorder.m_tot,
        **{k: o[k] for k in ("peak_force_N", "peak_force_stored_N", "peak_force_stored_phase_mean_N",
                             "peak_force_stored_phase_min_N", "peak_force_stored_phase_max_N",
                             "storage_interval_s", "storage_phases", "peak_time_s", "peak_time_fall_s",
                             "peak_force_sampled_N", "first_contact_s", "contact_duration_s",
                             "pulse_width_10pct_s", "separated")},
        "separation_hold_s": float(separation_hold),
        **{k: o[k] for k in ("held_after_separation_s", "rebound_height_mm", "restitution",
                             "restitution_velocity")},
        "bonds_formed": n_bonds,
        "bonds_broken": int(n_bonds - sim.n_intact_bonds()),
        "energy": o["energy"],
        "time_step_s": sim.dt,
        "rayleigh_time_step_s": sc.rayleigh_time_step,
        "rayleigh_fraction": sim.dt / sc.rayleigh_time_step,
        "stability_limit_s": sim.stability_limit,
        "steps": int(sim.step),
        "simulated_s": sim.time,
        "history_interval_s": recorder.every * sim.dt,
        "threads": threads_used,
    }


def _final_particles(sim):
    return pd.DataFrame({"x": sim.x[:, 0], "y": sim.x[:, 1], "z": sim.x[:, 2],
                         "vx": sim.v[:, 0], "vy": sim.v[:, 1], "vz": sim.v[:, 2], "radius": sim.radius})


def _peak_rss_mb():
    """Peak resident set size of this process so far (MB), or None where unknown."""
    try:
        import resource
        import sys
        r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return r / 1024.0 / 1024.0 if sys.platform == "darwin" else r / 1024.0
    except (ImportError, OSError):
        return None


def _pack_plate_contacts(recs, times, t_off):
    """wall_contacts.npz's format for the plate: per history sample s, rows offsets[s]:offsets[s+1]."""
    n_s = len(times)
    counts = np.zeros(n_s, np.int64)
    for s, on, *_ in recs:
        counts[s] = on.size
    out = {"time": times, "time_fall": times + t_off,
           "offsets": np.concatenate([[0], np.cumsum(counts)]).astype(np.int64),
           "wall_names": np.array(["plate"])}
    if recs:
        out["particle"] = np.concatenate([r[1] for r in recs]).astype(np.int64)
        pts = np.concatenate([r[2] for r in recs])
        out["x"], out["y"], out["z"] = pts[:, 0], pts[:, 1], pts[:, 2]
        out["normal_force"] = np.concatenate([r[3] for r in recs])
        out["contact_radius"] = np.concatenate([r[4] for r in recs])
        out["overlap"] = np.concatenate([r[5] for r in recs])
    else:
        for k in ("x", "y", "z", "normal_force", "contact_radius", "overlap"):
            out[k] = np.zeros(0)
        out["particle"] = np.zeros(0, np.int64)
    out["wall"] = np.zeros(out["particle"].size, np.int64)
    return out


# ----------------------------------------------------------------------------- outputs
DROP_FILES = ("force_history.csv", "summary.json", "plate_contacts.npz", "final_particles.csv")


def write_drop(result: DropResult, outdir):
    """Write the outputs into outdir atomically: all files are written into a temporary folder next
    to it and moved in; a previous run_failed.txt is removed."""
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    tmp = outdir / f".tmp-drop-{os.getpid()}"
    if tmp.exists():
        shutil.rmtree(tmp)
    tmp.mkdir()
    try:
        result.history.to_csv(tmp / "force_history.csv", index=False, float_format="%.10g")
        result.final_particles.to_csv(tmp / "final_particles.csv", index=False, float_format="%.10g")
        with open(tmp / "plate_contacts.npz", "wb") as fh:
            np.savez_compressed(fh, **result.plate_contacts)
        if result.frames:
            write_series(tmp / "vtk", result.frames)
        (tmp / "summary.json").write_text(json.dumps(result.summary, indent=2) + "\n")
        for name in ("run_failed.txt",):
            if (outdir / name).exists():
                (outdir / name).unlink()
        if (outdir / "vtk").exists():   # a former run's frames are not this run's
            shutil.rmtree(outdir / "vtk")
        if result.frames:
            os.replace(tmp / "vtk", outdir / "vtk")
        # summary.json last: its presence marks a complete run
        for name in DROP_FILES[:1] + DROP_FILES[2:] + ("summary.json",):
            publish(tmp / name, outdir / name)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def write_drop_failure(outdir, exc):
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    for name in DROP_FILES:
        if (outdir / name).exists():
            (outdir / name).unlink()
    kind = "bad input" if isinstance(exc, ScenarioError) else "unstable run"
    write_text(outdir / "run_failed.txt", f"run failed ({kind}): {exc}\n")


def add_drop_arguments(p):
    p.add_argument("--pot", required=True, help="pot folder from `potcal pot`")
    p.add_argument("--params", required=True, help="parameter file (YAML/JSON, the paper's names and units)")
    p.add_argument("--drop-height-mm", type=float, required=True, help="fall height of the pot's bottom, mm")
    p.add_argument("-o", "--outdir", required=True, help="output folder")
    p.add_argument("--model", choices=tuple(PRESETS), default="study",
                   help="the model: study (config/config.yaml's: bonds alone carry their pair, the formation "
                        "distance fitted to --bond-count on this pot, hysteretic bonds with the fitted u, the "
                        "plate contact limited at the pot's ultimate stress, the converged step), edem_like "
                        "(EDEM's documented elastic bonds, config/edem_like.yaml) or touching_spheres (the first "
                        "pot, config/touching_spheres.yaml); the options below override its settings "
                        "(potcal/model/presets.py)")
    p.add_argument("--fits", default=None,
                   help="the workflow's fit records (results/dem/fits: bond_formation.json, unloading_ratio.json), "
                        "whose formation distance and u the drop takes (default: none)")
    p.add_argument("--bond-unloading-ratio", type=float, default=None,
                   help="the hysteretic bonds' unloading stiffness ratio u (>= 1; default: the model's: for study, "
                        "from --fits or the parameter file's bond_unloading_stiffness_ratio)")
    p.add_argument("--rayleigh-fraction", type=float, default=None,
                   help="time step as a fraction of the Rayleigh step (default: the model's: for study the "
                        "convergence study's choice, read from --time-step-study; 0.01, the paper's, for the others)")
    p.add_argument("--time-step-study", default=str(TIME_STEP_STUDY),
                   help="the time-step convergence study the study model's step is read from")
    p.add_argument("--start-gap-mm", type=float, default=DEFAULT_START_GAP * 1e3,
                   help="start this far above the plate with the analytic fall velocity, mm")
    p.add_argument("--after-contact-ms", type=float, default=30.0, help="longest run after the first contact, ms")
    p.add_argument("--separation-hold-ms", type=float, default=SEPARATION_HOLD * 1e3,
                   help="run on this long after the pot has left the plate, ms (longer while a sphere heads "
                        "for the plate, up to %g ms)" % (SEPARATION_LOOKAHEAD * 1e3))
    p.add_argument("--threads", type=int, default=1, help="threads of the run")
    p.add_argument("--scale-bond-radius", action=argparse.BooleanOptionalAction, default=None,
                   help="scale bond_radius_mm by the pot's particle radius / 1.3 mm, as `potcal bonds` does, for a "
                        "coarse pot (default: the model's, off; no effect on the paper's 1.3 mm pot)")
    p.add_argument("--bond-count", type=int, default=None,
                   help="fit the formation distance on this pot to hold this many bonds (default: the model's: "
                        "the paper's 42027 for study and edem_like)")
    p.add_argument("--bond-formation-distance-mm", type=float, default=None,
                   help="bond the spheres closer than this centre distance (default: the model's: fitted to "
                        "--bond-count, or 2 x the bond radius for touching_spheres)")
    p.add_argument("--contact-while-bonded", action=argparse.BooleanOptionalAction, default=None,
                   help="spheres joined by an intact bond also push through Hertz-Mindlin (default: the model's: "
                        "off, on for touching_spheres)")
    p.add_argument("--rolling-torque", choices=ROLLING_TORQUES, default=None,
                   help="how EDEM's constant rolling-friction torque is applied: capped per contact at I |w| / dt, "
                        "uncapped (EDEM's torque as documented) or implicit (per sphere in its half kicks: stops a "
                        "spin without reversing it) (default: the model's: implicit for study, capped for the others)")
    p.add_argument("--vtk-ms", type=float, default=None,
                   help="write a binary VTK frame every this many ms: OUTDIR/vtk/series.pvd (particles, "
                        "bonds, the plate; physical time) for ParaView (default: none)")
    p.add_argument("--added-mass-g", type=float, default=0.0,
                   help="mass (g) of a seedling's stem and leaves, carried by the spheres in the top "
                        "20 %% of the fill (default 0: the pot alone)")


def _require_positive(option, value):
    if not (math.isfinite(value) and value > 0):
        raise ScenarioError(f"{option}: must be positive, got {value:g}")


def cli_model(args):
    """(config ``dem``'s model settings, the drop's parameters in paper units, the time step's fraction of the
    Rayleigh step) of ``potcal drop``'s options: the preset ``--model`` with the options given over it
    (:func:`potcal.model.presets.cli_settings`), the parameters the model adds to the file's
    (:func:`potcal.dem_stage.model_extras`, as the workflow adds them), and the model's step."""
    from ..dem_stage import EXTRA_PARAMETERS, model_extras
    from ..errors import InputError
    from ..timestep import resolve_for_point
    from .presets import cli_settings, pot_settings

    paper, _ = load_params(args.params)
    overrides = {"bond_count": getattr(args, "bond_count", None),
                 "bond_formation_distance_mm": getattr(args, "bond_formation_distance_mm", None),
                 "contact_while_bonded": getattr(args, "contact_while_bonded", None),
                 "rolling_friction_torque": getattr(args, "rolling_torque", None),
                 "bond_unloading_stiffness_ratio": getattr(args, "bond_unloading_ratio", None),
                 "rayleigh_fraction": getattr(args, "rayleigh_fraction", None),
                 "scale_bond_radius": getattr(args, "scale_bond_radius", None)}
    settings = cli_settings(getattr(args, "model", "study"), overrides, paper, pot_dir=args.pot,
                            fits_dir=getattr(args, "fits", None))
    try:
        # the model as dropped: the pot's packing, and the extras the parameter file sets itself
        dropped = {**settings, **pot_settings(args.pot, args.start_gap_mm),
                   **{k: paper[k] for k in EXTRA_PARAMETERS if k in paper}}
        fraction, _ = resolve_for_point(dropped, paper,
                                        getattr(args, "time_step_study", TIME_STEP_STUDY))
    except InputError as exc:
        raise ScenarioError(
            f"the time step of --model {getattr(args, 'model', 'study')}: its convergence study holds for "
            f"{exc.expected}; here {exc.key} is {exc.got!r}: pass --rayleigh-fraction (0.01 is the paper's)") from None
    return settings, {**paper, **model_extras(settings)}, fraction


def run_drop_cli(args):
    if Path(args.outdir).exists() and not Path(args.outdir).is_dir():
        raise ScenarioError(f"-o/--outdir: {args.outdir} is a file; expected a folder (new or existing)")
    try:
        if not args.drop_height_mm > 0:
            raise ScenarioError(f"--drop-height-mm: must be positive, got {args.drop_height_mm:g}")
        added_g = getattr(args, "added_mass_g", 0.0)
        if not (math.isfinite(added_g) and added_g >= 0):
            raise ScenarioError(f"--added-mass-g: must be >= 0, got {added_g:g}")
        if args.rayleigh_fraction is not None and not 0 < args.rayleigh_fraction <= 1:
            raise ScenarioError(f"--rayleigh-fraction: must be in (0, 1], got {args.rayleigh_fraction:g}")
        if not (math.isfinite(args.start_gap_mm) and args.start_gap_mm >= 0):
            raise ScenarioError(f"--start-gap-mm: must be >= 0, got {args.start_gap_mm:g}")
        _require_positive("--after-contact-ms", args.after_contact_ms)
        hold_ms = getattr(args, "separation_hold_ms", SEPARATION_HOLD * 1e3)
        _require_positive("--separation-hold-ms", hold_ms)
        fd = getattr(args, "bond_formation_distance_mm", None)
        if fd is not None:
            _require_positive("--bond-formation-distance-mm", fd)
        count = getattr(args, "bond_count", None)
        if count is not None and count < 1:
            raise ScenarioError(f"--bond-count: must be at least 1, got {count}")
        u = getattr(args, "bond_unloading_ratio", None)
        if u is not None and not (math.isfinite(u) and u >= 1):
            raise ScenarioError(f"--bond-unloading-ratio: must be >= 1 (1: elastic bonds), got {u:g}")
        settings, drop_parameters, fraction = cli_model(args)
        from ..dem_stage import PEAK_FORCE_KEYS, model_conventions
        res = run_drop(args.pot, drop_parameters, args.drop_height_mm * 1e-3,
                       start_gap=args.start_gap_mm * 1e-3, rayleigh_fraction=fraction,
                       after_contact=args.after_contact_ms * 1e-3, separation_hold=hold_ms * 1e-3,
                       threads=args.threads, scale_bond_radius=bool(settings["scale_bond_radius"]),
                       vtk_interval=None if args.vtk_ms is None else args.vtk_ms * 1e-3,
                       added_mass=added_g * 1e-3, **model_conventions(settings))
    except (ScenarioError, BlowUpError) as exc:
        write_drop_failure(args.outdir, exc)
        raise
    s = res.summary
    # what was dropped: the model's name and settings (config dem's keys), its reading of the impact force
    s["model"] = {"preset": getattr(args, "model", "study"), **settings, "rayleigh_fraction": fraction}
    s["impact_force_N"] = float(s[PEAK_FORCE_KEYS[settings["peak_force"]]])
    s["impact_force_definition"] = PEAK_FORCE_KEYS[settings["peak_force"]]
    write_drop(res, args.outdir)
    print(json.dumps({k: s[k] for k in ("impact_force_N", "peak_force_N", "peak_force_stored_N", "contact_duration_s",
                                        "rebound_height_mm", "restitution", "bonds_formed", "bonds_broken",
                                        "time_step_s", "steps", "wall_seconds")}))
