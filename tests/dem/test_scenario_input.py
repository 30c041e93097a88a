"""Scenario file: YAML 1.2 numbers, bad-input messages, time-step refusal, blow-up, CLI outputs."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from dem_helpers import GOOD, base_scenario

from dem import BlowUpError, ScenarioError, TimeStepError, load_scenario, run_scenario
from dem.yaml12 import load_yaml

REPO = Path(__file__).resolve().parents[2]


def test_yaml_12_numbers():
    d = load_yaml("a: 1e-7\nb: 5.3e5\nc: 3\nd: 1.0e+3\ne: -2E-2\nf: yes\ng: .5\n")
    assert d == {"a": 1e-7, "b": 5.3e5, "c": 3, "d": 1e3, "e": -0.02, "f": "yes", "g": 0.5}
    assert isinstance(d["a"], float) and isinstance(d["c"], int)


def test_good_scenario_parses_with_si_values(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(GOOD)
    sc = load_scenario(p)
    assert sc.time_step == 1e-7
    assert sc.youngs_modulus[1] == pytest.approx(2 * 7.0e10 * 1.3)
    assert sc.mass[0] == pytest.approx(4 / 3 * np.pi * 1e-6 * 2800)


def _error(tmp_path, text, name="s.yaml"):
    p = tmp_path / name
    p.write_text(text)
    with pytest.raises(ScenarioError) as exc:
        load_scenario(p)
    return str(exc.value)


@pytest.mark.parametrize("old,new,expected", [
    ("duration: 2.0e-5\n", "", "duration: missing required key"),
    ("output_interval:", "output_intervall:", "line 4: output_intervall: unknown key (did you mean 'output_interval'?)"),
    ("youngs_modulus: 4.8e10", "youngs_modulus: 4.8", "line 7: materials.glass.youngs_modulus: 4.8 Pa is an implausible"),
    ("radius: 0.01", "radius: 1.3", "line 12: particles[0].radius: 1.3 m is an implausible"),
    ("restitution: 0.5", "restitution: 1.5", "line 10: interactions[0].restitution: 1.5 is out of range"),
    ("static_friction: 0.3", "static_friction: -0.1", "interactions[0].static_friction: -0.1 is out of range"),
    ("material: glass, velocity", "material: glas, velocity", "particles[0].material: unknown material 'glas' (did you mean 'glass'?)"),
    ("poisson: 0.2}", "poisson: 0.2, youngs_modulus: 1e9}", "line 7: duplicate key 'youngs_modulus'"),
    ("[0, 0, 0.0101]", "[0, 0, 0.0098]", "particle 0 (particles[0], line 12) overlaps wall 'plate'"),
    ("time_step: 1e-7", "time_step: 1e-7s", "time_step: expected a number, got '1e-7s'"),
    ("walls:\n", "walls: [\n", "YAML syntax error"),
])
def test_bad_input_names_key_and_line(tmp_path, old, new, expected):
    text = GOOD.replace(old, new, 1)
    assert text != GOOD
    msg = _error(tmp_path, text)
    assert expected in msg, msg


def test_missing_interaction_pair(tmp_path):
    text = GOOD.replace("  - {position: [0, 0, 0.0101]", "  - {position: [0.05, 0, 0.0101], radius: 0.01, material: glass}\n  - {position: [0, 0, 0.0101]")
    msg = _error(tmp_path, text)
    assert "no interaction given for the material pair [glass, glass]" in msg


def test_initial_overlap_between_particles_named(tmp_path):
    text = GOOD.replace("  - {position: [0, 0, 0.0101]", "  - {position: [0.0198, 0, 0.0101], radius: 0.01, material: glass}\n  - {position: [0, 0, 0.0101]")
    text = text.replace("interactions:\n", "interactions:\n  - {materials: [glass, glass], restitution: 0.5, static_friction: 0.3, rolling_friction: 0.0}\n")
    msg = _error(tmp_path, text)
    assert "particle 0 (particles[0], line 13) and particle 1 (particles[1], line 14) overlap" in msg


def test_particle_file_errors(tmp_path):
    text = GOOD.split("particles:")[0] + "particles: {file: p.csv}\n" + "walls:" + GOOD.split("walls:")[1]
    header = "x,y,z,radius,material,vx,vy,vz,wx,wy,wz\n"
    (tmp_path / "p.csv").write_text(header + "0,0,0.0101,0.01,glass,0,0,-0.2,0,0,0\n")
    p = tmp_path / "s.yaml"
    p.write_text(text)
    assert load_scenario(p).radius.tolist() == [0.01]
    (tmp_path / "p.csv").write_text(header + "0,0,0.0101,0.01,glass,0,0,-0.2,0,0,0\n0,0,0.05,abc,glass,0,0,0,0,0,0\n")
    assert "p.csv line 3: column radius: 'abc' is not a number" in _error(tmp_path, text)
    (tmp_path / "p.csv").write_text(header + "0,0,0.0101,1.3,glass,0,0,-0.2,0,0,0\n")
    assert "p.csv line 2: radius 1.3 m is an implausible magnitude" in _error(tmp_path, text)
    (tmp_path / "p.csv").write_bytes(b"\xff\xfe\x00garbage\x00")
    assert "p.csv" in _error(tmp_path, text)
    os.remove(tmp_path / "p.csv")
    assert "cannot read particle file" in _error(tmp_path, text)


def test_time_step_above_stability_limit_refused():
    scen = base_scenario(time_step=1e-3, duration=1e-2, output_interval=1e-3,
                         particles=[{"position": [0, 0, 0], "radius": 0.01, "material": "a", "velocity": [1, 0, 0]},
                                    {"position": [0.03, 0, 0], "radius": 0.01, "material": "a"}])
    with pytest.raises(TimeStepError) as exc:
        run_scenario(scen)
    msg = str(exc.value)
    assert "exceeds the stability limit" in msg and "a-a contact" in msg
    limit = float(msg.split("stability limit ")[1].split(" s")[0])
    scen["time_step"] = 0.9 * limit
    scen["duration"] = scen["output_interval"] = 10 * limit
    run_scenario(scen)   # accepted just below the limit


def test_blow_up_is_reported_with_step_and_particle():
    # a bonded pair stepped at 3x its stability limit (check bypassed): the oscillation grows
    from test_bonds import pair_scenario
    scen = pair_scenario(v=((-0.05, 0, 0), (0.05, 0, 0)), dt=1e-4)
    scen["output_interval"] = 1e-4
    with pytest.raises(TimeStepError) as exc:
        run_scenario(scen)
    limit = float(str(exc.value).split("stability limit ")[1].split(" s")[0])
    assert "bond between particle 0" in str(exc.value)
    scen.update(time_step=3 * limit, output_interval=3 * limit, duration=3000 * limit)
    with pytest.raises(BlowUpError) as exc:
        run_scenario(scen, check_time_step=False)
    msg = str(exc.value)
    assert "unstable at step" in msg and "particle" in msg
    step = int(msg.split("unstable at step ")[1].split(" ")[0])
    assert 0 < step < 3000


def test_cli_outputs_and_failure_file(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(GOOD)
    out = tmp_path / "out"
    r = subprocess.run([sys.executable, "-m", "dem", "run", str(p), "-o", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert sorted(os.listdir(out)) == ["final_particles.csv", "history.csv", "summary.json"]
    hist = (out / "history.csv").read_text().splitlines()
    assert hist[0] == "t,plate_fx,plate_fy,plate_fz,kinetic_energy,rotational_energy,n_contacts,n_bonds"
    assert len(hist) == 1 + 21
    summary = json.loads((out / "summary.json").read_text())
    for key in ("steps", "time_step", "wall_seconds", "particle_steps_per_second", "peak_force",
                "bonds_formed", "bonds_broken"):
        assert key in summary
    assert summary["steps"] == 200
    final = (out / "final_particles.csv").read_text().splitlines()
    assert final[0] == "x,y,z,vx,vy,vz,wx,wy,wz,radius,material"
    # the same folder after a failed run keeps only the failure note
    p.write_text(GOOD.replace("radius: 0.01", "radius: 1.3"))
    r = subprocess.run([sys.executable, "-m", "dem", "run", str(p), "-o", str(out)], capture_output=True, text=True)
    assert r.returncode == 2
    assert "particles[0].radius" in r.stderr
    assert os.listdir(out) == ["run_failed.txt"]
    assert "particles[0].radius: 1.3 m" in (out / "run_failed.txt").read_text()


def test_wall_contact_records(tmp_path):
    text = GOOD + "record_wall_contacts: true\n"
    p = tmp_path / "s.yaml"
    p.write_text(text.replace("duration: 2.0e-5", "duration: 2.0e-4").replace("velocity: [0, 0, -0.2]", "velocity: [0, 0, -20.0]"))
    res = run_scenario(p, tmp_path / "out")
    with np.load(tmp_path / "out" / "wall_contacts.npz") as z:
        assert len(z["time"]) == len(res.history) and z["offsets"][-1] == len(z["particle"])
        assert len(z["particle"]) > 0
        # the recorded normal forces add up to the wall's normal force in the history, sample by sample
        fz = -res.history["plate_fz"].to_numpy()
        sums = np.add.reduceat(np.append(z["normal_force"], 0.0), z["offsets"][:-1])
        counts = np.diff(z["offsets"])
        sums[counts == 0] = 0.0
        assert np.allclose(sums, fz, rtol=1e-9, atol=1e-9)
        assert np.all(z["contact_radius"] == np.sqrt(0.01 * z["overlap"]))


def test_from_arrays_equals_the_mapping_form():
    """Scenario.from_arrays gives the scenario the per-particle mapping gives, field by field."""
    import numpy as np
    from dem.scenario import Scenario, parse_scenario
    rng = np.random.default_rng(1)
    x = np.column_stack([np.arange(5) * 0.03, rng.uniform(-1e-3, 1e-3, 5), np.full(5, 0.02)])
    settings = {"time_step": 1e-6, "duration": 1e-4, "gravity": [0, 0, -9.81], "output_interval": 1e-5,
                "materials": {"glass": {"density": 2800.0, "youngs_modulus": 4.8e10, "poisson": 0.2},
                              "steel": {"density": 7850.0, "shear_modulus": 7.0e10, "poisson": 0.3}},
                "interactions": [{"materials": ["glass", "glass"], "restitution": 0.5, "static_friction": 0.3,
                                  "rolling_friction": 0.0},
                                 {"materials": ["glass", "steel"], "restitution": 0.5, "static_friction": 0.3,
                                  "rolling_friction": 0.0}],
                "walls": [{"name": "plate", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "steel"}]}
    mapping = dict(settings, particles=[{"position": p.tolist(), "radius": 0.01, "material": "glass",
                                         "velocity": [0.0, 0.0, -0.5]} for p in x])
    a = parse_scenario(mapping, "s")
    b = Scenario.from_arrays(settings, position=x, radius=0.01, material="glass",
                             velocity=np.array([0.0, 0.0, -0.5]), source="s")
    for name in ("position", "velocity", "angular_velocity", "radius", "material", "fixed", "mass", "inertia",
                 "wall_normal"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert a.time_step == b.time_step and a.tables.keys() == b.tables.keys()
    bad = x.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ScenarioError, match=r"particles\[3\]\.position: expected finite numbers"):
        Scenario.from_arrays(settings, position=bad, radius=0.01, material="glass")
    with pytest.raises(ScenarioError, match=r"particles\[0\]\.radius: 10 m is an implausible magnitude"):
        Scenario.from_arrays(settings, position=x, radius=10.0, material="glass")
    with pytest.raises(ScenarioError, match="unknown material"):
        Scenario.from_arrays(settings, position=x, radius=0.01, material="gold")


def test_positions_outside_a_sane_domain_are_refused(tmp_path):
    """Two particles at +-1e308 m once crashed the neighbour search (signal 11): refused by name."""
    text = GOOD.replace("- {position: [0, 0, 0.0101], radius: 0.01, material: glass, velocity: [0, 0, -0.2], "
                        "angular_velocity: [0, 0, 0]}",
                        "- {position: [1e308, 0, 0.0101], radius: 0.01, material: glass}\n"
                        "  - {position: [-1e308, 0, 0.0101], radius: 0.01, material: glass}")
    text = text.replace("interactions:\n", "interactions:\n  - {materials: [glass, glass], restitution: 0.5, "
                                           "static_friction: 0.3, rolling_friction: 0.0}\n")
    msg = _error(tmp_path, text)
    assert "particle 0" in msg and "outside the domain |x|, |y|, |z| <= 1000 m" in msg


def test_an_alias_bomb_gets_a_short_message(tmp_path):
    """A YAML alias bomb (9^8 leaves) as gravity once spent 85 s here (283 s and 2.4 GB in the issue)
    building the error message: the message quotes a depth-bounded excerpt and names the key."""
    anchors = ["&a0 [1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    for k in range(1, 9):
        anchors.append(f"&a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]")
    text = GOOD.replace("gravity: [0.0, 0.0, -9.81]\n",
                        "description: [" + ", ".join(anchors) + "]\ngravity: *a8\n")
    msg = _error(tmp_path, text)
    assert "gravity: expected a list of 3 finite numbers" in msg
    # depth-bounded (the old repr built the whole 9^8-leaf string, then cut it to 40 characters)
    assert len(msg) < 300 and "got [[[...], [...]" in msg


def test_particle_file_path_rules_and_no_content_echo(tmp_path):
    """A particle file must be a regular *.csv file; a header that is not column names is not quoted
    (it once echoed /etc/passwd's first line and /proc/self/environ into the error)."""
    base = GOOD.replace(
        "particles:\n  - {position: [0, 0, 0.0101], radius: 0.01, material: glass, velocity: [0, 0, -0.2], "
        "angular_velocity: [0, 0, 0]}", "particles: {file: FILE}")
    assert "FILE" in base
    for target, expected in (("/proc/self/environ", "particles.file: expected a .csv particle file"),
                             ("/etc/passwd", "particles.file: expected a .csv particle file")):
        assert expected in _error(tmp_path, base.replace("FILE", target))
    (tmp_path / "dir.csv").mkdir()
    assert "is not a regular file" in _error(tmp_path, base.replace("FILE", "dir.csv"))
    (tmp_path / "secret.csv").write_text("SECRET=hunter2\x00TOKEN=abc:def\n1,2,3\n")
    msg = _error(tmp_path, base.replace("FILE", "secret.csv"))
    assert "hunter2" not in msg and "TOKEN" not in msg and "1 that are not column names" in msg
    (tmp_path / "colour.csv").write_text("x,y,z,radius,material,vx,vy,vz,wx,wy,wz,colour\n")
    assert "unknown: colour" in _error(tmp_path, base.replace("FILE", "colour.csv"))
