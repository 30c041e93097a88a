"""The packing fits by construction: every seed, the radius perturbed by one ulp, the confined press.

A deposit filled at the edge of what fits springs back above the rim by chance (round-off decides;
issue 14: seeds 2 and 3 of the paper's pot failed on another machine).  The protocol ends with a press
that keeps the lid at the rim when the free press cycles do not fit, so no seed can fail.  Each packing
is checked here independently of ``check_packing``: every centre at least 0.99 R inside each plane, every
top below the rim + 1 % R, no pair closer than 2 R (1 - 1 %).
"""
import math

import numpy as np
import pytest

from dem.errors import ScenarioError
from potcal.model.pot import PAPER_N_PARTICLES, PAPER_RADIUS, Frustum, default_radius, pack_pot, wall_distances

COARSE = 300                      # the quick configuration's pot (config/quick.yaml)


def assert_fits(x, r):
    f = Frustum()
    assert np.all(wall_distances(x, f) >= 0.99 * r)
    assert np.max(x[:, 2]) + r <= f.height + 0.01 * r
    d2 = np.sum((x[:, None, :] - x[None, :, :]) ** 2, axis=2) + np.eye(len(x)) * 1.0
    assert math.sqrt(np.min(d2)) > 2 * r * (1 - 0.01)


R0 = default_radius(COARSE)
RADII = {"-1ulp": float(np.nextafter(R0, 0.0)), "nominal": R0, "+1ulp": float(np.nextafter(R0, 1.0))}
# 20 seeds at the nominal radius, and the first 10 of them one ulp either side (40 packings, ~3 s each); the
# default run packs seeds 0-9 at the nominal radius and 0-4 one ulp either side, -m slow the other 20
CASES = [pytest.param(seed, name, id=f"seed{seed}-{name}",
                      marks=() if seed < (10 if name == "nominal" else 5) else pytest.mark.slow)
         for seed in range(20) for name in RADII if name == "nominal" or seed < 10]


@pytest.mark.parametrize("seed, radius_name", CASES)
def test_coarse_pot_packs_for_every_seed_and_ulp(seed, radius_name):
    radius = RADII[radius_name]
    x, info = pack_pot(COARSE, radius, seed)
    assert_fits(x, radius)
    assert len(x) == COARSE and info["press_cycles"] >= 3
    # the confined press comes only after the free cycles, and is recorded
    assert info["lid_kept"] == (info["press_cycles"] == 6)


def test_confined_press_fits_and_is_recorded():
    """max_cycles=0: the only press keeps the lid at the rim (what a deposit that never fits gets)."""
    x, info = pack_pot(COARSE, R0, seed=0, min_cycles=1, max_cycles=0)
    assert_fits(x, R0)
    assert info["lid_kept"] and info["press_cycles"] == 1 and "lid kept at the rim" in info["method"]
    free, info_free = pack_pot(COARSE, R0, seed=0, min_cycles=1, max_cycles=1)
    assert not info_free["lid_kept"]
    assert np.max(np.abs(free - x)) > 1e-6     # the lid changed the end state: the path was taken


def test_overfull_pot_is_refused_with_a_message():
    """A pot too full to be pressed to the rim (solid fraction 0.57 for 300 coarse spheres; 0.59 blows
    up the press) is refused as not fitting, not as a crash."""
    for fraction in (0.57, 0.59):
        with pytest.raises(ScenarioError, match="do not fit the frustum"):
            pack_pot(COARSE, default_radius(COARSE, fraction), seed=0)


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(10))
def test_paper_pot_packs_for_every_seed(seed):
    """The paper's pot (solid fraction 0.567), with the radius as the workflow computes it (1.3 * 1e-3,
    one ulp above 1.3e-3): about 30 s a seed."""
    radius = 1.3 * 1e-3
    assert radius == np.nextafter(PAPER_RADIUS, 1.0)
    x, info = pack_pot(PAPER_N_PARTICLES, radius, seed)
    assert_fits(x, radius)
