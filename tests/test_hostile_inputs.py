"""What a hostile (or careless) user types must not cost them their data or their machine (issue 39): each
case is refused with one message naming the file, key or option and the value or limit, quickly, and
nothing outside the command's output folder changes (snapshots of the project, the inputs and the repo's
data folder before and after).

Covered here: the results folder against the inputs and the repository (item 2), ``potcal synthesize``'s
-o/--truth (item 2), bounded readers of config files, ``--config`` values and parameter files (item 4),
config numbers by YAML 1.2 and leading-zero integers (item 5), the emulator JSON checked at parse time
(item 5), messages instead of tracebacks (report_check, synthesize --seed, bonds --step-mm, pot
--height-mm) and ``--cores 0``.  The Snakemake-driven cases are dry runs refused while the workflow is
parsed (a few seconds each)."""
import copy
import hashlib
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from potcal import bounded_yaml, config_files, safe_paths, synthesize
from potcal.config import COMMAND_LINE_VALUE_MAX_CHARS, check_config, coerce_command_line_strings
from potcal.emulator_file import check_emulator_json
from potcal.errors import InputError
from support import ROOT, copy_project, snakemake

SCHEMA = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
CONFIG = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
REFERENCE_EMULATOR = ROOT / "data" / "emulator" / "reference.json"


def tree_state(root, skip=(".snakemake",)):
    """{relative path: (sha256, mtime in ns)} of every file under root ("dir" for a folder), leaving out
    Snakemake's own bookkeeping folder."""
    root = Path(root)
    out = {}
    for p in sorted(root.rglob("*")):
        rel = p.relative_to(root)
        if rel.parts[0] in skip:
            continue
        out[str(rel)] = (hashlib.sha256(p.read_bytes()).hexdigest(), p.stat().st_mtime_ns) if p.is_file() else "dir"
    return out


def flow_alias_bomb(levels=7, width=10):
    """A flow-style YAML list of a few hundred characters (one --config value) standing for width ** levels."""
    items = [f"&a0 [{', '.join(['1'] * width)}]"]
    items += [f"&a{i} [{', '.join([f'*a{i - 1}'] * width)}]" for i in range(1, levels)]
    return "[" + ", ".join(items) + "]"


def alias_bomb(levels=9, width=10, indent=""):
    """YAML text of a few hundred bytes that stands for width ** levels scalars."""
    lines = [f"{indent}a0: &a0 [{', '.join(['x'] * width)}]"]
    lines += [f"{indent}a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * width)}]" for i in range(1, levels)]
    return "\n".join(lines) + "\n"


@pytest.fixture(scope="module")
def project(tmp_path_factory):
    """One copy of the project for the dry runs (each writes only below its own results folder, if at all)."""
    return copy_project(tmp_path_factory.mktemp("hostile") / "p")


def dry_run(project, *args, timeout=120):
    """A dry run in ``project`` (its results under the test's folder); (result, its text, seconds)."""
    start = time.monotonic()
    res = snakemake(project, "-n", *args, timeout=timeout)
    return res, res.stdout + res.stderr, time.monotonic() - start


# ----------------------------------------------------------------------------- item 2: the results folder
@pytest.mark.parametrize("results, raw, paper, overlapped", [
    ("/", "data/raw", "data/raw/paper", "file system's root"),
    ("out", "out/properties", "data/raw/paper", "raw_dir"),           # the sheets inside the results
    ("data/raw/results", "data/raw", "data/raw/paper", "raw_dir"),    # the results inside the sheets
    ("sheets", "sheets", "data/raw/paper", "raw_dir"),
    ("tables", "data/raw", "tables/paper", "paper_dir"),
    (".", "/srv/nowhere/raw", "/srv/nowhere/paper", "the repository's src/ folder"),   # the repo itself
    ("src/out", "elsewhere/raw", "elsewhere/paper", "the repository's src/ folder"),
    ("workflow", "elsewhere/raw", "elsewhere/paper", "the repository's workflow/ folder"),
    ("config/out", "elsewhere/raw", "elsewhere/paper", "the repository's config/ folder"),
    ("tests", "elsewhere/raw", "elsewhere/paper", "the repository's tests/ folder"),
    (".git/out", "elsewhere/raw", "elsewhere/paper", "the repository's .git/ folder"),
    ("docs/x", "elsewhere/raw", "elsewhere/paper", "the repository's docs/ folder"),
    ("benchmarks", "elsewhere/raw", "elsewhere/paper", "the repository's benchmarks/ folder"),
    ("examples/x", "elsewhere/raw", "elsewhere/paper", "the repository's examples/ folder"),
])
def test_a_results_folder_over_an_input_or_the_repo_is_refused(tmp_path, monkeypatch, results, raw, paper,
                                                               overlapped):
    monkeypatch.chdir(tmp_path)
    cfg = dict(copy.deepcopy(CONFIG), results_dir=results, raw_dir=raw, paper_dir=paper)
    with pytest.raises(InputError) as err:
        check_config(cfg, base=tmp_path)
    assert err.value.key == "results_dir"
    assert overlapped in str(err.value) and f"got '{results}" in str(err.value), str(err.value)


def test_a_results_folder_reached_through_a_symlink_is_refused(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "data" / "raw").mkdir(parents=True)
    (tmp_path / "link").symlink_to(tmp_path / "data" / "raw")
    cfg = dict(copy.deepcopy(CONFIG), results_dir="link/results")
    with pytest.raises(InputError, match=r"config key 'results_dir'.*sits inside raw_dir"):
        check_config(cfg, base=tmp_path)


@pytest.mark.parametrize("results", ["results", "results_quick", "../elsewhere/out", "data_out"])
def test_a_results_folder_clear_of_the_inputs_is_accepted(tmp_path, monkeypatch, results):
    monkeypatch.chdir(tmp_path)
    check_config(dict(copy.deepcopy(CONFIG), results_dir=results), base=tmp_path)


def test_the_workflow_refuses_a_results_folder_over_the_sheets_and_keeps_them(project, tmp_path):
    """The issue's case: raw_dir pointing at the results' properties/ folder, which holds the user's
    sheets; refused while the workflow is parsed, naming the key and both paths; no sheet is touched."""
    sheets = tmp_path / "results" / "properties"
    sheets.mkdir(parents=True)
    for f in (ROOT / "data" / "raw").glob("*.csv"):
        (sheets / f.name).write_bytes(f.read_bytes())
    before, project_before = tree_state(tmp_path), tree_state(project)
    res, text, _ = dry_run(project, "--config", f"raw_dir={sheets}", f"results_dir={tmp_path / 'results'}")
    assert res.returncode != 0
    assert "config key 'results_dir': expected a results folder that neither is, contains nor sits inside " \
           f"raw_dir ({os.path.realpath(sheets)})" in text, text[-2000:]
    assert tree_state(tmp_path) == before and tree_state(project) == project_before


@pytest.mark.slow
def test_the_workflow_refuses_the_root_as_results_folder(project):
    project_before = tree_state(project)
    res, text, _ = dry_run(project, "--config", "results_dir=/")
    assert res.returncode != 0 and "config key 'results_dir': expected a results folder below the file system's " \
                                   "root (every result is written below it), got '/'" in text, text[-2000:]
    assert tree_state(project) == project_before


# ----------------------------------------------------------------------------- item 2: potcal synthesize
@pytest.fixture
def fake_repo(tmp_path, monkeypatch):
    """A stand-in for the repository (its data/raw holding sheets), so that no test can touch the real one."""
    repo = tmp_path / "repo"
    (repo / "data" / "raw").mkdir(parents=True)
    for f in (ROOT / "data" / "raw").glob("*.csv"):
        (repo / "data" / "raw" / f.name).write_bytes(f.read_bytes())
    monkeypatch.setattr(safe_paths, "REPO_ROOT", repo)
    return repo


def run_synthesize(capsys, *args):
    """``potcal synthesize ARGS`` in this process: (exit code, stderr)."""
    code = synthesize.main(["--effect", "none", "--seed", "1", *map(str, args)])
    return code, capsys.readouterr().err


def test_synthesize_never_writes_over_sheets_or_a_truth_it_did_not_write(tmp_path, fake_repo, capsys):
    out, truth = tmp_path / "planted", tmp_path / "truth.json"
    assert run_synthesize(capsys, "-o", out, "--truth", truth)[0] == 0
    state = tree_state(tmp_path)
    cases = [  # (arguments, what the message says)
        (("-o", out, "--truth", tmp_path / "t2.json"), f"option -o/--out: expected a new folder, or one without "
                                                       f"sheets (--force replaces them), got '{out} holds bounce.csv"),
        (("-o", tmp_path / "new", "--truth", truth), f"option --truth: expected a new file (--force replaces a "
                                                     f"truth file potcal synthesize wrote), got '{truth} exists'"),
        (("-o", tmp_path / "new", "--truth", tmp_path / "new" / "sub" / "t.json"),
         "option --truth: expected a file outside --out"),
        (("-o", tmp_path / "new", "--truth", fake_repo / "data" / "t.json"),
         "option --truth: expected a file outside the repository's data folder"),
        (("-o", fake_repo / "data" / "raw", "--truth", tmp_path / "t3.json", "--force"),
         "option -o/--out: expected a folder outside the repository's data folder"),
        (("-o", tmp_path / "new", "--truth", truth / "x"), f"option --truth: expected a path through folders (new "
                                                           f"or existing), got '{truth} is a file'"),
        (("-o", out / "pots.csv" / "sub", "--truth", tmp_path / "t4.json"), "option -o/--out: expected a path through"),
        (("-o", out, "--truth", truth, "--force", "--sheets", "pots"),
         "--force would keep bounce.csv, impacts.csv, tilt.csv of another data set"),
        (("-o", tmp_path / "new", "--truth", out / "pots.csv", "--force"), "option --truth"),
        (("-o", tmp_path / "new", "--truth", ROOT / "README.md", "--force"), "option --truth"),
    ]
    for args, message in cases:
        code, err = run_synthesize(capsys, *args)
        assert code == 2 and message in err, (args, err)
        assert err.count("\n") == 1                                     # one line
    assert tree_state(tmp_path) == state                                # nothing written, the fake repo included
    assert not (tmp_path / "new").exists()
    (out / "provenance.csv").write_text("trial,note\n")
    code, err = run_synthesize(capsys, "-o", out, "--truth", truth, "--force")
    assert code == 2 and "--force would keep provenance.csv of another data set" in err
    (out / "provenance.csv").unlink()
    old = (out / "pots.csv").read_bytes()
    assert run_synthesize(capsys, "-o", out, "--truth", truth, "--force", "--seed", "2")[0] == 0   # replaced
    assert (out / "pots.csv").read_bytes() != old and json.loads(truth.read_text())["seed"] == 2


@pytest.mark.parametrize("option, value, message", [
    ("--seed", "-1", "option --seed: expected a seed >= 0, got -1"),
    ("--trials-per-height", "100000000", "option --trials-per-height: expected at most 10000"),
    ("--rebounds-per-height", "100000000", "option --rebounds-per-height: expected at most 10000"),
])
def test_synthesize_refuses_what_numpy_or_memory_cannot_take(tmp_path, capsys, option, value, message):
    args = ["-o", tmp_path / "o", "--truth", tmp_path / "t.json", option, value]
    code = synthesize.main([*map(str, args)])
    assert code == 2 and message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


# ----------------------------------------------------------------------------- item 5: YAML 1.2 numbers
def test_config_files_read_numbers_by_yaml_1_2(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("dem:\n  rayleigh_fraction: 1e-2\n  plate: {shear_modulus_MPa: 7.0e4}\n  start_gap_mm: .5\n"
                 "target: {drop_height_mm: 3.5E+2}\nflag: yes\n")
    read = config_files.read_config_file(f)
    assert read["dem"] == {"rayleigh_fraction": 0.01, "plate": {"shear_modulus_MPa": 70000.0}, "start_gap_mm": 0.5}
    assert read["target"]["drop_height_mm"] == 350.0 and read["flag"] == "yes"     # true in YAML 1.1
    assert type(read) is dict and type(read["dem"]) is dict                        # plain objects


@pytest.mark.parametrize("text, key", [
    ("dem:\n  seeds: [1, 010]\n", "dem.seeds[1]"),
    ("dem:\n  seeds:\n    - 1\n    - -007\n", "dem.seeds[1]"),
    ("bootstrap: 0100\n", "bootstrap"),
])
def test_a_leading_zero_integer_in_a_config_file_is_refused(tmp_path, text, key):
    f = tmp_path / "c.yaml"
    f.write_text(text)
    with pytest.raises(InputError) as err:
        config_files.read_config_file(f)
    assert err.value.key == key and str(f) in str(err.value) and "leading zeros" in str(err.value)


def test_quoted_leading_zeros_stay_a_string_in_a_file(tmp_path):
    f = tmp_path / "c.yaml"
    f.write_text("results_dir: '010'\n")
    assert config_files.read_config_file(f) == {"results_dir": "010"}


def test_command_line_values_read_by_yaml_1_2_and_leading_zeros_refused():
    cfg = copy.deepcopy(CONFIG)
    cfg["dem"] = dict(cfg["dem"], **yaml.load("{rayleigh_fraction: 1e-2, start_gap_mm: 5.0e-1}", yaml.BaseLoader))
    coerce_command_line_strings(cfg, SCHEMA)
    assert cfg["dem"]["rayleigh_fraction"] == 0.01 and cfg["dem"]["start_gap_mm"] == 0.5
    cfg["dem"]["seeds"] = ["1", "010"]
    with pytest.raises(InputError) as err:
        coerce_command_line_strings(cfg, SCHEMA)
    assert err.value.key == "dem.seeds[1]" and "--config" in str(err.value) and "'010'" in str(err.value)


def test_the_merge_is_snakemakes(tmp_path):
    """config_as_yaml12 gives what Snakemake's own merge gives (values and key order) where YAML 1.1 and 1.2
    agree: the workflow's file, the --configfile ones in order, then --config."""
    from snakemake.utils import update_config
    files = [ROOT / "config" / "quick.yaml", ROOT / "tests" / "configs" / "no_edem.yaml"]
    command_line = {"results_dir": "elsewhere", "dem": {"seeds": ["1"]}}
    overrides = {}
    for f in files:
        update_config(overrides, yaml.safe_load(f.read_text()))
    update_config(overrides, copy.deepcopy(command_line))
    expected = copy.deepcopy(overrides)
    update_config(expected, yaml.safe_load((ROOT / "config" / "config.yaml").read_text()))
    update_config(expected, copy.deepcopy(overrides))
    got = config_files.config_as_yaml12(ROOT / "config" / "config.yaml", files, command_line, False, 2000)
    assert json.dumps(got) == json.dumps(expected)
    assert config_files.config_as_yaml12(ROOT / "config" / "config.yaml") == CONFIG
    replaced = config_files.config_as_yaml12(ROOT / "config" / "config.yaml", files[:1], None, True, 2000)
    assert replaced == yaml.safe_load(files[0].read_text())          # --replace-workflow-config


def test_the_workflow_reads_config_files_by_yaml_1_2(project, tmp_path):
    """A --configfile with 1e-2 and 5.0e-1 plans (Snakemake's YAML 1.1 reading made them strings, which the
    schema refused); one with 010 is refused naming the file and the key; nothing is written."""
    good, bad = tmp_path / "good.yaml", tmp_path / "bad.yaml"
    good.write_text(f"results_dir: {tmp_path / 'out'}\ndem:\n  rayleigh_fraction: 1e-2\n  start_gap_mm: 5.0e-1\n")
    bad.write_text(f"results_dir: {tmp_path / 'out'}\ndem:\n  seeds: [1, 010]\n")
    before = tree_state(project)
    res, text, _ = dry_run(project, "--configfile", str(good))
    assert res.returncode == 0, text[-3000:]
    res, text, _ = dry_run(project, "--configfile", str(bad))
    assert res.returncode != 0 and f"{bad.name}, config key 'dem.seeds[1]'" in text and "leading zeros" in text, \
        text[-3000:]
    assert tree_state(project) == before and not (tmp_path / "out").exists()


# ----------------------------------------------------------------------------- item 5: the emulator JSON
def emulator_with(tmp_path, **change):
    data = json.loads(REFERENCE_EMULATOR.read_text())
    for k, v in change.items():
        if v is KeyError:
            del data[k]
        else:
            data[k] = v
    path = tmp_path / "emulator.json"
    path.write_text(json.dumps(data))
    return path


def test_the_reference_emulator_passes():
    assert check_emulator_json(REFERENCE_EMULATOR)["exponent"] > 0


@pytest.mark.parametrize("change, message", [
    ({"stiffness_N_per_m_n": KeyError}, "its key 'stiffness_N_per_m_n' to be a positive stiffness K (N/m^n), got 'missing'"),
    ({"stiffness_N_per_m_n": -1.0}, "a positive stiffness K (N/m^n), got -1.0"),
    ({"exponent": "1.5"}, "its key 'exponent' to be a positive exponent n, got '1.5'"),
    ({"exponent": True}, "its key 'exponent'"),
    ({"damping_ratio": 0.3}, "a damping ratio beta in (-1, 0], got 0.3"),
    ({"pot_mass_kg": float("nan")}, "its key 'pot_mass_kg'"),
    ({"sensel_area_m2": 0}, "its key 'sensel_area_m2'"),
    ({"reference_height_m": -0.35}, "its key 'reference_height_m'"),
    ({"sensel_fractions": []}, "its key 'sensel_fractions' to be a list of 1 to 10000"),
    ({"sensel_fractions": [0.5, "x"]}, "sensel_fractions[1] to be a share in [0, 1], got 'x'"),
    ({"sensel_fractions": [0.5, 0.4]}, "sensel_fractions summing to 1, got 'sum 0.9'"),
    ({"source": [1, 2]}, "its key 'source' to be a mapping"),
])
def test_a_malformed_emulator_is_refused_naming_the_key(tmp_path, change, message):
    path = emulator_with(tmp_path, **change)
    with pytest.raises(InputError) as err:
        check_emulator_json(path)
    assert str(path) in str(err.value) and "config key 'discrepancy.emulator'" in str(err.value)
    assert message in str(err.value), str(err.value)


@pytest.mark.parametrize("text, message", [
    ("[1, 2]", "expected a JSON object"), ("{not json", "expected an emulator JSON"),
    ("[" * 100_000 + "]" * 100_000, "expected an emulator JSON"),
])
def test_an_emulator_that_is_no_json_object_is_refused(tmp_path, text, message):
    path = tmp_path / "e.json"
    path.write_text(text)
    with pytest.raises(InputError, match=message):
        check_emulator_json(path)
    with pytest.raises(InputError, match="expected a readable emulator JSON, got 'No such file or directory'"):
        check_emulator_json(tmp_path / "missing.json")


def test_the_workflow_refuses_a_malformed_emulator_before_any_run(project, tmp_path):
    path = emulator_with(tmp_path, exponent=-1)
    before = tree_state(project)
    res, text, _ = dry_run(project, "--config", f"results_dir={tmp_path / 'out'}", f"discrepancy={{emulator: {path}}}")
    assert res.returncode != 0, text[-3000:]
    assert f"{path}, config key 'discrepancy.emulator': expected its key 'exponent' to be a positive exponent n, " \
           "got -1" in text, text[-3000:]
    assert tree_state(project) == before and not (tmp_path / "out").exists()


# ----------------------------------------------------------------------------- item 4: bounded readers
def test_an_alias_bomb_is_refused_before_it_is_built(tmp_path):
    f = tmp_path / "bomb.yaml"
    f.write_text(alias_bomb() + "validation: {drop_heights_mm: *a8}\n")
    start = time.monotonic()
    with pytest.raises(InputError) as err:
        config_files.read_config_file(f)
    assert time.monotonic() - start < 2
    assert str(f) in str(err.value) and f"at most {bounded_yaml.MAX_NODES} nodes" in str(err.value)


@pytest.mark.parametrize("make, message", [
    (lambda: "a: " + "[" * 200 + "]" * 200 + "\n", f"nesting at most {bounded_yaml.MAX_DEPTH} deep"),
    (lambda: "a: " + "{b: " * 100 + "1" + "}" * 100 + "\n", f"nesting at most {bounded_yaml.MAX_DEPTH} deep"),
    (lambda: "a: [" + ", ".join(["1"] * (bounded_yaml.MAX_NODES + 10)) + "]\n",
     f"at most {bounded_yaml.MAX_NODES} nodes"),
    (lambda: "a: '" + "x" * (bounded_yaml.MAX_BYTES + 1) + "'\n", f"at most {bounded_yaml.MAX_BYTES} bytes"),
])
def test_an_absurdly_deep_or_large_document_is_refused_naming_the_limit(tmp_path, make, message):
    f = tmp_path / "c.yaml"
    f.write_text(make())
    start = time.monotonic()
    with pytest.raises(InputError) as err:
        config_files.read_config_file(f)
    assert time.monotonic() - start < 5
    assert str(f) in str(err.value) and message in str(err.value)


def test_a_device_is_read_no_further_than_the_limit():
    with pytest.raises(InputError, match=f"at most {bounded_yaml.MAX_BYTES} bytes"):
        config_files.read_config_file("/dev/zero")


def test_command_line_values_are_bounded():
    """What Snakemake built from one --config word (an alias bomb read by its base loader is a tree of shared
    lists) is never walked past the limit; a value longer than COMMAND_LINE_VALUE_MAX_CHARS is refused with
    the key; a string value that is a bomb is refused before it is read."""
    shared = ["x"] * 10
    for _ in range(8):
        shared = [shared] * 10
    start = time.monotonic()
    with pytest.raises(InputError, match=r"--config, config key 'validation.drop_heights_mm.*at most 100000"):
        config_files.check_command_line_config({"validation": {"drop_heights_mm": shared}}, 2000)
    assert time.monotonic() - start < 2
    long = "1" * (COMMAND_LINE_VALUE_MAX_CHARS + 1)
    with pytest.raises(InputError) as err:
        config_files.check_command_line_config({"dem": {"n_particles": long}}, COMMAND_LINE_VALUE_MAX_CHARS)
    assert err.value.key == "dem.n_particles" and f"at most {COMMAND_LINE_VALUE_MAX_CHARS} characters" in str(err.value)
    cfg = copy.deepcopy(CONFIG)
    cfg["validation"]["drop_heights_mm"] = flow_alias_bomb(7)
    assert len(cfg["validation"]["drop_heights_mm"]) < COMMAND_LINE_VALUE_MAX_CHARS
    with pytest.raises(InputError, match=r"--config, config key 'validation.drop_heights_mm\[.*at most 100000"):
        coerce_command_line_strings(cfg, SCHEMA)


def test_the_workflow_refuses_a_bombed_config_file_quickly(project, tmp_path):
    """An alias bomb of 10^9 leaves in a --configfile held the machine for minutes at gigabytes: now the dry
    run stops within seconds, naming the file and the limit."""
    f = tmp_path / "bomb.yaml"
    f.write_text(alias_bomb() + "validation: {drop_heights_mm: *a8}\n")
    before = tree_state(project)
    res, text, seconds = dry_run(project, "--configfile", str(f), timeout=60)
    assert res.returncode != 0 and f"{f.name}, config key" in text, text[-3000:]
    assert f"expected a document of at most {bounded_yaml.MAX_NODES} nodes" in text and seconds < 40
    assert tree_state(project) == before


@pytest.mark.slow
def test_the_workflow_refuses_a_long_command_line_value(project, tmp_path):
    """A --config value past COMMAND_LINE_VALUE_MAX_CHARS is refused naming the key and the limit."""
    before = tree_state(project)
    long = "1" * (COMMAND_LINE_VALUE_MAX_CHARS + 1)
    res, text, _ = dry_run(project, "--config", f"dem={{n_particles: {long}}}", f"results_dir={tmp_path / 'out'}")
    assert res.returncode != 0
    assert f"--config, config key 'dem.n_particles': expected a value of at most {COMMAND_LINE_VALUE_MAX_CHARS} " \
           f"characters, got '{COMMAND_LINE_VALUE_MAX_CHARS + 1} characters'" in text, text[-3000:]
    assert tree_state(project) == before and not (tmp_path / "out").exists()


# ----------------------------------------------------------------------------- messages, not tracebacks
@pytest.fixture
def small_pot(tmp_path_factory):
    """A pot folder's two files (not a packed pot: every refusal here comes before the pot is read)."""
    d = tmp_path_factory.mktemp("pot") / "pot"
    d.mkdir()
    (d / "particles.csv").write_text("x,y,z,radius\n0,0,0,0.001\n")
    (d / "pot.json").write_text("{}")
    return d


@pytest.mark.parametrize("args, message", [
    (("-m", "potcal.report_check", "{tmp}/missing.html"), "error: report: {tmp}/missing.html: no such file"),
    (("-m", "potcal", "synthesize", "--seed", "-1", "-o", "{tmp}/o", "--truth", "{tmp}/t.json"),
     "error: option --seed: expected a seed >= 0, got -1"),
    (("-m", "potcal", "bonds", "--pot", "{pot}", "--step-mm", "0", "-o", "{tmp}/b.csv"),
     "error: --step-mm: must be a positive number, got 0"),
    (("-m", "potcal", "pot", "--height-mm", "-5", "-o", "{tmp}/p"), "error: --height-mm: must be a positive number, got -5"),
])
def test_the_issues_commands_say_what_is_wrong_in_one_line(tmp_path, small_pot, args, message):
    """The four tracebacks of the issue, run as a user runs them."""
    pot_before = tree_state(small_pot)
    fill = lambda text: text.format(tmp=tmp_path, pot=small_pot)  # noqa: E731
    res = subprocess.run([sys.executable, *map(fill, args)], capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert res.returncode == 2 and res.stderr.startswith(fill(message)), res.stderr
    assert "Traceback" not in res.stderr and res.stderr.count("\n") == 1
    assert list(tmp_path.iterdir()) == [] and tree_state(small_pot) == pot_before


@pytest.mark.parametrize("args, option", [
    (("bonds", "--pot", "{pot}", "--step-mm", "1e-9", "-o", "{tmp}/b.csv"), "--step-mm: at most 10000 bond radii"),
    (("bonds", "--pot", "{pot}", "--min-mm", "-1", "-o", "{tmp}/b.csv"), "--min-mm: must be a positive number"),
    (("bonds", "--pot", "{pot}", "--max-mm", "1", "-o", "{tmp}/b.csv"), "--max-mm: must be at least --min-mm"),
    (("bonds", "--pot", "{pot}", "-o", "{pot}/particles.csv"), "-o/--output: {pot}/particles.csv is an input"),
    (("bonds", "--pot", "{pot}", "-o", "{tmp}/b.csv", "--plot", "{pot}/pot.json"), "--plot: {pot}/pot.json is an input"),
    (("pot", "--top-side-mm", "nan", "-o", "{tmp}/p"), "--top-side-mm: must be a positive number, got nan"),
    (("pot", "--mass-g", "0", "-o", "{tmp}/p"), "--mass-g: must be a positive number, got 0"),
    (("pot", "--radius", "-1", "-o", "{tmp}/p"), "--radius: must be a positive number, got -1"),
    (("pot", "--threads", "0", "-o", "{tmp}/p"), "--threads: must be at least 1, got 0"),
    (("pot", "--n-particles", "0", "-o", "{tmp}/p"), "--n-particles: must be at least 1, got 0"),
])
def test_more_options_are_checked_before_the_model_builds_anything(tmp_path, small_pot, capsys, args, option):
    from potcal.cli import main
    pot_before = tree_state(small_pot)
    fill = lambda text: text.format(tmp=tmp_path, pot=small_pot)  # noqa: E731
    assert main([fill(a) for a in args]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: " + fill(option)) and err.count("\n") == 1, err
    assert list(tmp_path.iterdir()) == [] and tree_state(small_pot) == pot_before


@pytest.mark.parametrize("name, text, message", [
    ("params.yaml", "bond_radius_mm:\n" + alias_bomb(indent="  "), f"at most {bounded_yaml.MAX_NODES} nodes, each "
                                                                   "alias counted as what it repeats"),
    ("params.yaml", "bond_radius_mm: " + "[" * 100 + "]" * 100, f"nesting at most {bounded_yaml.MAX_DEPTH} deep"),
    ("params.yaml", "bond_radius_mm: 0100\n", "key 'bond_radius_mm': expected an integer without leading zeros"),
    ("params.json", "[" * 100_000 + "]" * 100_000, "expected JSON nested less deep than Python's reader allows"),
    ("params.yaml", "x: '" + "y" * bounded_yaml.MAX_BYTES + "'", f"at most {bounded_yaml.MAX_BYTES} bytes"),
])
def test_a_hostile_parameter_file_is_refused_before_the_drop(tmp_path, small_pot, capsys, name, text, message):
    """potcal drop --params: the file is bounded before the model reads it (a bomb's error message printed
    every copy, minutes at gigabytes); nothing is written, not even the run's failure note."""
    from potcal.cli import main
    f = tmp_path / name
    f.write_text(text)
    start = time.monotonic()
    assert main(["drop", "--pot", str(small_pot), "--params", str(f), "--drop-height-mm", "50", "-o",
                 str(tmp_path / "d")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: --params: {f}") and message in err and err.count("\n") == 1, err
    assert time.monotonic() - start < 10 and not (tmp_path / "d").exists()


# ----------------------------------------------------------------------------- --cores 0
def test_no_cores_is_refused_instead_of_waiting_forever(project, tmp_path):
    """`snakemake --cores 0` waited forever (Snakemake 9.27: no job ever gets a core); now refused."""
    before = tree_state(project)
    res, text, seconds = dry_run(project, "--cores", "0", "--config", f"results_dir={tmp_path / 'out'}", timeout=60)
    assert res.returncode != 0 and "option --cores: expected at least 1 core" in text and "got 0" in text, text[-2000:]
    assert tree_state(project) == before and not (tmp_path / "out").exists()
    with pytest.raises(InputError):
        config_files.check_cores(0)
    config_files.check_cores(None)       # a cluster run counts jobs instead
    config_files.check_cores(2)


def test_nothing_here_touched_the_repository():
    """None of these tests wrote into the clone's data/ or config/ (git sees no change there)."""
    if not (ROOT / ".git").exists():
        pytest.skip("not a git clone")
    res = subprocess.run(["git", "status", "--porcelain", "--", "data"], capture_output=True, text=True, cwd=ROOT)
    assert res.stdout == "", res.stdout


def test_paraview_frames_are_bounded_before_the_run():
    """--vtk-ms (paraview.vtk_frame_interval_ms): a non-positive interval is refused, and so is one whose
    frames the run could hold in memory past the limit, naming the option, the value and the limit."""
    from dem.errors import ScenarioError
    from potcal.model.drop import MAX_VTK_FRAME_VALUES, vtk_frame_steps
    assert vtk_frame_steps(None, 1e-6, 0.09, 2587) is None
    assert vtk_frame_steps(2.5e-4, 7e-6, 0.09, 2587) == 36          # the workflow's 0.25 ms at paper resolution
    for bad in (0.0, -1e-3, float("nan"), float("inf")):
        with pytest.raises(ScenarioError, match=r"--vtk-ms \(paraview.vtk_frame_interval_ms\): a frame interval > 0"):
            vtk_frame_steps(bad, 1e-6, 0.09, 2587)
    with pytest.raises(ScenarioError, match=re.escape(f"more than the limit of {MAX_VTK_FRAME_VALUES:.3g}")):
        vtk_frame_steps(1e-9, 7e-6, 0.09, 2587)                       # every step: 13 000 frames


def test_a_drop_that_cannot_finish_within_its_rule_says_so_before_it_starts():
    """Inside a rule that declares a runtime, a drop whose fewest steps at the fastest measured speed already
    take longer is refused before it starts, naming the rule, the steps, the limit and the key to change."""
    from dem.errors import ScenarioError
    from potcal.limits import declared_limits, declared_runtime
    from potcal.model.drop import check_declared_runtime
    check_declared_runtime(3.2e-3, 7e-10, 2587)                 # outside a rule: no limit
    with declared_limits("rule simulate_point (run_id=pb01-s1)", runtime_min=30):
        assert declared_runtime() == ("rule simulate_point (run_id=pb01-s1)", 30)
        check_declared_runtime(3.2e-3, 7e-6, 2587)              # the default step: well within
        with pytest.raises(ScenarioError, match=r"rule simulate_point \(run_id=pb01-s1\): this drop takes at least "
                                                r"4\.57e\+06 steps of 2587 spheres.*more than the 30 min its rule "
                                                r"declares.*dem\.rayleigh_fraction"):
            check_declared_runtime(3.2e-3, 7e-10, 2587)
    assert declared_runtime() == (None, None)
