"""Every scenario shipped under examples/ runs from the command line."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[2] / "examples").glob("*.yaml"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(path, tmp_path):
    r = subprocess.run([sys.executable, "-m", "dem", "run", str(path), "-o", str(tmp_path)],
                       capture_output=True, text=True, env={"NUMBA_NUM_THREADS": "1", "PATH": ""})
    assert r.returncode == 0, r.stderr
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["steps"] > 0 and (tmp_path / "history.csv").stat().st_size > 0


def test_sphere_on_plate_example_matches_hertz(tmp_path):
    from dem import run_scenario
    from dem.materials import effective_youngs_modulus, hertz_impact, sphere_mass

    res = run_scenario(EXAMPLES[[p.stem for p in EXAMPLES].index("sphere_on_plate")])
    e_star = effective_youngs_modulus(7.0e10, 0.33, 7.0e12, 0.33)
    _, force, _ = hertz_impact(e_star, 0.1, float(sphere_mass(0.1, 2699.0)), 0.2)
    assert res.summary["peak_force"]["plate"]["peak_normal_force"] == pytest.approx(force, rel=0.01)
