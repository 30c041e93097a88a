"""The scenario reader's refusals word for word (issue 38, the mutation run of dem/scenario.py): each bad
value gives one ScenarioError "<file> line <n>: <dotted key>: <what is wrong>", the line being the one the
key stands on in the file written here, the bound or plausible range the one the reader documents (RANGES),
and the optional laws' values, given right, land in the per-pair tables."""
import math

import numpy as np
import pytest

from dem import ScenarioError, load_scenario
from dem.scenario import MAX_INITIAL_OVERLAP, RANGES, Scenario, parse_scenario
from dem_helpers import GOOD  # the line numbers the expected messages name are those of this text

INTERACTION = "{materials: [glass, steel], restitution: 0.5, static_friction: 0.3, rolling_friction: 0.0"
BONDS = ("bonds: {materials: [glass, glass], radius: 0.001, normal_stiffness: 1.0e10, shear_stiffness: 1.0e10, "
         "normal_strength: 1.0e6, shear_strength: 1.0e6")


def _error(tmp_path, text, name="s.yaml"):
    p = tmp_path / name
    p.write_text(text)
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    return str(exc.value), str(p)


def _edit(old, new):
    assert GOOD.count(old) >= 1, old
    return GOOD.replace(old, new, 1)


def _with_line(text, after_line, line):
    lines = text.splitlines(keepends=True)
    return "".join(lines[:after_line] + [line + "\n"] + lines[after_line:])


def _interaction(extra):
    return _edit(INTERACTION + "}", INTERACTION + ", " + extra + "}")


def _bonds(extra=""):
    return GOOD + BONDS + (", " + extra if extra else "") + "}\n"


CASES = [
    # the top level's settings (line 1-5), their bounds and kinds
    (_edit("time_step: 1e-7", "time_step: 0"), "line 1: time_step: 0 s is out of range (must be > 0)"),
    (_edit("time_step: 1e-7", "time_step: 2"), "line 1: time_step: 2 s is out of range (must be <= 1)"),
    (_edit("duration: 2.0e-5", "duration: 0"), "line 2: duration: 0 s is out of range (must be > 0)"),
    (_edit("output_interval: 1e-6", "output_interval: -1e-6"),
     "line 4: output_interval: -1e-06 s is out of range (must be > 0)"),
    (_edit("output_interval: 1e-6", "output_interval: 1e-8"),
     "line 4: output_interval: 1e-08 s is shorter than the time step 1e-07 s"),
    (_edit("gravity: [0.0, 0.0, -9.81]", "gravity: [0.0, -9.81]"),
     "line 3: gravity: expected a list of 3 finite numbers, got [0.0, -9.81]"),
    (_edit("gravity: [0.0, 0.0, -9.81]", "gravity: [0.0, 0.0, -2000]"),
     "line 3: gravity: |g| = 2000 m/s^2 is implausible for SI"),
    (_edit("threads: 1", "threads: 1.5"), "line 5: threads: must be an integer, got 1.5"),
    (_edit("threads: 1", "threads: 0"), "line 5: threads: 0 is out of range (must be >= 1)"),
    (_edit("threads: 1", "threads: .inf"), "line 5: threads: must be finite, got inf"),
    (_edit("threads: 1", "threads: true"), "line 5: threads: expected a number, got True"),
    (_with_line(GOOD, 5, "record_wall_contacts: 1"),
     "line 6: record_wall_contacts: expected true or false, got 1"),
    (_with_line(GOOD, 5, "tangential_limit: sum"),
     "line 6: tangential_limit: expected 'total' or 'spring', got 'sum'"),
    (_with_line(GOOD, 5, "neighbour_skin: 5"),
     "line 6: neighbour_skin: 5 m is an implausible magnitude for SI units (expected 1e-06 to 1 m)"),
    (_with_line(GOOD, 5, "neighbour_skin: 0"), "line 6: neighbour_skin: 0 is out of range (must be > 0)"),
    (_with_line(GOOD, 5, "colour: red"),
     "line 6: colour: unknown key (allowed: time_step, duration, gravity, output_interval, materials, "
     "interactions, particles, threads, walls, bonds, record_wall_contacts, neighbour_skin, tangential_limit, "
     "name, description)"),
    (_edit("time_step: 1e-7", "time_step: {rayleigh_fraction: 0}"),
     "line 1: time_step.rayleigh_fraction: 0 is out of range (must be > 0)"),
    # the materials (lines 7-8)
    (_edit("poisson: 0.2}", "poisson: 0.5}"), "line 7: materials.glass.poisson: 0.5 is out of range (must be < 0.5)"),
    (_edit("poisson: 0.2}", "poisson: 0.2, shear_modulus: 1e9}"),
     "line 7: materials.glass: give exactly one of youngs_modulus and shear_modulus"),
    (_edit("density: 7850.0", "density: 7.85e6"),
     "line 8: materials.steel.density: 7.85e+06 kg/m^3 is an implausible magnitude for SI units "
     "(expected 1 to 100000 kg/m^3)"),
    (_edit("shear_modulus: 7.0e10", "shear_modulus: 7"),
     "line 8: materials.steel.shear_modulus: 7 Pa is an implausible magnitude for SI units "
     "(expected 100 to 1e+13 Pa)"),
    # the interactions (line 10), the optional laws' bounds
    (_interaction("yield_pressure: 0"), "line 10: interactions[0].yield_pressure: 0 Pa is out of range (must be > 0)"),
    (_interaction("yield_pressure: 10"),
     "line 10: interactions[0].yield_pressure: 10 Pa is an implausible magnitude for SI units "
     "(expected 1000 to 1e+11 Pa)"),
    (_interaction("damping_time: -1"), "line 10: interactions[0].damping_time: -1 s is out of range (must be >= 0)"),
    (_interaction("damping_time: 0.1"),
     "line 10: interactions[0].damping_time: 0.1 s is an implausible magnitude for SI units "
     "(expected 0 to 0.01 s)"),
    (_interaction("rolling_torque: sideways"),
     "line 10: interactions[0].rolling_torque: expected one of capped, uncapped, implicit, got 'sideways'"),
    (_interaction("rolling_torque: capped, rolling_torque_cap: true"),
     "line 10: interactions[0].rolling_torque: give rolling_torque or rolling_torque_cap, not both"),
    (_interaction("rolling_torque_cap: 1"), "line 10: interactions[0].rolling_torque_cap: expected true or false, got 1"),
    (_edit("restitution: 0.5", "restitution: 0"), "line 10: interactions[0].restitution: 0 is out of range (must be > 0)"),
    (_edit("static_friction: 0.3", "static_friction: 6"),
     "line 10: interactions[0].static_friction: 6 is out of range (must be <= 5)"),
    (_edit("rolling_friction: 0.0", "rolling_friction: 1.5"),
     "line 10: interactions[0].rolling_friction: 1.5 is out of range (must be <= 1)"),
    (_edit("[glass, steel], restitution", "[glass], restitution"),
     "line 10: interactions[0].materials: expected two material names, got ['glass']"),
    (_with_line(GOOD, 10, "  - " + INTERACTION + "}"),
     "line 11: interactions[1].materials: pair glass-steel given twice"),
    # the particles (line 12)
    (_edit("angular_velocity: [0, 0, 0]}", "angular_velocity: [0, 0, 0], fixed: 1}"),
     "line 12: particles[0].fixed: expected true or false, got 1"),
    (_edit("material: glass, velocity", "material: gold, velocity"),
     "line 12: particles[0].material: unknown material 'gold' (defined: glass, steel)"),
    # the walls (line 14)
    (_edit("name: plate", "name: 1plate"),
     "line 14: walls[0].name: expected a simple name (letters, digits, _), got '1plate'"),
    (_edit("material: steel}", "material: steel, velocity: [0, 1]}"),
     "line 14: walls[0].velocity: expected a list of 3 finite numbers, got [0, 1]"),
    (_edit("normal: [0, 0, 1]", "normal: [0, 0, 0]"), "line 14: walls[0].normal: must not be the zero vector"),
    (GOOD + "  - {name: plate, point: [0, 0, 1], normal: [0, 0, -1], material: steel}\n",
     "line 15: walls[1].name: duplicate wall name 'plate'"),
    # the bonds (line 15)
    (_bonds().replace("shear_strength: 1.0e6", "shear_strength: 1.0e15"),
     "line 15: bonds.shear_strength: 1e+15 Pa is an implausible magnitude for SI units (expected 0.001 to 1e+12 Pa)"),
    (_bonds().replace("normal_strength: 1.0e6", "normal_strength: 1.0e-6"),
     "line 15: bonds.normal_strength: 1e-06 Pa is an implausible magnitude for SI units (expected 0.001 to 1e+12 Pa)"),
    (_bonds().replace("normal_stiffness: 1.0e10", "normal_stiffness: 1.0e30"),
     "line 15: bonds.normal_stiffness: 1e+30 N/m^3 is an implausible magnitude for SI units "
     "(expected 0.001 to 1e+20 N/m^3)"),
    (_bonds().replace("radius: 0.001", "radius: 2"),
     "line 15: bonds.radius: 2 m is an implausible magnitude for SI units (expected 1e-07 to 1 m)"),
    (_bonds("compressive_strength: 0"), "line 15: bonds.compressive_strength: 0 is out of range (must be > 0)"),
    (_bonds("unloading_stiffness_ratio: 0.5"),
     "line 15: bonds.unloading_stiffness_ratio: 0.5 is out of range (must be >= 1)"),
    (_bonds("unloading_stiffness_ratio: 2e4"),
     "line 15: bonds.unloading_stiffness_ratio: 20000 is out of range (must be <= 10000)"),
    (_bonds("formation_distance: 0"), "line 15: bonds.formation_distance: 0 is out of range (must be > 0)"),
    (_bonds("contact_while_bonded: 1"), "line 15: bonds.contact_while_bonded: expected true or false, got 1"),
    (_bonds().replace("[glass, glass]", "[glass]"), "line 15: bonds.materials: expected two material names, got ['glass']"),
]


@pytest.mark.parametrize("text,expected", CASES, ids=[e.split(": ")[1] + "-" + str(k) for k, (_, e) in
                                                        enumerate(CASES)])
def test_each_bad_value_is_named_with_its_line_word_for_word(tmp_path, text, expected):
    msg, source = _error(tmp_path, text)
    assert msg == f"{source} {expected}"


def test_a_particle_file_named_by_no_string_is_refused_on_the_keys_line(tmp_path):
    # a flow mapping opened on line 11 whose key stands on line 12: the line named is the key's
    text = GOOD.split("particles:")[0] + "particles: {\n  file: 3}\n"
    msg, source = _error(tmp_path, text)
    assert msg == f"{source} line 12: particles.file: expected a file name, got 3"


@pytest.mark.parametrize("name,told", [("gold", "(defined: glass, steel)"), ("glas", "(did you mean 'glass'?)")])
def test_an_unknown_material_in_a_particle_file_is_named_with_its_line(tmp_path, name, told):
    text = GOOD.split("particles:")[0] + "particles: {file: p.csv}\n"
    (tmp_path / "p.csv").write_text("x,y,z,radius,material,vx,vy,vz,wx,wy,wz\n"
                                    f"0,0,0.0101,0.01,glass,0,0,0,0,0,0\n0,0,0.05,0.01,{name},0,0,0,0,0,0\n")
    msg, _ = _error(tmp_path, text)
    assert msg == f"{tmp_path / 'p.csv'} line 3: unknown material '{name}' {told}"


def test_an_initial_overlap_names_the_bound(tmp_path):
    # 0.2 mm into the plate: 2 % of the 10 mm radius, over the 1 % allowed
    msg, source = _error(tmp_path, _edit("[0, 0, 0.0101]", "[0, 0, 0.0098]"))
    assert MAX_INITIAL_OVERLAP == 0.01
    assert msg == (f"{source}: particles: particle 0 (particles[0], line 12) overlaps wall 'plate' by 0.0002 m = "
                   "2 % of its radius (at most 1 % allowed at the start)")


def test_two_particles_overlapping_name_the_bound(tmp_path):
    text = _edit("  - {position: [0, 0, 0.0101]",
                 "  - {position: [0.0197, 0, 0.0101], radius: 0.01, material: glass}\n  - {position: [0, 0, 0.0101]")
    text = text.replace("interactions:\n", "interactions:\n  - {materials: [glass, glass], restitution: 0.5, "
                                           "static_friction: 0.3, rolling_friction: 0.0}\n")
    msg, source = _error(tmp_path, text)
    # 20 mm between radii summing to 19.7 mm apart: 0.3 mm, 3 % of the smaller radius
    assert msg == (f"{source}: particles: particle 0 (particles[0], line 13) and particle 1 (particles[1], line 14) "
                   "overlap by 0.0003 m = 3 % of the smaller radius (at most 1 % allowed at the start)")


def test_the_optional_laws_land_in_the_pair_tables(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(_interaction("yield_pressure: 2.5e8, damping_time: 1e-5, rolling_torque: implicit"))
    sc = load_scenario(p)
    # glass is material 0, steel 1; both orders of the pair, nothing for the pairs not given
    for a, b in ((0, 1), (1, 0)):
        assert sc.tables["yield_pressure"][a, b] == 2.5e8
        assert sc.tables["damping_time"][a, b] == 1e-5
    assert sc.tables["yield_pressure"][0, 0] == 0.0 and sc.tables["damping_time"][1, 1] == 0.0
    from dem.contact_model import ROLLING_IMPLICIT
    assert sc.tables["rolling_torque_cap"][0, 1] == ROLLING_IMPLICIT


def test_a_bonds_entry_becomes_its_law(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(_bonds("compressive_strength: 3e6, unloading_stiffness_ratio: 4"))
    b = load_scenario(p).bonds
    assert b["materials"] == (0, 0) and b["contact_while_bonded"] is True
    assert b["formation_distance"] == pytest.approx(2 * 0.001)      # default: twice the bond's radius
    law = b["law"]
    assert (law.radius, law.normal_stiffness, law.shear_stiffness) == (0.001, 1.0e10, 1.0e10)
    assert (law.normal_strength, law.shear_strength) == (1.0e6, 1.0e6)
    assert (law.compressive_strength, law.unloading_stiffness_ratio) == (3e6, 4.0)
    p.write_text(_bonds("formation_distance: 0.0015, contact_while_bonded: false"))
    b = load_scenario(p).bonds
    assert b["formation_distance"] == 0.0015 and b["contact_while_bonded"] is False
    assert b["law"].compressive_strength == math.inf and b["law"].unloading_stiffness_ratio == 1.0


def test_a_neighbour_skin_and_the_flags_are_read(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(_with_line(GOOD, 5, "neighbour_skin: 0.002\nrecord_wall_contacts: true\ntangential_limit: spring"))
    sc = load_scenario(p)
    assert sc.neighbour_skin == 0.002 and sc.record_wall_contacts is True and sc.tangential_limit == "spring"
    p.write_text(GOOD)
    sc = load_scenario(p)
    assert sc.neighbour_skin is None and sc.record_wall_contacts is False and sc.tangential_limit == "total"


def test_a_time_step_as_a_fraction_of_rayleighs():
    from dem.materials import shear_from_youngs
    settings = dict(time_step={"rayleigh_fraction": 0.25}, duration=1e-4, gravity=[0, 0, 0], output_interval=1e-4,
                    materials={"glass": {"density": 2800.0, "youngs_modulus": 4.8e10, "poisson": 0.2}},
                    interactions=[{"materials": ["glass", "glass"], "restitution": 0.5, "static_friction": 0.3,
                                   "rolling_friction": 0.0}])
    sc = Scenario.from_arrays(settings, position=[[0, 0, 0], [0.1, 0, 0]], radius=[0.01, 0.005], material="glass")
    g = shear_from_youngs(4.8e10, 0.2)
    # Rayleigh's step pi R sqrt(rho/G) / (0.1631 nu + 0.8766) of the smaller particle
    t_r = math.pi * 0.005 * math.sqrt(2800.0 / g) / (0.1631 * 0.2 + 0.8766)
    assert sc.rayleigh_time_step == pytest.approx(t_r, rel=1e-12)
    assert sc.time_step == pytest.approx(0.25 * t_r, rel=1e-12)


def test_the_array_form_refuses_what_the_mapping_form_would():
    settings = dict(time_step=1e-7, duration=1e-5, gravity=[0, 0, 0], output_interval=1e-6,
                    materials={"glass": {"density": 2800.0, "youngs_modulus": 4.8e10, "poisson": 0.2}},
                    interactions=[{"materials": ["glass", "glass"], "restitution": 0.5, "static_friction": 0.3,
                                   "rolling_friction": 0.0}])
    x = [[0, 0, 0], [0.1, 0, 0]]
    ok = Scenario.from_arrays(settings, position=x, radius=0.01, material="glass")
    assert ok.fixed.tolist() == [False, False] and ok.velocity.shape == (2, 3) and not ok.velocity.any()
    assert ok.particle_origin == ["particle 0", "particle 1"]
    fixed = Scenario.from_arrays(settings, position=x, radius=0.01, material="glass", fixed=[True, False])
    assert fixed.fixed.tolist() == [True, False]
    for kw, expected in (
            (dict(position=x, radius=0.01, material="glass", colour="red"),
             "scenario: particles: unknown array(s) ['colour'] (known: position, radius, material, velocity, "
             "angular_velocity, fixed)"),
            (dict(position=x, radius=[0.01, 0.01, 0.01], material="glass"), "scenario: particles: arrays of "
                                                                            "mismatched shapes or types: "),
            (dict(position=np.zeros((0, 3)), radius=0.01, material="glass"), "scenario: particles: no particles given"),
            (dict(position=x, radius=0.01, material="glass", velocity=[[0, 0, np.inf], [0, 0, 0]]),
             "scenario: particles[0].velocity: expected finite numbers"),
            (dict(position=x, radius=[0.01, 1e-7], material="glass"),
             "scenario: particles[1].radius: 1e-07 m is an implausible magnitude for SI units (expected 1e-06 to 1 m)"),
            (dict(position=x, radius=0.01, material=["glass", "glas"]),
             "scenario: particles[1].material: unknown material 'glas' (did you mean 'glass'?)")):
        with pytest.raises(ScenarioError) as exc:
            parse_scenario(settings, particles={k: v for k, v in kw.items()})
        assert str(exc.value).startswith(expected), str(exc.value)
        if not expected.endswith(": "):
            assert str(exc.value) == expected
    with pytest.raises(ScenarioError, match=r"^scenario: particles: given both as arrays and in the mapping$"):
        parse_scenario(dict(settings, particles=[]), particles={"position": x, "radius": 0.01, "material": "glass"})
    assert RANGES["radius"] == (1.0e-6, 1.0, "m")
