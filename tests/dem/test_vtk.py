"""ParaView output (dem.vtk): the .pvd series and its binary .vtu frames read back with an independent
reader (meshio) hold what the run computed: physical times, positions, ids, radii, velocities, forces,
the intact bonds as line cells with their loads, and the walls as patches on their planes."""
import xml.etree.ElementTree as ET

import meshio
import numpy as np
import pandas as pd
import pytest

from dem import run_scenario
from dem.bonds import unpack_bond_state
from dem_helpers import base_scenario


def read_series(pvd):
    """[(time, part, path)] of a .pvd collection."""
    root = ET.parse(pvd).getroot()
    return [(float(d.get("timestep")), int(d.get("part")), pvd.parent / d.get("file"))
            for d in root.iter("DataSet")]


def bonded_chain():
    """Three spheres in a row, bonded, pulled apart along x (the bonds go into tension), above a plate."""
    r = 0.01
    parts = [{"position": [k * 2.0 * r, 0.0, 0.05], "radius": r, "material": "a",
              "velocity": [(k - 1) * 0.5, 0.0, 0.0]} for k in range(3)]
    parts.append({"position": [0.0, 0.06, 0.05], "radius": r, "material": "a"})   # a loose one
    return base_scenario(
        particles=parts, duration=2.0e-4, output_interval=5.0e-5, gravity=[0.0, 0.0, -9.81],
        walls=[{"name": "plate", "point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0], "material": "b"}],
        bonds={"materials": ["a", "a"], "radius": 0.5 * r, "formation_distance": 2.05 * r,
               "normal_stiffness": 1.0e10, "shear_stiffness": 1.0e10,
               "normal_strength": 1.0e12, "shear_strength": 1.0e12})


def test_scenario_series_reads_back(tmp_path):
    res = run_scenario(bonded_chain(), tmp_path / "out", vtk=True)
    sim = res.simulation
    series = read_series(tmp_path / "out" / "vtk" / "series.pvd")
    hist = pd.read_csv(tmp_path / "out" / "history.csv")
    times = sorted({t for t, _, _ in series})
    assert times == pytest.approx(hist["t"].tolist(), rel=1e-12, abs=1e-18)   # one frame per history row
    assert {p for _, p, _ in series} == {0, 1}

    last = [path for t, part, path in series if part == 0 and t == times[-1]][0]
    m = meshio.read(last)
    np.testing.assert_array_equal(m.points, sim.x)
    np.testing.assert_array_equal(m.point_data["id"].ravel(), np.arange(sim.n))
    np.testing.assert_array_equal(m.point_data["radius"].ravel(), sim.radius)
    np.testing.assert_array_equal(m.point_data["velocity"], sim.v)
    np.testing.assert_array_equal(m.point_data["force"], sim.force)
    cells = {c.type: c.data for c in m.cells}
    np.testing.assert_array_equal(cells["vertex"].ravel(), np.arange(sim.n))
    pairs = {tuple(sorted(p)) for p in cells["line"].tolist()}
    assert pairs == {(0, 1), (1, 2)} == {tuple(sorted(p)) for p in zip(sim.bond_i, sim.bond_j)}
    fn, fs, mt, mb = unpack_bond_state(sim.bond_state, len(sim.bond_i))
    def cell_values(name):
        return np.concatenate([np.ravel(b) for b in m.cell_data[name]])

    kinds, normal, shear = (cell_values(k) for k in ("cell_kind", "bond_normal_force", "bond_shear_force"))
    assert (kinds[:sim.n] == 0).all() and (kinds[sim.n:] == 1).all()
    assert (normal[:sim.n] == 0).all()
    np.testing.assert_array_equal(normal[sim.n:], fn)
    np.testing.assert_array_equal(shear[sim.n:], np.linalg.norm(fs, axis=1))
    assert (fn < 0).all()      # pulled apart: tension is negative (dem.bonds' sign convention)

    walls = meshio.read([path for t, part, path in series if part == 1 and t == times[-1]][0])
    assert [c.type for c in walls.cells] == ["quad"]
    assert np.abs(walls.points[:, 2]).max() == 0.0                  # on the plate z = 0
    centre = walls.points.mean(axis=0)
    assert centre[:2] == pytest.approx(sim.x.mean(axis=0)[:2], abs=1e-12)   # under the particles


def test_drop_writes_a_series_in_physical_time(tmp_path_factory):
    from pot_helpers import small_pot
    from potcal.model.drop import PAPER_OPTIMUM, run_drop, write_drop

    _, pot = small_pot(tmp_path_factory)
    res = run_drop(pot, dict(PAPER_OPTIMUM), 0.02, vtk_interval=2.0e-4, after_contact=1.0e-3,
                   scale_bond_radius=True, rayleigh_fraction=0.05)
    out = tmp_path_factory.mktemp("drop")
    write_drop(res, out)
    series = read_series(out / "vtk" / "series.pvd")
    times = np.array(sorted({t for t, _, _ in series}))
    assert len(times) == len(res.frames) >= 3
    dt = res.summary["time_step_s"]
    step_of_frames = round(2.0e-4 / dt) * dt                          # the interval in whole steps
    assert np.diff(times) == pytest.approx(step_of_frames, rel=1e-9)  # physical time, not frame index
    assert abs(step_of_frames - 2.0e-4) <= dt
    m = meshio.read([p for t, part, p in series if part == 0 and t == times[-1]][0])
    assert len(m.points) == len(pot[0])
    lines = {c.type: c.data for c in m.cells}.get("line", np.zeros((0, 2)))
    assert 0 < len(lines) <= res.summary["bonds_formed"]       # the bonds intact at that frame
    assert not list(out.glob(".tmp-*"))                                  # nothing half-written left


def test_a_run_without_frames_leaves_no_former_frames(tmp_path):
    out = tmp_path / "out"
    run_scenario(bonded_chain(), out, vtk=True)
    assert (out / "vtk" / "series.pvd").exists()
    run_scenario(bonded_chain(), out)
    assert not (out / "vtk").exists()
