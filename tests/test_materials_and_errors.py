"""dem.materials, dem.errors and potcal.errors on closed forms and whole messages (issue 38: their mutation runs)."""
import math

import numpy as np
import pytest

from dem import materials as mt
from dem.errors import BlowUpError, ScenarioError, TimeStepError, exit_code
from potcal.errors import InputError


def test_moduli_and_mixing_rules():
    assert mt.shear_from_youngs(2.6e9, 0.3) == pytest.approx(1e9, rel=1e-15)
    assert mt.youngs_from_shear(1e9, 0.3) == pytest.approx(2.6e9, rel=1e-15)
    assert mt.effective_youngs_modulus(1e9, 0.5, 3e9, 0.0) == pytest.approx(1 / (0.75e-9 + 1 / 3e9), rel=1e-15)
    assert mt.effective_youngs_modulus(2e9, 0.0, 2e9, 0.0) == pytest.approx(1e9, rel=1e-15)
    assert mt.effective_youngs_modulus(3e9, 0.0, 1e9, 0.5) == pytest.approx(1 / (1 / 3e9 + 0.75e-9), rel=1e-15)
    assert mt.effective_shear_modulus(1e9, 0.5, 2e9, 0.0) == pytest.approx(1 / (1.5e-9 + 1e-9), rel=1e-15)


def test_sphere_mass_inertia_and_rayleigh_step():
    np.testing.assert_allclose(mt.sphere_mass([1.0, 0.5], 3.0), [4 * math.pi, 0.5 * math.pi], rtol=1e-15)
    np.testing.assert_allclose(mt.sphere_inertia([2.0, 1.0], [1.0, 3.0]), [0.8, 3.6], rtol=1e-15)
    assert mt.rayleigh_time_step(0.01, 2500.0, 1e8, 0.25) == pytest.approx(
        math.pi * 0.01 * math.sqrt(2500 / 1e8) / (0.1631 * 0.25 + 0.8766), rel=1e-15)
    assert mt.rayleigh_time_step(1.0, 1.0, 1.0, 0.0) == pytest.approx(math.pi / 0.8766, rel=1e-15)


def test_edem_damping_ratio_and_its_restitution():
    assert mt.edem_damping_ratio(1.0) == 0.0 and mt.edem_damping_ratio(1.5) == 0.0
    le = math.log(0.5)
    assert mt.edem_damping_ratio(0.5) == pytest.approx(le / math.sqrt(le * le + math.pi ** 2), rel=1e-15)
    assert mt.edem_damping_ratio(math.exp(-math.pi)) == pytest.approx(-1 / math.sqrt(2), rel=1e-15)
    assert mt.hertz_restitution(0.0) == 1.0
    # Hertz with EDEM's damping rebounds with the restitution its beta was mapped from
    for e in (0.2, 0.5, 0.9):
        assert mt.hertz_restitution(mt.edem_damping_ratio(e)) == pytest.approx(e, abs=1e-7)
    assert mt.hertz_restitution(-0.3) == mt.hertz_restitution(0.3)
    assert mt.hertz_restitution(-0.1) > mt.hertz_restitution(-0.4) > mt.hertz_restitution(-0.9) > 0


def test_hertz_impact_closed_form():
    e_star, r_star, m_star, v = 1e8, 0.01, 0.004, 3.0
    delta, force, duration = mt.hertz_impact(e_star, r_star, m_star, v)
    assert delta == pytest.approx((15 * m_star * v ** 2 / (16 * e_star * math.sqrt(r_star))) ** 0.4, rel=1e-14)
    assert force == pytest.approx(4 / 3 * e_star * math.sqrt(r_star) * delta ** 1.5, rel=1e-14)
    # energy: the work of the Hertz force to the peak is the kinetic energy
    assert 2 / 5 * force * delta == pytest.approx(0.5 * m_star * v ** 2, rel=1e-12)
    assert duration == pytest.approx(2.868265699 * (m_star ** 2 / (r_star * e_star ** 2 * v)) ** 0.2, rel=1e-14)
    assert duration == pytest.approx(2.9432 * delta / v, rel=1e-4)          # T = 2.94 delta_max / v


def test_exit_codes(capsys):
    def ok(args):
        assert args == ["a"]
    assert exit_code(ok, ["a"]) == 0 and capsys.readouterr().err == ""

    def bad(_):
        raise TimeStepError("dt too large")
    assert exit_code(bad, []) == 2 and capsys.readouterr().err == "error: dt too large\n"

    def unstable(_):
        raise BlowUpError("NaN at step 3")
    assert exit_code(unstable, []) == 3 and capsys.readouterr().err == "error: NaN at step 3\n"

    def other(_):
        raise KeyError("x")
    with pytest.raises(KeyError):
        exit_code(other, [])
    assert issubclass(TimeStepError, ScenarioError) and issubclass(ScenarioError, ValueError)


def test_input_error_messages():
    e = InputError("sheets/impacts.csv", "a number", line=4, column="drop_height_mm", got="x", row_label="trial 3")
    assert str(e) == "sheets/impacts.csv, line 4 (trial 3), column 'drop_height_mm': expected a number, got 'x'"
    assert (e.file, e.line, e.column, e.key, e.option, e.expected, e.got, e.row_label) == (
        "sheets/impacts.csv", 4, "drop_height_mm", None, None, "a number", "x", "trial 3")
    assert str(InputError(None, "at least 1", option="--cores", got=0)) == "option --cores: expected at least 1, got 0"
    assert str(InputError("c.yaml", "a mapping", key="dem")) == "c.yaml, config key 'dem': expected a mapping"
    assert str(InputError("f", "x", line=0)) == "f, line 0: expected x"
    assert str(InputError("f", "x", column=0, got=None)) == "f, column '0': expected x"
    e = InputError("f", "y", key="k", option="-o", line=2, column="c", got=[1])
    assert str(e) == "f, line 2, column 'c', config key 'k', option -o: expected y, got [1]"
    assert isinstance(e, ValueError)
