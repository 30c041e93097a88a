"""potcal.config_doc on a hand-made schema (issue 38: its mutation run)."""
import pytest

from potcal import config_doc as cd

SCHEMA = {"type": "object", "properties": {
    "results_dir": {"type": "string", "default": "results", "description": "where | results go"},
    "unit": {"type": ["string", "null"], "default": "µm", "description": "a unit"},
    "tags": {"type": "array", "items": {"type": "string"}, "default": [], "description": "tags", "minItems": 1},
    "any": {"description": "anything", "default": None},
    "blocks": {"type": "array", "items": {"type": "object", "properties": {
        "name": {"type": "string", "description": "its name"}}}},
    "dem": {"type": "object", "properties": {
        "n": {"type": "integer", "minimum": 1, "maximum": 9, "default": 3, "description": "count"},
        "mode": {"type": "string", "enum": ["a", "b"], "pattern": "^[ab]$", "default": "a", "description": "m"},
        "list": {"type": "array", "uniqueItems": True, "default": [1], "description": "no repeats here"}}},
}}


def test_types_defaults_and_limits():
    assert cd._type({"type": "array", "items": {"type": "number"}}) == "array of number"
    assert cd._type({"type": "array"}) == "array" and cd._type({"type": "array", "items": {}}) == "array"
    assert cd._type({"items": {"type": "number"}}) == "any"
    assert cd._type({"type": ["integer", "null"]}) == "integer or null"
    assert cd._default({"default": "µm"}) == "`\"µm\"`" and cd._default({}) == "(required)"
    assert cd._limits({"exclusiveMinimum": 0, "exclusiveMaximum": 1}) == "> 0; < 1"
    assert cd._limits(SCHEMA["properties"]["dem"]["properties"]["mode"]) == "one of `a`, `b`; matches `^[ab]$`"


def test_render_and_undocumented():
    page = cd.render(SCHEMA)
    assert page.startswith(cd.INTRO)
    assert "| `results_dir` | string | `\"results\"` |  | where \\| results go |" in page
    assert "| `unit` | string or null | `\"µm\"` |" in page
    assert "| `tags` | array of string | `[]` | at least 1 item(s) | tags |" in page
    assert "## `blocks`\n\n\n\n| key |" in page                   # no description: an empty paragraph
    assert "| `blocks` | array of object | (required) |  |  |" in page
    assert "| `blocks[].name` | string | (required) |  | its name |" in page
    assert "## `dem`\n" in page and "| `dem.n` | integer | `3` | >= 1; <= 9 | count |" in page
    assert "| `dem.list` | array | `[1]` | no repeats | no repeats here |" in page
    assert page.endswith("|\n") and not page.endswith("\n\n")
    assert cd.undocumented(SCHEMA) == ["blocks", "dem"]                 # no description (nor default)


def test_main_writes_the_page_and_says_so(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(cd, "PAGE", tmp_path / "README.md")
    assert cd.main([]) == 0
    assert capsys.readouterr().out == f"wrote {tmp_path / 'README.md'}\n"
    assert cd.main(["--check"]) == 0
    (tmp_path / "README.md").write_text("old")
    assert cd.main(["--check"]) == 1
    assert "README.md is out of date: run python -m potcal.config_doc" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cd.main(["--help"])
    assert capsys.readouterr().out.startswith("usage: python -m potcal.config_doc [-h] [--check]")
