"""potcal.config_files function by function: reading, Snakemake's merge, --config and --cores (issue 38)."""
import pytest

from potcal import config_files as cf
from potcal.errors import InputError


def test_read_config_file_json_yaml_and_refusals(tmp_path):
    (tmp_path / "c.json").write_text('{"a": {"b": 1e-2}, "n": "010"}')
    assert cf.read_config_file(tmp_path / "c.json") == {"a": {"b": 0.01}, "n": "010"}
    (tmp_path / "c.yaml").write_text("a:\n  b: 1e-2\nlist: [1, {x: 2}]\n")
    got = cf.read_config_file(tmp_path / "c.yaml")
    assert got == {"a": {"b": 0.01}, "list": [1, {"x": 2}]} and type(got["list"][1]) is dict
    (tmp_path / "l.yaml").write_text("- 1\n- 2\n")
    with pytest.raises(InputError) as err:
        cf.read_config_file(tmp_path / "l.yaml")
    assert str(err.value) == f"{tmp_path / 'l.yaml'}: expected a mapping of config keys at the top level, got 'list'"
    # too deep for the JSON reader and for libyaml's parser (1000 levels): refused, not a RecursionError
    (tmp_path / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    with pytest.raises(InputError, match=r"deep.json: expected nesting at most 64 deep, got 'more levels than the YAML parser takes'"):
        cf.read_config_file(tmp_path / "deep.json")
    (tmp_path / "deep.yaml").write_text("a: " + "[" * 2000 + "]" * 2000 + "\n")
    with pytest.raises(InputError, match="expected nesting at most 64 deep"):
        cf.read_config_file(tmp_path / "deep.yaml")
    with pytest.raises(InputError, match="expected a readable config file"):
        cf.read_config_file(tmp_path / "missing.yaml")


def test_a_yte_template_is_rendered_by_snakemake(tmp_path):
    (tmp_path / "t.yaml").write_text("__use_yte__: true\n?if True:\n  a: 1\n?else:\n  a: 2\n")
    assert cf.read_config_file(tmp_path / "t.yaml") == {"a": 1}


def test_merge_config_is_snakemakes_update_config():
    from snakemake.utils import update_config
    base = {"a": {"x": 1, "y": 2}, "b": [1, 2], "c": 3, "d": 4}
    over = {"a": {"y": 20, "z": {"k": 1}}, "b": [3], "c": {"n": 1}, "e": 5}
    expected = {"a": {"x": 1, "y": 2}, "b": [1, 2], "c": 3, "d": 4}
    update_config(expected, over)
    got = cf.merge_config(dict(base, a=dict(base["a"])), over)
    assert got == expected == {"a": {"x": 1, "y": 20, "z": {"k": 1}}, "b": [3], "c": {"n": 1}, "d": 4, "e": 5}
    config = {}
    assert cf.merge_config(config, {"a": 1}) is config and config == {"a": 1}


def test_config_as_yaml12_merges_in_snakemakes_order(tmp_path):
    wf, f1, f2 = tmp_path / "config.yaml", tmp_path / "one.yaml", tmp_path / "two.yaml"
    wf.write_text("a: 1\nb: {x: 1, y: 1}\nc: 1\n")
    f1.write_text("b: {y: 2}\nd: 2\n")
    f2.write_text("b: {x: 3}\nd: 3\n")
    got = cf.config_as_yaml12(wf, [f1, f2], {"c": "9"})
    assert got == {"b": {"y": 2, "x": 3}, "d": 3, "c": "9", "a": 1}
    assert list(got) == ["b", "d", "c", "a"]           # the overrides' keys first, as Snakemake's merge leaves them
    assert cf.config_as_yaml12(wf) == {"a": 1, "b": {"x": 1, "y": 1}, "c": 1}
    assert cf.config_as_yaml12(tmp_path / "none.yaml", [f1]) == {"b": {"y": 2}, "d": 2}
    # --replace-workflow-config: the workflow's file dropped where there are overrides, kept where none
    assert cf.config_as_yaml12(wf, [f1], None, True) == {"b": {"y": 2}, "d": 2}
    assert cf.config_as_yaml12(wf, [], None, True) == {"a": 1, "b": {"x": 1, "y": 1}, "c": 1}
    with pytest.raises(InputError, match=r"--config, config key 'c': expected a value of at most 3 characters"):
        cf.config_as_yaml12(wf, [], {"c": "1234"}, False, 3)


def test_check_command_line_config_and_replace_config():
    class Tracked(dict):
        pass
    values = Tracked(a=Tracked(b=[1, ("x", 2)]))
    got = cf.check_command_line_config(values, 10)
    assert got == {"a": {"b": [1, ["x", 2]]}} and type(got) is dict and type(got["a"]) is dict
    config = {"old": 1}
    reading = {"new": {"k": [1]}}
    assert cf.replace_config(config, reading) is config and config == {"new": {"k": [1]}}
    config["new"]["k"].append(2)
    assert reading == {"new": {"k": [1]}}            # a copy


@pytest.mark.parametrize("cores", [0, -1, 1.5, "2"])
def test_check_cores_refuses_no_core(cores):
    with pytest.raises(InputError) as err:
        cf.check_cores(cores)
    assert str(err.value) == ("option --cores: expected at least 1 core (with 0, Snakemake waits forever for a "
                              f"free one), got {cores!r}")


def test_check_cores_accepts():
    assert cf.check_cores(None) is None and cf.check_cores(1) is None and cf.check_cores(16) is None
