"""potcal.discrepancy.forward against the effective contact called directly (issue 38: its mutation run)."""
import math
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest

from potcal.discrepancy.emulator import Emulator
from potcal.discrepancy.forward import Forward
from potcal.model.effective_contact import drop_response, saturated_fraction
from potcal.synthesize import REFERENCE_EMULATOR

BETA = -0.3


@pytest.fixture
def em():
    return Emulator.read(REFERENCE_EMULATOR)


def _obs(em, use_water=True, use_order=True):
    trials = pd.DataFrame({"specimen": ["pot", "seedling", "pot", "seedling", "pot"],
                           "drop_height_m": [0.05, 0.05, 0.35, 0.35, 0.05],
                           "force_N": 1.0, "water_content_pct": [58.0, 60.0, 61.0, 62.0, 59.0],
                           "order_frac": [0.0, 0.25, 0.5, 0.75, 1.0]})
    rebounds = pd.DataFrame({"drop_height_m": [0.05, 0.35, 0.05], "restitution": 0.5})
    return SimpleNamespace(trials=trials, rebounds=rebounds, pot_mass_kg=em.pot_mass_kg, use_water=use_water,
                           use_order=use_order)


def _drop(em, mass, h, **kw):
    return drop_response(mass, h, em.stiffness, em.exponent, BETA, **kw)


def test_no_candidate_is_the_effective_contact_relative_to_350_mm(em):
    fw = Forward(em)
    obs = _obs(em)
    m = em.pot_mass_kg
    ref = _drop(em, m, em.reference_height_m)
    assert fw.reference(BETA, m)["peak_force"] == ref["peak_force"]
    logf, var, mean, loge, mix = fw.predict(obs, None, 0.0, BETA)
    expected = [math.log(_drop(em, m, h)["peak_force"] / ref["peak_force"]) for h in obs.trials.drop_height_m]
    np.testing.assert_allclose(logf, expected, rtol=1e-12)
    np.testing.assert_allclose(mean, np.exp(expected), rtol=1e-12)
    assert mix is None and not var.any()
    np.testing.assert_allclose(loge, [math.log(_drop(em, m, h)["restitution"]) for h in obs.rebounds.drop_height_m],
                               rtol=1e-12)
    # the trials and rebounds given replace the observations'
    logf2, *_, loge2, _ = fw.predict(obs, None, 0.0, BETA, obs.trials.iloc[2:4], obs.rebounds.iloc[:1])
    np.testing.assert_allclose(logf2, expected[2:4], rtol=1e-12) and len(loge2) == 1
    assert len(loge2) == 1 and loge2[0] == pytest.approx(loge[0])


def test_added_mass_weighs_the_seedlings_only(em):
    fw = Forward(em)
    obs = _obs(em)
    m = em.pot_mass_kg
    logf, *_ = fw.predict(obs, "added_mass", 0.4, BETA)
    ref = _drop(em, m, em.reference_height_m)["peak_force"]
    for i, (spec, h) in enumerate(zip(obs.trials.specimen, obs.trials.drop_height_m)):
        mass = m * 1.4 if spec == "seedling" else m
        assert logf[i] == pytest.approx(math.log(_drop(em, mass, h)["peak_force"] / ref), rel=1e-12)
    assert logf[1] > logf[0]


def test_rate_dependent_damping_and_plastic_yield_act_on_force_and_rebound(em):
    fw = Forward(em)
    obs = _obs(em)
    m = em.pot_mass_kg
    ref = _drop(em, m, em.reference_height_m)
    f_ref, t_ref = ref["peak_force"], ref["contact_duration"]
    logf, _, _, loge, _ = fw.predict(obs, "rate_dependent_damping", 0.3, BETA)
    np.testing.assert_allclose(logf, [math.log(_drop(em, m, h, damping_time=0.3 * t_ref)["peak_force"] / f_ref)
                                      for h in obs.trials.drop_height_m], rtol=1e-12)
    np.testing.assert_allclose(loge, [math.log(_drop(em, m, h, damping_time=0.3 * t_ref)["restitution"])
                                      for h in obs.rebounds.drop_height_m], rtol=1e-12)
    logf, _, _, loge, _ = fw.predict(obs, "plastic_yield", 0.5, BETA)
    np.testing.assert_allclose(logf, [math.log(_drop(em, m, h, yield_force=0.5 * f_ref)["peak_force"] / f_ref)
                                      for h in obs.trials.drop_height_m], rtol=1e-12)
    np.testing.assert_allclose(loge, [math.log(max(_drop(em, m, h, yield_force=0.5 * f_ref)["restitution"], 1e-6))
                                      for h in obs.rebounds.drop_height_m], rtol=1e-12)
    # a yield force at the peak or above: elastic
    np.testing.assert_allclose(fw.predict(obs, "plastic_yield", 1.0, BETA)[0], fw.predict(obs, None, 0.0, BETA)[0])


def test_sensor_sampling_is_a_mixture_over_phases(em):
    fw = Forward(em, n_phases=16)
    obs = _obs(em)
    m = em.pot_mass_kg
    ref = _drop(em, m, em.reference_height_m)
    logf, var, mean, loge, mix = fw.predict(obs, "sensor_sampling", 0.5, BETA)
    assert mix.shape == (5, 16)
    for i, h in enumerate(obs.trials.drop_height_m):
        r = _drop(em, m, h, scan_interval=0.5 * ref["contact_duration"], n_phases=16)
        lf = math.log(r["peak_force"] / ref["peak_force"])
        lu = np.log(np.maximum(r["sampled_fractions"], 1e-3))
        np.testing.assert_allclose(mix[i], lf + lu, rtol=1e-12)
        assert logf[i] == pytest.approx(lf + lu.mean(), rel=1e-12) and var[i] == pytest.approx(lu.var(), rel=1e-12)
        assert mean[i] == pytest.approx(math.exp(lf) * np.maximum(r["sampled_fractions"], 1e-3).mean(), rel=1e-12)
    assert var.min() > 0
    # the rebounds do not see the scan
    np.testing.assert_allclose(loge, fw.predict(obs, None, 0.0, BETA)[3], rtol=1e-12)
    # a scan interval of at most 1e-3 contact durations: no sampling
    assert fw.predict(obs, "sensor_sampling", 1e-3, BETA)[4] is None
    assert fw.predict(obs, "sensor_sampling", 2e-3, BETA)[4] is not None


def test_sensor_saturation_clips_the_reading(em):
    fw = Forward(em)
    obs = _obs(em)
    m = em.pot_mass_kg
    f_ref = _drop(em, m, em.reference_height_m)["peak_force"]
    base = fw.predict(obs, None, 0.0, BETA)[0]
    logf, _, mean, _, _ = fw.predict(obs, "sensor_saturation", 0.02, BETA)
    for i, h in enumerate(obs.trials.drop_height_m):
        x = _drop(em, m, h)["peak_force"] / f_ref
        g = saturated_fraction(x, em.sensel_fractions, 1.0, 0.02)
        assert logf[i] == pytest.approx(base[i] + math.log(max(g, 1e-6)), rel=1e-12)
        assert mean[i] == pytest.approx(math.exp(logf[i]), rel=1e-12)
    assert (logf < base - 0.1).all()
    np.testing.assert_allclose(fw.predict(obs, "sensor_saturation", 1.0, BETA)[0], base)   # no clipping at 1


def test_water_content_and_drift_as_covariates(em):
    fw = Forward(em)
    obs = _obs(em)
    base_logf, _, base_mean, _, _ = fw.predict(obs, None, 0.0, BETA)
    logf, _, mean, _, _ = fw.predict(obs, "water_content", 0.2, BETA)
    w = obs.trials.water_content_pct.to_numpy()
    adj = 0.2 * (w - w.mean()) / (em.exponent + 1.0)
    np.testing.assert_allclose(logf, base_logf + adj, rtol=1e-12)
    np.testing.assert_allclose(mean, base_mean * np.exp(adj), rtol=1e-12)
    # the mean is the observations' (all trials), even for a subset
    sub = obs.trials.iloc[:2]
    logf_sub = fw.predict(obs, "water_content", 0.2, BETA, sub)[0]
    np.testing.assert_allclose(logf_sub, base_logf[:2] + adj[:2], rtol=1e-12)
    logf, _, mean, _, _ = fw.predict(obs, "sensor_drift", -0.4, BETA)
    adj = np.log(1.0 - 0.4 * obs.trials.order_frac.to_numpy())
    np.testing.assert_allclose(logf, base_logf + adj, rtol=1e-12)
    np.testing.assert_allclose(mean, base_mean * np.exp(adj), rtol=1e-12)
    # a drift past -100 %: the reading floors at 1e-3 of the level
    logf = fw.predict(obs, "sensor_drift", -2.0, BETA)[0]
    assert logf[-1] == pytest.approx(base_logf[-1] + math.log(1e-3), rel=1e-12)
    # covariates not in evidence: nothing
    off = _obs(em, use_water=False, use_order=False)
    np.testing.assert_allclose(fw.predict(off, "water_content", 0.2, BETA)[0], base_logf)
    np.testing.assert_allclose(fw.predict(off, "sensor_drift", -0.4, BETA)[0], base_logf)


def test_drops_and_groups_are_memoised(em):
    fw = Forward(em)
    obs = _obs(em)
    fw.predict(obs, None, 0.0, BETA)
    assert len(fw._cache) == 2           # 50 and 350 mm (the reference is the 350 mm drop)
    assert "pulse" not in next(iter(fw._cache.values()))
    first = fw._indices(obs.trials, ["specimen", "drop_height_m"])
    assert fw._indices(obs.trials, ["specimen", "drop_height_m"]) is first
    assert sorted(len(i) for _, i in first) == [1, 1, 1, 2]
    assert [k for k, _ in fw._indices(obs.rebounds, ["drop_height_m"])] == [0.05, 0.35]


def test_plastic_yield_at_its_off_value_does_nothing_above_350_mm(em):
    """yield_force_rel = 1 is the catalogue's 'off': no yield at all, also for drops higher than the 350 mm
    reference, whose elastic force would pass the reference peak."""
    fw = Forward(em)
    obs = _obs(em)
    obs.trials = pd.DataFrame({"specimen": ["pot"], "drop_height_m": [0.5], "force_N": 1.0,
                               "water_content_pct": 60.0, "order_frac": 0.0})
    obs.rebounds = pd.DataFrame({"drop_height_m": [0.5], "restitution": 0.5})
    off = fw.predict(obs, "plastic_yield", 1.0, BETA)
    none = fw.predict(obs, None, 0.0, BETA)
    assert off[0][0] == none[0][0] and off[3][0] == none[3][0]
    assert fw.predict(obs, "plastic_yield", 0.999, BETA)[3][0] < none[3][0]     # it yields: a lower rebound


def test_the_drop_cache_tells_damping_ratios_apart(em):
    fw = Forward(em)
    obs = _obs(em)
    first = fw.predict(obs, None, 0.0, -0.3)
    second = fw.predict(obs, None, 0.0, -0.2)
    fresh = Forward(em).predict(obs, None, 0.0, -0.2)
    for got, want in zip(second[:4], fresh[:4]):
        np.testing.assert_array_equal(got, want)
    assert not np.array_equal(first[3], second[3])
    # equal to 12 decimals: one drop
    n = len(fw._cache)
    fw.predict(obs, None, 0.0, -0.2 + 3e-13)
    assert len(fw._cache) == n
    fw.predict(obs, None, 0.0, -0.2 + 2e-12)
    assert len(fw._cache) == n + 2
