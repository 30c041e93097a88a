"""reconstruct.py's branches the shipped sheets never take (issue 38, the survivors of its mutation run): the
last pot's water content pinned by the draw (it must swap with a free one: the last balances the wet mass), a
pinned pot's wet mass changed by the least that reaches its water content, a reading at the sensor's ceiling
(never drawn), and with exact means the last trial of a cell within three force CVs of its own expected force."""
import numpy as np
import pytest

from potcal import reconstruct as rc


class _Normal:
    """A stand-in Generator whose normal() returns the given wet masses (g)."""

    def __init__(self, wet_g):
        self.wet_g = np.asarray(wet_g, float)

    def normal(self, mean, sd, size):
        assert size == len(self.wet_g)
        return self.wet_g.copy()


def _least_change(wet_c, w):
    """(wet, dry) in 0.01 g: of the wet masses within 0.30 g of the drawn one, those whose water content
    (wet - dry) / wet, dry rounded from wet (1 - w), comes closest to w; of them the least change (the
    lighter on a tie)."""
    cands = []
    for dw in range(-30, 31):
        wc = wet_c + dw
        dc = int(round(wc * (1 - w / 100)))
        cands.append((abs((wc - dc) / wc * 100 - w), abs(dw), dw, wc, dc))
    least = min(c[0] for c in cands)
    best = min((c for c in cands if c[0] <= least + 1e-12), key=lambda c: (c[1], c[2]))
    return best[3], best[4]


def test_a_pinned_last_pot_swaps_and_pinned_pots_change_their_mass_the_least(monkeypatch):
    # 62.5 % and 57.5 % are reached exactly by many wet masses (every 8 and every 40 in 0.01 g): the least change
    water = rc.TrialSpec(n=4, mean=60.0, sd=1.0, lo=57.5, hi=62.5, exact_mean=False)
    spec = rc.PotSpec(n=4, wet_mass_mean_g=15.0, water=water)
    drawn = np.array([60.1, 57.5, 61.0, 62.5])            # the last pinned: it swaps with the first free pot
    monkeypatch.setattr(rc, "draw_trials", lambda rng, s: drawn.copy())
    pots = rc.pots_sheet(_Normal([15.1, 14.9, 15.2, 14.8]), spec)
    w = [62.5, 57.5, 61.0, 60.1]
    wet0, dry0 = _least_change(1510, 62.5)
    wet1, dry1 = _least_change(1490, 57.5)
    assert (wet0, wet1) == (1512, 1480)                     # +0.02 g (not 1480's -0.30 g), -0.10 g
    wet_last = 1500 * 4 - wet0 - wet1 - 1520                 # the last balances the mean to 15 g exactly
    expected_wet = [wet0, wet1, 1520, wet_last]
    expected_dry = [dry0, dry1, int(round(1520 * (1 - 61.0 / 100))), int(round(wet_last * (1 - 60.1 / 100)))]
    assert np.rint(pots.wet_mass_g.to_numpy() * 100).astype(int).tolist() == expected_wet
    assert np.rint(pots.dry_mass_g.to_numpy() * 100).astype(int).tolist() == expected_dry
    wc = rc.water_content_pct(pots).to_numpy()
    assert wc[0] == pytest.approx(62.5, abs=1e-9) and wc[1] == pytest.approx(57.5, abs=1e-9)
    assert wc.tolist() == pytest.approx(w, abs=0.05)


@pytest.mark.parametrize("seed", range(12))
def test_the_pots_keep_their_pinned_range_and_mean_whatever_the_draw(seed):
    pots = rc.pots_sheet(np.random.default_rng(seed))
    spec = rc.PotSpec()
    wc = rc.water_content_pct(pots)
    assert round(wc.min(), 2) == spec.water.lo and round(wc.max(), 2) == spec.water.hi
    assert int(np.rint(pots.wet_mass_g * 100).sum()) == int(round(spec.wet_mass_mean_g * 100)) * spec.n


def test_some_draws_pin_the_last_pot():
    # the branch above is taken: of these seeds' draws, some end on a pinned value
    spec = rc.PotSpec()
    last = [rc.draw_trials(np.random.default_rng(s), spec.water)[-1] for s in range(12)]
    assert any(v in (spec.water.lo, spec.water.hi) for v in last)


def _pots():
    return rc.pots_sheet(np.random.default_rng(0))


def test_a_reading_at_the_sensors_ceiling_is_never_drawn():
    q = rc._FORCE_QUANTUM_N
    exact = rc.ImpactNoise(force_cv=0.0, sensel_sd=0.0)
    top = int(round(rc.SENSOR_MAX_KPA * 100))                 # 179.00 kPa in 0.01 kPa
    below = rc.impacts_sheet(np.random.default_rng(0), [rc.ImpactCell("pot", 350, (top - 1) * 10 * q, 10, n=3)],
                             _pots(), exact, exact_means=False, max_tries=5)
    assert below.mean_pressure_kPa.tolist() == [(top - 1) / 100] * 3
    with pytest.raises(RuntimeError, match="could not draw impact trials"):
        rc.impacts_sheet(np.random.default_rng(0), [rc.ImpactCell("pot", 350, top * 10 * q, 10, n=3)], _pots(), exact,
                         exact_means=False, max_tries=5)


@pytest.mark.parametrize("seed", range(20))
def test_with_exact_means_the_last_trial_is_near_its_own_expected_force(seed):
    # an order drift of 2 % a trial over 3 trials: the trials' expected forces differ by up to 4 %, more than
    # the last trial's check of 3 CVs (6 %) can tell from another trial's
    cv, drift, f = 0.02, 0.02, 5.0
    cell = rc.ImpactCell("pot", 350, f, 20, n=3)
    sheet = rc.impacts_sheet(np.random.default_rng(seed), [cell], _pots(), rc.ImpactNoise(force_cv=cv, sensel_sd=0.6),
                             rc.ImpactEffects(order_drift=drift))
    force = sheet.mean_pressure_kPa * sheet.contact_area_mm2 * 1e-3
    assert force.mean() == pytest.approx(f, abs=rc._FORCE_QUANTUM_N)
    last = sheet.iloc[-1]
    expected = f * (1 + drift * (last.order - 1))
    assert abs(force.iloc[-1] / expected - 1) <= 3 * cv + 1e-9
