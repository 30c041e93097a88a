"""potcal.bounded_yaml function by function: the limits, the keys named, the messages (issue 38)."""
import builtins

import pytest

from potcal import bounded_yaml as by
from potcal.errors import InputError


def test_read_text_bounded_messages(tmp_path, monkeypatch):
    with pytest.raises(InputError) as err:
        by.read_text_bounded(tmp_path / "none.json", "truth JSON", "k.x")
    assert str(err.value) == (f"{tmp_path / 'none.json'}, config key 'k.x': expected a readable truth JSON, "
                              "got 'No such file or directory'")
    (tmp_path / "bad.txt").write_bytes(b"ok \xff\xfe")
    with pytest.raises(InputError) as err:
        by.read_text_bounded(tmp_path / "bad.txt", "parameter file", "p")
    assert err.value.key == "p" and "expected a parameter file in UTF-8, got \"'utf-8' codec can't decode" in str(
        err.value)
    (tmp_path / "big.txt").write_bytes(b"x" * (by.MAX_BYTES + 1))
    with pytest.raises(InputError) as err:
        by.read_text_bounded(tmp_path / "big.txt")
    assert str(err.value).endswith(f"expected a file of at most {by.MAX_BYTES} bytes, got 'more than "
                                   f"{by.MAX_BYTES} bytes'")
    (tmp_path / "full.txt").write_bytes("é".encode() * (by.MAX_BYTES // 2))
    assert by.read_text_bounded(tmp_path / "full.txt") == "é" * (by.MAX_BYTES // 2)      # at the limit: read

    def no_reason(*a, **k):
        raise OSError("the mount went away")        # an OSError without an errno's text
    monkeypatch.setattr(builtins, "open", no_reason)
    with pytest.raises(InputError, match=r"expected a readable file, got 'the mount went away'$"):
        by.read_text_bounded(tmp_path / "x")


def test_the_key_of_a_leading_zero_after_other_keys():
    with pytest.raises(InputError) as err:
        by.check_yaml_text("a: 1\nb: 010\n", "c.yaml")
    assert err.value.key == "b"
    with pytest.raises(InputError) as err:
        by.check_yaml_text("a: {x: 1, y: [2, 3]}\nb: {z: -07}\n", "c.yaml", key="top")
    assert err.value.key == "top.b.z"
    by.check_yaml_text("010: x\n'010': '010'\nv: 10\nw: 0\nf: 0.5\n", "c.yaml")    # a key, quoted, no leading zero


def test_depth_and_node_limits_name_the_prefixed_key():
    deep = "a: " + "[" * (by.MAX_DEPTH + 1) + "]" * (by.MAX_DEPTH + 1) + "\n"
    with pytest.raises(InputError) as err:
        by.check_yaml_text(deep, "--config", key="validation")
    assert err.value.key.startswith("validation.a[0]") and f"nesting at most {by.MAX_DEPTH} deep" in str(err.value)
    by.check_yaml_text("a: " + "[" * (by.MAX_DEPTH - 1) + "]" * (by.MAX_DEPTH - 1) + "\n", "c")   # 64 levels in all
    # the list and its items: MAX_NODES nodes pass, one more is refused
    by.check_yaml_text("[" + ", ".join(["1"] * (by.MAX_NODES - 1)) + "]", "c")
    with pytest.raises(InputError) as err:
        by.check_yaml_text("[" + ", ".join(["1"] * by.MAX_NODES) + "]", "c", key="k")
    assert str(err.value) == (f"c, config key 'k[{by.MAX_NODES - 1}]': expected a document of at most "
                              f"{by.MAX_NODES} nodes, each alias counted as what it repeats, got 'more than "
                              f"{by.MAX_NODES} nodes'")
    with pytest.raises(InputError, match=f"at most {by.MAX_BYTES} characters"):
        by.check_yaml_text("x" * (by.MAX_BYTES + 1), "c")
    assert by.check_yaml_text("a: [unclosed\n", "c") is None        # syntax errors: the reader's
    # deeper than libyaml's parser goes (1000 flow levels: it stops before the first event): refused here, as
    # the recursive reader after it would crash
    with pytest.raises(InputError) as err:
        by.check_yaml_text("[" * 1001 + "]" * 1001, "p.yaml", key="--params")
    assert str(err.value) == ("p.yaml, config key '--params': expected nesting at most 64 deep, got 'more levels "
                              "than the YAML parser takes'")


def test_load_yaml12_names_a_syntax_error():
    assert by.load_yaml12("a: 1e-2\nb: [1, {c: x}]\n", "s") == {"a": 0.01, "b": [1, {"c": "x"}]}
    with pytest.raises(InputError) as err:
        by.load_yaml12("a: [unclosed\n", "params.yaml", key="dem.params")
    assert str(err.value).startswith("params.yaml, config key 'dem.params': expected valid YAML, got ")


def test_check_tree_limits():
    by.check_tree({"a": ["x" * 5]}, "--config", max_chars=5)
    with pytest.raises(InputError) as err:
        by.check_tree({"a": ["x" * 6]}, "--config", key="top", max_chars=5)
    assert str(err.value) == "--config, config key 'top.a[0]': expected a value of at most 5 characters, got " \
                             "'6 characters'"
    deep = 1
    for _ in range(by.MAX_DEPTH + 1):
        deep = [deep]
    with pytest.raises(InputError) as err:
        by.check_tree(deep, "--config", key="v")
    assert str(err.value).startswith(f"--config, config key 'v{'[0]' * (by.MAX_DEPTH + 1)}': expected nesting at "
                                     f"most {by.MAX_DEPTH} deep, got 'more than {by.MAX_DEPTH} levels'")
    by.check_tree(deep[0], "--config", key="v")


def test_an_alias_counts_the_nodes_of_what_it_repeats():
    anchored = "a: &x [" + ", ".join(["1"] * 99) + "]\n"      # the list and its 99 items: 100 nodes
    # so far: the mapping, key a, the list, 99 items, key b, the list of aliases = 104; each alias 100 more
    by.check_yaml_text(anchored + "b: [" + ", ".join(["*x"] * 998) + "]\n", "c")
    with pytest.raises(InputError, match=f"at most {by.MAX_NODES} nodes"):
        by.check_yaml_text(anchored + "b: [" + ", ".join(["*x"] * 999) + "]\n", "c")
    nested = "a: &x {k: [1, 2, {m: 3}]}\n"                  # mapping, key, list, 2 items, mapping, key, item: 8
    by.check_yaml_text(nested + "b: [" + ", ".join(["*x"] * ((by.MAX_NODES - 11) // 8)) + "]\n", "c")
    with pytest.raises(InputError, match=f"at most {by.MAX_NODES} nodes"):
        by.check_yaml_text(nested + "b: [" + ", ".join(["*x"] * ((by.MAX_NODES - 11) // 8 + 1)) + "]\n", "c")


def test_the_depth_message_and_the_readers_keys(tmp_path):
    with pytest.raises(InputError) as err:
        by.check_yaml_text("[" * (by.MAX_DEPTH + 1) + "]" * (by.MAX_DEPTH + 1), "c")
    assert str(err.value).endswith(f"expected nesting at most {by.MAX_DEPTH} deep, got 'more than {by.MAX_DEPTH} "
                                   "levels'")
    with pytest.raises(InputError) as err:
        by.load_yaml12("a: 010\n", "p.yaml", key="dem.params")
    assert err.value.key == "dem.params.a"
    (tmp_path / "p.yaml").write_text("a: 1e-2\n")
    assert by.read_yaml12(tmp_path / "p.yaml") == {"a": 0.01}
    with pytest.raises(InputError, match=r"none.yaml: expected a readable YAML file, got"):
        by.read_yaml12(tmp_path / "none.yaml")
    with pytest.raises(InputError, match=r"none.yaml: expected a readable parameter file, got"):
        by.read_yaml12(tmp_path / "none.yaml", "parameter file")
