"""The discrepancy stage on planted-effect data sets: it must name what was planted, say `none` when
nothing was, and `unexplained` for an effect outside its catalogue.

Each data set is written by ``potcal synthesize``'s function from the reference emulator with
its own hidden truth, and analysed by the stage's function (the same one the workflow's rule calls).
The magnitudes are the stated detection limits (near-limit) and about twice them, see
``benchmarks/discrepancy/bench_detection.py`` and the README for the rates over 20 data sets each.
"""
import json
import math
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from potcal.discrepancy import CATALOGUE, Emulator, analyse, observations
from potcal.errors import InputError
from potcal.sheets import read_raw_dir
from potcal.synthesize import REFERENCE_EMULATOR, STATED_DETECTION, synthesize

# effect: (near the detection limit, clear)
MAGNITUDES = STATED_DETECTION
SEED = 11
# the physical parameter (in physical_parameters) that equals each candidate's relative parameter
PARAMETER = {"sensor_sampling": "scan_interval_rel", "sensor_saturation": "saturation_rel",
             "rate_dependent_damping": "damping_time_rel", "plastic_yield": "yield_force_rel",
             "added_mass": "added_mass_rel", "water_content": "stiffness_per_pct", "sensor_drift": "drift"}


@pytest.fixture(scope="module")
def emulator():
    return Emulator.read(REFERENCE_EMULATOR)


def run(tmp_path, emulator, effect, magnitude, seed=SEED):
    """(verdict, truth, candidates table, per-trial residuals, the sheets' folder) for one planted data set."""
    raw = tmp_path / f"{effect}-{magnitude}-{seed}"
    truth = synthesize(effect, magnitude, seed, 0.05, raw, tmp_path / f"{effect}-{magnitude}-{seed}.truth.json",
                       emulator)
    verdict, table, residuals = analyse(observations(read_raw_dir(raw), raw), emulator)
    return verdict, truth, table, residuals, raw


def _forces(raw):
    """impacts.csv read with plain pandas, with the per-trial force F = P A 1e-3 (N)."""
    imp = pd.read_csv(raw / "impacts.csv")
    imp["force_N"] = imp.mean_pressure_kPa * imp.contact_area_mm2 * 1e-3
    return imp


def _sheet_forces(raw):
    """Per-trial force F = P A 1e-3 (N) and its specimen@height condition, from impacts.csv by plain pandas."""
    imp = _forces(raw)
    return imp.force_N.to_numpy(), (imp.specimen + "@" + imp.drop_height_mm.astype(str)).to_numpy()


def test_every_catalogue_entry_has_magnitudes():
    assert set(MAGNITUDES) == {c.name for c in CATALOGUE}


# in the default run, two causes about twice their detection limit: the seedlings' own (added mass) and a
# per-sensel one (saturation), the closest candidates on the shipped data; the other five (the trends with
# trial order and water content among them, whose tests tests/test_selection.py checks piece by piece),
# and every cause at its detection limit, run with -m slow (each data set's analysis takes 20 s to a minute)
DEFAULT_RUN = ("added_mass", "sensor_saturation")


@pytest.mark.parametrize("effect, which", [
    pytest.param(effect, which, marks=() if (which == "clear" and effect in DEFAULT_RUN) else pytest.mark.slow)
    for effect in MAGNITUDES for which in ("near_limit", "clear")])
def test_planted_cause_is_named(tmp_path, emulator, effect, which):
    """The planted cause is named, its fitted parameter is the planted one, and the gain and its
    interval are what the held-out predictions give; the verdict has its documented keys."""
    m = MAGNITUDES[effect][0 if which == "near_limit" else 1]
    verdict, truth, table, res, raw = run(tmp_path, emulator, effect, m)
    for key in ("cause", "ambiguous_with", "evidence", "baseline_heldout_rmse_N", "extended_heldout_rmse_N",
                "gain", "gain_ci", "parameters_before", "parameters_after"):
        assert key in verdict
    for name, ev in verdict["evidence"].items():
        assert {"score", "fitted_parameters"} <= set(ev)
    found = verdict["cause"] == effect or (which == "near_limit" and effect in verdict["ambiguous_with"])
    assert found, (verdict["cause"], verdict["ambiguous_with"], table[["candidate", "evidence_nats", "gof_pass"]])
    # the extended model predicts held-out heights to within 1.5x the irreducible scatter
    assert verdict["extended_heldout_rmse_N"] <= 1.5 * truth["irreducible_rmse_N"]
    # the planted candidate's fitted parameter is the planted one (the truth's candidate_parameter), to
    # 20 % for the clear magnitude and 30 % near the detection limit (what the noise allows here)
    fitted = verdict["evidence"][effect]["fitted_parameters"][PARAMETER[effect]]
    assert fitted == pytest.approx(truth["candidate_parameter"], rel=0.3 if which == "near_limit" else 0.2)
    # the gain against held-out predictions recomputed from the sheet's forces: the RMSE ratio, and its
    # 95 % interval by a stratified bootstrap of our own (other generator, 10000 draws; agrees to a few
    # % of the interval's width, the Monte Carlo error of two bootstraps)
    y, cond = _sheet_forces(raw)
    e_base, e_ext = (y - res.baseline_heldout_N.to_numpy()) ** 2, (y - res.extended_heldout_N.to_numpy()) ** 2
    assert verdict["gain"] == pytest.approx(math.sqrt(e_base.mean() / e_ext.mean()), rel=1e-12)
    assert verdict["gain"] >= 1.0 - 1e-9
    rng = np.random.default_rng(2024)
    picks = np.concatenate([ix[rng.integers(0, ix.size, (10000, ix.size))]
                            for ix in (np.flatnonzero(cond == c) for c in np.unique(cond))], axis=1)
    lo, hi = np.quantile(np.sqrt(e_base[picks].mean(axis=1) / e_ext[picks].mean(axis=1)), [0.025, 0.975])
    width = hi - lo
    assert verdict["gain_ci"] == pytest.approx([lo, hi], abs=0.06 * width)


# 108: the best candidate's evidence lies between 0 and ln 100 (the naming thresholds matter); the other
# four null sets run with -m slow
@pytest.mark.parametrize("seed", [108] + [pytest.param(s, marks=pytest.mark.slow) for s in (101, 102, 103, 104)])
def test_nothing_planted_gives_none(tmp_path, emulator, seed):
    """Nothing planted: `none`.  Seed 108's best candidate (sensor_drift) has positive evidence below
    ln 100 (0.26 nats) with a baseline that passes its goodness of fit: the decisive threshold, not the
    misfit one (0), applies.  The evidence arithmetic: held-out score of the baseline minus the
    candidate's, less ln(N)/2 for its parameter, N = trials + rebounds counted in the sheets."""
    verdict, truth, table, _, raw = run(tmp_path, emulator, "none", 0.0, seed)
    assert verdict["cause"] == "none", table[["candidate", "evidence_nats", "gof_pass"]]
    bounce = pd.read_csv(raw / "bounce.csv")
    rebounds = (bounce.pair == "pot-steel") & (bounce.rebound_height_mm > 0)    # pot on steel, e > 0
    n_obs = len(pd.read_csv(raw / "impacts.csv")) + int(rebounds.sum())
    assert n_obs == 80 + 40
    penalty = 0.5 * math.log(n_obs)                        # 2.394 nats
    base = table[table.candidate == "baseline"].iloc[0]
    cand = table[table.candidate != "baseline"]
    assert verdict["rules"]["penalty_nats_per_parameter"] == pytest.approx(penalty, rel=1e-12)
    assert np.allclose(cand.penalty, penalty, rtol=1e-12)
    assert np.allclose(cand.evidence_nats, base.heldout_nll - cand.heldout_nll - penalty, rtol=0, atol=1e-9)
    for r in cand.itertuples():
        by_hand = base.heldout_nll - r.heldout_nll - penalty
        assert verdict["evidence"][r.candidate]["score"] == pytest.approx(by_hand, abs=1e-9)
    if seed == 108:
        best = cand.sort_values("evidence_nats").iloc[-1]
        assert 0.0 < best.evidence_nats < math.log(100.0) and bool(base.gof_pass), best
    # the baseline predicts held-out trials to the planted noise (the truth's rms of reading - expected)
    assert 0.97 < verdict["baseline_heldout_rmse_N"] / truth["irreducible_rmse_N"] < 1.10


@pytest.mark.slow
def test_effect_outside_the_catalogue_is_unexplained(tmp_path, emulator):
    verdict, _, table, _, _ = run(tmp_path, emulator, "force_offset", -0.25)
    assert verdict["cause"] == "unexplained", table[["candidate", "evidence_nats", "gof_pass"]]




def test_synthesize_cli_keeps_the_truth_out_of_the_data(tmp_path):
    out = tmp_path / "raw"
    cmd = [sys.executable, "-m", "potcal", "synthesize", "--effect", "plastic_yield", "--magnitude", "0.1",
           "--seed", "3", "--noise-cv", "0.05", "-o", str(out), "--truth", str(tmp_path / "truth.json")]
    res = subprocess.run(cmd, capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert sorted(p.name for p in out.iterdir()) == ["bounce.csv", "impacts.csv", "pots.csv", "tilt.csv"]
    text = " ".join(p.read_text() for p in out.iterdir())
    assert "plastic" not in text and "yield" not in text
    truth = json.loads((tmp_path / "truth.json").read_text())
    assert truth["effect"] == "plastic_yield" and truth["magnitude"] == 0.1
    sheets = read_raw_dir(out)           # the sheets pass the workflow's validation
    assert set(sheets["bounce"].drop_height_mm) == {50, 150, 250, 350}   # rebounds at every height
    bad = subprocess.run(cmd[:-2] + ["--truth", str(out / "truth.json")], capture_output=True, text=True)
    assert bad.returncode == 2 and "truth" in bad.stderr
    bad = subprocess.run(cmd[:7] + ["0.9"] + cmd[8:], capture_output=True, text=True)
    assert bad.returncode == 2 and "--magnitude" in bad.stderr and "0.4" in bad.stderr


def test_shipped_data_provenance_limits_the_evidence(emulator):
    from potcal.discrepancy import active_candidates
    from support import RAW

    obs = observations(read_raw_dir(RAW), RAW)
    assert obs.sigma_force is not None          # trial scatter is reconstructed: assumed, not evidence
    assert not obs.use_water and not obs.use_order
    assert "water_content" not in active_candidates(obs) and "sensor_drift" not in active_candidates(obs)
    assert any("water_content_pct" in n for n in obs.notes)
    # condition means are the published Table 2 values
    t = obs.trials
    m = t[(t.specimen == "pot") & ((t.drop_height_m - 0.35).abs() < 1e-9)].force_N
    assert m.nunique() == 1 and m.iloc[0] == pytest.approx(6.84, rel=2e-3)


def test_bad_provenance_names_line_and_column(tmp_path):
    import shutil

    from support import RAW

    for f in ("pots.csv", "bounce.csv", "tilt.csv", "impacts.csv"):
        shutil.copy(RAW / f, tmp_path / f)
    (tmp_path / "provenance.csv").write_text("sheet,column,status,note\nimpacts.csv,order,guessed,x\n")
    with pytest.raises(InputError) as e:
        observations(read_raw_dir(tmp_path), tmp_path)
    msg = str(e.value)
    assert "provenance.csv" in msg and "line 2" in msg and "status" in msg and "guessed" in msg


def test_synthetic_scatter_is_the_requested_noise_cv(tmp_path, emulator):
    """`--noise-cv C` is the coefficient of variation of every reading: log-normal noise whose log
    standard deviation is sqrt(ln(1 + C^2)) (0.04997 for C = 0.05), for the forces within each
    specimen and height and for the rebound heights within each drop height.  Nothing is planted, so
    all scatter within a condition is noise; 60 trials per condition pin the pooled sd to about 3 %."""
    cv = 0.05
    raw = tmp_path / "raw"
    synthesize("none", 0.0, 7, cv, raw, tmp_path / "truth.json", emulator, trials_per_height=60,
               rebounds_per_height=60)
    sigma = math.sqrt(math.log(1 + cv * cv))

    def pooled_log_sd(values, groups):
        lv = pd.Series(np.log(values.to_numpy()))
        dev = lv - lv.groupby(groups.to_numpy()).transform("mean")
        return math.sqrt(float(np.sum(dev ** 2)) / (len(lv) - groups.nunique()))

    imp = _forces(raw)
    key = imp.specimen + "@" + imp.drop_height_mm.astype(str)
    assert pooled_log_sd(imp.force_N, key) == pytest.approx(sigma, rel=0.12)
    cvs = imp.groupby(key).force_N.agg(lambda f: f.std() / f.mean())
    assert cvs.mean() == pytest.approx(cv, rel=0.12) and ((cvs > 0.6 * cv) & (cvs < 1.4 * cv)).all()
    b = pd.read_csv(raw / "bounce.csv")
    b = b[b.pair == "pot-steel"]
    assert pooled_log_sd(b.rebound_height_mm, b.drop_height_mm) == pytest.approx(sigma, rel=0.15)


def test_water_content_effect_is_the_stiffness_change_through_the_contact(tmp_path, emulator):
    """The water-content candidate changes the pot's stiffness by exp(s (w - mean w)) (s: d ln K / dw).
    At a fixed drop the power-law contact's peak force goes as K^(1/(n+1)) (energy K d^(n+1)/(n+1)
    fixes the peak indentation), so the force factor is exp(s (w - mean w)/(n+1)).  Checked two
    ways on noise-free planted data: the forward model's prediction against the effective contact
    rerun at each pot's stiffness; the synthetic forces' log slope against water content, whose
    change across the paper's range (58.78-62.47 %) is the magnitude asked for (ln 1.3)."""
    from potcal.discrepancy import Forward
    from potcal.model.effective_contact import drop_response
    raw = tmp_path / "raw"
    truth = synthesize("water_content", 0.3, 3, 0.0, raw, tmp_path / "truth.json", emulator)
    s, beta, n = truth["candidate_parameter"], truth["parameters"]["damping_ratio"], emulator.exponent
    imp = _forces(raw)
    for _, g in imp.groupby(["specimen", "drop_height_mm"]):
        slope = np.polyfit(g.water_content_pct, np.log(g.force_N), 1)[0]
        assert slope * (62.47 - 58.78) == pytest.approx(math.log(1.3), rel=0.01)
    obs = observations(read_raw_dir(raw), raw)
    fw = Forward(emulator)
    with_water = fw.predict(obs, "water_content", s, beta)[0]
    without = fw.predict(obs, None, 0.0, beta)[0]
    mean_w = imp.water_content_pct.mean()
    mass = obs.pot_mass_kg
    for i in range(0, len(imp), 7):
        r = imp.iloc[i]
        m = mass            # nothing added: a seedling falls as its pot here
        h = r.drop_height_mm * 1e-3
        k = emulator.stiffness * math.exp(s * (r.water_content_pct - mean_w))
        expected = math.log(drop_response(m, h, k, n, beta)["peak_force"]
                            / drop_response(m, h, emulator.stiffness, n, beta)["peak_force"])
        assert with_water[i] - without[i] == pytest.approx(expected, rel=1e-6, abs=1e-12)


@pytest.mark.parametrize("row, column, got", [
    ("impacts.csv,impact_forse_N,summary,x", "column", "impact_forse_N (did you mean 'impact_force_N'?)"),
    ("impact.csv,impact_force_N,summary,x", "sheet", "impact.csv"),
])
def test_a_misspelt_provenance_entry_is_refused(tmp_path, row, column, got):
    """A one-letter typo in provenance.csv used to leave the column 'measured' without a word, turning a
    published summary into per-trial evidence (sensor_saturation's evidence 390.6 -> 25.8 nats)."""
    import shutil

    from potcal.discrepancy.observations import load_provenance
    from support import RAW
    for f in ("pots.csv", "bounce.csv", "tilt.csv", "impacts.csv"):
        shutil.copy(RAW / f, tmp_path / f)
    (tmp_path / "provenance.csv").write_text("sheet,column,status,note\nbounce.csv,rebound_height_mm,summary,x\n"
                                             + row + "\n")
    with pytest.raises(InputError, match=rf"provenance.csv, line 3, column '{column}'") as e:
        load_provenance(tmp_path)
    assert got in str(e.value)
    assert load_provenance(RAW)[("impacts.csv", "impact_force_N")] == "summary"   # the shipped file reads
