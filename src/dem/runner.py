"""Running a scenario: set-up, time loop with sampling and blow-up checks, and atomic outputs.

``run_scenario(scenario, outdir=None)`` takes a path to a YAML scenario or an already parsed dict
(or a :class:`~dem.scenario.Scenario`) and returns a :class:`RunResult`.  With ``outdir`` it writes
history.csv, final_particles.csv, summary.json (and wall_contacts.npz when
``record_wall_contacts: true``), each atomically; if the run fails, those are removed and
``run_failed.txt`` says why.
"""
from __future__ import annotations

import json
import math
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd

from .atomic import atomic_path
from .bonds import bond_section, form_bonds
from .contact_laws import thornton_unloading_curve
from .engine import STATUS_DONE, STATUS_NOT_FINITE, STATUS_TOO_FAST, Simulation
from .errors import BlowUpError, ScenarioError, TimeStepError
from .neighbours import build_pair_list
from .progress import RunProgress
from .vtk import frame_of, write_series
from .scenario import Scenario, load_scenario
from .stability import bond_time_step_limit, contact_time_step_limit

OUTPUT_FILES = ("history.csv", "final_particles.csv", "summary.json", "wall_contacts.npz")
FAILED_FILE = "run_failed.txt"
ENERGY_GROWTH_FACTOR = 1.25


@dataclass
class RunResult:
    scenario: Scenario
    history: pd.DataFrame
    final_particles: pd.DataFrame
    summary: dict
    simulation: Simulation
    wall_contacts: dict | None = None
    outdir: Path | None = None
    extra: dict = field(default_factory=dict)
    frames: list = field(default_factory=list)   # VTK frames (dem.vtk.Frame), one per output interval


# ----------------------------------------------------------------------------- set-up
def build_simulation(sc: Scenario, check_time_step=True):
    """Form bonds, check the time step and create the Simulation for a validated scenario."""
    bonds = None
    bond_law = None
    if sc.bonds is not None:
        b = sc.bonds
        ci, cj, _ = build_pair_list(sc.position, sc.radius, 0.0, b["formation_distance"])
        bi, bj = form_bonds(sc.position, sc.material, ci, cj, b["materials"], b["formation_distance"])
        bonds = (bi, bj)
        bond_law = b["law"]
    limit_c, what_c = contact_time_step_limit(sc)
    limit_b, kb = (math.inf, -1)
    if bonds is not None:
        limit_b, kb = bond_time_step_limit(sc.radius, sc.mass, sc.inertia, bonds[0], bonds[1], bond_law)
    limit = min(limit_c, limit_b)
    if check_time_step and sc.time_step > limit:
        if limit_b < limit_c:
            what = (f"bond between {sc.particle_origin[bonds[0][kb]]} and "
                    f"{sc.particle_origin[bonds[1][kb]]}")
        else:
            what = what_c
        raise TimeStepError(
            f"{sc.source}: time_step: {sc.time_step:.4g} s exceeds the stability limit "
            f"{limit:.4g} s of the stiffest {what} (Rayleigh step {sc.rayleigh_time_step:.4g} s)")
    walls = dict(point=sc.wall_point, normal=sc.wall_normal, velocity=sc.wall_velocity,
                 material=sc.wall_material)
    sim = Simulation(sc.position, sc.velocity, sc.angular_velocity, sc.radius, sc.mass, sc.inertia,
                     sc.material, sc.fixed, sc.tables, sc.time_step, sc.gravity, walls=walls,
                     bonds=bonds, bond_law=bond_law, skin=sc.neighbour_skin,
                     contact_while_bonded=sc.bonds is None or sc.bonds.get("contact_while_bonded", True))
    sim.stability_limit = limit
    sim.spring_limit = 1 if sc.tangential_limit == "spring" else 0
    return sim


def contact_elastic_energy(sim):
    """Elastic (recoverable) energy of the current sphere and wall overlaps: Hertz's 8/15 E* sqrt(R*)
    d^2.5, or Thornton's unloading curve where the material pair has a yield pressure."""
    e = 0.0
    t = sim.tables["youngs_star"]
    py = sim.tables["yield_pressure"]
    on = sim.pair_overlap > 0
    if np.any(on):
        i, j = sim.pair_i[on], sim.pair_j[on]
        rs = sim.radius[i] * sim.radius[j] / (sim.radius[i] + sim.radius[j])
        mi, mj = sim.material[i], sim.material[j]
        plastic = py[mi, mj] > 0
        e += float(np.sum(8.0 / 15.0 * t[mi, mj][~plastic] * np.sqrt(rs[~plastic])
                          * sim.pair_overlap[on][~plastic] ** 2.5))
        for k, r_star in zip(np.nonzero(on)[0][plastic], rs[plastic]):   # Thornton pairs
            a, b = sim.material[sim.pair_i[k]], sim.material[sim.pair_j[k]]
            e += thornton_elastic_energy(t[a, b], r_star, py[a, b], sim.pair_overlap[k], sim.history[k, 3])
    for q in range(sim.wall_point.shape[0]):
        onw = sim.wall_overlap[q] > 0
        if np.any(onw):
            mw = sim.wall_material[q]
            if np.any(py[sim.material[onw], mw] > 0):   # Thornton: recoverable energy of the unloading curve
                for p in np.nonzero(onw)[0]:
                    e += thornton_elastic_energy(t[sim.material[p], mw], sim.radius[p], py[sim.material[p], mw],
                                                 sim.wall_overlap[q, p], sim.wall_history[q, p, 3])
                continue
            e += float(np.sum(8.0 / 15.0 * t[sim.material[onw], sim.wall_material[q]]
                              * np.sqrt(sim.radius[onw]) * sim.wall_overlap[q][onw] ** 2.5))
    return e


def bond_elastic_energy(sim):
    """Elastic energy of the intact bonds: F_n^2/(2 u S_n A) + |F_t|^2/(2 S_t A) + M_t^2/(2 S_t J) + |M_b|^2/(S_n J)
    (u: the hysteretic normal force's unloading stiffness ratio, 1 without; its force comes back along
    the unloading line)."""
    law = sim.bond_law
    if sim.bond_i.shape[0] == 0 or law.normal_stiffness <= 0:
        return 0.0
    a, j = bond_section(law.radius)
    on = sim.intact > 0
    sn, st = law.normal_stiffness, law.shear_stiffness
    fn, ft, mn, mt = (load[on] for load in sim.bond_loads())
    u = law.unloading_stiffness_ratio
    e = (fn ** 2 / (2 * sn * u * a) + np.sum(ft ** 2, axis=1) / (2 * st * a)
         + mn ** 2 / (2 * st * j) + np.sum(mt ** 2, axis=1) / (sn * j))
    return float(np.sum(e))


def thornton_elastic_energy(youngs_star, radius, yield_pressure, overlap, max_overlap):
    """Elastic (recoverable) energy of one contact of effective radius R (a sphere's radius on a
    wall): 8/15 E* sqrt(R) d^2.5 (Hertz, and Thornton
    below yield); after yield 8/15 E* sqrt(R_p) (d - d_p)^2.5 on Thornton's unloading curve."""
    if overlap <= 0.0:
        return 0.0
    if yield_pressure > 0.0:
        d_y = (math.pi * yield_pressure / (2.0 * youngs_star)) ** 2 * radius
        if max(max_overlap, overlap) > d_y:
            r_p, d_p, _ = thornton_unloading_curve(youngs_star, radius, yield_pressure, max(max_overlap, overlap))
            return 8.0 / 15.0 * youngs_star * math.sqrt(r_p) * max(overlap - d_p, 0.0) ** 2.5
    return 8.0 / 15.0 * youngs_star * math.sqrt(radius) * overlap ** 2.5


# ----------------------------------------------------------------------------- running
def run_scenario(scenario, outdir=None, *, base_dir=None, threads=None, check_time_step=True, vtk=False):
    """Run a scenario (path, parsed dict or Scenario); write outputs to outdir if given.  ``vtk``: keep
    a frame at every output interval and write them as OUTDIR/vtk/series.pvd (:mod:`dem.vtk`)."""
    outdir = Path(outdir) if outdir is not None else None
    if outdir is not None and outdir.exists() and not outdir.is_dir():
        raise ScenarioError(f"output folder {outdir} is a file; expected a folder (new or existing)")
    try:
        sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario, base_dir)
        result = _run(sc, threads=threads, check_time_step=check_time_step, vtk=vtk)
    except (ScenarioError, BlowUpError) as exc:
        if outdir is not None:
            _write_failure(outdir, exc)
        raise
    if outdir is not None:
        write_outputs(result, outdir)
        result.outdir = outdir
    return result


def set_threads(requested):
    import numba
    available = numba.config.NUMBA_NUM_THREADS
    used = max(1, min(int(requested), available))
    numba.set_num_threads(used)
    return used


class Probe:
    """What an experiment plugs into the one time loop (:func:`run_loop`).

    ``next_step``: the next step at which the probe looks at the state (not before the current one);
    ``observe(sim)``: record what it needs at that step, move ``next_step`` on, and return True to end
    the run (a stop rule such as "the pot has left the plate"); it may raise to end it with a message.
    """
    next_step: int

    def observe(self, sim) -> bool:  # pragma: no cover - the protocol
        raise NotImplementedError


def run_loop(sim, probes, sc, progress=None):
    """The time loop of every scenario: step to the next step a probe asks for, let the probes due
    there observe, and end when one of them says so.  A step that fails (non-finite state, a particle
    moving more than its radius) ends the run with a BlowUpError naming the particle.  ``progress``
    (a :class:`dem.progress.RunProgress`, or any callable of the simulation) is told the state after
    each observation; it does not choose the steps, so it cannot change a result."""
    while True:
        target = min(p.next_step for p in probes)
        status, particle = sim.run_steps(target - sim.step)
        if status != STATUS_DONE:
            raise BlowUpError(_blow_up_message(sc, sim, status, particle))
        stop = False
        for p in probes:
            if p.next_step <= sim.step:
                stop = p.observe(sim) or stop
        if progress is not None:
            progress(sim)
        if stop:
            return
        if min(p.next_step for p in probes) < sim.step:
            raise RuntimeError("run_loop: a probe asked for a step in the past")


class _History(Probe):
    """The scenario runner's probe: a history row every ``every`` steps and at the end, with the energy
    check (kinetic energy growing beyond what the start and the external work can supply)."""

    def __init__(self, sc, sim, every, n_steps, sample, energy_check, e_start):
        self.sc, self.every, self.n_steps, self.sample = sc, every, n_steps, sample
        self.energy_check, self.e_start = energy_check, e_start
        self.free = ~sc.fixed
        self.x0 = sim.x.copy()
        self.next_step = min(every, n_steps)

    def observe(self, sim):
        sc, free, dt = self.sc, self.free, sim.dt
        energy = self.sample()
        if self.energy_check:
            work_gravity = float(np.sum(sim.mass[free] * np.sum((sim.x[free] - self.x0[free]) * sc.gravity, axis=1)))
            budget = self.e_start + max(work_gravity, 0.0) + max(float(sim.work[0]), 0.0)
            if energy > ENERGY_GROWTH_FACTOR * budget + 1e-300:
                p = int(np.argmax(sim.mass * np.einsum("ij,ij->i", sim.v, sim.v)))
                raise BlowUpError(
                    f"{sc.source}: run unstable at step {sim.step} (t = {sim.time:.6g} s): kinetic "
                    f"energy {energy:.4g} J exceeds the {budget:.4g} J available "
                    f"from the start and external work (energy growing without a source); fastest: "
                    f"{sc.particle_origin[p]}, speed {np.linalg.norm(sim.v[p]):.4g} m/s. "
                    f"Reduce time_step (now {dt:.4g} s, stability estimate {sim.stability_limit:.4g} s).")
        self.next_step = min(self.next_step + self.every, self.n_steps)
        return sim.step >= self.n_steps


def _run(sc: Scenario, threads=None, check_time_step=True, vtk=False):
    t_setup = time.perf_counter()
    threads_used = set_threads(threads if threads is not None else sc.threads)
    sim = build_simulation(sc, check_time_step=check_time_step)
    dt = sc.time_step
    n_steps = max(1, int(math.ceil(sc.duration / dt - 1e-9)))
    every = max(1, int(round(sc.output_interval / dt)))
    sim.compute_initial_forces()  # compiles (or loads) the kernels
    setup_seconds = time.perf_counter() - t_setup

    n_walls = len(sc.wall_names)
    energy_check = not np.any(np.linalg.norm(sc.velocity[sc.fixed], axis=1) > 0) if np.any(sc.fixed) else True
    e_start = sum(sim.kinetic_energies()) + contact_elastic_energy(sim)
    rows = []
    contacts = [] if sc.record_wall_contacts else None
    frames = []

    def sample():
        if vtk:
            frames.append(frame_of(sim))
        ke, re = sim.kinetic_energies()
        row = [sim.time]
        for q in range(n_walls):
            row.extend(sim.wall_total[q].tolist())
        row.extend([ke, re, sim.n_contacts(), sim.n_intact_bonds()])
        rows.append(row)
        if contacts is not None:
            recs = []
            for q in range(n_walls):
                on = np.nonzero(sim.wall_overlap[q] > 0)[0]
                ov = sim.wall_overlap[q][on]
                dist = sim.radius[on] - ov
                point = sim.x[on] - dist[:, None] * sim.wall_normal[q]
                recs.append((np.full(on.size, q), on, point, sim.wall_fn[q][on],
                             np.sqrt(sim.radius[on] * ov), ov))
            contacts.append((sim.time, recs))
        return ke + re

    sample()
    t_loop = time.perf_counter()
    progress = RunProgress(f"run {Path(str(sc.source)).name}", total_steps=n_steps)
    try:
        run_loop(sim, [_History(sc, sim, every, n_steps, sample, energy_check, e_start)], sc, progress)
    finally:
        progress.close()
    loop_seconds = time.perf_counter() - t_loop

    cols = ["t"]
    for name in sc.wall_names:
        cols += [f"{name}_fx", f"{name}_fy", f"{name}_fz"]
    cols += ["kinetic_energy", "rotational_energy", "n_contacts", "n_bonds"]
    history = pd.DataFrame(rows, columns=cols)
    history["n_contacts"] = history["n_contacts"].astype(int)
    history["n_bonds"] = history["n_bonds"].astype(int)
    final = pd.DataFrame({
        "x": sim.x[:, 0], "y": sim.x[:, 1], "z": sim.x[:, 2],
        "vx": sim.v[:, 0], "vy": sim.v[:, 1], "vz": sim.v[:, 2],
        "wx": sim.w[:, 0], "wy": sim.w[:, 1], "wz": sim.w[:, 2],
        "radius": sim.radius, "material": [sc.material_names[m] for m in sim.material]})
    peaks = {}
    for q, name in enumerate(sc.wall_names):
        peaks[name] = {"peak_normal_force": float(max(sim.wall_peak[q], 0.0)),
                       "peak_time": float(sim.wall_peak_step[q] * dt)}
    n_bonds = int(sim.bond_i.shape[0])
    summary = {
        "steps": int(sim.step),
        "time_step": dt,
        "duration": sim.time,
        "n_particles": int(sim.n),
        "threads": threads_used,
        "wall_seconds": setup_seconds + loop_seconds,
        "setup_seconds": setup_seconds,
        "loop_seconds": loop_seconds,
        "particle_steps_per_second": (sim.n * sim.step / loop_seconds) if loop_seconds > 0 else None,
        "peak_force": peaks,
        "bonds_formed": n_bonds,
        "bonds_broken": int(n_bonds - sim.n_intact_bonds()),
        "rayleigh_time_step": sc.rayleigh_time_step,
        "stability_limit": sim.stability_limit,
        "neighbour_rebuilds": int(sim.n_rebuilds),
    }
    laws = contact_laws_beyond_hertz(sc)
    if laws:   # only when used: summaries of runs without them are unchanged
        summary["contact_laws"] = laws
    wc = _pack_wall_contacts(contacts, sc.wall_names) if contacts is not None else None
    return RunResult(scenario=sc, history=history, final_particles=final, summary=summary,
                     simulation=sim, wall_contacts=wc, frames=frames)


def contact_laws_beyond_hertz(sc: Scenario):
    """Material pairs (sphere-sphere or sphere-wall) with Thornton plasticity or Kuwabara-Kono damping:
    [{materials, yield_pressure (Pa or None = off), damping_time (s)}]."""
    out = []
    py = sc.tables.get("yield_pressure")
    a = sc.tables.get("damping_time")
    cap = sc.tables.get("rolling_torque_cap")
    if py is None or a is None:
        return out
    from .contact_model import ROLLING_CAPPED, ROLLING_UNCAPPED
    from .scenario import ROLLING_TORQUE_SCHEMES
    names = {code: name for name, code in ROLLING_TORQUE_SCHEMES.items()}
    nm = len(sc.material_names)
    for i in range(nm):
        for j in range(i, nm):
            scheme = ROLLING_CAPPED if cap is None else float(cap[i, j])
            if py[i, j] > 0 or a[i, j] > 0 or scheme != ROLLING_CAPPED:
                rec = {"materials": [sc.material_names[i], sc.material_names[j]],
                       "yield_pressure": float(py[i, j]) if py[i, j] > 0 else None,
                       "damping_time": float(a[i, j])}
                if scheme == ROLLING_UNCAPPED:   # only when used: records of capped runs are unchanged
                    rec["rolling_torque_cap"] = False
                elif scheme != ROLLING_CAPPED:
                    rec["rolling_torque"] = names[scheme]
                out.append(rec)
    return out


def _blow_up_message(sc, sim, status, particle):
    who = sc.particle_origin[particle] if 0 <= particle < len(sc.particle_origin) else f"particle {particle}"
    if status == STATUS_NOT_FINITE:
        what = "has a non-finite position or velocity (NaN/inf)"
    elif status == STATUS_TOO_FAST:
        what = (f"moved more than its radius in one step (speed {np.linalg.norm(sim.v[particle]):.4g} m/s)")
    else:
        what = f"failed with status {status}"
    return (f"{sc.source}: run unstable at step {sim.step} (t = {sim.time:.6g} s): {who} {what}. "
            f"Reduce time_step (now {sim.dt:.4g} s, stability estimate {sim.stability_limit:.4g} s).")


def _pack_wall_contacts(contacts, wall_names):
    """Per output sample, the particle-wall contacts, as flat arrays with sample offsets."""
    times = np.array([t for t, _ in contacts])
    parts = {k: [] for k in ("wall", "particle", "x", "y", "z", "normal_force", "contact_radius", "overlap")}
    offsets = [0]
    for _, recs in contacts:
        count = 0
        for wall, part, point, fn, a, ov in recs:
            parts["wall"].append(wall)
            parts["particle"].append(part)
            parts["x"].append(point[:, 0])
            parts["y"].append(point[:, 1])
            parts["z"].append(point[:, 2])
            parts["normal_force"].append(fn)
            parts["contact_radius"].append(a)
            parts["overlap"].append(ov)
            count += part.size
        offsets.append(offsets[-1] + count)
    out = {"time": times, "offsets": np.array(offsets, np.int64), "wall_names": np.array(wall_names)}
    for k, v in parts.items():
        out[k] = np.concatenate(v) if v else np.zeros(0)
    out["wall"] = out["wall"].astype(np.int64)
    out["particle"] = out["particle"].astype(np.int64)
    return out


# ----------------------------------------------------------------------------- outputs
def _atomic_write(path: Path, write):
    with atomic_path(path) as tmp:
        write(tmp)


def write_outputs(result: RunResult, outdir):
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    for name in OUTPUT_FILES + (FAILED_FILE,):
        p = outdir / name
        if p.exists():
            p.unlink()
    _atomic_write(outdir / "history.csv",
                  lambda p: result.history.to_csv(p, index=False, float_format="%.12g"))
    _atomic_write(outdir / "final_particles.csv",
                  lambda p: result.final_particles.to_csv(p, index=False, float_format="%.12g"))
    if result.wall_contacts is not None:
        def write_npz(p):
            with open(p, "wb") as fh:
                np.savez_compressed(fh, **result.wall_contacts)
        _atomic_write(outdir / "wall_contacts.npz", write_npz)
    if result.frames:
        write_series(outdir / "vtk", result.frames)
    elif (outdir / "vtk").exists():    # a former run's frames are not this run's
        shutil.rmtree(outdir / "vtk")
    _atomic_write(outdir / "summary.json",
                  lambda p: p.write_text(json.dumps(result.summary, indent=2) + "\n"))


def _write_failure(outdir: Path, exc: Exception):
    outdir.mkdir(parents=True, exist_ok=True)
    for name in OUTPUT_FILES:
        p = outdir / name
        if p.exists():
            p.unlink()
    kind = "bad input" if isinstance(exc, ScenarioError) else "unstable run"
    _atomic_write(outdir / FAILED_FILE,
                  lambda p: p.write_text(f"run failed ({kind}): {exc}\n"))
