"""Scenario file: reading, validation and conversion to arrays (SI units).

Every error is a :class:`ScenarioError` whose message names the key (dotted path), the source line
where known, or the particle (index, and line of the particle file).
"""
from __future__ import annotations

import csv
import difflib
import math
import os
import re
import reprlib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .bonds import BondLaw
from .errors import ScenarioError
from .contact_model import ROLLING_CAPPED, ROLLING_IMPLICIT, ROLLING_UNCAPPED
from .materials import (effective_shear_modulus, effective_youngs_modulus, edem_damping_ratio,
                        rayleigh_time_step, shear_from_youngs, sphere_inertia, sphere_mass,
                        youngs_from_shear)
from .yaml12 import load_yaml

TOP_REQUIRED = ("time_step", "duration", "gravity", "output_interval", "materials", "interactions",
                "particles")
TOP_OPTIONAL = ("threads", "walls", "bonds", "record_wall_contacts", "neighbour_skin", "tangential_limit", "name",
                "description")
MATERIAL_KEYS = ("density", "youngs_modulus", "shear_modulus", "poisson")
INTERACTION_KEYS = ("materials", "restitution", "static_friction", "rolling_friction")
# optional, for sphere-sphere and sphere-wall contacts alike (one contact chain, dem.contact_model):
# Thornton's limiting contact pressure (Pa; absent = off = Hertz) and the Kuwabara-Kono dissipative
# time constant (s; absent or 0 = off)
# rolling_torque: how EDEM's constant directional rolling torque -mu_r |F_n| R w/|w| is applied: "capped" (the
# default) per contact at I |w| / dt, "uncapped" per contact as EDEM documents it, or "implicit": summed per
# particle and applied in its half kicks so that it stops a spin without reversing it (dem.contact_model);
# rolling_torque_cap (true = "capped", false = "uncapped") is the older spelling of the first two
INTERACTION_OPTIONAL_KEYS = ("yield_pressure", "damping_time", "rolling_torque", "rolling_torque_cap")
ROLLING_TORQUE_SCHEMES = {"capped": ROLLING_CAPPED, "uncapped": ROLLING_UNCAPPED, "implicit": ROLLING_IMPLICIT}
PARTICLE_KEYS = ("position", "radius", "material", "velocity", "angular_velocity", "fixed")
WALL_KEYS = ("name", "point", "normal", "material", "velocity")
BOND_KEYS = ("materials", "radius", "formation_distance", "normal_stiffness", "shear_stiffness",
             "normal_strength", "shear_strength", "contact_while_bonded", "compressive_strength",
             "unloading_stiffness_ratio")
# the bonds entry with its law given whole (a dem.bonds.BondLaw under "law") in place of the law's keys
BOND_GIVEN_LAW_KEYS = ("materials", "law", "formation_distance", "contact_while_bonded")
PARTICLE_COLUMNS = ("x", "y", "z", "radius", "material", "vx", "vy", "vz", "wx", "wy", "wz")

# plausible magnitudes for SI input (a value outside is almost surely in the wrong unit)
RANGES = {
    "density": (1.0, 1.0e5, "kg/m^3"),
    "youngs_modulus": (1.0e3, 1.0e13, "Pa"),
    "shear_modulus": (1.0e2, 1.0e13, "Pa"),
    "radius": (1.0e-6, 1.0, "m"),
    "bond_radius": (1.0e-7, 1.0, "m"),
    "bond_stiffness": (1.0e-3, 1.0e20, "N/m^3"),
    "bond_strength": (1.0e-3, 1.0e12, "Pa"),
    "yield_pressure": (1.0e3, 1.0e11, "Pa"),
    "damping_time": (0.0, 1.0e-2, "s"),
}
MAX_INITIAL_OVERLAP = 0.01  # fraction of the (smaller) radius
MAX_COORDINATE = 1.0e3      # m: particle positions beyond this are refused (a sane domain)

class _Shown(reprlib.Repr):
    """reprlib's bounded repr, which also bounds the YAML reader's list and dict types (reprlib
    dispatches on the type's name and would give those the full, unbounded builtin repr)."""

    def repr_LineList(self, x, level):
        return self.repr_list(x, level)

    def repr_LineDict(self, x, level):
        return self.repr_dict(x, level)


_SHOWN = _Shown()
_SHOWN.maxlevel, _SHOWN.maxlist, _SHOWN.maxdict, _SHOWN.maxstring, _SHOWN.maxother = 2, 4, 4, 40, 40


def shown(value) -> str:
    """A bounded repr of an input value for error messages: never the whole of an unbounded value
    (a YAML alias bomb, a file's content), control characters escaped."""
    return _SHOWN.repr(value)


@dataclass
class Scenario:
    """A validated scenario, in SI units and arrays."""
    source: str
    time_step: float
    time_step_spec: object
    duration: float
    gravity: np.ndarray
    output_interval: float
    threads: int
    material_names: list
    density: np.ndarray
    youngs_modulus: np.ndarray
    shear_modulus: np.ndarray
    poisson: np.ndarray
    tables: dict
    position: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray
    radius: np.ndarray
    material: np.ndarray
    fixed: np.ndarray
    mass: np.ndarray
    inertia: np.ndarray
    particle_origin: list              # per particle: "particles[3] (line 12)" / "p.csv line 5"
    wall_names: list = field(default_factory=list)
    wall_point: np.ndarray = None
    wall_normal: np.ndarray = None
    wall_velocity: np.ndarray = None
    wall_material: np.ndarray = None
    bonds: dict | None = None
    record_wall_contacts: bool = False
    neighbour_skin: float | None = None
    tangential_limit: str = "total"    # Coulomb limit on spring + damping ("total") or on the spring ("spring")
    rayleigh_time_step: float = math.nan

    @classmethod
    def from_arrays(cls, settings: dict, *, position, radius, material, velocity=0.0, angular_velocity=0.0,
                    fixed=False, source="scenario") -> "Scenario":
        """A scenario whose particles are arrays (SI; per-particle or one value for all), the other keys
        (time_step, duration, gravity, materials, interactions, walls, bonds, ...) as in the YAML format.
        Checked like a scenario file; no per-particle mapping is built."""
        return parse_scenario(settings, source, particles={
            "position": position, "radius": radius, "material": material, "velocity": velocity,
            "angular_velocity": angular_velocity, "fixed": fixed})


# ----------------------------------------------------------------------------- helpers
class _Ctx:
    def __init__(self, source):
        self.source = source

    def fail(self, path, message, node=None, key=None):
        line = None
        if node is not None:
            lines = getattr(node, "lines", None)
            if key is not None and isinstance(lines, dict):
                line = lines.get(key)
            elif key is not None and isinstance(lines, list) and isinstance(key, int) and key < len(lines):
                line = lines[key]
            if line is None:
                line = getattr(node, "line", None)
        where = f"{self.source} line {line}" if line else self.source
        raise ScenarioError(f"{where}: {path}: {message}")


def _check_keys(ctx, node, path, allowed, required=()):
    if not isinstance(node, dict):
        ctx.fail(path, f"expected a mapping, got {type(node).__name__} {shown(node)}")
    for k in node:
        if k not in allowed:
            hint = difflib.get_close_matches(str(k), allowed, n=1)
            extra = f" (did you mean '{hint[0]}'?)" if hint else f" (allowed: {', '.join(allowed)})"
            ctx.fail(f"{path}.{k}" if path else str(k), f"unknown key{extra}", node, k)
    for k in required:
        if k not in node:
            ctx.fail(f"{path}.{k}" if path else k, "missing required key", node)


def _number(ctx, node, key, path, lo=None, hi=None, lo_open=False, hi_open=False, unit="",
            plausible=None, integer=False):
    value = node[key]
    full = f"{path}.{key}" if path else key
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        ctx.fail(full, f"expected a number, got {shown(value)}", node, key)
    value = float(value)
    if not math.isfinite(value):
        ctx.fail(full, f"must be finite, got {shown(value)}", node, key)
    if integer and value != int(value):
        ctx.fail(full, f"must be an integer, got {shown(value)}", node, key)
    u = f" {unit}" if unit else ""
    if lo is not None and (value < lo or (lo_open and value == lo)):
        ctx.fail(full, f"{value:g}{u} is out of range (must be {'>' if lo_open else '>='} {lo:g})", node, key)
    if hi is not None and (value > hi or (hi_open and value == hi)):
        ctx.fail(full, f"{value:g}{u} is out of range (must be {'<' if hi_open else '<='} {hi:g})", node, key)
    if plausible is not None:
        plo, phi, punit = RANGES[plausible]
        if not (plo <= value <= phi):
            ctx.fail(full, f"{value:g} {punit} is an implausible magnitude for SI units "
                           f"(expected {plo:g} to {phi:g} {punit})", node, key)
    return value


def _vector(ctx, node, key, path, nonzero=False):
    value = node[key]
    full = f"{path}.{key}" if path else key
    if not isinstance(value, list) or len(value) != 3 or any(
            isinstance(c, bool) or not isinstance(c, (int, float)) or not math.isfinite(c) for c in value):
        ctx.fail(full, f"expected a list of 3 finite numbers, got {shown(value)}", node, key)
    vec = np.array(value, dtype=float)
    if nonzero and not np.any(vec):
        ctx.fail(full, "must not be the zero vector", node, key)
    return vec


def unit_vector(vec):
    """vec / |vec| in plain IEEE arithmetic, the same bits on every machine.

    ``np.linalg.norm`` of a 1-D array goes through the BLAS dot product, whose kernel OpenBLAS picks by
    CPU (SkylakeX with AVX-512, Haswell/Zen with AVX2): the same wall normal then differs by one ulp from
    one machine to another, and a chaotic deposit or drop diverges from it (docs/dem.md, "Results on
    another machine")."""
    x, y, z = (float(c) for c in vec)
    norm = math.sqrt(x * x + y * y + z * z)
    return np.array([x / norm, y / norm, z / norm])


# ----------------------------------------------------------------------------- loading
def load_scenario(spec, base_dir=None) -> Scenario:
    """Read and validate a scenario from a path or an already parsed dict."""
    if isinstance(spec, (str, os.PathLike)):
        path = Path(spec)
        try:
            text = path.read_text()
        except OSError as exc:
            raise ScenarioError(f"{path}: cannot read scenario file: {exc.strerror or exc}") from None
        data = load_yaml(text, str(path))
        source = str(path)
        base = path.parent if base_dir is None else Path(base_dir)
    else:
        data = spec
        source = "scenario"
        base = Path(base_dir) if base_dir is not None else Path.cwd()
    return parse_scenario(data, source, base)


def parse_scenario(data, source="scenario", base_dir=".", particles=None) -> Scenario:
    """Validate a scenario mapping (the YAML's keys) into a :class:`Scenario`.  ``particles``: the
    particles as arrays instead of the mapping's ``particles`` key (:meth:`Scenario.from_arrays`).

    The steps, each refusing what it reads with the key's path: the top-level settings
    (:func:`_settings`), the materials (:func:`_materials`), the particles, the walls (:func:`_walls`),
    the interactions and their per-pair tables (:func:`_interactions`, :func:`_check_pairs_covered`,
    :func:`_interaction_tables`), the bonds (:func:`_bonds`) and the time step (:func:`_time_step`)."""
    ctx = _Ctx(source)
    if not isinstance(data, dict):
        ctx.fail("(top level)", "a scenario is a mapping of keys such as time_step, duration, materials")
    if particles is not None:
        if "particles" in data:
            ctx.fail("particles", "given both as arrays and in the mapping", data, "particles")
        required = tuple(k for k in TOP_REQUIRED if k != "particles")
        _check_keys(ctx, data, "", required + TOP_OPTIONAL, required)
    else:
        _check_keys(ctx, data, "", TOP_REQUIRED + TOP_OPTIONAL, TOP_REQUIRED)

    duration, output_interval, gravity, threads, tangential_limit, record = _settings(ctx, data)
    mats = _materials(ctx, data)
    if particles is not None:
        particles = _particle_arrays(ctx, particles, mats.index_of)
    else:
        particles = _read_particles(ctx, data, base_dir, mats.index_of)
    position, velocity, omega, radius, material, fixed, origin = particles
    n = len(radius)
    density = np.array(mats.density)
    mass = sphere_mass(radius, density[material]) if n else np.zeros(0)
    inertia = sphere_inertia(mass, radius) if n else np.zeros(0)
    w_names, w_point, w_normal, w_vel, w_mat = _walls(ctx, data, mats.index_of)
    given = _interactions(ctx, data, mats)
    _check_pairs_covered(ctx, data, mats.names, material, w_mat, given)
    tables = _interaction_tables(mats, given)
    bonds = _bonds(ctx, data, mats.index_of)
    skin = None
    if "neighbour_skin" in data:
        skin = _number(ctx, data, "neighbour_skin", "", lo=0.0, lo_open=True, plausible="radius")
    shear = np.array(mats.shear_modulus)
    poisson = np.array(mats.poisson)
    dt, t_rayleigh = _time_step(ctx, data, radius, material, density, shear, poisson, output_interval)

    sc = Scenario(
        source=source, time_step=dt, time_step_spec=data["time_step"], duration=duration, gravity=gravity,
        output_interval=output_interval, threads=threads, material_names=mats.names,
        density=density, youngs_modulus=np.array(mats.youngs_modulus), shear_modulus=shear, poisson=poisson,
        tables=tables, position=position, velocity=velocity, angular_velocity=omega, radius=radius,
        material=material, fixed=fixed, mass=mass, inertia=inertia, particle_origin=origin,
        wall_names=w_names, wall_point=np.array(w_point).reshape(-1, 3),
        wall_normal=np.array(w_normal).reshape(-1, 3), wall_velocity=np.array(w_vel).reshape(-1, 3),
        wall_material=np.array(w_mat, dtype=np.int64), bonds=bonds, record_wall_contacts=record,
        neighbour_skin=skin, rayleigh_time_step=t_rayleigh, tangential_limit=tangential_limit)
    check_initial_overlaps(sc)
    return sc


def _settings(ctx, data):
    """(duration, output interval, gravity, threads, tangential limit, record_wall_contacts) of the top level."""
    duration = _number(ctx, data, "duration", "", lo=0.0, lo_open=True, unit="s")
    output_interval = _number(ctx, data, "output_interval", "", lo=0.0, lo_open=True, unit="s")
    gravity = _vector(ctx, data, "gravity", "")
    if np.linalg.norm(gravity) > 1.0e3:
        ctx.fail("gravity", f"|g| = {np.linalg.norm(gravity):g} m/s^2 is implausible for SI", data, "gravity")
    threads = 1
    if "threads" in data:
        threads = int(_number(ctx, data, "threads", "", lo=1, integer=True))
    tangential_limit = data.get("tangential_limit", "total")
    if tangential_limit not in ("total", "spring"):
        ctx.fail("tangential_limit", f"expected 'total' or 'spring', got {shown(tangential_limit)}", data,
                 "tangential_limit")
    record = data.get("record_wall_contacts", False)
    if not isinstance(record, bool):
        ctx.fail("record_wall_contacts", f"expected true or false, got {shown(record)}", data, "record_wall_contacts")
    return duration, output_interval, gravity, threads, tangential_limit, record


@dataclass
class _Materials:
    """The scenario's materials, in the order given: their names and properties (SI), and the lookup of a
    material by name that every other key uses (:meth:`index_of`)."""
    ctx: _Ctx
    names: list
    density: list
    youngs_modulus: list
    shear_modulus: list
    poisson: list

    def index_of(self, value, path, node, key):
        if not isinstance(value, str) or value not in self.names:
            hint = difflib.get_close_matches(str(value), [str(m) for m in self.names], n=1)
            extra = f" (did you mean '{hint[0]}'?)" if hint else f" (defined: {', '.join(self.names)})"
            self.ctx.fail(path, f"unknown material {shown(value)}{extra}", node, key)
        return self.names.index(value)


def _materials(ctx, data) -> _Materials:
    """The ``materials`` mapping: each with its density, Poisson ratio and one of Young's and the shear
    modulus (the other derived)."""
    mats = data["materials"]
    if not isinstance(mats, dict) or not mats:
        ctx.fail("materials", "expected a non-empty mapping of material name to properties", data, "materials")
    names = list(mats)
    dens, ym, sm, nu = [], [], [], []
    for name in names:
        props = mats[name]
        path = f"materials.{name}"
        _check_keys(ctx, props, path, MATERIAL_KEYS, ("density", "poisson"))
        if ("youngs_modulus" in props) == ("shear_modulus" in props):
            ctx.fail(path, "give exactly one of youngs_modulus and shear_modulus", mats, name)
        d = _number(ctx, props, "density", path, plausible="density")
        p = _number(ctx, props, "poisson", path, lo=0.0, hi=0.5, hi_open=True)
        if "youngs_modulus" in props:
            e = _number(ctx, props, "youngs_modulus", path, plausible="youngs_modulus")
            g = shear_from_youngs(e, p)
        else:
            g = _number(ctx, props, "shear_modulus", path, plausible="shear_modulus")
            e = youngs_from_shear(g, p)
        dens.append(d)
        ym.append(e)
        sm.append(g)
        nu.append(p)
    return _Materials(ctx, names, dens, ym, sm, nu)


def _walls(ctx, data, material_index):
    """(names, points, unit normals, velocities, material indices) of the ``walls`` list."""
    walls = data.get("walls", []) or []
    if not isinstance(walls, list):
        ctx.fail("walls", "expected a list of walls", data, "walls")
    w_names, w_point, w_normal, w_vel, w_mat = [], [], [], [], []
    for k, wall in enumerate(walls):
        path = f"walls[{k}]"
        _check_keys(ctx, wall, path, WALL_KEYS, ("name", "point", "normal", "material"))
        wname = wall["name"]
        if not isinstance(wname, str) or not wname.isidentifier():
            ctx.fail(f"{path}.name", f"expected a simple name (letters, digits, _), got {shown(wname)}", wall, "name")
        if wname in w_names:
            ctx.fail(f"{path}.name", f"duplicate wall name {shown(wname)}", wall, "name")
        w_names.append(wname)
        w_point.append(_vector(ctx, wall, "point", path))
        nrm = _vector(ctx, wall, "normal", path, nonzero=True)
        w_normal.append(unit_vector(nrm))
        w_vel.append(_vector(ctx, wall, "velocity", path) if "velocity" in wall else np.zeros(3))
        w_mat.append(material_index(wall["material"], f"{path}.material", wall, "material"))
    return w_names, w_point, w_normal, w_vel, w_mat


def _interactions(ctx, data, mats: _Materials) -> dict:
    """{(material a, material b), a <= b: (restitution, static friction, rolling friction, yield pressure,
    damping time, rolling-torque scheme)} of the ``interactions`` list, each pair given once."""
    inter = data["interactions"]
    if not isinstance(inter, list):
        ctx.fail("interactions", "expected a list of material-pair entries", data, "interactions")
    given = {}
    for k, entry in enumerate(inter):
        path = f"interactions[{k}]"
        _check_keys(ctx, entry, path, INTERACTION_KEYS + INTERACTION_OPTIONAL_KEYS, INTERACTION_KEYS)
        pair = entry["materials"]
        if not isinstance(pair, list) or len(pair) != 2:
            ctx.fail(f"{path}.materials", f"expected two material names, got {shown(pair)}", entry, "materials")
        a = mats.index_of(pair[0], f"{path}.materials", entry, "materials")
        b = mats.index_of(pair[1], f"{path}.materials", entry, "materials")
        key = (min(a, b), max(a, b))
        if key in given:
            ctx.fail(f"{path}.materials", f"pair {mats.names[a]}-{mats.names[b]} given twice", entry, "materials")
        e = _number(ctx, entry, "restitution", path, lo=0.0, hi=1.0, lo_open=True)
        mu = _number(ctx, entry, "static_friction", path, lo=0.0, hi=5.0)
        mur = _number(ctx, entry, "rolling_friction", path, lo=0.0, hi=1.0)
        py = (_number(ctx, entry, "yield_pressure", path, lo=0.0, lo_open=True, unit="Pa",
                      plausible="yield_pressure") if "yield_pressure" in entry else 0.0)
        a_kk = (_number(ctx, entry, "damping_time", path, lo=0.0, unit="s", plausible="damping_time")
                if "damping_time" in entry else 0.0)
        cap = _rolling_torque_scheme(ctx, entry, path)
        given[key] = (e, mu, mur, py, a_kk, cap)
    return given


def _check_pairs_covered(ctx, data, names, material, wall_material, given):
    """Refuse a scenario in which two materials that can touch (two particles', or a particle's and a
    wall's) have no interaction."""
    used = sorted(set(material.tolist()))
    needed = set()
    counts = np.bincount(material, minlength=len(names))
    for a in used:
        for b in used:
            if a != b or counts[a] > 1:
                needed.add((min(a, b), max(a, b)))
        for wm in wall_material:
            needed.add((min(a, wm), max(a, wm)))
    for key in sorted(needed):
        if key not in given:
            ctx.fail("interactions", f"no interaction given for the material pair "
                                     f"[{names[key[0]]}, {names[key[1]]}], which can touch", data, "interactions")


def _interaction_tables(mats: _Materials, given) -> dict:
    """The per-pair tables (materials x materials) the contact laws read: the effective moduli, EDEM's
    damping ratio of the restitution, friction, the optional laws' parameters (0: off)."""
    nm = len(mats.names)
    ym, sm, nu = mats.youngs_modulus, mats.shear_modulus, mats.poisson
    tables = {k: np.zeros((nm, nm)) for k in
              ("youngs_star", "shear_star", "damping_ratio", "static_friction", "rolling_friction",
               "restitution", "yield_pressure", "damping_time", "rolling_torque_cap")}
    for a in range(nm):
        for b in range(nm):
            tables["youngs_star"][a, b] = effective_youngs_modulus(ym[a], nu[a], ym[b], nu[b])
            tables["shear_star"][a, b] = effective_shear_modulus(sm[a], nu[a], sm[b], nu[b])
            e, mu, mur, py, a_kk, cap = given.get((min(a, b), max(a, b)), (1.0, 0.0, 0.0, 0.0, 0.0, 1.0))
            tables["rolling_torque_cap"][a, b] = cap
            tables["restitution"][a, b] = e
            tables["yield_pressure"][a, b] = py
            tables["damping_time"][a, b] = a_kk
            tables["damping_ratio"][a, b] = edem_damping_ratio(e)
            tables["static_friction"][a, b] = mu
            tables["rolling_friction"][a, b] = mur
    return tables


def _bonds(ctx, data, material_index):
    """The ``bonds`` entry as the engine's bond parameters (SI), or None: its material pair, radius,
    formation distance (default 2 R_B), whether bonded pairs also touch, stiffnesses, strengths, and the
    optional laws beyond EDEM's documented model (absent: off)."""
    if data.get("bonds") is None:
        return None
    bnode = data["bonds"]
    path = "bonds"
    if isinstance(bnode, dict) and "law" in bnode:
        # a law built by the caller (Scenario.from_arrays; potcal's drop): its numbers are checked as the
        # keys would be, under bonds.law
        law = bnode["law"]
        if not isinstance(law, BondLaw):
            ctx.fail("bonds.law", f"expected a dem.bonds.BondLaw, got {type(law).__name__}", bnode, "law")
        _check_keys(ctx, bnode, path, BOND_GIVEN_LAW_KEYS, ("materials", "law"))
        bnode = {**{k: v for k, v in bnode.items() if k != "law"}, **law._asdict()}
        if bnode["compressive_strength"] == math.inf:
            del bnode["compressive_strength"]
        path = "bonds.law"
    _check_keys(ctx, bnode, path, BOND_KEYS,
                tuple(k for k in BOND_KEYS
                      if k not in ("formation_distance", "contact_while_bonded", "compressive_strength",
                                   "unloading_stiffness_ratio")))
    pair = bnode["materials"]
    if not isinstance(pair, list) or len(pair) != 2:
        ctx.fail("bonds.materials", f"expected two material names, got {shown(pair)}", bnode, "materials")
    ba = material_index(pair[0], "bonds.materials", bnode, "materials")
    bb = material_index(pair[1], "bonds.materials", bnode, "materials")
    br = _number(ctx, bnode, "radius", path, plausible="bond_radius")
    fd = (_number(ctx, bnode, "formation_distance", path, lo=0.0, lo_open=True, plausible="radius")
          if "formation_distance" in bnode else 2.0 * br)
    cwb = bnode.get("contact_while_bonded", True)
    if not isinstance(cwb, bool):
        ctx.fail("bonds.contact_while_bonded", f"expected true or false, got {shown(cwb)}", bnode,
                 "contact_while_bonded")
    law = BondLaw.of(
        normal_stiffness=_number(ctx, bnode, "normal_stiffness", path, plausible="bond_stiffness"),
        shear_stiffness=_number(ctx, bnode, "shear_stiffness", path, plausible="bond_stiffness"),
        radius=br,
        normal_strength=_number(ctx, bnode, "normal_strength", path, plausible="bond_strength"),
        shear_strength=_number(ctx, bnode, "shear_strength", path, plausible="bond_strength"),
        # optional, beyond EDEM's documented model: the compressive stress at which a bond's
        # normal force stops growing (elastic-perfectly plastic); absent = off
        compressive_strength=(_number(ctx, bnode, "compressive_strength", path, lo=0.0, lo_open=True,
                                      plausible="bond_strength")
                              if "compressive_strength" in bnode else math.inf),
        # optional, beyond EDEM's documented model: the hysteretic normal force's unloading
        # stiffness over its loading one (Walton-Braun in a bond); absent = 1 = off
        unloading_stiffness_ratio=(_number(ctx, bnode, "unloading_stiffness_ratio", path, lo=1.0, hi=1.0e4)
                                   if "unloading_stiffness_ratio" in bnode else 1.0))
    # how bonds form (which pairs, below what distance), whether bonded pairs also touch, and their law
    return dict(materials=(ba, bb), formation_distance=fd, contact_while_bonded=cwb, law=law)


def _time_step(ctx, data, radius, material, density, shear, poisson, output_interval):
    """(time step, Rayleigh step) in s: ``time_step`` in s, or ``{rayleigh_fraction: f}`` of the smallest
    particle's Rayleigh step; the output interval may not be shorter."""
    n = len(radius)
    if n:
        tr = np.pi * radius * np.sqrt(density[material] / shear[material]) / (0.1631 * poisson[material] + 0.8766)
        t_rayleigh = float(np.min(tr))
    else:
        t_rayleigh = math.nan
    ts = data["time_step"]
    if isinstance(ts, dict):
        _check_keys(ctx, ts, "time_step", ("rayleigh_fraction",), ("rayleigh_fraction",))
        frac = _number(ctx, ts, "rayleigh_fraction", "time_step", lo=0.0, hi=1.0, lo_open=True)
        if not n:
            ctx.fail("time_step", "rayleigh_fraction needs at least one particle", data, "time_step")
        dt = frac * t_rayleigh
    else:
        dt = _number(ctx, data, "time_step", "", lo=0.0, hi=1.0, lo_open=True, unit="s")
    if output_interval < dt:
        ctx.fail("output_interval", f"{output_interval:g} s is shorter than the time step {dt:g} s",
                 data, "output_interval")
    return dt, t_rayleigh


def _rolling_torque_scheme(ctx, entry, path):
    """The rolling torque's scheme code (contact_model.ROLLING_*) of an interaction: its ``rolling_torque``
    (capped, uncapped, implicit) or its older ``rolling_torque_cap`` (true, false); capped when neither."""
    if "rolling_torque" in entry and "rolling_torque_cap" in entry:
        ctx.fail(f"{path}.rolling_torque", "give rolling_torque or rolling_torque_cap, not both", entry,
                 "rolling_torque")
    if "rolling_torque" in entry:
        scheme = entry["rolling_torque"]
        if not isinstance(scheme, str) or scheme not in ROLLING_TORQUE_SCHEMES:
            ctx.fail(f"{path}.rolling_torque", f"expected one of {', '.join(ROLLING_TORQUE_SCHEMES)}, got "
                     f"{shown(scheme)}", entry, "rolling_torque")
        return ROLLING_TORQUE_SCHEMES[scheme]
    cap = entry.get("rolling_torque_cap", True)
    if not isinstance(cap, bool):
        ctx.fail(f"{path}.rolling_torque_cap", f"expected true or false, got {shown(cap)}", entry,
                 "rolling_torque_cap")
    return ROLLING_CAPPED if cap else ROLLING_UNCAPPED


def _particle_arrays(ctx, arrays: dict, material_index):
    """The particles of :meth:`Scenario.from_arrays`, checked as the mapping's would be."""
    allowed = ("position", "radius", "material", "velocity", "angular_velocity", "fixed")
    unknown = [k for k in arrays if k not in allowed]
    if unknown:
        ctx.fail("particles", f"unknown array(s) {unknown} (known: {', '.join(allowed)})")
    try:
        position = np.array(arrays["position"], dtype=float).reshape(-1, 3)
        n = len(position)
        radius = np.broadcast_to(np.asarray(arrays["radius"], dtype=float), (n,)).copy()
        velocity = np.broadcast_to(np.asarray(arrays.get("velocity", 0.0), dtype=float), (n, 3)).copy()
        omega = np.broadcast_to(np.asarray(arrays.get("angular_velocity", 0.0), dtype=float), (n, 3)).copy()
        fixed = np.broadcast_to(np.asarray(arrays.get("fixed", False), dtype=bool), (n,)).copy()
        names = np.broadcast_to(np.asarray(arrays["material"], dtype=object), (n,))
    except KeyError as exc:
        ctx.fail("particles", f"missing array {shown(exc.args[0])}")
    except (TypeError, ValueError) as exc:
        ctx.fail("particles", f"arrays of mismatched shapes or types: {exc}")
    if n == 0:
        ctx.fail("particles", "no particles given")
    for name, a in (("position", position), ("radius", radius), ("velocity", velocity),
                    ("angular_velocity", omega)):
        bad = np.nonzero(~np.all(np.isfinite(a.reshape(n, -1)), axis=1))[0]
        if bad.size:
            ctx.fail(f"particles[{bad[0]}].{name}", "expected finite numbers")
    lo, hi, unit = RANGES["radius"]
    bad = np.nonzero((radius < lo) | (radius > hi))[0]
    if bad.size:
        ctx.fail(f"particles[{bad[0]}].radius", f"{radius[bad[0]]:g} {unit} is an implausible magnitude for SI "
                 f"units (expected {lo:g} to {hi:g} {unit})")
    index = {}
    material = np.empty(n, np.int64)
    for k, name in enumerate(names):
        if name not in index:
            index[name] = material_index(name, f"particles[{k}].material", None, None)
        material[k] = index[name]
    origin = [f"particle {k}" for k in range(n)]
    return position, velocity, omega, radius, material, fixed, origin


def _read_particles(ctx, data, base_dir, material_index):
    node = data["particles"]
    pos, vel, om, rad, mat, fix, origin = [], [], [], [], [], [], []
    if isinstance(node, dict):
        _check_keys(ctx, node, "particles", ("file",), ("file",))
        fname = node["file"]
        if not isinstance(fname, str):
            ctx.fail("particles.file", f"expected a file name, got {shown(fname)}", node, "file")
        fpath = Path(fname)
        if not fpath.is_absolute():
            fpath = Path(base_dir) / fpath
        # path rules: a regular file named *.csv (relative paths from the scenario's folder); no
        # device, pipe or /proc entry, and nothing that is not a particle table
        if fpath.suffix.lower() != ".csv":
            ctx.fail("particles.file", f"expected a .csv particle file, got {shown(fname)}", node, "file")
        if fpath.exists() and not fpath.is_file():
            ctx.fail("particles.file", f"{shown(str(fpath))} is not a regular file", node, "file")
        try:
            fh = open(fpath, newline="")
        except OSError as exc:
            ctx.fail("particles.file", f"cannot read particle file {fpath}: {exc.strerror or exc}", node, "file")
        with fh:
            try:
                reader = csv.reader(fh)
                header = next(reader, None)
                if header is None:
                    raise ScenarioError(f"{fpath} line 1: empty particle file (expected a header "
                                        f"{','.join(PARTICLE_COLUMNS)}[,fixed])")
                header = [h.strip() for h in header]
                missing = [c for c in PARTICLE_COLUMNS if c not in header]
                unknown = [c for c in header if c not in PARTICLE_COLUMNS + ("fixed",)]
                if missing or unknown:
                    # quote only column-name-like unknowns, at most three (never a file's content)
                    names = [c for c in unknown if re.fullmatch(r"[A-Za-z_][A-Za-z0-9_ .-]{0,30}", c)]
                    other = len(unknown) - len(names[:3])
                    told = ", ".join(names[:3]) + (f" and {other} more" if other and names[:3] else
                                                   f"{other} that are not column names" if other else "")
                    raise ScenarioError(
                        f"{fpath} line 1: header must have columns {','.join(PARTICLE_COLUMNS)} and "
                        f"optionally fixed; missing {', '.join(missing) or 'none'}; unknown: {told or 'none'}")
                col = {c: header.index(c) for c in header}
                for row in reader:
                    line = reader.line_num
                    if not row or all(not c.strip() for c in row):
                        continue
                    where = f"{fpath} line {line}"
                    if len(row) != len(header):
                        raise ScenarioError(f"{where}: expected {len(header)} fields, got {len(row)}")
                    vals = {}
                    for c in PARTICLE_COLUMNS + (("fixed",) if "fixed" in col else ()):
                        if c == "material":
                            continue
                        s = row[col[c]].strip()
                        try:
                            vals[c] = float(s)
                        except ValueError:
                            raise ScenarioError(f"{where}: column {c}: {shown(s)} is not a number") from None
                        if not math.isfinite(vals[c]):
                            raise ScenarioError(f"{where}: column {c}: {shown(s)} is not finite")
                    mname = row[col["material"]].strip()
                    try:
                        m = material_index(mname, "material", None, None)
                    except ScenarioError as exc:
                        raise ScenarioError(f"{where}: {str(exc).split(': ', 2)[-1]}") from None
                    r = vals["radius"]
                    lo, hi, unit = RANGES["radius"]
                    if not lo <= r <= hi:
                        raise ScenarioError(f"{where}: radius {r:g} {unit} is an implausible magnitude "
                                            f"for SI units (expected {lo:g} to {hi:g} {unit})")
                    fx = vals.get("fixed", 0.0)
                    if fx not in (0.0, 1.0):
                        raise ScenarioError(f"{where}: column fixed must be 0 or 1, got {fx:g}")
                    pos.append([vals["x"], vals["y"], vals["z"]])
                    vel.append([vals["vx"], vals["vy"], vals["vz"]])
                    om.append([vals["wx"], vals["wy"], vals["wz"]])
                    rad.append(r)
                    mat.append(m)
                    fix.append(bool(fx))
                    origin.append(f"particle {len(rad) - 1} ({fpath} line {line})")
            except UnicodeDecodeError:
                raise ScenarioError(f"{fpath}: unreadable particle file (not text)") from None
            except csv.Error as exc:
                raise ScenarioError(f"{fpath}: unreadable particle file: {exc}") from None
    elif isinstance(node, list):
        for k, p in enumerate(node):
            path = f"particles[{k}]"
            _check_keys(ctx, p, path, PARTICLE_KEYS, ("position", "radius", "material"))
            pos.append(_vector(ctx, p, "position", path))
            rad.append(_number(ctx, p, "radius", path, plausible="radius"))
            mat.append(material_index(p["material"], f"{path}.material", p, "material"))
            vel.append(_vector(ctx, p, "velocity", path) if "velocity" in p else np.zeros(3))
            om.append(_vector(ctx, p, "angular_velocity", path) if "angular_velocity" in p else np.zeros(3))
            f = p.get("fixed", False)
            if not isinstance(f, bool):
                ctx.fail(f"{path}.fixed", f"expected true or false, got {shown(f)}", p, "fixed")
            fix.append(f)
            line = node.lines[k] if hasattr(node, "lines") else None
            origin.append(f"particle {k} (particles[{k}]" + (f", line {line})" if line else ")"))
    else:
        ctx.fail("particles", "expected a list of particles or {file: particles.csv}", data, "particles")
    if not rad:
        ctx.fail("particles", "no particles given", data, "particles")
    return (np.array(pos, float).reshape(-1, 3), np.array(vel, float).reshape(-1, 3),
            np.array(om, float).reshape(-1, 3), np.array(rad, float), np.array(mat, np.int64),
            np.array(fix, bool), origin)


def check_initial_overlaps(sc: Scenario):
    """Refuse positions outside a sane domain (|x| <= MAX_COORDINATE in each axis) and initial
    overlaps deeper than 1 % of the smaller radius (sphere-sphere and sphere-wall)."""
    from .neighbours import build_pair_list

    x, r = sc.position, sc.radius
    far = np.nonzero(np.max(np.abs(x), axis=1) > MAX_COORDINATE)[0] if len(r) else []
    if len(far):
        p = int(far[0])
        raise ScenarioError(f"{sc.source}: particles: {sc.particle_origin[p]} lies at {shown(x[p].tolist())} m, "
                            f"outside the domain |x|, |y|, |z| <= {MAX_COORDINATE:g} m (positions are in metres)")
    if len(r) > 1:
        pi, pj, _ = build_pair_list(x, r, 1.0, 0.0)
        if len(pi):
            d = np.linalg.norm(x[pj] - x[pi], axis=1)
            depth = r[pi] + r[pj] - d
            rel = depth / np.minimum(r[pi], r[pj])
            k = int(np.argmax(rel))
            if rel[k] > MAX_INITIAL_OVERLAP:
                raise ScenarioError(
                    f"{sc.source}: particles: {sc.particle_origin[pi[k]]} and {sc.particle_origin[pj[k]]} "
                    f"overlap by {depth[k]:.3g} m = {100 * rel[k]:.3g} % of the smaller radius "
                    f"(at most {100 * MAX_INITIAL_OVERLAP:g} % allowed at the start)")
    for q, name in enumerate(sc.wall_names):
        dist = (x - sc.wall_point[q]) @ sc.wall_normal[q]
        rel = (r - dist) / r
        k = int(np.argmax(rel))
        if rel[k] > MAX_INITIAL_OVERLAP:
            raise ScenarioError(
                f"{sc.source}: particles: {sc.particle_origin[k]} overlaps wall '{name}' by "
                f"{r[k] - dist[k]:.3g} m = {100 * rel[k]:.3g} % of its radius "
                f"(at most {100 * MAX_INITIAL_OVERLAP:g} % allowed at the start)")


_ = rayleigh_time_step  # re-exported for users of this module
