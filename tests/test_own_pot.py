"""A pot of another size is simulated in its own shape: the DEM pot takes its frustum from the user's
pots.csv (through properties.json), is filled at the paper's solid fraction, and the worked example
(examples/own_pot: a made-up 50/25/56 mm pot, its own sheets, another X9 range) runs end to end."""
import json
import math

import numpy as np
import pandas as pd
import pytest

from potcal import dem_stage, stages
from potcal.model.pot import (PAPER_SOLID_FRACTION, Frustum, particle_count, read_pot, sphere_volume,
                              wall_distances)
from support import ROOT, copy_project, snakemake

OWN = ROOT / "examples" / "own_pot"


def test_sphere_count_follows_the_geometry_at_the_papers_solid_fraction():
    paper = Frustum()
    # the paper's numbers, not ours: 2587 spheres of 1.3 mm in the 40/20/45 mm frustum of 42 cm^3
    assert paper.volume == pytest.approx(42.0e-6, rel=1e-12)
    assert PAPER_SOLID_FRACTION == pytest.approx(2587 * 4 / 3 * math.pi * 1.3e-3 ** 3 / 42.0e-6, rel=1e-12)
    assert particle_count(1.3e-3, paper) == 2587
    big = Frustum(0.050, 0.025, 0.056)
    v = 0.056 / 3 * (0.025 ** 2 + 0.050 ** 2 + 0.025 * 0.050)
    assert particle_count(1.3e-3, big) == round(PAPER_SOLID_FRACTION * v / sphere_volume(1.3e-3)) == 5030


def test_the_dem_pot_is_packed_in_the_measured_pots_shape(tmp_path):
    stages.properties(OWN / "raw", tmp_path / "props", target_specimen="pot", target_drop_height_mm=350,
                      confidence=0.95)
    props = json.loads((tmp_path / "props" / "properties.json").read_text())
    assert (props["pot"]["top_side_mm"], props["pot"]["bottom_side_mm"], props["pot"]["height_mm"]) == (50, 25, 56)
    # coarse, so that it packs in seconds: 150 spheres, their radius filling this pot at 0.50 (default_radius)
    settings = {"n_particles": 150, "particle_radius_mm": None}
    dem_stage.pack(1, tmp_path / "props" / "properties.json", settings, tmp_path / "pot")
    x, r, info = read_pot(tmp_path / "pot")
    big = Frustum(0.050, 0.025, 0.056)
    assert info["frustum"] == {"top_side_mm": 50.0, "bottom_side_mm": 25.0, "height_mm": 56.0,
                               "volume_cm3": pytest.approx(big.volume * 1e6)}
    assert len(x) == 150
    assert 150 * sphere_volume(r) == pytest.approx(0.50 * big.volume, rel=1e-12)
    assert info["mass_kg"] == pytest.approx(props["pot"]["mass_kg"])
    assert (wall_distances(x, big) >= r * (1 - 0.011)).all()         # inside its own pot
    outside_paper = wall_distances(x, Frustum())[:, 1:] < r * (1 - 0.011)   # through the paper pot's sides
    assert outside_paper.any(axis=1).sum() >= 10                     # ... which the paper's could not hold
    assert np.max(x[:, 2]) + r > 0.045                               # filled above the paper's rim


@pytest.mark.slow
def test_own_pot_end_to_end_at_the_quick_resolution(tmp_path):
    work = copy_project(tmp_path / "p")
    out = tmp_path / "out"
    res = snakemake(work, "--configfile", "config/quick.yaml", "examples/own_pot/config.yaml",
                    str(ROOT / "tests" / "configs" / "no_edem.yaml"), "--config", f"results_dir={out}", timeout=1500)
    assert res.returncode == 0, (res.stdout + res.stderr)[-5000:]
    pot = json.loads(next((out / "dem" / "packings").glob("*/seed1/pot.json")).read_text())
    assert pot["frustum"]["top_side_mm"] == 50.0 and pot["frustum"]["height_mm"] == 56.0
    pb = pd.read_csv(out / "dem" / "designs" / "pb_design.csv")
    assert sorted(set(pb["X9"].round(9))) == [0.4, 1.6]              # the example's range, not the paper's
    val = pd.read_csv(out / "dem" / "tables" / "validation.csv")
    assert len(val) > 0
    assert (out / "dem" / "report.html").exists()
