"""dem.vtk on hand-made frames, read back with meshio (issue 38: its mutation run)."""
import numpy as np
import pytest

from dem import vtk


def frame(t=0.0, shift=0.0):
    return vtk.Frame(time=t, position=np.array([[0.0, 0.0, 0.01], [0.02, 0.0, 0.01], [0.0, 0.03, 0.02]]) + shift,
                     radius=np.array([0.01, 0.005, 0.002]), material=np.array([0, 1, 1]),
                     velocity=np.array([[1.0, 2.0, 3.0], [4.0, 5.0, 6.0], [7.0, 8.0, 9.0]]),
                     angular_velocity=np.array([[0.1, 0.2, 0.3], [0.4, 0.5, 0.6], [0.7, 0.8, 0.9]]),
                     force=np.array([[-1.0, 0.0, 0.0], [0.0, -2.0, 0.0], [0.0, 0.0, -3.0]]),
                     bond_i=np.array([0, 1]), bond_j=np.array([1, 2]),
                     bond_normal_force=np.array([5.0, -1.0]), bond_shear_force=np.array([0.5, 0.25]),
                     bond_twisting_moment=np.array([1e-3, 2e-3]), bond_bending_moment=np.array([3e-3, 4e-3]),
                     wall_point=np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0]]),
                     wall_normal=np.array([[0.0, 0.0, 2.0], [-1.0, 0.0, 0.0]]))


def test_a_series_reads_back(tmp_path):
    import meshio
    pvd = vtk.write_series(tmp_path / "vtk", [frame(0.0), frame(1.5e-3, 0.001)], wall_size=0.2)
    assert pvd == tmp_path / "vtk" / "series.pvd"
    assert sorted(p.name for p in (tmp_path / "vtk").iterdir()) == [
        "particles_00000.vtu", "particles_00001.vtu", "series.pvd", "walls_00000.vtu", "walls_00001.vtu"]
    assert pvd.read_text() == (
        '<?xml version="1.0"?>\n<VTKFile type="Collection" version="0.1" byte_order="LittleEndian">\n  <Collection>\n'
        '    <DataSet timestep="0.0" part="0" file="particles_00000.vtu"/>\n'
        '    <DataSet timestep="0.0" part="1" file="walls_00000.vtu"/>\n'
        '    <DataSet timestep="0.0015" part="0" file="particles_00001.vtu"/>\n'
        '    <DataSet timestep="0.0015" part="1" file="walls_00001.vtu"/>\n  </Collection>\n</VTKFile>\n')
    fr = frame(1.5e-3, 0.001)
    m = meshio.read(tmp_path / "vtk" / "particles_00001.vtu")
    np.testing.assert_array_equal(m.points, fr.position)
    cells = {c.type: c.data for c in m.cells}
    np.testing.assert_array_equal(cells["vertex"].ravel(), [0, 1, 2])
    np.testing.assert_array_equal(cells["line"], [[0, 1], [1, 2]])
    cd = {k: np.concatenate(v).ravel() for k, v in m.cell_data.items()}
    np.testing.assert_array_equal(cd["cell_kind"], [0, 0, 0, 1, 1])
    np.testing.assert_array_equal(cd["bond_normal_force"], [0, 0, 0, 5.0, -1.0])
    np.testing.assert_array_equal(cd["bond_shear_force"], [0, 0, 0, 0.5, 0.25])
    np.testing.assert_array_equal(cd["bond_twisting_moment"], [0, 0, 0, 1e-3, 2e-3])
    np.testing.assert_array_equal(cd["bond_bending_moment"], [0, 0, 0, 3e-3, 4e-3])
    pd_ = m.point_data
    np.testing.assert_array_equal(pd_["id"].ravel(), [0, 1, 2])
    np.testing.assert_array_equal(pd_["radius"].ravel(), fr.radius)
    np.testing.assert_array_equal(pd_["material"].ravel(), [0, 1, 1])
    np.testing.assert_array_equal(pd_["velocity"], fr.velocity)
    np.testing.assert_array_equal(pd_["angular_velocity"], fr.angular_velocity)
    np.testing.assert_array_equal(pd_["force"], fr.force)
    w = meshio.read(tmp_path / "vtk" / "walls_00001.vtu")
    quads = {c.type: c.data for c in w.cells}["quad"]
    np.testing.assert_array_equal(quads, [[0, 1, 2, 3], [4, 5, 6, 7]])
    np.testing.assert_array_equal(np.concatenate(w.cell_data["wall"]).ravel(), [0, 1])
    np.testing.assert_allclose(w.points, vtk.wall_patches(fr, 0.2))


def test_wall_patches_are_squares_about_the_particles_foot():
    fr = frame()
    pts = vtk.wall_patches(fr, 0.2)
    assert pts.shape == (8, 3)
    centre = fr.position.mean(axis=0)
    floor, side = pts[:4], pts[4:]
    np.testing.assert_allclose(floor[:, 2], 0.0, atol=1e-15)                  # on the plane z = 0
    np.testing.assert_allclose(floor.mean(axis=0), [centre[0], centre[1], 0.0], atol=1e-15)
    np.testing.assert_allclose(side[:, 0], 0.1, atol=1e-15)                   # on the plane x = 0.1
    np.testing.assert_allclose(side.mean(axis=0), [0.1, centre[1], centre[2]], atol=1e-15)
    for q in (floor, side):
        edges = np.linalg.norm(np.roll(q, -1, axis=0) - q, axis=1)
        np.testing.assert_allclose(edges, 0.2, rtol=1e-12)                     # a square of side 0.2
        np.testing.assert_allclose(np.linalg.norm(q[2] - q[0]), 0.2 * np.sqrt(2), rtol=1e-12)
    # the default size: twice the particles' extent (largest span plus a diameter)
    extent = np.ptp(fr.position, axis=0).max() + 2 * 0.01
    edges = np.linalg.norm(np.diff(vtk.wall_patches(fr)[:4], axis=0), axis=1)
    np.testing.assert_allclose(edges, 2 * extent, rtol=1e-12)
    empty = vtk.Frame(0.0, np.zeros((0, 3)), np.zeros(0), np.zeros(0, int), np.zeros((0, 3)), np.zeros((0, 3)),
                      np.zeros((0, 3)), np.zeros(0, int), np.zeros(0, int), np.zeros(0), np.zeros(0), np.zeros(0),
                      np.zeros(0), np.array([[0.0, 0.0, 1.0]]), np.array([[0.0, 1.0, 0.0]]))
    q = vtk.wall_patches(empty)
    np.testing.assert_allclose(q.mean(axis=0), [0.0, 0.0, 0.0], atol=1e-15)  # about the origin, side 2
    np.testing.assert_allclose(np.linalg.norm(q[1] - q[0]), 2.0, rtol=1e-12)


def test_a_series_replaces_the_folder_and_a_failure_leaves_it(tmp_path, monkeypatch):
    (tmp_path / "vtk").mkdir()
    (tmp_path / "vtk" / "old.vtu").write_text("x")
    vtk.write_series(tmp_path / "vtk", [frame()])
    assert not (tmp_path / "vtk" / "old.vtu").exists()
    assert vtk.write_series(tmp_path / "none", []).read_text().count("DataSet") == 0

    def broken(*a, **k):
        raise OSError("disk full")
    monkeypatch.setattr(vtk, "_write_walls", broken)
    with pytest.raises(OSError, match="disk full"):
        vtk.write_series(tmp_path / "vtk", [frame()])
    assert (tmp_path / "vtk" / "particles_00000.vtu").exists()          # the former series stays whole
    assert sorted(p.name for p in tmp_path.iterdir()) == ["none", "vtk"]   # no temporary folder left
    (tmp_path / f".tmp-again-{__import__('os').getpid()}").mkdir()       # a stale temporary of this process
    monkeypatch.undo()
    vtk.write_series(tmp_path / "again", [frame()])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["again", "none", "vtk"]


def test_frame_of_keeps_the_intact_bonds_with_their_magnitudes():
    from types import SimpleNamespace

    from dem.bonds import pack_bond_state
    fr = frame()
    state = pack_bond_state(np.array([5.0, 9.0, -1.0]), np.array([[0.3, 0.4, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.25]]),
                            np.array([-1e-3, 7.0, 2e-3]), np.array([[0.0, 3e-3, 4e-3], [1.0, 1.0, 1.0], [4e-3, 0.0, 0.0]]))
    sim = SimpleNamespace(time=2.5e-3, x=fr.position, radius=fr.radius, material=fr.material, v=fr.velocity,
                          w=fr.angular_velocity, force=fr.force, bond_i=np.array([0, 2, 1]),
                          bond_j=np.array([1, 0, 2]), intact=np.array([1, 0, 1, 1]), bond_state=state,
                          wall_point=fr.wall_point, wall_normal=fr.wall_normal)
    got = vtk.frame_of(sim)
    assert got.time == 2.5e-3
    np.testing.assert_array_equal(got.bond_i, [0, 1])
    np.testing.assert_array_equal(got.bond_j, [1, 2])
    np.testing.assert_allclose(got.bond_normal_force, [5.0, -1.0])
    np.testing.assert_allclose(got.bond_shear_force, [0.5, 0.25])
    np.testing.assert_allclose(got.bond_twisting_moment, [1e-3, 2e-3])
    np.testing.assert_allclose(got.bond_bending_moment, [5e-3, 4e-3])
    for name, value in (("position", sim.x), ("radius", sim.radius), ("material", sim.material),
                        ("velocity", sim.v), ("angular_velocity", sim.w), ("force", sim.force),
                        ("wall_point", sim.wall_point), ("wall_normal", sim.wall_normal)):
        np.testing.assert_array_equal(getattr(got, name), value)
        assert getattr(got, name) is not value                            # a copy: the run may go on
    none = vtk.frame_of(SimpleNamespace(**{**vars(sim), "bond_i": np.zeros(0, int), "bond_j": np.zeros(0, int),
                                           "bond_state": pack_bond_state(np.zeros(0), np.zeros((0, 3)), np.zeros(0),
                                                                         np.zeros((0, 3)))}))
    assert none.bond_i.size == 0 and none.bond_normal_force.size == 0


def test_a_series_in_a_folder_not_made_yet(tmp_path):
    pvd = vtk.write_series(tmp_path / "results" / "runs" / "x" / "vtk", [frame()])
    assert pvd.exists() and sorted(p.name for p in pvd.parent.iterdir())[0] == "particles_00000.vtu"
