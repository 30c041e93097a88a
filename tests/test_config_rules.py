"""potcal.config's cross-key rules and command-line coercion, one rule at a time on the default config
(issue 38: its mutation run)."""
import copy

import pytest
import yaml

from potcal.config import _fits, check_config, coerce_command_line_strings
from potcal.errors import InputError
from support import ROOT

CONFIG = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())


def cfg(**top):
    c = copy.deepcopy(CONFIG)
    c.update(top)
    return c


def refused(c, key, message):
    with pytest.raises(InputError) as err:
        check_config(c, base=ROOT / "no-such-repo")
    assert err.value.key == key and message in str(err.value), str(err.value)
    return err.value


def test_the_default_config_passes():
    check_config(cfg())
    check_config(cfg(), "my.yaml", ROOT / "elsewhere")


def test_factor_rules():
    c = cfg()
    c["factors"] = c["factors"][:1]
    assert str(refused(c, "factors", "at least two screening factors")).startswith("config, config key 'factors'")
    c = cfg()
    c["factors"] = []
    refused(c, "factors", "got 0")
    c = cfg()
    del c["factors"]
    refused(c, "factors", "at least two")
    c = cfg()
    c["factors"][3]["symbol"] = "X1"
    e = refused(c, "factors[3].symbol", "unique factor symbols")
    assert e.got == "X1"
    c = cfg()
    c["factors"][2]["low"] = c["factors"][2]["high"]
    e = refused(c, "factors[2].low", "low < high for X3")
    assert e.got == (c["factors"][2]["low"], c["factors"][2]["high"])
    c = cfg()
    c["factors"][0]["measured"] = "restitution.pot_glass"
    refused(c, "factors[0].measured", "one of restitution.pot_pot, restitution.pot_steel, static_friction.pot_pot, "
                                      "static_friction.pot_steel")
    c = cfg()
    c["factors"][0]["measured"] = "static_friction.pot_steel"
    check_config(c)
    with pytest.raises(InputError, match=r"^other.yaml, config key 'factors'"):
        check_config(cfg(factors=[]), "other.yaml")


def test_model_parameter_rules():
    c = cfg()
    c["factors"][1]["name"] = "pot_shear_modulos"
    e = refused(c, "factors[1].name", "a parameter of the pot model (potcal/model/params.py) in its unit")
    assert "pot_shear_modulos" in e.got
    c = cfg()
    c["factors"][2]["high"] = 1.5                       # a restitution above 1
    e = refused(c, "factors[2].high", "a valid restitution_pot_pot: 1.5")
    assert e.got == 1.5
    c = cfg()
    c["factors"][2]["low"] = -0.1
    c["factors"][2]["high"] = 0.5
    refused(c, "factors[2].low", "a valid restitution_pot_pot: -0.1")
    # paper responses: the model's parameters are not checked, nor the EDEM reproduction
    c = cfg(responses="paper")
    c["factors"][1]["name"] = "anything"
    c["factors"] = c["factors"][:10]
    c["optimisation"]["named_points"] = None
    check_config(c)


def test_edem_reproduction_rules():
    c = cfg()
    c["factors"] = c["factors"][:10]
    refused(c, "edem_reproduction.enabled", "the paper's eleven factors X1..X11 (Table 3), or "
                                            "edem_reproduction.enabled: false")
    c["edem_reproduction"] = {"enabled": False}
    c["optimisation"]["named_points"] = None
    check_config(c)
    c = cfg(edem_reproduction={"enabled": True, "seeds": [1, 4]})
    e = refused(c, "edem_reproduction.seeds", "seeds among dem.seeds [1, 2, 3]")
    assert e.got == 4
    check_config(cfg(edem_reproduction={"seeds": ["2", 3]}))          # enabled by default; seeds as numbers
    check_config(cfg(edem_reproduction=None))


def test_the_design_stages_name_configured_factors_only():
    c = cfg()
    c["screening"]["pin_factors"] = ["X5", "X12"]
    e = refused(c, "screening.pin_factors", "symbols of configured factors")
    assert e.got == "X12"
    for name in ("direction", "physical_bounds", "pin_interval"):
        c = cfg()
        c["steepest_ascent"][name] = {"X13": [0.0, 1.0]}
        refused(c, f"steepest_ascent.{name}", "symbols of configured factors")
    for name in ("physical_bounds", "pin_interval"):
        c = cfg()
        c["steepest_ascent"][name] = {"X5": [0.5, 0.5]}
        e = refused(c, f"steepest_ascent.{name}.X5", "[low, high] with low < high")
        assert e.got == [0.5, 0.5]
        c["steepest_ascent"][name] = {"X5": [0.1, 0.5]}
        check_config(c)
    c = cfg()
    c["steepest_ascent"]["direction"] = {"X5": [0.5, 0.5]}       # a direction is no interval
    check_config(c)
    c = cfg()
    c["optimisation"]["named_points"][1]["values"]["X14"] = 1.0
    e = refused(c, "optimisation.named_points[1].values", "symbols of configured factors")
    assert e.got == "X14"
    c = cfg()
    c["optimisation"]["named_points"] = None
    c["screening"]["pin_factors"] = None
    c["steepest_ascent"]["physical_bounds"] = None
    check_config(c)


def test_fits_json_types():
    assert _fits(3, ["integer"]) and _fits(3, ["number"]) and _fits(2.5, ["number"]) and not _fits(2.5, ["integer"])
    assert not _fits(True, ["integer"]) and not _fits(True, ["number"]) and _fits(True, ["boolean"])
    assert _fits(True, ["integer", "boolean"]) and _fits(None, ["null"]) and _fits([1], ["array"])
    assert _fits({}, ["object"]) and _fits("x", ["string"]) and not _fits("x", ["integer", "unknown"])


def test_command_line_strings_read_where_the_schema_wants_no_string():
    schema = {"type": "object", "properties": {
        "n": {"type": "integer"}, "x": {"type": ["number", "null"]}, "s": {"type": "string"},
        "mode": {"type": ["string", "number"], "pattern": "^(auto)$"},
        "list": {"type": "array", "items": {"type": "number"}},
        "sub": {"type": "object", "additionalProperties": {"type": "boolean"}},
        "closed": {"type": "object", "properties": {"k": {"type": "integer"}}, "additionalProperties": False}}}
    c = {"n": "300", "x": "null", "s": "300", "mode": "1.5", "list": ["1e-2", "2"], "sub": {"a": "true", "b": "no"},
         "closed": {"k": "4", "other": "5"}, "free": "7"}
    out = coerce_command_line_strings(c, schema)
    assert out is c
    assert c == {"n": 300, "x": None, "s": "300", "mode": 1.5, "list": [0.01, 2], "sub": {"a": True, "b": "no"},
                 "closed": {"k": 4, "other": "5"}, "free": "7"}
    c = {"mode": "auto", "n": "[1, 2]", "x": "{a: 1}", "list": "[3, 4]"}
    coerce_command_line_strings(c, schema)
    assert c == {"mode": "auto", "n": "[1, 2]", "x": "{a: 1}", "list": [3, 4]}   # what does not fit: left as is
    c = {"n": "a: [unclosed"}
    coerce_command_line_strings(c, schema)
    assert c == {"n": "a: [unclosed"}                     # a syntax error: left for the schema to refuse
    with pytest.raises(InputError, match=r"--config, config key 'list\[1\]': expected an integer without leading"):
        coerce_command_line_strings({"list": ["1", "010"]}, schema)
    long = "1" * 2001
    assert coerce_command_line_strings({"n": long}, schema) == {"n": long}       # too long to read: as given
    assert coerce_command_line_strings({"n": "1" * 2000}, schema) == {"n": int("1" * 2000)}


def test_edges_of_the_rules():
    # two factors are enough (paper responses: no model or EDEM checks)
    c = cfg(responses="paper")
    c["factors"] = c["factors"][4:6]
    c["optimisation"]["named_points"] = None
    check_config(c)
    # a factor without a unit: the parameter's dimensionless unit
    c = cfg()
    del c["factors"][0]["unit"]
    check_config(c)
    # the EDEM reproduction is on unless disabled
    c = cfg(edem_reproduction={"seeds": [1]})
    c["factors"] = c["factors"][:10]
    c["optimisation"]["named_points"] = None
    e = refused(c, "edem_reproduction.enabled", "the paper's eleven factors")
    assert e.got == "X1, X10, X2, X3, X4, X5, X6, X7, X8, X9"
    e = refused(cfg(edem_reproduction={"seeds": [9]}), "edem_reproduction.seeds", "seeds among dem.seeds")
    assert str(e).startswith("config, config key 'edem_reproduction.seeds': expected seeds among dem.seeds [1, 2, 3]")
