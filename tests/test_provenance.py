"""Run records carry their provenance, and a record that cannot be reused is found (issue 14): edited,
truncated, a file of the run changed or missing, computed under another configuration or other code."""
import json

import pytest

from potcal import provenance as pv

FACTORS = [{"symbol": "X9", "name": "bond_stiffness", "unit": "MN/m3", "low": 0.2, "high": 1.2}]
DEM = {"seeds": [1], "n_particles": 300, "peak_force": "instantaneous"}


def fake_run(d, force=12.5):
    """A run folder as simulate_point leaves it (the files' content does not matter here)."""
    d.mkdir(parents=True)
    (d / "force_history.csv").write_text("t,plate_force\n0,0\n1e-5,%r\n" % force)
    (d / "plate_contacts.npz").write_bytes(b"npz bytes")
    (d / "final_particles.csv").write_text("x,y,z\n0,0,0\n")
    rec = {"run_id": d.name, "impact_force_N": force,
           "provenance": {"config_sha256": pv.config_sha256(FACTORS, DEM, 350), "code_sha256": "c0de"}}
    (d / "summary.json").write_text(json.dumps(rec, indent=2))
    return pv.seal(d)


def test_a_sealed_record_checks_clean(tmp_path):
    rec = fake_run(tmp_path / "pb01-aaaa-s1")
    assert set(rec["files_sha256"]) == {"force_history.csv", "plate_contacts.npz", "final_particles.csv"}
    assert pv.check_run(tmp_path / "pb01-aaaa-s1", pv.config_sha256(FACTORS, DEM, 350), "c0de") is None
    assert pv.config_sha256(FACTORS, DEM, 350) == pv.config_sha256(FACTORS, dict(DEM), 350.0)


@pytest.mark.parametrize("damage, reason", [
    (lambda d: (d / "summary.json").write_text((d / "summary.json").read_text()[:40]), "cannot be read"),
    (lambda d: (d / "summary.json").write_text((d / "summary.json").read_text().replace("12.5", "6.84")),
     "edited or damaged"),
    (lambda d: (d / "force_history.csv").write_text("t,plate_force\n0,0\n"), "force_history.csv was changed"),
    (lambda d: (d / "plate_contacts.npz").unlink(), "plate_contacts.npz is missing"),
    (lambda d: (d / "summary.json").write_text(json.dumps({"run_id": d.name, "impact_force_N": 1.0})),
     "no provenance"),
])
def test_damage_is_found(tmp_path, damage, reason):
    d = tmp_path / "pb01-aaaa-s1"
    fake_run(d)
    damage(d)
    assert reason in pv.check_run(d)


def test_another_configuration_or_code_is_stale(tmp_path):
    d = tmp_path / "pb01-aaaa-s1"
    fake_run(d)
    other = pv.config_sha256(FACTORS, dict(DEM, peak_force="stored"), 350)
    assert "another configuration" in pv.check_run(d, other, "c0de")
    assert "other code" in pv.check_run(d, pv.config_sha256(FACTORS, DEM, 350), "beef")


def test_code_hash_follows_the_engine_and_model_only(tmp_path):
    root = tmp_path / "repo"
    for rel in ("src/dem", "src/potcal/model"):
        (root / rel).mkdir(parents=True)
    (root / "src/dem/engine.py").write_text("x = 1\n")
    (root / "src/potcal/model/drop.py").write_text("y = 2\n")
    (root / "src/potcal/dem_stage.py").write_text("z = 3\n")
    (root / "src/potcal/report.py").write_text("r = 4\n")
    h0 = pv.code_sha256(root)
    (root / "src/potcal/report.py").write_text("r = 5\n")       # not run code: same hash
    (root / "README.md").write_text("docs\n")
    assert pv.code_sha256(root) == h0
    (root / "src/dem/engine.py").write_text("x = 1.0\n")
    assert pv.code_sha256(root) != h0
    (root / "src/dem/engine.py").write_text("x = 1\n")
    assert pv.code_sha256(root) == h0


def test_stale_runs_are_set_aside_and_the_rest_kept(tmp_path):
    runs = tmp_path / "runs"
    good, edited = runs / "pb01-aaaa-s1", runs / "pb02-bbbb-s1"
    fake_run(good)
    fake_run(edited)
    (edited / "summary.json").write_text((edited / "summary.json").read_text().replace("12.5", "1.0"))
    (runs / "pb03-cccc-s1").mkdir()                                  # not run yet: left to Snakemake
    (runs / ".tmp-drop-123").mkdir()
    stale = pv.stale_runs(runs, pv.config_sha256(FACTORS, DEM, 350), "c0de")
    assert list(stale) == [edited]
    msgs = pv.set_aside(stale, tmp_path / "stale_runs")
    assert not edited.exists() and good.exists() and len(msgs) == 1 and "pb02-bbbb-s1 is rerun" in msgs[0]
    kept = list((tmp_path / "stale_runs").iterdir())
    assert len(kept) == 1 and (kept[0] / "summary.json").exists()
    assert pv.stale_runs(tmp_path / "nowhere") == {}


def test_provenance_names_versions_and_code():
    p = pv.provenance(FACTORS, DEM, 350)
    assert len(p["code_sha256"]) == 64 and p["code_sha256"] == pv.code_sha256()
    assert {"numpy", "numba", "snakemake", "statsmodels", "pyDOE3", "python"} <= set(p["versions"])
    assert all(p["versions"][k] for k in ("numpy", "numba", "statsmodels", "pyDOE3"))
    assert p["engine_version"]


def test_outdate_dates_existing_files_back(tmp_path):
    a = tmp_path / "pb.csv"
    a.write_text("x\n")
    pv.outdate([a, tmp_path / "missing.csv"])
    assert a.stat().st_mtime == 0 and a.read_text() == "x\n"
