"""Planted in the DEM (issue 36, item 6), on a coarse pot: the "measured" forces are DEM drops of a pot with an
effect switched on (a physical one in the engine, a measurement one through the virtual sensor on its stored
plate contacts), with noise at the sheets' standard error; the calibrated model is the pot without it,
recalibrated to the planted pot's force and rebound at the calibration height. The stage, run blind on that
(its design dropped on the calibrated model), must name what was planted, and name nothing when the
"measured" pot is the model itself on another packing.

Two effects are planted as a plate limit with a slow scan: both act on every height. Not planted together: a
plate limit with sensel saturation (0.1 and 0.12 MPa): a plate that yields at 0.1 MPa keeps the pressure under
each sensel below 0.12 MPa, so the saturation hardly reads."""
import math

import numpy as np
import pytest

from potcal.discrepancy import dem_candidates as dc
from potcal.model.drop import PAPER_OPTIMUM
from potcal.model.pot import build_pot

pytestmark = pytest.mark.slow

HEIGHTS = [50.0, 150.0, 250.0, 350.0]
CAL = 3
SE = 0.02                      # the measured means' standard error of ln F
SETTINGS = {"rayleigh_fraction": 0.05, "start_gap_mm": 0.5, "scale_bond_radius": True, "peak_force": "instantaneous",
            "bond_formation_distance_mm": None, "bond_count": None, "contact_while_bonded": True,
            "rolling_friction_torque": "capped"}
PARAMS = dict(PAPER_OPTIMUM, bond_unloading_stiffness_ratio=8.0)
CANDS = (dc.BY_NAME["plate_yield_pressure"], dc.BY_NAME["rate_dependent_damping"], dc.BY_NAME["sensor_scan_rate"])


@pytest.fixture(scope="module")
def pots(tmp_path_factory):
    root = tmp_path_factory.mktemp("coarse")
    for seed in (1, 2):
        build_pot(root / f"seed{seed}", n_particles=300, seed=seed, bond_table=False)
    return {seed: str(root / f"seed{seed}") for seed in (1, 2)}


def _truth(pots, seed, physical=None, measurement=None):
    """The planted pot's drops: (force per height as the mat reads it, restitution at the calibration
    height).  A measurement effect reads the pot's stored plate contacts through the virtual sensor, their
    forces scaled as one (potcal.discrepancy.dem_candidates.scaled_contacts) so that the mat reads at the
    calibration height what the pot's force is there: on this coarse pot, whose force hardly depends on X9, a
    short pulse read at 25-100 Hz loses more of its peak than X9 can recalibrate."""
    return dc.planted_truth(PARAMS, SETTINGS, pots[seed], HEIGHTS, CAL, physical, measurement)


def _blind_stage(pots, y, e_target, se=SE, n_grid=3):
    """The stage as the workflow runs it, told only the measured forces and rebound: the model recalibrated to
    them at the calibration height, its design dropped, scored."""
    model = dc.Model(dict(PARAMS), SETTINGS, pots[1], HEIGHTS, HEIGHTS[CAL], float(y[CAL]), float(e_target))
    jac = dc.baseline_jacobian(model)
    calibrated, _, _, _ = dc.recalibrate(model, dict(PARAMS), jac)
    model = dc.Model(calibrated, SETTINGS, pots[1], HEIGHTS, HEIGHTS[CAL], float(y[CAL]), float(e_target))
    base, contacts = [], {}
    for h in HEIGHTS:
        f, _, c, _ = dc._drop(model, calibrated, h)
        base.append(f)
        contacts[h] = c
    s = np.full(len(HEIGHTS), se)
    d = dc.design_and_score(model, contacts, y, s, CAL, np.log(base), CANDS, n_grid=n_grid, n_grid_measurement=17)
    return dc.name_cause(d["rows"], d["baseline"]), d["rows"]


NOISE = np.array([0.7, -0.5, 0.3, 0.0])     # in standard errors: one fixed draw, within the errors


def test_a_plate_limit_planted_in_the_dem_is_named(pots):
    """A pot whose contacts on the plate yield at 0.1 MPa (the calibrated model's plate is elastic). On the
    coarse pot the limit lifts the 50 mm force by about 5 % against the 350 mm one, and its effect is not
    monotonic in the limit: sheets with a 1 % standard error (about 30 trials per height at the paper's CV)
    and a five-point design."""
    cand = dc.BY_NAME["plate_yield_pressure"]
    f, e = _truth(pots, 1, physical=(cand, 0.1))
    verdict, rows = _blind_stage(pots, f * np.exp(0.01 * NOISE), e, se=0.01, n_grid=5)
    assert verdict["verdict"] == "named" and verdict["cause"] == "plate_yield_pressure", rows[:3]
    assert math.log(verdict["theta"] / 0.1) == pytest.approx(0.0, abs=math.log(2.0))


def test_nothing_planted_names_nothing(pots):
    """The "measured" pot is the model itself on another packing: no cause is named."""
    f, e = _truth(pots, 2)
    verdict, rows = _blind_stage(pots, f * np.exp(SE * NOISE), e)
    assert verdict["verdict"] != "named", rows[:3]




@pytest.mark.parametrize("plate_MPa", [0.1, float(np.nextafter(0.1, 1.0))], ids=["0.1", "0.1+ulp"])
def test_two_effects_planted_in_the_dem_are_both_named(pots, plate_MPa):
    """A plate limit at 0.1 MPa in the engine and the mat scanning every 20 ms (50 Hz), read off the planted
    pot's own plate contacts. The stage scores the pair on its joint design (the scan read off each plate
    design point's own drops) and names it, the limit within a factor 2 and the scan within 25 % of what was
    planted, with more than 2 ln 100 over either alone. The planted limit moved by one ulp names the same
    (round-off does not decide it). At the sheets' own standard error (2.5 %)."""
    plate, scan = dc.BY_NAME["plate_yield_pressure"], dc.BY_NAME["sensor_scan_rate"]
    f, e = _truth(pots, 1, physical=(plate, plate_MPa), measurement=(scan, 20.0))
    verdict, rows = _blind_stage(pots, f * np.exp(0.025 * NOISE), e, se=0.025, n_grid=5)
    assert verdict["verdict"] == "named" and verdict["cause"] == f"{plate.name}+{scan.name}", rows[:3]
    limit, interval = verdict["theta"]
    assert math.log(limit / 0.1) == pytest.approx(0.0, abs=math.log(2.0))
    assert math.log(interval / 20.0) == pytest.approx(0.0, abs=math.log(1.25))
    # each alone is far worse: the second parameter earns its penalty
    alone = {r["candidate"]: r["evidence_nats"] for r in rows if r["kind"] != "pair"}
    assert verdict["evidence_nats"] - max(alone[plate.name], alone[scan.name]) > 2 * math.log(100.0)


_EXTENSION = """
import json, sys
from potcal.discrepancy import dem_candidates as dc
from potcal.model.drop import PAPER_OPTIMUM
settings, pots = json.loads(sys.argv[1]), json.loads(sys.argv[2])
params = dict(PAPER_OPTIMUM, bond_unloading_stiffness_ratio=8.0)
model = dc.Model(params, settings, pots["1"], [250.0, 350.0], 350.0, 2.0, 0.3)
with dc._mapper(2) as mapper:
    jac = dc.baseline_jacobian(model, mapper)
cand = dc.BY_NAME["plate_yield_pressure"]
both = dc.extended_model(model, cand, 0.1, jac, {1: pots["1"], 2: pots["2"]}, {}, workers=2)
one = dc.extended_model(model, cand, 0.1, jac, {1: pots["1"], 2: pots["2"]}, {}, workers=1)
print(json.dumps([both["force_N"], one["force_N"], both["X9"], one["X9"]]))
"""


def test_the_extension_of_a_physical_candidate_runs_in_workers(pots):
    """The stage's process, which drops nothing itself: the extension's recalibration and reruns on two packings
    in two workers (a drop in the stage's own process would start the engine's OpenMP threads, and the workers
    forked after it are killed: the pool breaks), with the numbers of the same drops one at a time. In a fresh
    process, as the workflow's rule runs it (this test process has dropped pots already)."""
    import json
    import subprocess
    import sys
    out = subprocess.run([sys.executable, "-c", _EXTENSION, json.dumps(SETTINGS), json.dumps({str(k): v for k, v in pots.items()})],
                         capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-2000:]
    both, one, x9_both, x9_one = json.loads(out.stdout.strip().splitlines()[-1])
    assert both == one and x9_both == x9_one
    assert set(both) == {"1", "2"} and set(both["2"]) == {"250", "350"}
