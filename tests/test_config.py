"""Configuration values given on the command line: Snakemake reads a nested ``--config`` value with YAML's
base loader, so every leaf arrives as a string; they are read by the type the schema gives them, and
what still does not fit is refused by the schema with the key named (issue 14)."""
import copy

import pytest
import yaml
from jsonschema import Draft202012Validator

from potcal.config import COMMAND_LINE_VALUE_MAX_CHARS, coerce_command_line_strings
from support import ROOT, copy_project, snakemake

SCHEMA = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
CONFIG = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())


def from_command_line(text):
    """What Snakemake makes of `--config key=<text>` for a mapping value: YAML's base loader."""
    return yaml.load(text, Loader=yaml.BaseLoader)


def test_nested_values_take_the_schemas_types():
    cfg = copy.deepcopy(CONFIG)
    cfg["dem"] = from_command_line("{n_particles: 300, seeds: [4, 5], use_bulk_density: true, "
                                   "bond_formation_distance_mm: 5.12, particle_radius_mm: '1.3'}")
    assert cfg["dem"]["n_particles"] == "300"              # what arrives
    coerce_command_line_strings(cfg, SCHEMA)
    assert cfg["dem"]["n_particles"] == 300 and cfg["dem"]["seeds"] == [4, 5]
    assert cfg["dem"]["use_bulk_density"] is True and cfg["dem"]["bond_formation_distance_mm"] == 5.12
    assert cfg["dem"]["particle_radius_mm"] == 1.3
    Draft202012Validator(SCHEMA).validate(cfg)


def test_strings_the_schema_wants_stay_strings():
    cfg = copy.deepcopy(CONFIG)
    cfg.update(results_dir="123", raw_dir="true")
    coerce_command_line_strings(cfg, SCHEMA)
    assert cfg["results_dir"] == "123" and cfg["raw_dir"] == "true"


@pytest.mark.parametrize("text, key, message", [
    ("{n_particles: 3}", "n_particles", "3 is less than the minimum of 10"),       # a range message, not a type one
    ("{n_particles: three}", "n_particles", "'three' is not of type 'integer'"),
    ("{seeds: [1, 1]}", "seeds", "has non-unique elements"),
    ("{use_bulk_density: 2}", "use_bulk_density", "is not of type 'boolean'"),
])
def test_what_does_not_fit_is_refused_by_the_schema(text, key, message):
    cfg = copy.deepcopy(CONFIG)
    cfg["dem"] = dict(cfg["dem"], **from_command_line(text))
    coerce_command_line_strings(cfg, SCHEMA)
    errors = [e for e in Draft202012Validator(SCHEMA).iter_errors(cfg)]
    assert [list(e.path) for e in errors] == [["dem", key]]
    assert message in errors[0].message


def test_long_strings_are_not_read():
    cfg = {"dem": {"n_particles": "1" * (COMMAND_LINE_VALUE_MAX_CHARS + 1)}}
    coerce_command_line_strings(cfg, SCHEMA)
    assert isinstance(cfg["dem"]["n_particles"], str)


def test_nested_config_plans_through_snakemake(tmp_path):
    """The README's kind of override, `--config 'dem={n_particles: 300}'`, plans (a dry run)."""
    work = copy_project(tmp_path / "p")
    res = snakemake(work, "-n", "--config", "dem={n_particles: 300, seeds: [1]}", f"results_dir={tmp_path / 'out'}")
    assert res.returncode == 0, (res.stdout + res.stderr)[-3000:]
    assert "n300-r" in res.stdout                            # the 300-sphere packing is planned
    assert not (tmp_path / "out").exists()
