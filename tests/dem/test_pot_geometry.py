"""potcal/model/pot.py's geometry and files (issue 38), against closed forms worked out here: the frustum's
slope, volume and planes, the distances to them, the packing check on hand-placed spheres, the density, the
bond counts on spheres in a row, the particle count and radius that fill a pot, pot.json and particles.csv."""
import hashlib
import json
import math

import numpy as np
import pytest

from dem.errors import ScenarioError
from potcal.model import pot as pm

F = pm.Frustum()


def test_the_frustum_of_table_1():
    assert F.slope == pytest.approx((0.040 - 0.020) / 2 / 0.045, rel=1e-14)
    a1, a2 = 0.020 ** 2, 0.040 ** 2
    assert F.volume == pytest.approx(0.045 / 3 * (a1 + a2 + 0.020 * 0.040), rel=1e-14)   # the prismoid's volume
    assert F.half_width(0.0) == pytest.approx(0.010) and F.half_width(0.045) == pytest.approx(0.020, rel=1e-14)
    assert F.half_width(np.array([0.0225])).tolist() == pytest.approx([0.015], rel=1e-14)


@pytest.mark.parametrize("frustum", [F, pm.Frustum(0.06, 0.03, 0.05), pm.Frustum(0.03, 0.03, 0.04)])
def test_the_volume_below_a_height_is_the_integral_of_the_section(frustum):
    for z in (0.0, 0.3 * frustum.height, frustum.height, 1.7 * frustum.height):
        # the section (b + 2 s z)^2 is quadratic in z: Simpson's rule is exact
        side = lambda t: (frustum.bottom_side + 2 * frustum.slope * t) ** 2   # noqa: E731
        simpson = z / 6 * (side(0.0) + 4 * side(z / 2) + side(z))
        assert frustum.volume_below(z) == pytest.approx(simpson, rel=1e-12, abs=1e-18)
    assert frustum.volume_below(frustum.height) == pytest.approx(frustum.volume, rel=1e-12)


def test_the_planes_are_the_bottom_and_the_four_sides_with_inward_normals():
    points, normals = F.planes()
    assert points.shape == normals.shape == (5, 3)
    assert np.linalg.norm(normals, axis=1) == pytest.approx(np.ones(5), rel=1e-14)
    # each plane holds its bottom edge's middle and its rim's middle; its normal points at the axis
    rim = [(0, 0), (0.02, 0.0), (-0.02, 0.0), (0.0, 0.02), (0.0, -0.02)]
    bottom = [(0, 0), (0.01, 0.0), (-0.01, 0.0), (0.0, 0.01), (0.0, -0.01)]
    for k in range(1, 5):
        for (x, y), z in ((bottom[k], 0.0), (rim[k], 0.045)):
            assert (np.array([x, y, z]) - points[k]) @ normals[k] == pytest.approx(0.0, abs=1e-15)
        assert (np.array([0.0, 0.0, 0.02]) - points[k]) @ normals[k] > 0
    assert normals[0].tolist() == [0.0, 0.0, 1.0] and points[0].tolist() == [0.0, 0.0, 0.0]


def test_the_distances_to_the_walls():
    # on the axis at height z: z to the bottom, the half width there times cos(lean) to each side
    lean = math.atan(F.slope)
    z = np.array([0.005, 0.03])
    x = np.column_stack([np.zeros(2), np.zeros(2), z])
    d = pm.wall_distances(x, F)
    assert d[:, 0] == pytest.approx(z, rel=1e-14)
    for k in range(1, 5):
        assert d[:, k] == pytest.approx((0.010 + F.slope * z) * math.cos(lean), rel=1e-12)
    # 3 mm off the axis towards +x: 3 mm cos(lean) nearer the +x side, as much farther from the -x side
    d2 = pm.wall_distances(np.array([[0.003, 0.0, 0.03]]), F)[0]
    assert d2[1] == pytest.approx(d[1, 1] - 0.003 * math.cos(lean), rel=1e-12)
    assert d2[2] == pytest.approx(d[1, 2] + 0.003 * math.cos(lean), rel=1e-12)
    assert d2[3] == pytest.approx(d[1, 3], rel=1e-12) and d2[4] == pytest.approx(d[1, 4], rel=1e-12)


def test_the_packing_check_on_hand_placed_spheres():
    r = 0.002
    lean = math.cos(math.atan(F.slope))
    ok, rep = pm.check_packing(np.array([[0.0, 0.0, 0.01], [0.0045, 0.0, 0.01]]), r, F)
    assert ok and rep["max_pair_overlap_rel"] == 0.0
    assert rep["max_height_above_rim_mm"] == pytest.approx((0.012 - 0.045) * 1e3, rel=1e-12)
    # the wall overlap: the bottom sphere 2 % of r into the bottom
    ok, rep = pm.check_packing(np.array([[0.0, 0.0, 0.98 * r]]), r, F)
    assert not ok and rep["max_wall_overlap_rel"] == pytest.approx(0.02, rel=1e-9)
    ok, rep = pm.check_packing(np.array([[0.0, 0.0, 0.995 * r]]), r, F)
    assert ok and rep["max_wall_overlap_rel"] == pytest.approx(0.005, rel=1e-9)
    # into the +x side by 2 % (its centre 0.98 r from the side at height 0.02)
    x_side = (0.010 + F.slope * 0.02) - 0.98 * r / lean
    ok, rep = pm.check_packing(np.array([[x_side, 0.0, 0.02]]), r, F)
    assert not ok and rep["max_wall_overlap_rel"] == pytest.approx(0.02, rel=1e-6)
    # two spheres 2 % of the smaller radius into each other (radii 2 and 3 mm)
    ok, rep = pm.check_packing(np.array([[0.0, 0.0, 0.01], [0.0, 0.00496, 0.01]]), np.array([0.002, 0.003]), F)
    assert not ok and rep["max_pair_overlap_rel"] == pytest.approx(0.02, rel=1e-9)
    # above the rim: 0.5 % of r is allowed, 2 % is not
    for above, fine in ((0.005 * r, True), (0.02 * r, False)):
        ok, rep = pm.check_packing(np.array([[0.0, 0.0, 0.045 - r + above]]), r, F)
        assert ok is fine and rep["max_height_above_rim_mm"] == pytest.approx(above * 1e3, rel=1e-6)


def test_the_particle_density():
    n, r = 150, 0.003
    assert pm.particle_density(n, r, 0.015) == pytest.approx(0.015 / (n * 4 / 3 * math.pi * r ** 3), rel=1e-14)
    assert pm.particle_density(n, r, 0.015, use_bulk_density=True) == pytest.approx(0.015 / F.volume, rel=1e-14)
    other = pm.Frustum(0.05, 0.03, 0.06)
    assert pm.particle_density(n, r, 0.02, other, True) == pytest.approx(0.02 / other.volume, rel=1e-14)
    for bad in (0.0, -0.01, math.nan):
        with pytest.raises(ScenarioError) as exc:
            pm.particle_density(n, r, bad)
        assert str(exc.value) == f"pot: mass must be positive, got {bad!r} kg"


def test_bonds_form_below_twice_the_bond_radius():
    # spheres of 1 mm in a row 2.0 and 2.5 mm apart: pairs at 2.0, 2.5 and 4.5 mm
    x = np.array([[0.0, 0.0, 0.0], [0.002, 0.0, 0.0], [0.0045, 0.0, 0.0]])
    assert pm.count_bonds(x, 0.001, 0.00099) == 0
    assert pm.count_bonds(x, 0.001, 0.00101) == 1
    assert pm.count_bonds(x, 0.001, 0.00126) == 2
    assert pm.count_bonds(x, 0.001, 0.00226) == 3
    assert pm.count_bonds(x, 0.001, 0.00226, formation_distance=0.0021) == 1
    assert pm.count_bonds(x[:1], 0.001, 0.01) == 0
    rows = pm.bond_count_table(x, 0.001, [1.01, 1.26])
    assert rows == [{"bond_radius_mm": 1.01, "formation_distance_mm": 2.02, "n_bonds": 1, "bonds_per_particle": 1 / 3},
                    {"bond_radius_mm": 1.26, "formation_distance_mm": 2.52, "n_bonds": 2, "bonds_per_particle": 2 / 3}]
    scaled = pm.bond_count_table(x, 0.001, [1.0], scale=1.26)
    assert scaled == [{"bond_radius_mm": 1.0, "formation_distance_mm": pytest.approx(2.52), "n_bonds": 2,
                       "bonds_per_particle": 2 / 3, "bond_radius_used_mm": 1.26}]
    default = pm.bond_count_table(x, 0.001)
    assert [r["bond_radius_mm"] for r in default] == [round(1.56 + 0.13 * k, 3) for k in range(9)]


def test_the_count_and_the_radius_that_fill_a_pot():
    assert pm.sphere_volume(0.002) == pytest.approx(4 / 3 * math.pi * 8e-9, rel=1e-14)
    fraction = 2587 * 4 / 3 * math.pi * 1.3e-3 ** 3 / F.volume
    assert pm.PAPER_SOLID_FRACTION == pytest.approx(fraction, rel=1e-14) and 0.56 < fraction < 0.57
    assert pm.particle_count(1.3e-3) == 2587
    assert pm.particle_count(2.6e-3) == round(2587 / 8)
    assert pm.particle_count(2.6e-3, solid_fraction=0.5) == round(0.5 * F.volume / (4 / 3 * math.pi * 2.6e-3 ** 3))
    assert pm.particle_count(0.1) == 1
    big = pm.Frustum(0.08, 0.04, 0.09)
    assert pm.particle_count(1.3e-3, big) == round(fraction * big.volume / (4 / 3 * math.pi * 1.3e-3 ** 3))
    assert pm.default_radius(2587) == 1.3e-3
    assert pm.default_radius(2587, frustum=big) == pytest.approx((0.5 * big.volume * 3 / (4 * math.pi * 2587)) ** (1 / 3),
                                                                 rel=1e-14)
    assert pm.default_radius(100, solid_fraction=0.4) == pytest.approx((0.4 * F.volume * 3 / (4 * math.pi * 100)) ** (1 / 3),
                                                                       rel=1e-14)


def test_the_frustum_from_properties():
    f = pm.frustum_from_properties({"top_side_m": "0.05", "bottom_side_m": 0.025, "height_m": 0.06})
    assert (f.top_side, f.bottom_side, f.height) == (0.05, 0.025, 0.06)
    with pytest.raises(ScenarioError) as exc:
        pm.frustum_from_properties({"top_side_m": 0.05, "height_m": 0.06})
    assert str(exc.value) == ("pot: properties.json's pot entry lacks its geometry (top_side_m, bottom_side_m, "
                              "height_m): 'bottom_side_m'")
    with pytest.raises(ScenarioError, match="lacks its geometry"):
        pm.frustum_from_properties({"top_side_m": "wide", "bottom_side_m": 0.025, "height_m": 0.06})


def test_the_pot_files_round_trip(tmp_path):
    x = np.array([[0.001, -0.002, 0.0035], [1.0 / 3.0, 0.0, 0.01]])
    text = pm.particles_csv_text(x, 0.0013)
    assert text == ("x,y,z,radius,material,vx,vy,vz,wx,wy,wz\n"
                    "0.001,-0.002,0.0035,0.0013,pot,0,0,0,0,0,0\n"
                    "0.333333333333,0,0.01,0.0013,pot,0,0,0,0,0,0\n")
    out = tmp_path / "new" / "pot"
    pm.write_pot(out, x, {"n_particles": 2}, 0.0013)
    assert (out / "particles.csv").read_text() == text
    info = json.loads((out / "pot.json").read_text())
    assert info == {"n_particles": 2, "particles_sha256": hashlib.sha256(text.encode()).hexdigest()}
    assert (out / "pot.json").read_text().endswith("}\n") and "\n  \"n_particles\": 2" in (out / "pot.json").read_text()
    x2, r2, info2 = pm.read_pot(out)
    assert r2 == 0.0013 and info2 == info
    np.testing.assert_allclose(x2, x, rtol=1e-11)
    one = tmp_path / "one"
    pm.write_pot(one, x[:1], {}, 0.002)
    x1, r1, _ = pm.read_pot(one)
    assert x1.shape == (1, 3) and r1 == 0.002
    with pytest.raises(ScenarioError) as exc:
        pm.read_pot(tmp_path / "nowhere")
    assert str(exc.value).startswith(f"{tmp_path / 'nowhere'}: not a pot folder (particles.csv and pot.json): ")


def test_the_bond_table_file(tmp_path):
    rows = [{"bond_radius_mm": 1.56, "formation_distance_mm": 3.12, "n_bonds": 42027, "bonds_per_particle": 16.24555},
            {"bond_radius_mm": 2.6, "formation_distance_mm": 5.2, "n_bonds": 3, "bonds_per_particle": 1 / 3}]
    pm.write_bond_table(tmp_path / "b.csv", rows)
    assert (tmp_path / "b.csv").read_text() == ("bond_radius_mm,formation_distance_mm,n_bonds,bonds_per_particle\n"
                                                "1.56,3.12,42027,16.25\n2.6,5.2,3,0.3333\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.csv"]
    pm.write_bond_table(tmp_path / "c.csv", rows, plot=tmp_path / "c.png")
    assert (tmp_path / "c.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_a_sphere_exactly_at_the_allowed_height_above_the_rim_passes():
    # dyadic numbers, so that the height above the rim is the allowance to the bit: 0.125 = tol r
    f = pm.Frustum(top_side=16.0, bottom_side=8.0, height=4.0)
    ok, rep = pm.check_packing(np.array([[0.0, 0.0, 3.625]]), 0.5, f, tol=0.25)
    assert ok and rep["max_height_above_rim_mm"] == 125.0
    ok, _ = pm.check_packing(np.array([[0.0, 0.0, 3.625 + 2 ** -20]]), 0.5, f, tol=0.25)
    assert not ok
