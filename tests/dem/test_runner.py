"""dem/runner.py's plain-Python parts (issue 38) against what they are meant to give, worked out here: the
recoverable energy of a contact (Hertz, Thornton's unloading curve from the 1997 paper's formulas), the
record of the laws beyond Hertz, the blow-up message, the packed wall contacts, the time-step refusal,
the outputs and the failure note, the thread count."""
import json
import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from dem_helpers import base_scenario

from dem import BlowUpError, ScenarioError, TimeStepError
from dem.engine import STATUS_NOT_FINITE, STATUS_TOO_FAST
from dem.runner import (FAILED_FILE, RunResult, _blow_up_message, _pack_wall_contacts, _write_failure,
                        build_simulation, contact_elastic_energy, contact_laws_beyond_hertz, run_scenario,
                        set_threads, thornton_elastic_energy, write_outputs)
from dem.scenario import parse_scenario

E, R, PY = 1.0e9, 0.002, 2.0e7


def _thornton_curve(e, r, py, d_max):
    """Thornton (1997): F_y at d_y = (pi p_y / 2E*)^2 R, F_max = F_y + pi p_y R (d_max - d_y),
    a_max^2 = (2 F_max + F_y) / (2 pi p_y), R_p = 4 E* a_max^3 / (3 F_max), d_p = d_max - (3 F_max / (4 E* sqrt R_p))^(2/3)."""
    d_y = (math.pi * py / (2 * e)) ** 2 * r
    f_y = 4 / 3 * e * math.sqrt(r) * d_y ** 1.5
    f_max = f_y + math.pi * py * r * (d_max - d_y)
    a_max = math.sqrt((2 * f_max + f_y) / (2 * math.pi * py))
    r_p = 4 * e * a_max ** 3 / (3 * f_max)
    return r_p, d_max - (3 * f_max / (4 * e * math.sqrt(r_p))) ** (2 / 3)


def test_the_recoverable_energy_of_a_contact():
    d_y = (math.pi * PY / (2 * E)) ** 2 * R
    hertz = lambda d: 8 / 15 * E * math.sqrt(R) * d ** 2.5   # noqa: E731
    assert thornton_elastic_energy(E, R, PY, 0.0, 0.0) == 0.0
    assert thornton_elastic_energy(E, R, PY, -1e-6, 5 * d_y) == 0.0
    # no yield pressure, or below yield so far: Hertz's
    assert thornton_elastic_energy(E, R, 0.0, 3 * d_y, 3 * d_y) == pytest.approx(hertz(3 * d_y), rel=1e-12)
    assert thornton_elastic_energy(E, R, PY, 0.5 * d_y, 0.9 * d_y) == pytest.approx(hertz(0.5 * d_y), rel=1e-12)
    # after yield: the unloading curve of the largest overlap so far, 8/15 E sqrt(R_p) (d - d_p)^2.5
    r_p, d_p = _thornton_curve(E, R, PY, 6 * d_y)
    assert d_p > 0 and r_p > R
    for d in (6 * d_y, 0.5 * (d_p + 6 * d_y)):
        assert thornton_elastic_energy(E, R, PY, d, 6 * d_y) == pytest.approx(
            8 / 15 * E * math.sqrt(r_p) * (d - d_p) ** 2.5, rel=1e-10)
    assert thornton_elastic_energy(E, R, PY, 0.9 * d_p, 6 * d_y) == 0.0      # unloaded past d_p: nothing stored
    # an overlap beyond the recorded largest is the largest: its own curve
    r_p, d_p = _thornton_curve(E, R, PY, 8 * d_y)
    assert thornton_elastic_energy(E, R, PY, 8 * d_y, 6 * d_y) == pytest.approx(
        8 / 15 * E * math.sqrt(r_p) * (8 * d_y - d_p) ** 2.5, rel=1e-10)
    # the current overlap past yield, the recorded largest below it
    r_p, d_p = _thornton_curve(E, R, PY, 2 * d_y)
    assert thornton_elastic_energy(E, R, PY, 2 * d_y, 0.5 * d_y) == pytest.approx(
        8 / 15 * E * math.sqrt(r_p) * (2 * d_y - d_p) ** 2.5, rel=1e-10)


def test_the_elastic_energy_of_overlapping_spheres_and_a_wall():
    from dem.materials import effective_youngs_modulus
    r = 0.01
    # two spheres 0.5 % of a radius into each other, the first 0.4 % into a plate of b
    sc = base_scenario(particles=[{"position": [0.0, 0.0, 0.996 * r], "radius": r, "material": "a"},
                                  {"position": [1.995 * r, 0.0, 0.996 * r], "radius": r, "material": "a"}],
                       walls=[{"name": "plate", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "b"}])
    s = parse_scenario(sc)
    sim = build_simulation(s)
    sim.compute_initial_forces()
    e_aa = effective_youngs_modulus(4.8e10, 0.2, 4.8e10, 0.2)
    e_ab = effective_youngs_modulus(4.8e10, 0.2, 2.0e11, 0.3)
    pair = 8 / 15 * e_aa * math.sqrt(r / 2) * (0.005 * r) ** 2.5
    wall = 2 * 8 / 15 * e_ab * math.sqrt(r) * (0.004 * r) ** 2.5
    assert contact_elastic_energy(sim) == pytest.approx(pair + wall, rel=1e-6)


def test_the_elastic_energy_of_thornton_contacts_is_their_unloading_curves():
    from dem.materials import effective_youngs_modulus
    r = 0.01
    e_aa = effective_youngs_modulus(4.8e10, 0.2, 4.8e10, 0.2)
    e_ab = effective_youngs_modulus(4.8e10, 0.2, 2.0e11, 0.3)
    inter = [{"materials": ["a", "a"], "restitution": 1.0, "static_friction": 0.0, "rolling_friction": 0.0,
              "yield_pressure": 1.0e8},
             {"materials": ["a", "b"], "restitution": 1.0, "static_friction": 0.0, "rolling_friction": 0.0,
              "yield_pressure": 2.0e8}]
    sc = base_scenario(interactions=inter,
                       particles=[{"position": [0.0, 0.0, 0.996 * r], "radius": r, "material": "a"},
                                  {"position": [1.995 * r, 0.0, 0.996 * r], "radius": r, "material": "a"}],
                       walls=[{"name": "plate", "point": [0, 0, 0], "normal": [0, 0, 1], "material": "b"}])
    sim = build_simulation(parse_scenario(sc))
    sim.compute_initial_forces()
    expected = (thornton_elastic_energy(e_aa, r / 2, 1.0e8, 0.005 * r, float(sim.history[0, 3]))
                + 2 * thornton_elastic_energy(e_ab, r, 2.0e8, 0.004 * r, float(sim.wall_history[0, 0, 3])))
    assert contact_elastic_energy(sim) == pytest.approx(expected, rel=1e-6)
    # both past yield at these overlaps: less than Hertz's energy at them
    hertz = (8 / 15 * e_aa * math.sqrt(r / 2) * (0.005 * r) ** 2.5 + 2 * 8 / 15 * e_ab * math.sqrt(r) * (0.004 * r) ** 2.5)
    assert contact_elastic_energy(sim) < 0.99 * hertz


def _three_materials(**pair_extra):
    mats = {m: {"density": 2800.0, "youngs_modulus": 4.8e10, "poisson": 0.2} for m in ("a", "b", "c")}
    inter = []
    for pair in (("a", "a"), ("a", "b"), ("a", "c"), ("b", "b"), ("b", "c"), ("c", "c")):
        entry = {"materials": list(pair), "restitution": 0.5, "static_friction": 0.3, "rolling_friction": 0.01}
        entry.update(pair_extra.get("".join(pair), {}))
        inter.append(entry)
    parts = [{"position": [0.05 * k, 0.0, 0.0], "radius": 0.01, "material": m} for k, m in enumerate("abc")]
    return parse_scenario(base_scenario(materials=mats, interactions=inter, particles=parts))


def test_the_laws_beyond_hertz_are_recorded_pair_by_pair():
    assert contact_laws_beyond_hertz(_three_materials()) == []
    sc = _three_materials(ab={"yield_pressure": 3.0e7}, bc={"damping_time": 2e-5}, ac={"rolling_torque": "uncapped"},
                          cc={"rolling_torque": "implicit", "damping_time": 1e-6}, bb={"rolling_torque_cap": True})
    assert contact_laws_beyond_hertz(sc) == [
        {"materials": ["a", "b"], "yield_pressure": 3.0e7, "damping_time": 0.0},
        {"materials": ["a", "c"], "yield_pressure": None, "damping_time": 0.0, "rolling_torque_cap": False},
        {"materials": ["b", "c"], "yield_pressure": None, "damping_time": 2e-5},
        {"materials": ["c", "c"], "yield_pressure": None, "damping_time": 1e-6, "rolling_torque": "implicit"}]


def test_the_blow_up_message_names_the_particle_and_what_failed():
    sc = SimpleNamespace(source="s.yaml", particle_origin=["particle 0 (particles[0], line 9)", "particle 1"])
    sim = SimpleNamespace(step=12, time=1.2e-6, dt=1e-7, stability_limit=2.5e-7, v=np.array([[0, 0, 0], [3.0, 4.0, 0]]))
    tail = "Reduce time_step (now 1e-07 s, stability estimate 2.5e-07 s)."
    assert _blow_up_message(sc, sim, STATUS_NOT_FINITE, 0) == (
        "s.yaml: run unstable at step 12 (t = 1.2e-06 s): particle 0 (particles[0], line 9) has a non-finite "
        f"position or velocity (NaN/inf). {tail}")
    assert _blow_up_message(sc, sim, STATUS_TOO_FAST, 1) == (
        "s.yaml: run unstable at step 12 (t = 1.2e-06 s): particle 1 moved more than its radius in one step "
        f"(speed 5 m/s). {tail}")
    assert _blow_up_message(sc, sim, 99, -1) == (
        f"s.yaml: run unstable at step 12 (t = 1.2e-06 s): particle -1 failed with status 99. {tail}")
    assert _blow_up_message(sc, sim, STATUS_NOT_FINITE, 2).split(": ")[2].startswith("particle 2 has a non-finite")


def test_the_wall_contacts_are_packed_sample_by_sample():
    def rec(wall, parts, fn):
        parts = np.array(parts)
        point = np.column_stack([parts * 1.0, parts * 2.0, parts * 3.0])
        return (np.full(parts.size, wall), parts, point, np.array(fn), np.array(fn) / 10, np.array(fn) / 100)

    contacts = [(0.0, [rec(0, [], []), rec(1, [], [])]),
                (0.5, [rec(0, [2, 5], [1.0, 2.0]), rec(1, [3], [4.0])]),
                (1.0, [rec(0, [], []), rec(1, [1, 2], [5.0, 6.0])])]
    z = _pack_wall_contacts(contacts, ["floor", "lid"])
    assert z["time"].tolist() == [0.0, 0.5, 1.0]
    assert z["offsets"].tolist() == [0, 0, 3, 5] and z["offsets"].dtype == np.int64
    assert z["wall"].tolist() == [0, 0, 1, 1, 1] and z["wall"].dtype == np.int64
    assert z["particle"].tolist() == [2, 5, 3, 1, 2] and z["particle"].dtype == np.int64
    assert z["x"].tolist() == [2.0, 5.0, 3.0, 1.0, 2.0] and z["y"].tolist() == [4.0, 10.0, 6.0, 2.0, 4.0]
    assert z["z"].tolist() == [6.0, 15.0, 9.0, 3.0, 6.0]
    assert z["normal_force"].tolist() == [1.0, 2.0, 4.0, 5.0, 6.0]
    assert z["contact_radius"].tolist() == pytest.approx([0.1, 0.2, 0.4, 0.5, 0.6])
    assert z["overlap"].tolist() == pytest.approx([0.01, 0.02, 0.04, 0.05, 0.06])
    assert z["wall_names"].tolist() == ["floor", "lid"]
    empty = _pack_wall_contacts([], ["floor"])
    assert empty["offsets"].tolist() == [0] and empty["particle"].size == 0 and empty["time"].size == 0


def test_a_time_step_over_the_limit_is_refused_naming_the_stiffest():
    from dem.stability import contact_time_step_limit
    sc = parse_scenario(base_scenario(
        time_step=1e-3, duration=1e-2, output_interval=1e-3,
        particles=[{"position": [0, 0, 0], "radius": 0.01, "material": "a", "velocity": [1, 0, 0]},
                   {"position": [0.03, 0, 0], "radius": 0.01, "material": "a"}]), "s.yaml")
    limit, what = contact_time_step_limit(sc)
    with pytest.raises(TimeStepError) as exc:
        build_simulation(sc)
    assert str(exc.value) == (f"s.yaml: time_step: 0.001 s exceeds the stability limit {limit:.4g} s of the stiffest "
                              f"{what} (Rayleigh step {sc.rayleigh_time_step:.4g} s)")
    sim = build_simulation(sc, check_time_step=False)
    assert sim.stability_limit == limit and sim.spring_limit == 0
    spring = parse_scenario(base_scenario(tangential_limit="spring"))
    assert build_simulation(spring).spring_limit == 1


def test_a_bond_stiffer_than_any_contact_is_named_with_its_particles():
    from dem.stability import bond_time_step_limit, contact_time_step_limit
    # a bonded pair at rest (no contact speed: no contact limit), stepped at 1 ms
    bonds = {"materials": ["a", "a"], "radius": 0.005, "normal_stiffness": 1e12, "shear_stiffness": 1e12,
             "normal_strength": 1e8, "shear_strength": 1e8, "formation_distance": 0.025}
    sc = parse_scenario(base_scenario(time_step=1e-3, duration=1e-2, output_interval=1e-3, bonds=bonds,
                                      particles=[{"position": [0, 0, 0], "radius": 0.01, "material": "a"},
                                                 {"position": [0.0201, 0, 0], "radius": 0.01, "material": "a"}]),
                        "b.yaml")
    assert contact_time_step_limit(sc) == (math.inf, "")
    limit, k = bond_time_step_limit(sc.radius, sc.mass, sc.inertia, np.array([0]), np.array([1]), sc.bonds["law"])
    with pytest.raises(TimeStepError) as exc:
        build_simulation(sc)
    assert str(exc.value) == (f"b.yaml: time_step: 0.001 s exceeds the stability limit {limit:.4g} s of the stiffest "
                              f"bond between {sc.particle_origin[0]} and {sc.particle_origin[1]} "
                              f"(Rayleigh step {sc.rayleigh_time_step:.4g} s)")
    assert build_simulation(sc, check_time_step=False).stability_limit == limit


def _result(history, frames=(), wall_contacts=None):
    return RunResult(scenario=None, history=history, final_particles=pd.DataFrame({"x": [0.125], "material": ["a"]}),
                     summary={"steps": 3, "peak": 1.5}, simulation=None, wall_contacts=wall_contacts,
                     frames=list(frames))


def test_the_outputs_replace_a_former_runs(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    for name in ("wall_contacts.npz", FAILED_FILE, "history.csv"):
        (out / name).write_text("former\n")
    (out / "vtk").mkdir()
    (out / "vtk" / "series.pvd").write_text("former\n")
    (out / "notes.txt").write_text("mine\n")
    write_outputs(_result(pd.DataFrame({"t": [0.0, 1.0 / 3.0], "n_contacts": [0, 2]})), out)
    assert sorted(p.name for p in out.iterdir()) == ["final_particles.csv", "history.csv", "notes.txt", "summary.json"]
    assert (out / "history.csv").read_text() == "t,n_contacts\n0,0\n0.333333333333,2\n"     # 12 significant digits
    assert (out / "final_particles.csv").read_text() == "x,material\n0.125,a\n"
    assert json.loads((out / "summary.json").read_text()) == {"steps": 3, "peak": 1.5}
    assert (out / "summary.json").read_text().endswith("}\n") and "\n  \"peak\"" in (out / "summary.json").read_text()
    contacts = {"time": np.array([0.0, 1.0]), "offsets": np.array([0, 0, 1])}
    write_outputs(_result(pd.DataFrame({"t": [0.0]}), wall_contacts=contacts), tmp_path / "new" / "deeper")
    with np.load(tmp_path / "new" / "deeper" / "wall_contacts.npz") as z:
        assert z["time"].tolist() == [0.0, 1.0] and z["offsets"].tolist() == [0, 0, 1]


def test_the_failure_note_says_what_failed_and_leaves_no_outputs(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    for name in ("history.csv", "final_particles.csv", "summary.json", "wall_contacts.npz"):
        (out / name).write_text("former\n")
    (out / "notes.txt").write_text("mine\n")
    _write_failure(out, ScenarioError("s.yaml: duration: missing required key"))
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt", FAILED_FILE]
    assert (out / FAILED_FILE).read_text() == "run failed (bad input): s.yaml: duration: missing required key\n"
    _write_failure(tmp_path / "other", BlowUpError("s.yaml: run unstable at step 3"))
    assert (tmp_path / "other" / FAILED_FILE).read_text() == "run failed (unstable run): s.yaml: run unstable at step 3\n"


def test_an_output_folder_that_is_a_file_is_refused_before_the_run(tmp_path):
    f = tmp_path / "afile"
    f.write_text("keep\n")
    with pytest.raises(ScenarioError) as exc:
        run_scenario(base_scenario(), f)
    assert str(exc.value) == f"output folder {f} is a file; expected a folder (new or existing)"
    assert f.read_text() == "keep\n"


def test_a_bad_scenario_leaves_the_failure_note(tmp_path):
    bad = base_scenario()
    del bad["duration"]
    with pytest.raises(ScenarioError):
        run_scenario(bad, tmp_path / "out")
    assert (tmp_path / "out" / FAILED_FILE).read_text() == "run failed (bad input): scenario: duration: missing required key\n"


def test_the_thread_count_is_clamped_to_what_numba_has():
    import numba
    available = numba.config.NUMBA_NUM_THREADS
    try:
        assert set_threads(0) == 1 and numba.get_num_threads() == 1
        assert set_threads(10 ** 6) == available and numba.get_num_threads() == available
        assert set_threads(1) == 1
    finally:
        numba.set_num_threads(1)


def test_a_run_s_summary_and_history():
    # one sphere falling freely for 25 steps, a row every 10 and at the end
    res = run_scenario(base_scenario(gravity=[0.0, 0.0, -9.81], time_step=1e-5, duration=2.45e-4,
                                     output_interval=1e-4))
    s = res.summary
    assert s["steps"] == 25 and s["time_step"] == 1e-5 and s["duration"] == pytest.approx(2.5e-4, rel=1e-12)
    assert s["n_particles"] == 1 and s["bonds_formed"] == 0 and s["bonds_broken"] == 0
    assert s["rayleigh_time_step"] == res.scenario.rayleigh_time_step and "contact_laws" not in s
    assert s["wall_seconds"] == pytest.approx(s["setup_seconds"] + s["loop_seconds"], rel=1e-12)
    assert s["particle_steps_per_second"] == pytest.approx(25 / s["loop_seconds"], rel=1e-12)
    assert list(res.history.columns) == ["t", "kinetic_energy", "rotational_energy", "n_contacts", "n_bonds"]
    assert res.history["t"].tolist() == pytest.approx([0.0, 1e-4, 2e-4, 2.5e-4], rel=1e-12)
    m = float(res.scenario.mass[0])
    ke = [0.5 * m * (9.81 * t) ** 2 for t in (0.0, 1e-4, 2e-4, 2.5e-4)]
    assert res.history["kinetic_energy"].tolist() == pytest.approx(ke, rel=1e-9, abs=1e-18)
    assert res.history["n_contacts"].dtype == np.int64 and res.history["n_bonds"].dtype == np.int64
    assert list(res.final_particles.columns) == ["x", "y", "z", "vx", "vy", "vz", "wx", "wy", "wz", "radius",
                                                 "material"]
    assert res.final_particles["vz"].tolist() == pytest.approx([-9.81 * 2.5e-4], rel=1e-12)
    assert res.final_particles["material"].tolist() == ["a"]


def test_the_energy_check_allows_the_start_gravitys_work_and_the_walls():
    from dem.runner import ENERGY_GROWTH_FACTOR, _History
    assert ENERGY_GROWTH_FACTOR == 1.25
    # two free particles of 1 and 2 kg fallen 1 m and 0.5 m under g = 10 (work 10 + 10 J); a fixed one of 5 kg
    # "moved" 1 m (not counted); the walls did 3 J; the start had 1 J: 24 J available, 30 J allowed
    sc = SimpleNamespace(fixed=np.array([False, False, True]), gravity=np.array([0.0, 0.0, -10.0]), source="s.yaml",
                         particle_origin=["particle 0", "particle 1", "particle 2"])
    x0 = np.zeros((3, 3))
    sim = SimpleNamespace(x=x0.copy(), mass=np.array([1.0, 2.0, 5.0]), v=np.array([[0, 0, -1.0], [0, 0, -3.0],
                                                                                  [0, 0, 0]]),
                          work=np.array([3.0]), step=0, time=0.0, dt=1e-3, stability_limit=2e-3)
    energy = [0.0]
    probe = _History(sc, sim, 10, 25, lambda: energy[0], True, 1.0)
    assert probe.next_step == 10
    sim.x = np.array([[0, 0, -1.0], [0, 0, -0.5], [0, 0, -1.0]])
    sim.step, sim.time = 10, 0.01
    energy[0] = 29.9
    assert probe.observe(sim) is False and probe.next_step == 20
    sim.step, sim.time = 20, 0.02
    energy[0] = 30.1
    with pytest.raises(BlowUpError) as exc:
        probe.observe(sim)
    assert str(exc.value) == (
        "s.yaml: run unstable at step 20 (t = 0.02 s): kinetic energy 30.1 J exceeds the 24 J available from the "
        "start and external work (energy growing without a source); fastest: particle 1, speed 3 m/s. "
        "Reduce time_step (now 0.001 s, stability estimate 0.002 s).")
    # negative work (a climb, walls taking energy) is no credit; without the check nothing is refused
    sim.x = np.array([[0, 0, 1.0], [0, 0, 0.5], [0, 0, 0.0]])
    sim.work = np.array([-3.0])
    low = _History(sc, SimpleNamespace(x=x0.copy()), 10, 25, lambda: 1.26, True, 1.0)
    with pytest.raises(BlowUpError, match="exceeds the 1 J available"):
        low.observe(sim)
    off = _History(sc, SimpleNamespace(x=x0.copy()), 10, 25, lambda: 1e9, False, 1.0)
    sim.step = 20
    assert off.observe(sim) is False and off.next_step == 20        # every 10 steps, the last at n_steps = 25
    assert off.observe(sim) is False and off.next_step == 25
    sim.step = 25
    assert off.observe(sim) is True


def test_the_bond_energy_is_each_intact_bonds_load_over_its_stiffness():
    from dem.bonds import BondLaw
    sn, st, rb, u = 2.0e11, 5.0e10, 0.001, 3.0
    law = BondLaw.of(normal_stiffness=sn, shear_stiffness=st, radius=rb, unloading_stiffness_ratio=u)
    a, j = math.pi * rb ** 2, math.pi * rb ** 4 / 2
    fn = np.array([2.0, -1.0, 7.0])
    ft = np.array([[0.5, 1.0, 0.0], [0.0, 0.0, 2.0], [9.0, 9.0, 9.0]])
    mn = np.array([1e-3, 3e-3, 9.0])
    mb = np.array([[2e-3, 0.0, 1e-3], [0.0, 4e-3, 0.0], [9.0, 9.0, 9.0]])
    sim = SimpleNamespace(bond_law=law, bond_i=np.array([0, 1, 2]), intact=np.array([1, 1, 0]),
                          bond_loads=lambda: (fn, ft, mn, mb))
    from dem.runner import bond_elastic_energy
    expected = 0.0
    for k in (0, 1):             # the third is broken
        expected += (fn[k] ** 2 / (2 * u * sn * a) + (ft[k] @ ft[k]) / (2 * st * a) + mn[k] ** 2 / (2 * st * j)
                     + (mb[k] @ mb[k]) / (sn * j))
    assert bond_elastic_energy(sim) == pytest.approx(expected, rel=1e-12)
    none = SimpleNamespace(bond_law=law, bond_i=np.zeros(0, np.int64))
    assert bond_elastic_energy(none) == 0.0
    off = SimpleNamespace(bond_law=BondLaw.of(normal_stiffness=0.0, shear_stiffness=st, radius=rb),
                          bond_i=np.array([0]))
    assert bond_elastic_energy(off) == 0.0


def test_a_spinning_sphere_keeps_its_spin_in_the_final_table():
    res = run_scenario(base_scenario(duration=1e-6, output_interval=1e-6,
                                     particles=[{"position": [0.0, 0.0, 0.0], "radius": 0.01, "material": "a",
                                                 "velocity": [0.1, 0.2, 0.3], "angular_velocity": [1.0, 2.0, 3.0]}]))
    row = res.final_particles.iloc[0]
    assert (row.wx, row.wy, row.wz) == (1.0, 2.0, 3.0) and (row.vx, row.vy, row.vz) == (0.1, 0.2, 0.3)
    assert row.x == pytest.approx(0.1 * 1e-6, rel=1e-9) and row.radius == 0.01
    assert res.scenario.particle_origin == ["particle 0 (particles[0])"]
