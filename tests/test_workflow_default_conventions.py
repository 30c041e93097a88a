"""The default study's model end to end on a coarse pot (slow, about 2.5 minutes on 2 cores).

quick.yaml keeps the touching-sphere conventions (its 300-sphere pot was never identified on Table 4), so
the quick study does not exercise the model that command 1 runs.  Here quick.yaml's coarse pot and one
seed take config/config.yaml's conventions instead (read from it, so the test follows the default): bonds
formed below one distance fitted to a bond count (the paper's bonds per sphere on the coarse pot), no Hertz
between bonded spheres, the bulk density, the save-grid peak, the hysteretic bonds with u fitted to the
measured rebound, the plate's limiting pressure at the pot's ultimate stress.  The whole DAG, the fits and
EDEM's published points included, must run, and every drop must have used those settings.
"""
import json

import pandas as pd
import pytest
import yaml

from support import DEM_CONVENTION_KEYS as CONVENTIONS, ROOT, copy_project, snakemake

PAPER_RADIUS_MM = 1.3


@pytest.mark.slow
def test_the_default_model_runs_the_whole_study_on_a_coarse_pot(tmp_path):
    default = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["dem"]
    quick = yaml.safe_load((ROOT / "config" / "quick.yaml").read_text())["dem"]
    assert any(quick.get(k) != default[k] for k in CONVENTIONS)   # else quick.yaml already covers this
    overlay = tmp_path / "default_conventions.yaml"
    # the paper's bonds per sphere (42 027 on 2 587 spheres) on the coarse pot
    bond_count = round(default["bond_count"] / 2587 * quick["n_particles"])
    overlay.write_text(yaml.safe_dump({"results_dir": "results_defaults",
                                       "dem": {**{k: default[k] for k in CONVENTIONS}, "bond_count": bond_count}}))
    work = copy_project(tmp_path / "p")
    res = snakemake(work, "--configfile", "config/quick.yaml", str(overlay), timeout=2400)
    assert res.returncode == 0, (res.stdout + res.stderr)[-5000:]
    out = work / "results_defaults" / "dem"

    # the packing: particle density from the bulk density (mass / pot volume)
    (pot_json,) = list((out / "packings").glob("*/seed1/pot.json"))
    pot = json.loads(pot_json.read_text())
    assert pot["density_basis"].startswith("bulk density")
    assert pot["particle_density_kg_m3"] == pytest.approx(pot["mass_kg"] / (pot["frustum"]["volume_cm3"] * 1e-6),
                                                          rel=1e-12)

    runs = pd.read_csv(out / "runs.csv")
    assert len(runs) > 30 and (runs.impact_force_N > 0).all()
    summaries = [json.loads((out / "runs" / r / "summary.json").read_text()) for r in runs.run_id]
    # the fits: the distance gives the bond count asked on the packing, u the measured rebound
    formation = json.loads((out / "fits" / "bond_formation.json").read_text())
    assert formation["mean_bonds"] == bond_count
    u_fit = json.loads((out / "fits" / "unloading_ratio.json").read_text())
    assert u_fit["converged"] and abs(u_fit["restitution_at_value"] / u_fit["target"]["restitution"] - 1) <= 0.005
    ultimate = [f for f in yaml.safe_load((ROOT / "config" / "config.yaml").read_text())["factors"]
                if f["name"] == "ultimate_stress"][0]
    for s in summaries:
        assert s["contact_while_bonded"] == default["contact_while_bonded"], s["run_id"]
        assert s["bond_formation_distance_mm"] == pytest.approx(formation["value"], rel=1e-12), s["run_id"]
        assert s["bond_unloading_stiffness_ratio"] == pytest.approx(u_fit["value"], rel=1e-12)
        assert s["fits"] == {"bond_formation_distance_mm": formation["value"],
                             "bond_unloading_stiffness_ratio": u_fit["value"]}
        assert s["yield_pressure_pot_steel_MPa"] == pytest.approx(0.5 * (ultimate["low"] + ultimate["high"]))
        assert s["rolling_torque"] == default["rolling_friction_torque"]
        assert s["impact_force_N"] == s["peak_force_stored_N"]     # the save-grid peak is the response
    # one formation distance: the same bonds at every bond radius X11 (the 2 R_B rule ties them to X11)
    pb = [s for s in summaries if s["stage"] == "pb"]
    assert len({s["parameters_paper_units"]["bond_radius_mm"] for s in pb}) == 2
    assert len({s["bonds_formed"] for s in pb}) == 1

    # EDEM's published points ran on the same model and were compared
    rep = pd.read_csv(out / "tables" / "edem_reproduction.csv")
    assert len(rep) == 35 and rep.ours_N.notna().all() and (rep.ours_N > 0).all()
    assert json.loads((out / "tables" / "edem_reproduction.json").read_text())["n_points"] == 35
    assert (out / "report.html").exists()
