"""potcal.synthesize on noise-free data sets, against the effective contact called directly (issue 38)."""
import json
import math
from dataclasses import replace

import numpy as np
import pandas as pd
import pytest

from potcal import synthesize as sy
from potcal.discrepancy.emulator import Emulator
from potcal.errors import InputError
from potcal.model.effective_contact import drop_response


@pytest.fixture
def em():
    return Emulator.read(sy.REFERENCE_EMULATOR)


def _run(tmp_path, em, effect="none", magnitude=0.0, **kw):
    out = tmp_path / f"{effect}-{magnitude}"
    truth = sy.synthesize(effect, magnitude, 4, 0.0, out, tmp_path / f"{effect}-{magnitude}.json", em, **kw)
    read = {n: pd.read_csv(out / f) for n, f in (("impacts", "impacts.csv"), ("bounce", "bounce.csv"),
                                                  ("pots", "pots.csv"), ("tilt", "tilt.csv"))}
    imp = read["impacts"]
    imp["force"] = imp.mean_pressure_kPa * imp.contact_area_mm2 * 1e-3
    return truth, read


def _peak(em, truth, h_mm, mass=None, **kw):
    p = truth["parameters"]
    return drop_response(mass or p["pot_mass_kg"], h_mm * 1e-3, em.stiffness, em.exponent, p["damping_ratio"],
                         **kw)


def test_nothing_planted_is_the_effective_contact_at_the_drawn_level(tmp_path, em):
    truth, s = _run(tmp_path, em, heights_mm=(50, 350), trials_per_height=3, rebounds_per_height=2, n_pots=4)
    p = truth["parameters"]
    ref = _peak(em, truth, 350)["peak_force"]
    scale = p["force_350mm_pot_N"] / ref
    assert p["stiffness_factor"] == pytest.approx(scale ** (em.exponent + 1), rel=1e-12)
    assert 5 <= p["force_350mm_pot_N"] <= 9 and 0.15 <= p["restitution"] <= 0.35
    imp = s["impacts"]
    assert len(imp) == 12 and imp.specimen.tolist() == ["pot"] * 6 + ["seedling"] * 6
    assert imp.drop_height_mm.tolist() == [50, 50, 50, 350, 350, 350] * 2
    for _, r in imp.iterrows():
        assert r.force == pytest.approx(_peak(em, truth, r.drop_height_mm)["peak_force"] * scale, rel=2e-4)
    area = len(em.sensel_fractions) * em.sensel_area_m2 * 1e6
    assert (imp.contact_area_mm2 == round(area, 2)).all()
    assert sorted(imp.order) == list(range(1, 13)) and imp.trial.tolist() == list(range(1, 13))
    pots = s["pots"]
    assert pots.pot_id.tolist() == ["P01", "P02", "P03", "P04"] and pots.wet_mass_g.nunique() == 4
    assert p["pot_mass_kg"] == pytest.approx(pots.wet_mass_g.mean() * 1e-3, rel=1e-12)
    water = (pots.wet_mass_g - pots.dry_mass_g) / pots.wet_mass_g * 100
    by_pot = dict(zip(pots.pot_id, water))
    for pid, w in zip(imp.pot_id, imp.water_content_pct):
        assert w == pytest.approx(by_pot[pid], abs=0.006)
    b = s["bounce"]
    steel = b[b.pair == "pot-steel"]
    assert steel.drop_height_mm.tolist() == [50, 50, 350, 350] and (b.pair == "pot-pot").sum() == 10
    for _, r in steel.iterrows():
        e = _peak(em, truth, r.drop_height_mm)["restitution"]
        assert r.rebound_height_mm == pytest.approx(r.drop_height_mm * e * e, abs=6e-4)
    assert len(s["tilt"]) == 20
    assert truth["design"] == {"heights_mm": [50.0, 350.0], "trials_per_height": 3, "rebounds_per_height": 2}
    assert truth["irreducible_rmse_N"] == pytest.approx(0.0, abs=1e-12)
    assert json.loads((tmp_path / "none-0.0.json").read_text()) == json.loads(json.dumps(truth))


@pytest.mark.parametrize("effect, magnitude", [("added_mass", 0.3), ("force_offset", 0.2), ("sensor_drift", -0.25),
                                               ("water_content", 0.2)])
def test_a_planted_effect_is_the_stated_change(tmp_path, em, effect, magnitude):
    base, s0 = _run(tmp_path, em, heights_mm=(150, 350), trials_per_height=3, rebounds_per_height=1)
    truth, s = _run(tmp_path, em, effect, magnitude, heights_mm=(150, 350), trials_per_height=3,
                    rebounds_per_height=1)
    f0, f = s0["impacts"].force.to_numpy(), s["impacts"].force.to_numpy()
    imp = s["impacts"]
    v, p = truth["candidate_parameter"], truth["parameters"]
    if effect == "added_mass":
        assert v == magnitude
        for i, r in imp.iterrows():
            m = p["pot_mass_kg"] * (1.3 if r.specimen == "seedling" else 1.0)
            ratio = _peak(em, truth, r.drop_height_mm, m)["peak_force"] / _peak(em, truth, r.drop_height_mm)[
                "peak_force"]
            assert f[i] / f0[i] == pytest.approx(ratio, rel=5e-4)
        assert (f[6:] > f0[6:] * 1.1).all()
    elif effect == "force_offset":
        np.testing.assert_allclose(f - f0, 0.2 * p["force_350mm_pot_N"], atol=5e-4)
    elif effect == "sensor_drift":
        n = len(imp)
        np.testing.assert_allclose(f / f0, 1.0 - 0.25 * (imp.order.to_numpy() - 1) / (n - 1), rtol=5e-4)
    else:
        w = imp.water_content_pct.to_numpy()
        assert v == pytest.approx(math.log1p(0.2) * (em.exponent + 1) / (62.47 - 58.78), rel=1e-12)
        pots = s["pots"]
        water = ((pots.wet_mass_g - pots.dry_mass_g) / pots.wet_mass_g * 100).mean()
        np.testing.assert_allclose(np.log(f / f0), v * (w - water) / (em.exponent + 1), atol=2e-3)


def test_damping_and_yield_are_planted_at_their_magnitude(tmp_path, em):
    truth, s = _run(tmp_path, em, "rate_dependent_damping", 0.2, heights_mm=(50, 350), trials_per_height=2,
                    rebounds_per_height=1)
    p = truth["parameters"]
    t_ref = _peak(em, truth, 350)["contact_duration"]
    e = [_peak(em, truth, h, damping_time=truth["candidate_parameter"] * t_ref)["restitution"] for h in (50, 350)]
    assert 1 - e[1] / e[0] == pytest.approx(0.2, abs=1e-8)
    steel = s["bounce"][s["bounce"].pair == "pot-steel"]
    np.testing.assert_allclose(steel.rebound_height_mm, [50 * e[0] ** 2, 350 * e[1] ** 2], atol=6e-4)
    y = sy.planted_value("plastic_yield", 0.1, em, p["damping_ratio"], p["pot_mass_kg"])
    ref = _peak(em, truth, 350)["peak_force"]
    assert 1 - _peak(em, truth, 350, yield_force=y * ref)["peak_force"] / ref == pytest.approx(0.1, abs=1e-8)
    q = sy.planted_value("sensor_saturation", 0.12, em, p["damping_ratio"], p["pot_mass_kg"])
    from potcal.model.effective_contact import saturated_fraction
    assert 1 - saturated_fraction(1.0, em.sensel_fractions, 1.0, q) == pytest.approx(0.12, abs=1e-8)
    assert sy.planted_value("plastic_yield", 0.0, em, p["damping_ratio"], p["pot_mass_kg"]) == 0.0
    with pytest.raises(InputError, match=r"option --effect: expected one of none, sensor_sampling, .*, got 'x'"):
        sy.MAGNITUDES["x"] = ("test", (0.0, 1.0))
        try:
            sy.planted_value("x", 0.5, em, p["damping_ratio"], p["pot_mass_kg"])
        finally:
            del sy.MAGNITUDES["x"]


def test_the_refusals_name_their_option(tmp_path, em):
    for kw, option in ((dict(noise_cv=1.0), "--noise-cv"), (dict(trials_per_height=1), "--trials-per-height"),
                       (dict(heights_mm=(50, 0)), "--heights-mm")):
        args = dict(effect="none", magnitude=0.0, seed=0, noise_cv=0.05, out_dir=tmp_path / "o", emulator=em)
        args.update(kw)
        with pytest.raises(InputError, match=f"^option {option}: expected"):
            sy.synthesize(**args)
    with pytest.raises(InputError, match=r"^option --magnitude: expected for added_mass a magnitude in \[0, 0.5\]"):
        sy.check_magnitude("added_mass", 0.6)
    with pytest.raises(InputError) as err:
        sy.check_targets(tmp_path / "sheets", tmp_path / "sheets" / "truth.json", ["pots"])
    assert str(err.value).endswith(f", got '{tmp_path / 'sheets' / 'truth.json'}'")


def test_one_sensel_at_least(tmp_path, em):
    bare = replace(em, sensel_fractions=[])
    _, s = _run(tmp_path, bare, heights_mm=(350,), trials_per_height=2, rebounds_per_height=0)
    assert (s["impacts"].contact_area_mm2 == round(em.sensel_area_m2 * 1e6, 2)).all()


def test_the_command_plants_at_the_default_heights(tmp_path):
    assert sy.main(["--effect", "none", "-o", str(tmp_path / "s"), "--truth", str(tmp_path / "t.json"),
                    "--trials-per-height", "2", "--rebounds-per-height", "1"]) == 0
    truth = json.loads((tmp_path / "t.json").read_text())
    assert truth["design"]["heights_mm"] == [50.0, 150.0, 250.0, 350.0]
    assert pd.read_csv(tmp_path / "s" / "impacts.csv").drop_height_mm.unique().tolist() == [50, 150, 250, 350]
