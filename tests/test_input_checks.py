"""potcal.safe_paths and potcal.emulator_file function by function (issue 38: their mutation runs)."""
import json
import os

import pytest

from potcal import emulator_file, safe_paths
from potcal.errors import InputError
from potcal.synthesize import REFERENCE_EMULATOR


def test_the_root_is_refused_with_the_whole_message():
    with pytest.raises(InputError) as err:
        safe_paths.check_results_dir({"results_dir": "/"})
    assert str(err.value) == ("config, config key 'results_dir': expected a results folder below the file system's "
                              "root (every result is written below it), got '/'")
    with pytest.raises(InputError, match=r"^my.yaml, config key 'results_dir'"):
        safe_paths.check_results_dir({"results_dir": "/"}, "my.yaml")
    assert safe_paths.check_results_dir({}) is None and safe_paths.check_results_dir({"results_dir": ""}) is None


def test_input_location(tmp_path, monkeypatch):
    base, here = tmp_path / "base", tmp_path / "here"
    (base / "data").mkdir(parents=True)
    here.mkdir()
    monkeypatch.chdir(here)
    assert safe_paths.input_location("data", base) == str(base / "data")          # only beside the workflow
    assert safe_paths.input_location("nowhere", base) == "nowhere"                 # neither: as given
    (here / "data").mkdir()
    assert safe_paths.input_location("data", base) == "data"                       # both: the working folder's
    assert safe_paths.input_location(str(tmp_path / "x"), base) == str(tmp_path / "x")


def test_inside_and_overlaps(tmp_path):
    (tmp_path / "a" / "b").mkdir(parents=True)
    (tmp_path / "link").symlink_to(tmp_path / "a")
    assert safe_paths.inside(tmp_path / "a", tmp_path / "a")
    assert safe_paths.inside(tmp_path / "a" / "b" / "c", tmp_path / "a")
    assert safe_paths.inside(tmp_path / "link" / "b", tmp_path / "a")              # through the symlink
    assert not safe_paths.inside(tmp_path / "a", tmp_path / "a" / "b")             # above is not inside
    assert not safe_paths.inside(tmp_path / "ab", tmp_path / "a")                  # a sibling by its prefix
    assert safe_paths.overlaps(tmp_path / "a", tmp_path / "a" / "b") and safe_paths.overlaps(tmp_path / "a" / "b",
                                                                                               tmp_path / "a")
    assert not safe_paths.overlaps(tmp_path / "ab", tmp_path / "a")
    assert safe_paths.real("x/../y") == safe_paths.real(os.getcwd()) / "y"


def test_protected_folders(tmp_path):
    got = safe_paths.protected_folders({"raw_dir": "r", "paper_dir": ""}, tmp_path)
    assert got["raw_dir"] == "r" and "paper_dir" not in got
    assert got["the repository's .git/ folder"] == tmp_path / ".git"
    assert len(got) == 1 + len(safe_paths.REPO_FOLDERS)


def _emulator(tmp_path, **change):
    data = json.loads(REFERENCE_EMULATOR.read_text())
    data.update(change)
    path = tmp_path / "e.json"
    path.write_text(json.dumps(data))
    return path


def test_emulator_messages_name_the_key_and_the_value(tmp_path):
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(InputError, match=r"bad.json, config key 'discrepancy.emulator': expected an emulator JSON "
                                         r"\(written by the discrepancy_emulator rule\), got 'Expecting"):
        emulator_file.check_emulator_json(tmp_path / "bad.json")
    with pytest.raises(InputError, match=r"config key 'x.y': expected a JSON object, got 'list'"):
        (tmp_path / "list.json").write_text("[1]")
        emulator_file.check_emulator_json(tmp_path / "list.json", key="x.y")
    with pytest.raises(InputError, match=r"expected its key 'sensel_fractions' to be a list of 1 to 10000 sensel "
                                         r"shares, got 5$"):
        emulator_file.check_emulator_json(_emulator(tmp_path, sensel_fractions=5))
    with pytest.raises(InputError, match=r": expected its key 'source' to be a mapping \(where the emulator came "
                                         r"from\), got 'x'$"):
        emulator_file.check_emulator_json(_emulator(tmp_path, source="x"))
    data = emulator_file.check_emulator_json(_emulator(tmp_path, reference_height_m=0.2))
    assert data["reference_height_m"] == 0.2
    with pytest.raises(InputError, match="reference_height_m"):
        emulator_file.check_emulator_json(_emulator(tmp_path, reference_height_m=0))


def test_a_value_in_a_message_is_cut_at_80_characters():
    assert emulator_file._short("x" * 78) == "x" * 78                    # its repr: 80 characters
    assert emulator_file._short("x" * 79) == "'" + "x" * 79 + "..."      # 81: cut to 80
    assert emulator_file._short([1] * 100, limit=10) == "[1, 1, 1, ..."
    assert emulator_file._short(5) == 5
