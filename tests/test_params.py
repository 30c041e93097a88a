"""The model's one parameter table (potcal/model/params.py): the config's factors name its parameters,
conversions to SI, and bad factor entries refused when the config is read."""
import copy

import pytest
import yaml

from dem.errors import ScenarioError
from potcal.config import check_config
from potcal.errors import InputError
from potcal.model.drop import PAPER_OPTIMUM
from potcal.model.params import BY_NAME, REQUIRED, TABLE, to_si
from support import ROOT

CONFIG = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())


def test_config_factors_are_the_tables_paper_parameters():
    factors = CONFIG["factors"]
    assert [f["symbol"] for f in factors] == [p.symbol for p in TABLE if p.symbol]
    for f in factors:
        p = BY_NAME[f["name"]]
        assert (p.symbol, p.unit) == (f["symbol"], f.get("unit", "-"))
    assert set(REQUIRED) == set(PAPER_OPTIMUM)


def test_conversion_to_si_once():
    si = to_si(dict(PAPER_OPTIMUM))
    assert si["bond_radius"] == pytest.approx(1.97e-3, rel=1e-15)
    assert si["bond_stiffness"] == pytest.approx(0.53e6, rel=1e-15)       # MN/m^3 -> N/m^3
    assert si["shear_modulus"] == pytest.approx(1.4e6, rel=1e-15)         # MPa -> Pa
    assert si["ultimate_stress"] == pytest.approx(0.11e6, rel=1e-15)
    assert si["restitution_ps"] == 0.21 and si["poisson"] == 0.37
    assert "yield_pressure_ps" not in si                                  # an extra, absent = off
    with pytest.raises(ScenarioError, match="bond_radius_mmm: unknown parameter .*did you mean 'bond_radius_mm'"):
        to_si(dict(PAPER_OPTIMUM, bond_radius_mmm=2.0))


def _config_with(index, **change):
    cfg = copy.deepcopy(CONFIG)
    cfg["factors"][index].update(change)
    return cfg


@pytest.mark.parametrize("index, change, key, text", [
    (10, {"name": "bond_raduis"}, "factors[10].name", "did you mean 'bond_radius'"),
    (10, {"unit": "m"}, "factors[10].name", "is given in 'mm', not 'm'"),
    (5, {"high": 1.5}, "factors[5].high", "is outside (0, 1]"),
    (8, {"low": -0.2}, "factors[8].low", "must be positive"),
])
def test_bad_factor_entries_are_refused_when_the_config_is_read(index, change, key, text):
    with pytest.raises(InputError) as exc:
        check_config(_config_with(index, **change))
    assert key in str(exc.value) and text in str(exc.value)


def test_replay_mode_does_not_need_the_models_names():
    cfg = _config_with(10, name="my_own_factor")
    cfg["responses"] = "paper"
    check_config(cfg)


def test_the_typed_parameter_set_is_the_table():
    """PotModel has one field per row of the table, in its order, and holds what to_si gives."""
    import math
    from dataclasses import fields
    from potcal.model.params import PotModel, pot_model
    assert [f.name for f in fields(PotModel)] == [p.si_key for p in TABLE]
    extras = dict(PAPER_OPTIMUM, bond_unloading_stiffness_ratio=30.0, bond_compressive_strength_MPa=0.002,
                  yield_pressure_pot_steel_MPa=0.11)
    m = pot_model(extras)
    assert m.as_si_dict() == to_si(extras)
    assert pot_model(dict(PAPER_OPTIMUM)).bond_unloading_stiffness_ratio is None    # absent: off
    with pytest.raises(ScenarioError, match="bond_radius_mm: expected a finite number"):
        pot_model(dict(PAPER_OPTIMUM, bond_radius_mm="2"))
    law = m.bond_law()
    assert (law.normal_stiffness, law.shear_stiffness) == (0.53e6, 0.53e6)            # X9 both
    assert (law.normal_strength, law.shear_strength) == (0.11e6, 0.11e6)              # X10 both
    assert law.radius == 1.97e-3 and law.unloading_stiffness_ratio == 30.0
    assert law.compressive_strength == pytest.approx(2000.0)
    off = pot_model(dict(PAPER_OPTIMUM)).bond_law()
    assert off.compressive_strength == math.inf and off.unloading_stiffness_ratio == 1.0
    assert m.with_bond_radius(3e-3).bond_radius == 3e-3 and m.bond_radius == 1.97e-3


def test_the_refusals_say_what_is_known_and_what_is_plausible():
    with pytest.raises(ScenarioError, match=r"zzz: unknown parameter \(known: pot_poisson_ratio, pot_shear_modulus_MPa"):
        to_si(dict(PAPER_OPTIMUM, zzz=1.0))
    with pytest.raises(ScenarioError, match=r"yield_pressure_pot_steel_MPa: 5e\+06 MPa is an implausible magnitude "
                                            r"\(expected 0.001 to 100000 MPa\)$"):
        to_si(dict(PAPER_OPTIMUM, yield_pressure_pot_steel_MPa=5e6))
