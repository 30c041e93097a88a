"""potcal/model/drop.py's parts that need no drop (issue 38), against what they are meant to give worked out
here: the parameter file's reading and refusals, the optional pot-plate laws' keys, the bond radius scaled to a
coarse pot, the plate contacts packed per sample, the look-ahead for a sphere heading for the plate, where an
overlap crosses zero between steps, the declared-runtime and ParaView-frame bounds' messages."""
import json
import math

import numpy as np
import pytest

from dem.errors import ScenarioError
from potcal.model import drop
from potcal.model.drop import PAPER_OPTIMUM


def test_a_parameter_file_is_read_by_its_suffix(tmp_path):
    paper, model = drop.load_params(dict(PAPER_OPTIMUM))
    assert paper == PAPER_OPTIMUM and paper is not PAPER_OPTIMUM
    assert model.bond_radius == pytest.approx(1.97e-3, rel=1e-12)
    j = tmp_path / "p.JSON"
    j.write_text(json.dumps(PAPER_OPTIMUM))
    assert drop.load_params(j) == (PAPER_OPTIMUM, model)
    y = tmp_path / "p.yml"
    y.write_text("".join(f"{k}: {v}\n" for k, v in PAPER_OPTIMUM.items()))
    assert drop.load_params(y) == (PAPER_OPTIMUM, model)
    bad = tmp_path / "bad.json"
    bad.write_text("{\"bond_radius_mm\": 1.97,")
    with pytest.raises(ScenarioError) as exc:
        drop.load_params(bad)
    assert str(exc.value).startswith(f"{bad}: not valid JSON: ")
    with pytest.raises(ScenarioError) as exc:
        drop.load_params(tmp_path / "missing.yaml")
    assert str(exc.value) == f"{tmp_path / 'missing.yaml'}: cannot read parameter file: No such file or directory"
    # a YAML list is no parameter set: the model names the file
    lst = tmp_path / "list.yaml"
    lst.write_text("- 1\n- 2\n")
    with pytest.raises(ScenarioError, match=str(lst)):
        drop.load_params(lst)


def test_the_optional_pot_plate_laws_only_where_switched_on():
    _, model = drop.load_params(dict(PAPER_OPTIMUM))
    assert drop._plate_contact_extras(model) == {}
    on = model.__class__(**{**model.__dict__, "yield_pressure_ps": 2.0e6, "damping_time_ps": 1e-5})
    assert drop._plate_contact_extras(on) == {"yield_pressure": 2.0e6, "damping_time": 1e-5}
    zero = model.__class__(**{**model.__dict__, "yield_pressure_ps": 0.0, "damping_time_ps": 0.0})
    assert drop._plate_contact_extras(zero) == {}


def test_the_bond_radius_scaled_to_a_coarse_pot():
    _, model = drop.load_params(dict(PAPER_OPTIMUM))
    # spheres of 3.25 mm, 2.5 times the paper's 1.3 mm
    scaled, fd = drop.scaled_bonds(model, 3.25e-3, True, 4.0e-3)
    assert scaled.bond_radius == pytest.approx(2.5 * 1.97e-3, rel=1e-12) and fd == pytest.approx(1.0e-2, rel=1e-12)
    assert scaled.shear_modulus == model.shear_modulus
    kept, fd = drop.scaled_bonds(model, 3.25e-3, True, 4.0e-3, scale_formation_distance=False)
    assert kept.bond_radius == pytest.approx(2.5 * 1.97e-3, rel=1e-12) and fd == 4.0e-3     # fitted on this pot
    none, fd = drop.scaled_bonds(model, 3.25e-3, True, None)
    assert fd is None and none.bond_radius == pytest.approx(2.5 * 1.97e-3, rel=1e-12)
    same, fd = drop.scaled_bonds(model, 3.25e-3, False, 4.0e-3)
    assert same is model and fd == 4.0e-3


def test_the_plate_contacts_are_packed_per_sample():
    times = np.array([0.0, 1e-4, 2e-4])
    recs = [(1, np.array([4, 7]), np.array([[1.0, 2.0, 0.0], [3.0, 4.0, 0.0]]), np.array([0.5, 1.5]),
             np.array([0.01, 0.02]), np.array([1e-5, 2e-5])),
            (2, np.array([7]), np.array([[5.0, 6.0, 0.1]]), np.array([2.5]), np.array([0.03]), np.array([3e-5]))]
    z = drop._pack_plate_contacts(recs, times, 0.25)
    assert z["time"].tolist() == times.tolist() and z["time_fall"].tolist() == pytest.approx([0.25, 0.2501, 0.2502])
    assert z["offsets"].tolist() == [0, 0, 2, 3] and z["offsets"].dtype == np.int64
    assert z["particle"].tolist() == [4, 7, 7] and z["particle"].dtype == np.int64
    assert z["wall"].tolist() == [0, 0, 0] and z["wall"].dtype == np.int64 and z["wall_names"].tolist() == ["plate"]
    assert z["x"].tolist() == [1.0, 3.0, 5.0] and z["y"].tolist() == [2.0, 4.0, 6.0] and z["z"].tolist() == [0, 0, 0.1]
    assert z["normal_force"].tolist() == [0.5, 1.5, 2.5] and z["contact_radius"].tolist() == [0.01, 0.02, 0.03]
    assert z["overlap"].tolist() == [1e-5, 2e-5, 3e-5]
    empty = drop._pack_plate_contacts([], times, 0.25)
    assert empty["offsets"].tolist() == [0, 0, 0, 0] and empty["particle"].dtype == np.int64
    for k in ("particle", "wall", "x", "y", "z", "normal_force", "contact_radius", "overlap"):
        assert empty[k].size == 0, k


def test_a_sphere_heading_for_the_plate_within_the_lookahead():
    r = 0.001
    # 2 mm up (1 mm gap), falling at 1 m/s: reaches the plate in 1 ms
    assert drop.heading_for_plate(np.array([0.002]), np.array([-1.0]), r, 1.1e-3)
    assert not drop.heading_for_plate(np.array([0.002]), np.array([-1.0]), r, 0.9e-3)
    assert not drop.heading_for_plate(np.array([0.002]), np.array([1.0]), r, 1.0)      # rising: never
    assert drop.heading_for_plate(np.array([0.0009]), np.array([1.0]), r, 0.0)        # touching already
    assert drop.heading_for_plate(np.array([0.01, 0.002]), np.array([0.0, -1.0]), np.array([r, r]), 1.1e-3)
    assert isinstance(drop.heading_for_plate(np.array([0.01]), np.array([0.0]), r, 1.0), bool)


def test_where_an_overlap_crosses_zero_between_steps():
    assert drop._crossing(np.array([-1.0, -3.0, 2.0]), np.array([1.0, 1.0, -2.0])).tolist() == [0.5, 0.75, 0.5]
    # no change between the steps: the step after; crossings outside the step are clipped to it
    assert drop._crossing(np.array([0.0, -1.0, -1.0]), np.array([0.0, -0.5, 3.0])).tolist() == [1.0, 1.0, 0.25]
    assert drop._crossing(np.array([1.0]), np.array([2.0])).tolist() == [0.0]


def test_the_first_touch_and_the_last_release_between_steps():
    r = np.array([0.001, 0.001])
    times = drop.PlateContactTimes(np.array([0.0015, 0.003]), r, 0.0)
    assert times.first_contact is None and times.last_release is None
    # step to t = 1: sphere 0 from 0.5 mm above the plate to 0.5 mm into it: touched at t = 0.5
    assert times.observe(np.array([0.0005, 0.0025]), np.array([0.0005, 0.0]), 1.0)
    assert times.first_contact == pytest.approx(0.5) and times.last_release is None
    # t = 2: sphere 0 out again (0.5 mm into it to 0.75 mm above: left at 1.4); sphere 1 in (at 1.75)
    assert times.observe(np.array([0.00175, 0.0005]), np.array([0.0, 0.0005]), 2.0)
    assert times.first_contact == pytest.approx(0.5) and times.last_release == pytest.approx(1.4)
    # t = 4: sphere 1 out (0.5 mm in to 1.5 mm above over 2 s: left at 2.5)
    assert not times.observe(np.array([0.003, 0.0025]), np.array([0.0, 0.0]), 4.0)
    assert times.last_release == pytest.approx(2.5) and times.first_contact == pytest.approx(0.5)


def test_the_runtime_a_rule_declares_bounds_the_drop(monkeypatch):
    import potcal.limits as limits
    assert drop.FASTEST_SPHERE_STEP == 3.0e-7
    monkeypatch.setattr(limits, "declared_runtime", lambda: ("rule x", 10))
    # 1e5 steps of 2000 spheres at 3e-7 s: 60 s, within 10 min; 1e6 steps: 600 s, exactly 10 min, still within
    drop.check_declared_runtime(0.1, 1e-6, 2000)
    drop.check_declared_runtime(1.0, 1e-6, 2000)
    with pytest.raises(ScenarioError) as exc:
        drop.check_declared_runtime(1.1, 1e-6, 2000)
    assert str(exc.value) == (
        "rule x: this drop takes at least 1.1e+06 steps of 2000 spheres (time step 1e-06 s), at least 11 min at "
        "the fastest measured speed, more than the 10 min its rule declares (resources: runtime): raise the time "
        "step (dem.rayleigh_fraction) or the runtime")
    monkeypatch.setattr(limits, "declared_runtime", lambda: (None, None))
    drop.check_declared_runtime(1e9, 1e-9, 10 ** 6)


def test_the_paraview_frames_a_drop_may_hold():
    assert drop.MAX_VTK_FRAME_VALUES == 1_500_000
    # a frame every 10 steps of 1 us over 0.1 s: 10 000 frames (and 2), 100 spheres: 1 000 200 sphere frames
    assert drop.vtk_frame_steps(1e-5, 1e-6, 0.1, 100) == 10
    assert drop.vtk_frame_steps(1e-7, 1e-6, 1e-4, 100) == 1            # at least every step
    # the most spheres whose frames fit: 149 (1 490 298 sphere frames); 150 are refused
    fits = 1_500_000 // (10_000 + 2)
    assert drop.vtk_frame_steps(1e-5, 1e-6, 0.1, fits) == 10
    with pytest.raises(ScenarioError) as exc:
        drop.vtk_frame_steps(1e-5, 1e-6, 0.1, fits + 1)
    n = fits + 1
    assert str(exc.value) == (
        f"--vtk-ms (paraview.vtk_frame_interval_ms): 0.01 ms would hold up to {10_002:.3g} frames of {n} spheres in "
        f"memory, more than the limit of {1_500_000:.3g} sphere frames; at least "
        f"{0.1 * n / (1_500_000 - 2 * n) * 1e3:.3g} ms")
    with pytest.raises(ScenarioError) as exc:
        drop.vtk_frame_steps(-2e-3, 1e-6, 0.1, 100)
    assert str(exc.value) == "--vtk-ms (paraview.vtk_frame_interval_ms): a frame interval > 0, got -2 ms"


def test_a_positive_option_of_the_drop():
    drop._require_positive("--drop-height-mm", 1e-9)
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(ScenarioError) as exc:
            drop._require_positive("--drop-height-mm", bad)
        assert str(exc.value) == f"--drop-height-mm: must be positive, got {bad:g}"


def test_a_pot_given_as_its_triple_is_taken_as_it_is(tmp_path):
    from potcal.model.pot import write_pot
    triple = (np.zeros((1, 3)), 0.002, {"n": 1})
    assert drop._read_pot(triple) is triple
    write_pot(tmp_path, np.array([[0.0, 0.0, 0.002]]), {"n": 1}, 0.002)
    x, r, info = drop._read_pot(tmp_path)
    assert x.tolist() == [[0.0, 0.0, 0.002]] and r == 0.002 and info["n"] == 1
    x, r, _ = drop._read_pot(str(tmp_path))
    assert r == 0.002


def test_a_bad_parameter_is_named_with_where_it_came_from(tmp_path):
    bad = dict(PAPER_OPTIMUM, restitution_pot_pot=0.0)
    for call in (drop.validate_params, drop.load_params):
        with pytest.raises(ScenarioError) as exc:
            call(bad)
        assert str(exc.value) == "parameters: restitution_pot_pot: 0 is outside (0, 1]"     # a dict: "parameters"
    with pytest.raises(ScenarioError) as exc:
        drop.validate_params(bad, "p.yaml")
    assert str(exc.value) == "p.yaml: restitution_pot_pot: 0 is outside (0, 1]"
    f = tmp_path / "p.json"
    f.write_text(json.dumps(bad))
    with pytest.raises(ScenarioError) as exc:
        drop.load_params(f)
    assert str(exc.value) == f"{f}: restitution_pot_pot: 0 is outside (0, 1]"
