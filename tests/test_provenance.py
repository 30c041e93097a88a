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


ENGINE = '''"""The engine (a module docstring)."""
import math

GRAVITY = 9.81   # m/s2


class Plate:
    """A plate."""

    def force(self, overlap, stiffness):
        """Hertz."""
        # the contact law
        return stiffness * math.sqrt(overlap) + GRAVITY


def step(x, dt):
    total = x + dt * 2
    return total
'''


def code_tree(root, engine=ENGINE):
    """A small copy of the code a run's hash covers (never the real src)."""
    for rel in ("src/dem", "src/potcal/model"):
        (root / rel).mkdir(parents=True, exist_ok=True)
    (root / "src/dem/engine.py").write_text(engine)
    (root / "src/potcal/model/drop.py").write_text("def drop(h):\n    return 2 * h\n")
    (root / "src/potcal/dem_stage.py").write_text("z = 3\n")
    return pv.code_sha256(root)


@pytest.mark.parametrize("edit", [
    pytest.param(lambda s: s.replace("# the contact law", "# Hertz's law, see the README"), id="comment"),
    pytest.param(lambda s: s.replace("   # m/s2", ""), id="trailing comment removed"),
    pytest.param(lambda s: s.replace('"""Hertz."""', '"""Hertz contact, F = k sqrt(d)."""'), id="docstring"),
    pytest.param(lambda s: s.replace('"""The engine (a module docstring)."""', '"""Another."""'),
                 id="module docstring"),
    pytest.param(lambda s: s.replace('    """A plate."""\n', ""), id="class docstring removed"),
    pytest.param(lambda s: s.replace("x + dt * 2", "x  +  dt*2"), id="spaces"),
    pytest.param(lambda s: s.replace("stiffness * math.sqrt(overlap) + GRAVITY",
                                     "(stiffness * math.sqrt(overlap)\n                + GRAVITY)"),
                 id="line break in parentheses"),
    pytest.param(lambda s: s.replace("\n\n\ndef step", "\n\n\n\n\ndef step"), id="blank lines"),
])
def test_code_hash_ignores_comments_docstrings_and_formatting(tmp_path, edit):
    h0 = code_tree(tmp_path / "a")
    edited = edit(ENGINE)
    assert edited != ENGINE
    assert code_tree(tmp_path / "b", edited) == h0
    assert pv.code_bytes_sha256(tmp_path / "b") != pv.code_bytes_sha256(tmp_path / "a")


@pytest.mark.parametrize("edit", [
    pytest.param(lambda s: s.replace("9.81", "9.80665"), id="constant"),
    pytest.param(lambda s: s.replace("dt * 2", "dt * 3"), id="integer constant"),
    pytest.param(lambda s: s.replace("x + dt", "x - dt"), id="operator"),
    pytest.param(lambda s: s.replace("total", "result"), id="renamed variable"),
    pytest.param(lambda s: s.replace("return total", '"a string statement"\n    return total'),
                 id="a string that is no docstring"),
])
def test_code_hash_follows_what_computes(tmp_path, edit):
    h0 = code_tree(tmp_path / "a")
    edited = edit(ENGINE)
    assert edited != ENGINE
    assert code_tree(tmp_path / "b", edited) != h0


def test_code_hash_follows_an_added_or_moved_file(tmp_path):
    root = tmp_path / "a"
    h0 = code_tree(root)
    (root / "src/dem/walls.py").write_text("WALL = 1\n")
    h1 = pv.code_sha256(root)
    assert h1 != h0
    (root / "src/dem/walls.py").rename(root / "src/dem/plates.py")      # the same code in another file
    assert pv.code_sha256(root) not in (h0, h1)


def test_a_file_that_does_not_parse_is_hashed_by_its_bytes(tmp_path):
    root = tmp_path / "a"
    h0 = code_tree(root)
    broken = "def half_written(:\n    return 1  # a comment\n"
    (root / "src/dem/broken.py").write_text(broken)
    h1 = pv.code_sha256(root)
    assert len(h1) == 64 and h1 != h0
    (root / "src/dem/broken.py").write_text(broken.replace("a comment", "another comment"))   # bytes count
    assert pv.code_sha256(root) != h1
    (root / "src/dem/nul.py").write_bytes(b"x = 1\0\n")                  # null bytes: no parse either
    assert len(pv.code_sha256(root)) == 64
    assert pv.source_digest(b"x = 1  # c\n") == pv.source_digest(b"x=1\n")
    assert pv.source_digest(b"x = (\n") == b"bytes\0x = (\n"


def test_stale_runs_are_found_read_only_and_the_rest_kept(tmp_path):
    runs = tmp_path / "runs"
    good, edited = runs / "pb01-aaaa-s1", runs / "pb02-bbbb-s1"
    fake_run(good)
    fake_run(edited)
    (edited / "summary.json").write_text((edited / "summary.json").read_text().replace("12.5", "1.0"))
    (runs / "pb03-cccc-s1").mkdir()                                  # not run yet: left to Snakemake
    (runs / ".tmp-drop-123").mkdir()
    before = tree_state(tmp_path)
    stale = pv.stale_runs(runs, pv.config_sha256(FACTORS, DEM, 350), "c0de")
    assert list(stale) == [edited] and "edited or damaged" in stale[edited]
    assert tree_state(tmp_path) == before                            # found, not moved
    assert pv.stale_runs(tmp_path / "nowhere") == {}


def tree_state(root):
    """{relative path: (bytes, mtime_ns)} of every file under root, and the folders."""
    return {str(p.relative_to(root)): (p.read_bytes(), p.stat().st_mtime_ns) if p.is_file() else "dir"
            for p in sorted(root.rglob("*"))}


RUN = "pb02-0123abcd-s1"                           # a run id as layout.RUN_ID_PATTERN has them


def test_set_aside_moves_a_stale_run_and_leaves_a_marker(tmp_path):
    run_dir = tmp_path / "runs" / RUN
    rec = fake_run(run_dir)
    (run_dir / "vtk").mkdir()
    (run_dir / "vtk" / "frame0.vtu").write_text("frame\n")
    (run_dir / "summary.json").write_text((run_dir / "summary.json").read_text().replace("12.5", "1.0"))
    tag = pv.record_tag(run_dir)
    assert tag == rec["record_sha256"][:12]         # an edited record keeps its claimed hash: the tag
    into = tmp_path / "stale_runs"
    assert pv.unique_tag(into, RUN, tag) == tag and pv.set_aside_markers(into) == {}
    dest = into / f"{RUN}-{tag}"
    marker = pv.set_aside(run_dir, dest, tag, pv.config_sha256(FACTORS, DEM, 350), ("c0de", "other"))
    assert not run_dir.exists()
    assert sorted(marker["moved"]) == ["final_particles.csv", "force_history.csv", "plate_contacts.npz",
                                       "summary.json", "vtk"]
    assert marker["moved"][-1] == "summary.json"    # the record last: an interrupted move is found again
    assert "edited or damaged" in marker["reason"] and marker["source"] == str(run_dir)
    assert json.loads((dest / "set_aside.json").read_text()) == marker
    assert (dest / "vtk" / "frame0.vtu").read_text() == "frame\n" and "1.0" in (dest / "summary.json").read_text()
    assert pv.set_aside_markers(into) == {RUN: [str(dest / "set_aside.json")]}
    # the same record stale again (restored by hand, say): a new, deterministic tag
    assert pv.unique_tag(into, RUN, tag) == f"{tag}-2"
    (into / f"{RUN}-{tag}-2").mkdir()
    (into / f"{RUN}-{tag}-2" / "set_aside.json").write_text("{}")
    assert pv.unique_tag(into, RUN, tag) == f"{tag}-3"
    # folders of earlier versions (<run>-<unix time>, no marker) and strays are no markers
    (into / f"{RUN}-1712345678").mkdir()
    (into / f"{RUN}-1712345678" / "summary.json").write_text("{}")
    (into / "notes.txt").write_text("x")
    assert pv.set_aside_markers(into) == {RUN: [str(dest / "set_aside.json"),
                                                 str(into / f"{RUN}-{tag}-2" / "set_aside.json")]}


def test_a_truncated_record_is_tagged_by_its_bytes(tmp_path):
    import hashlib
    run_dir = tmp_path / "runs" / RUN
    fake_run(run_dir)
    (run_dir / "summary.json").write_text((run_dir / "summary.json").read_text()[:50])
    assert pv.record_tag(run_dir) == hashlib.sha256((run_dir / "summary.json").read_bytes()).hexdigest()[:12]
    dest = tmp_path / "stale_runs" / f"{RUN}-{pv.record_tag(run_dir)}"
    marker = pv.set_aside(run_dir, dest, pv.record_tag(run_dir))
    assert "cannot be read" in marker["reason"] and not run_dir.exists()


def test_set_aside_moves_nothing_that_is_not_the_stale_record(tmp_path):
    """A marker's job done again (its script edited) finds the rerun's record, or a reusable one, or none:
    it moves nothing and writes its marker."""
    run_dir = tmp_path / "runs" / RUN
    fake_run(run_dir)
    config = pv.config_sha256(FACTORS, DEM, 350)
    before = tree_state(run_dir)
    for tag, code in (("0123456789ab", "beef"), (pv.record_tag(run_dir), "c0de")):   # not its tag; current
        dest = tmp_path / "stale_runs" / f"{RUN}-{tag}"
        marker = pv.set_aside(run_dir, dest, tag, config, code)
        assert marker["moved"] == [] and marker["reason"] is None and "left in place" in marker["note"]
        assert tree_state(run_dir) == before and (dest / "set_aside.json").exists()
    marker = pv.set_aside(tmp_path / "runs" / "pb09-00000000-s1", tmp_path / "stale_runs" / "x", None, config)
    assert marker["moved"] == [] and marker["note"] == "no record to set aside"
    # other code: stale, moved
    dest = tmp_path / "stale_runs" / "y"
    marker = pv.set_aside(run_dir, dest, pv.record_tag(run_dir), config, "beef")
    assert "other code" in marker["reason"] and not run_dir.exists() and "note" not in marker
    fake_run(run_dir, force=13.0)                          # rerun; then the marker's job is done again
    before = tree_state(tmp_path)
    again = pv.set_aside(run_dir, dest, pv.record_tag(dest), config, "beef")   # the tag it was set aside under
    assert again["moved"] == [] and "set aside before is in this folder" in again["note"]
    after = tree_state(tmp_path)
    assert {k: v for k, v in after.items() if not k.endswith("y/set_aside.json")} == \
        {k: v for k, v in before.items() if not k.endswith("y/set_aside.json")}


def test_a_run_is_current_when_either_code_hash_matches(tmp_path):
    """Records hold the syntax-tree hash and the bytes hash; those written before hold the bytes hash as
    code_sha256: a record matching either current hash is reused."""
    d = tmp_path / RUN
    fake_run(d)                                            # code_sha256 "c0de", no code_bytes_sha256
    config = pv.config_sha256(FACTORS, DEM, 350)
    assert pv.check_run(d, config, ("ast-now", "c0de")) is None
    assert "other code" in pv.check_run(d, config, ("ast-now", "bytes-now"))
    rec = json.loads((d / "summary.json").read_text())
    rec.pop("record_sha256")
    rec["provenance"]["code_bytes_sha256"] = "bytes-now"
    (d / "summary.json").write_text(json.dumps(rec))
    pv.seal(d)
    assert pv.check_run(d, config, ("ast-now", "bytes-now")) is None
    assert "other code" in pv.check_run(d, config, ("ast-other", "bytes-other"))


def test_provenance_names_versions_and_code():
    p = pv.provenance(FACTORS, DEM, 350)
    assert len(p["code_sha256"]) == 64 and p["code_sha256"] == pv.code_sha256()
    assert p["code_bytes_sha256"] == pv.code_bytes_sha256() and pv.code_hashes() == (p["code_sha256"],
                                                                                       p["code_bytes_sha256"])
    assert {"numpy", "numba", "snakemake", "statsmodels", "pyDOE3", "python"} <= set(p["versions"])
    assert all(p["versions"][k] for k in ("numpy", "numba", "statsmodels", "pyDOE3"))
    assert p["engine_version"]


def test_a_record_copied_into_another_run_s_folder_is_stale(tmp_path):
    """A run's record names its run: another run's intact folder copied into place is redone (issue 39)."""
    import shutil
    d = tmp_path / "pb01-aaaa-s1"
    fake_run(d)
    other = tmp_path / "pb02-bbbb-s1"
    shutil.copytree(d, other)
    assert pv.check_run(d) is None
    assert "is run pb01-aaaa-s1's (copied into this folder)" in pv.check_run(other)


def test_a_run_whose_packing_or_fit_changed_is_stale(tmp_path):
    """The record holds the sha256 of its inputs (the packing's particles.csv, the fit records): a changed
    input makes the run stale; the same bytes keep it current."""
    packing = tmp_path / "particles.csv"
    packing.write_text("x,y,z,r\n0,0,0,1\n")
    d = tmp_path / "run"
    fake_run(d)
    rec = json.loads((d / "summary.json").read_text())
    rec["provenance"]["inputs_sha256"] = {"particles.csv": pv.file_sha256(packing)}
    (d / "summary.json").write_text(json.dumps(rec))
    pv.seal(d)
    assert pv.check_run(d, inputs={"particles.csv": packing}) is None
    packing.write_text("x,y,z,r\n0,0,0,1\n")          # the same bytes rewritten
    assert pv.check_run(d, inputs={"particles.csv": packing}) is None
    packing.write_text("x,y,z,r\n0,0,0,1.0000001\n")
    assert "particles.csv" in pv.check_run(d, inputs={"particles.csv": packing})
    assert pv.stale_runs(tmp_path, inputs_of=lambda run_id: {"particles.csv": packing}) != {}


def test_a_packing_changed_by_hand_is_refused(tmp_path):
    """pot.json records its particles.csv (sha256 and count): a truncated or edited packing is found."""
    import numpy as np
    from potcal.model.pot import write_pot
    x = np.random.default_rng(1).uniform(0, 0.01, (30, 3))
    write_pot(tmp_path, x, {"n_particles": 30}, 0.001)
    assert pv.check_packing(tmp_path) is None
    lines = (tmp_path / "particles.csv").read_text().splitlines(True)
    (tmp_path / "particles.csv").write_text("".join(lines[:11]))
    assert "not the file its pot.json records" in pv.check_packing(tmp_path)
    info = json.loads((tmp_path / "pot.json").read_text())
    del info["particles_sha256"]                       # a packing written before the hash: by its count
    (tmp_path / "pot.json").write_text(json.dumps(info))
    assert "10 spheres where its pot.json records 30" in pv.check_packing(tmp_path)
    (tmp_path / "particles.csv").write_text("".join(lines))
    assert pv.check_packing(tmp_path) is None


def test_an_edited_sealed_record_is_refused_by_the_gather(tmp_path):
    """A sealed record (a DEM run's, a replayed point's) edited by hand is refused by name where the
    responses are gathered, never used; an intact one is gathered."""
    import pandas as pd

    from potcal.dem_stage import gather
    d = tmp_path / "runs" / "pb01"
    d.mkdir(parents=True)
    (d / "summary.json").write_text(json.dumps({"run_id": "pb01", "impact_force_N": 6.5, "mode": "paper"}))
    pv.seal(d)
    design = tmp_path / "design.csv"
    pd.DataFrame({"run_id": ["pb01"]}).to_csv(design, index=False)
    gather(design, [d / "summary.json"], tmp_path / "r.csv", tmp_path / "o.csv")
    assert pd.read_csv(tmp_path / "o.csv").impact_force_N.tolist() == [6.5]
    rec = json.loads((d / "summary.json").read_text())
    rec["impact_force_N"] = 7.5
    (d / "summary.json").write_text(json.dumps(rec))
    assert not pv.record_seal_ok(rec)
    with pytest.raises(ValueError, match="pb01/summary.json: the record was edited"):
        gather(design, [d / "summary.json"], tmp_path / "r.csv", tmp_path / "o.csv")


def test_the_workflow_s_config_hash_is_the_run_s():
    """config_sha256_of(config) hashes what simulate_point passes a run: the factors, dem, the target height."""
    config = {"factors": FACTORS, "dem": DEM, "target": {"drop_height_mm": 350, "specimen": "pot"}, "other": 1}
    assert pv.config_sha256_of(config) == pv.config_sha256(FACTORS, DEM, 350)
    assert pv.config_sha256_of(dict(config, target={"drop_height_mm": 250})) != pv.config_sha256(FACTORS, DEM, 350)


def test_only_a_set_aside_folder_s_marker_is_listed(tmp_path):
    """A marker in a folder whose name is not <run>-<tag> (a user's own folder) is no run's."""
    good = tmp_path / "pb01-0a1b2c3d-s1-0123456789ab"
    junk = tmp_path / "my notes"
    for d in (good, junk):
        d.mkdir()
        (d / pv.MARKER).write_text("{}")
    (tmp_path / "pb02-0a1b2c3d-s1-0123456789ab").mkdir()          # no marker
    assert pv.set_aside_markers(tmp_path) == {"pb01-0a1b2c3d-s1": [f"{tmp_path}/{good.name}/{pv.MARKER}"]}


def test_a_git_checkout_is_described(tmp_path):
    """The record names the commit where the code is a git checkout (a checkout made here), and nothing where
    it is not one."""
    import re
    import subprocess
    git = ["git", "-C", str(tmp_path), "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run(git[:3] + ["init", "-q"], check=True)
    (tmp_path / "f.py").write_text("x = 1\n")
    subprocess.run(git + ["add", "f.py"], check=True)
    subprocess.run(git + ["commit", "-q", "-m", "c"], check=True)
    described = pv.git_describe(tmp_path)
    assert described is not None and re.fullmatch(r"[0-9a-f]{7,40}", described)
    (tmp_path / "f.py").write_text("x = 2\n")
    assert pv.git_describe(tmp_path).endswith("-dirty")
    assert pv.git_describe(tmp_path / "nowhere") is None
