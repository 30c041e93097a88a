"""Pot packing: geometry, validity (inside, overlaps), reproducibility, mass, bond counts, bad input."""
import json
import math

import numpy as np
import pytest

from dem.errors import ScenarioError
from potcal.model.pot import (Frustum, POT_MASS, bond_count_table, build_pot, check_packing, count_bonds,
                     default_radius, pack_pot, particle_density, wall_distances)
from pot_helpers import small_pot


def test_frustum_is_table_1():
    f = Frustum()
    assert f.volume == pytest.approx(42.0e-6, rel=1e-12)      # 42 cm^3 (Table 1)
    assert f.volume_below(f.height) == pytest.approx(f.volume, rel=1e-12)
    # points on the rim and the bottom edges lie on the planes; the axis is inside
    corners = np.array([[0.02, 0.0, 0.045], [-0.02, 0.0, 0.045], [0.0, 0.02, 0.045], [0.0, -0.01, 0.0],
                        [0.01, 0.0, 0.0]])
    d = wall_distances(corners, f)
    assert np.min(np.abs(d), axis=1) == pytest.approx(np.zeros(5), abs=1e-15)
    assert np.all(wall_distances(np.array([[0, 0, 0.02]]), f) > 0)


def test_packing_is_valid_and_reproducible(tmp_path_factory):
    d, (x, r, info) = small_pot(tmp_path_factory)
    ok, rep = check_packing(x, r, Frustum())
    assert ok, rep
    # independently: distance of each sphere to each plane >= 0.99 R, below the rim, pair overlaps < 1 % R
    assert np.all(wall_distances(x, Frustum()) >= 0.99 * r)
    assert np.all(x[:, 2] + r <= 0.045 + 0.01 * r)
    dist = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2) + np.eye(len(x)) * 1e9
    assert np.min(dist) > 2 * r * (1 - 0.005)
    assert info["n_particles"] == len(x) == 150
    assert info["packing_fraction_of_pot"] == pytest.approx(150 * 4 / 3 * math.pi * r ** 3 / 42e-6, rel=1e-9)
    assert info["packing_fraction"] >= info["packing_fraction_of_pot"]
    assert 43.0 < info["fill_height_mm"] < 45.0 + 0.01 * r * 1e3
    r0 = default_radius(150)
    assert r == pytest.approx(r0, rel=1e-11)
    x2, _ = pack_pot(150, r0, seed=3)
    np.testing.assert_allclose(x2, x, rtol=0, atol=1e-13)   # same seed, same packing (CSV keeps 12 digits)
    x3, _ = pack_pot(150, r0, seed=4)
    assert np.max(np.abs(x3 - x)) > r                    # another seed, another packing


def test_mass_from_measured_mass_and_bulk_switch(tmp_path_factory):
    d, (x, r, info) = small_pot(tmp_path_factory)
    solid = len(x) * 4 / 3 * math.pi * r ** 3
    assert info["particle_density_kg_m3"] * solid == pytest.approx(POT_MASS, rel=1e-12)
    assert info["model_mass_kg"] == pytest.approx(0.015, rel=1e-9)
    bulk = particle_density(len(x), r, 0.015, use_bulk_density=True)
    assert bulk == pytest.approx(0.015 / 42e-6, rel=1e-12)       # 357 kg/m^3 (Table 1)
    assert bulk * solid == pytest.approx(0.015 * info["packing_fraction_of_pot"], rel=1e-9)
    with pytest.raises(ScenarioError, match="mass"):
        particle_density(10, r, 0.0)


def test_bond_counts_match_brute_force(tmp_path_factory):
    d, (x, r, info) = small_pot(tmp_path_factory)
    dist = np.linalg.norm(x[:, None, :] - x[None, :, :], axis=2)
    iu = np.triu_indices(len(x), 1)
    counts = []
    for rb in (1.0 * r, 1.3 * r, 1.6 * r, 2.0 * r):
        n = count_bonds(x, r, rb)
        assert n == int(np.count_nonzero(dist[iu] < 2 * rb))
        counts.append(n)
    assert counts == sorted(counts) and counts[0] < counts[-1]
    rows = bond_count_table(x, r, scale=r / 1.3e-3)
    assert [row["bond_radius_mm"] for row in rows][0] == 1.56 and rows[-1]["bond_radius_mm"] == 2.6
    assert [row["n_bonds"] for row in rows] == [row["n_bonds"] for row in info["bond_counts"]]
    csv = (tmp_path_factory.getbasetemp() / "pot-150-3" / "bond_counts.csv").read_text().splitlines()
    assert csv[0].startswith("bond_radius_mm,") and len(csv) == 10


def test_default_radius():
    assert default_radius(2587) == 1.3e-3
    r = default_radius(300)
    assert 300 * 4 / 3 * math.pi * r ** 3 == pytest.approx(0.50 * 42e-6, rel=1e-12)


@pytest.mark.parametrize("kw, match", [
    ({"n_particles": 20, "radius": 6e-3}, "does not fit"),
    ({"n_particles": 3000, "radius": 1.3e-3}, "do not fit"),
    ({"n_particles": 0}, "at least 1"),
])
def test_pot_that_does_not_fit_is_refused(tmp_path, kw, match):
    out = tmp_path / "pot"
    with pytest.raises(ScenarioError, match=match):
        build_pot(out, **kw)
    assert not (out / "particles.csv").exists() and not (out / "pot.json").exists()


def test_cli_writes_pot(tmp_path):
    from potcal.cli import main
    out = tmp_path / "p"
    assert main(["pot", "-o", str(out), "--n-particles", "100", "--seed", "2", "--mass-g", "12"]) == 0
    info = json.loads((out / "pot.json").read_text())
    assert info["n_particles"] == 100 and info["seed"] == 2 and info["mass_kg"] == pytest.approx(0.012)
    lines = (out / "particles.csv").read_text().splitlines()
    assert lines[0] == "x,y,z,radius,material,vx,vy,vz,wx,wy,wz" and len(lines) == 101
    assert main(["pot", "-o", str(tmp_path / "q"), "--n-particles", "5000", "--radius", "1.3"]) == 2
    assert not (tmp_path / "q" / "pot.json").exists()


def test_bonds_cli_table_and_plot(tmp_path_factory, tmp_path):
    from potcal.cli import main
    d, (x, r, info) = small_pot(tmp_path_factory)
    out, png = tmp_path / "b.csv", tmp_path / "b.png"
    # pot.json's table is that of the bond radii scaled to the coarse pot's spheres
    assert main(["bonds", "--pot", d, "-o", str(out), "--plot", str(png), "--scale-bond-radius"]) == 0
    rows = out.read_text().splitlines()[1:]
    assert [int(row.split(",")[2]) for row in rows] == [row["n_bonds"] for row in info["bond_counts"]]
    assert png.stat().st_size > 1000
    # by default, as the study's drops, the radii as given: on spheres of 3.2 mm, 1.56-2.6 mm discs bond no pair
    assert main(["bonds", "--pot", d, "-o", str(out)]) == 0
    assert [int(row.split(",")[2]) for row in out.read_text().splitlines()[1:]] == [0] * len(rows)


@pytest.mark.slow
def test_paper_pot_packs_validly(tmp_path):
    """The paper's pot: 2587 spheres of 1.3 mm, all inside, overlaps < 1 %, 15 g (about 20 s)."""
    info = build_pot(tmp_path / "pot", seed=0)
    x = np.loadtxt(tmp_path / "pot" / "particles.csv", delimiter=",", skiprows=1, usecols=(0, 1, 2))
    ok, rep = check_packing(x, 1.3e-3, Frustum())
    assert ok, rep
    assert len(x) == info["n_particles"] == 2587
    assert info["model_mass_kg"] == pytest.approx(0.015, rel=1e-9)
    assert info["packing_fraction_of_pot"] == pytest.approx(0.567, abs=0.001)
    n197 = count_bonds(x, 1.3e-3, 1.97e-3)
    assert 15000 < n197 < 20000      # 17 441 for seed 0 (docs/dem.md); the paper's EDEM: 42 027
