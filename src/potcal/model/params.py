"""ONE table of the pot model's parameters: symbol, paper name, paper unit, drop-test key, SI key,
conversion and check (the paper's names and units at the edge, SI inside; converted once, here).

A parameter's drop-test key is its paper name with the unit as suffix (``bond_radius`` in ``mm`` is
``bond_radius_mm``): the config's factor entries (symbol, name, unit, range) name parameters of this
table, and ``potcal.config`` refuses one that is not here.  The factor *ranges* are science and stay in
the config (Table 3); this table holds what a value must satisfy to be a valid model at all.
"""
from __future__ import annotations

import difflib
import math
from dataclasses import dataclass, fields, replace

from dem.errors import ScenarioError

#: paper unit -> suffix of the drop-test key
UNIT_SUFFIX = {"-": "", "MPa": "_MPa", "MN/m3": "_MN_per_m3", "mm": "_mm", "s": "_s"}
#: units as messages print them
DISPLAY_UNIT = {"MN/m3": "MN/m^3"}
#: checks: name -> (test, what a valid value is)
CHECKS = {
    "poisson": (lambda v: 0.0 <= v < 0.5, "out of range (Poisson ratio must be in [0, 0.5))"),
    "restitution": (lambda v: 0.0 < v <= 1.0, "is outside (0, 1]"),
    "friction": (lambda v: 0.0 <= v <= 5.0, "is out of range (friction must be >= 0 and <= 5)"),
    "rolling": (lambda v: 0.0 <= v <= 1.0, "is out of range (rolling friction must be in [0, 1])"),
    "positive": (lambda v: v > 0.0, "must be positive"),
    "nonnegative": (lambda v: v >= 0.0, "must be >= 0"),
    "ratio_at_least_one": (lambda v: v >= 1.0, "must be >= 1 (1: off)"),
}


@dataclass(frozen=True)
class Param:
    symbol: str | None     # the paper's factor symbol (Table 3), None for the extras
    name: str              # the paper's name
    unit: str              # the paper's unit ("-" for none)
    si_key: str            # the key of the SI parameter set the drop scenario reads
    to_si: float           # paper unit -> SI
    check: str             # a key of CHECKS
    optional: bool = False  # an extra beyond the paper: absent = off, the model is then the paper's
    plausible: tuple | None = None   # (low, high) in the paper's unit, beyond which a value is implausible
    implausible: str = "is an implausible magnitude (expected {low:g} to {high:g} {unit})"
    description: str = ""

    @property
    def key(self):
        return self.name + UNIT_SUFFIX[self.unit]


TABLE = (
    Param("X1", "pot_poisson_ratio", "-", "poisson", 1.0, "poisson", description="Poisson's ratio of the pot"),
    Param("X2", "pot_shear_modulus", "MPa", "shear_modulus", 1.0e6, "positive",
          description="shear modulus of the pot material"),
    Param("X3", "restitution_pot_pot", "-", "restitution_pp", 1.0, "restitution",
          description="coefficient of restitution, pot on pot"),
    Param("X4", "static_friction_pot_pot", "-", "static_friction_pp", 1.0, "friction",
          description="static friction, pot on pot"),
    Param("X5", "rolling_friction_pot_pot", "-", "rolling_friction_pp", 1.0, "rolling",
          description="rolling friction, pot on pot"),
    Param("X6", "restitution_pot_steel", "-", "restitution_ps", 1.0, "restitution",
          description="coefficient of restitution, pot on steel"),
    Param("X7", "static_friction_pot_steel", "-", "static_friction_ps", 1.0, "friction",
          description="static friction, pot on steel"),
    Param("X8", "rolling_friction_pot_steel", "-", "rolling_friction_ps", 1.0, "rolling",
          description="rolling friction, pot on steel"),
    Param("X9", "bond_stiffness", "MN/m3", "bond_stiffness", 1.0e6, "positive",
          description="bond normal (= shear) stiffness per unit area"),
    Param("X10", "ultimate_stress", "MPa", "ultimate_stress", 1.0e6, "positive",
          description="bond normal (= shear) strength"),
    Param("X11", "bond_radius", "mm", "bond_radius", 1.0e-3, "positive", description="bond (disc) radius R_B"),
    # extras of the discrepancy stage's physical candidates (not in the paper)
    Param(None, "yield_pressure_pot_steel", "MPa", "yield_pressure_ps", 1.0e6, "positive", optional=True,
          plausible=(1.0e-3, 1.0e5), description="Thornton's limiting contact pressure of the pot-plate contact"),
    Param(None, "damping_time_pot_steel", "s", "damping_time_ps", 1.0, "nonnegative", optional=True,
          plausible=(0.0, 1.0e-2),
          implausible="is implausibly long (at most {high:g} {unit}, longer than the whole pot-plate contact)",
          description="Kuwabara-Kono dissipative time of the pot-plate contact"),
    Param(None, "bond_compressive_strength", "MPa", "bond_compressive_strength", 1.0e6, "positive", optional=True,
          plausible=(1.0e-6, 1.0e3),
          description="compressive stress at which a bond's normal force stops growing (elastic-perfectly "
                      "plastic bond; beyond EDEM's documented model)"),
    Param(None, "bond_unloading_stiffness_ratio", "-", "bond_unloading_stiffness_ratio", 1.0, "ratio_at_least_one",
          optional=True, plausible=(1.0, 1.0e4),
          description="a bond's unloading (and tensile) normal stiffness over its loading one, X9: hysteresis "
                      "in compression with a permanent set (Walton-Braun in a bond; 1: off; beyond EDEM's "
                      "documented model)"),
)

BY_KEY = {p.key: p for p in TABLE}
BY_NAME = {p.name: p for p in TABLE}
REQUIRED = tuple(p.key for p in TABLE if not p.optional)
OPTIONAL = tuple(p.key for p in TABLE if p.optional)


def parameter_key(name: str, unit: str) -> str:
    """The drop-test key of the parameter a config factor entry names; ValueError if none."""
    p = BY_NAME.get(name)
    if p is None:
        hint = difflib.get_close_matches(str(name), list(BY_NAME), n=1)
        raise ValueError(f"unknown model parameter {name!r}" + (f" (did you mean {hint[0]!r}?)" if hint else
                         f" (known: {', '.join(BY_NAME)})"))
    if unit != p.unit:
        raise ValueError(f"{name} is given in {p.unit!r}, not {unit!r}")
    return p.key


def to_si(paper: dict, source="parameters") -> dict:
    """Check a parameter set in the paper's names and units; return it in SI (keys ``Param.si_key``)."""
    if not isinstance(paper, dict):
        raise ScenarioError(f"{source}: expected a mapping of parameter names to numbers")
    for k in paper:
        if k not in BY_KEY:
            hint = difflib.get_close_matches(str(k), list(BY_KEY), n=1)
            extra = f" (did you mean '{hint[0]}'?)" if hint else f" (known: {', '.join(BY_KEY)})"
            raise ScenarioError(f"{source}: {k}: unknown parameter{extra}")
    missing = [k for k in REQUIRED if k not in paper]
    if missing:
        raise ScenarioError(f"{source}: missing parameter(s): {', '.join(missing)}")
    si = {}
    for p in TABLE:
        if p.key not in paper:
            continue
        v = paper[p.key]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(float(v)):
            raise ScenarioError(f"{source}: {p.key}: expected a finite number, got {v!r}")
        v = float(v)
        ok, what = CHECKS[p.check]
        unit = DISPLAY_UNIT.get(p.unit, p.unit)
        if not ok(v):
            u = f" {unit}" if p.unit != "-" and p.check in ("positive", "nonnegative") else ""
            raise ScenarioError(f"{source}: {p.key}: {v:g}{u} {what}")
        if p.plausible is not None and not p.plausible[0] <= v <= p.plausible[1]:
            low, high = p.plausible
            raise ScenarioError(f"{source}: {p.key}: {v:g} {unit} " + p.implausible.format(low=low, high=high, unit=unit))
        si[p.si_key] = v * p.to_si
    return si


@dataclass(frozen=True)
class PotModel:
    """The pot model's parameters in SI, checked: built once from a parameter set in the paper's names and
    units (:func:`pot_model`) and passed whole to the drop, which hands the engine its bond law
    (:meth:`bond_law`).  One field per row of :data:`TABLE` (its ``si_key``; tests/test_params.py keeps the
    two in step); the extras beyond the paper are None when off."""
    poisson: float                    # X1, Poisson's ratio of the pot
    shear_modulus: float              # X2, Pa
    restitution_pp: float             # X3, pot on pot
    static_friction_pp: float         # X4
    rolling_friction_pp: float        # X5
    restitution_ps: float             # X6, pot on steel
    static_friction_ps: float         # X7
    rolling_friction_ps: float        # X8
    bond_stiffness: float             # X9, normal = shear, Pa/m
    ultimate_stress: float            # X10, normal = shear strength, Pa
    bond_radius: float                # X11, m
    yield_pressure_ps: float | None = None             # Thornton's limit on the pot-plate contact, Pa
    damping_time_ps: float | None = None               # Kuwabara-Kono A of the pot-plate contact, s
    bond_compressive_strength: float | None = None     # Pa
    bond_unloading_stiffness_ratio: float | None = None

    def bond_law(self):
        """The engine's bond law (:class:`dem.bonds.BondLaw`): X9 the normal and shear stiffness, X10 the
        normal and shear strength, X11 the radius, and the extras where on."""
        from dem.bonds import BondLaw
        return BondLaw.of(normal_stiffness=self.bond_stiffness, shear_stiffness=self.bond_stiffness,
                          radius=self.bond_radius, normal_strength=self.ultimate_stress,
                          shear_strength=self.ultimate_stress,
                          compressive_strength=(math.inf if self.bond_compressive_strength is None
                                                else self.bond_compressive_strength),
                          unloading_stiffness_ratio=(1.0 if self.bond_unloading_stiffness_ratio is None
                                                     else self.bond_unloading_stiffness_ratio))

    def with_bond_radius(self, radius: float) -> "PotModel":
        return replace(self, bond_radius=float(radius))

    def as_si_dict(self) -> dict:
        """{si_key: value} of the parameters given (the extras that are off left out), as :func:`to_si`."""
        return {f.name: getattr(self, f.name) for f in fields(self) if getattr(self, f.name) is not None}


def pot_model(paper: dict, source="parameters") -> PotModel:
    """The checked SI parameter set of ``paper`` (the paper's names and units; :func:`to_si` checks it and
    names the parameter in every error)."""
    return PotModel(**to_si(paper, source))
