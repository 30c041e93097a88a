"""Round-off stands in for another machine: the quick study's screening responses under a one-ulp
perturbation of the sphere radius differ from the nominal ones no more than one packing seed differs
from another (issue 14).

A DEM drop is chaotic: a one-ulp change of an input changes the deposit and the impact beyond the last
bit, as another CPU's rounding would.  What the study may not do is depend on it more than on the
replicate seed, whose spread its statistics already carry (pure error).  Slow: three Plackett-Burman
stages of the quick pot (about 4 minutes).
"""
import math

import numpy as np
import pandas as pd
import pytest
import yaml

from potcal.model.pot import default_radius
from support import snakemake


def _pb_runs(tmp_path, name, dem):
    cfg = tmp_path / f"{name}.yaml"
    cfg.write_text(yaml.safe_dump({"results_dir": str(tmp_path / name), "dem": dem}))
    target = f"{tmp_path / name}/dem/responses/pb_runs.csv"
    res = snakemake(tmp_path, "--configfile", "config/quick.yaml", str(cfg), "--", target, timeout=1800)
    assert res.returncode == 0, res.stderr[-4000:]
    return pd.read_csv(target)


@pytest.mark.slow
def test_quick_screening_under_roundoff_within_seed_spread(tmp_path):
    from support import ROOT
    (tmp_path / "config").mkdir()
    (tmp_path / "config" / "quick.yaml").write_text((ROOT / "config" / "quick.yaml").read_text())
    r_nominal = default_radius(300)
    r_mm = float(np.nextafter(r_nominal * 1e3, math.inf))
    assert r_mm * 1e-3 != r_nominal and abs(r_mm * 1e-3 / r_nominal - 1) < 1e-15
    nominal = _pb_runs(tmp_path, "nominal", {"seeds": [1, 2]})
    perturbed = _pb_runs(tmp_path, "perturbed", {"seeds": [1], "particle_radius_mm": r_mm})
    f = nominal.pivot(index="run_id", columns="seed", values="impact_force_N")
    fp = perturbed.set_index("run_id")["impact_force_N"].reindex(f.index)
    assert len(f) == 12 and fp.notna().all()
    seed_rms = float(np.sqrt(np.mean((f[2] - f[1]) ** 2)))
    pert_rms = float(np.sqrt(np.mean((fp - f[1]) ** 2)))
    # two RMS of 12 differences from the same spread: their ratio exceeds 3 with p < 0.001 (F(12, 12))
    assert pert_rms <= 3.0 * seed_rms, (pert_rms, seed_rms)
    assert pert_rms > 0          # the perturbation reached the results (else the test says nothing)
    print(f"round-off RMS {pert_rms:.3g} N, seed-to-seed RMS {seed_rms:.3g} N")
