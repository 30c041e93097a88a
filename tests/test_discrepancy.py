"""The discrepancy stage on planted-effect data sets: it must name what was planted, say `none` when
nothing was, and `unexplained` for an effect outside its catalogue.

Each data set is written by ``potcal synthesize``'s function from the reference emulator with
its own hidden truth, and analysed by the stage's function (the same one the workflow's rule calls).
The magnitudes are the stated detection limits (near-limit) and about twice them, see
``benchmarks/discrepancy/bench_detection.py`` and the README for the rates over 20 data sets each.
"""
import json
import subprocess
import sys

import pytest

from potcal.discrepancy import CATALOGUE, Emulator, analyse, observations
from potcal.errors import InputError
from potcal.sheets import read_raw_dir
from potcal.synthesize import REFERENCE_EMULATOR, STATED_DETECTION, synthesize

# effect: (near the detection limit, clear)
MAGNITUDES = STATED_DETECTION
SEED = 11


@pytest.fixture(scope="module")
def emulator():
    return Emulator.read(REFERENCE_EMULATOR)


def run(tmp_path, emulator, effect, magnitude, seed=SEED):
    raw = tmp_path / f"{effect}-{magnitude}-{seed}"
    truth = synthesize(effect, magnitude, seed, 0.05, raw, tmp_path / f"{effect}-{magnitude}-{seed}.truth.json",
                       emulator)
    verdict, table, _ = analyse(observations(read_raw_dir(raw), raw), emulator)
    return verdict, truth, table


def test_every_catalogue_entry_has_magnitudes():
    assert set(MAGNITUDES) == {c.name for c in CATALOGUE}


@pytest.mark.parametrize("effect", list(MAGNITUDES))
@pytest.mark.parametrize("which", ["near_limit", "clear"])
def test_planted_cause_is_named(tmp_path, emulator, effect, which):
    m = MAGNITUDES[effect][0 if which == "near_limit" else 1]
    verdict, truth, table = run(tmp_path, emulator, effect, m)
    found = verdict["cause"] == effect or (which == "near_limit" and effect in verdict["ambiguous_with"])
    assert found, (verdict["cause"], verdict["ambiguous_with"], table[["candidate", "evidence_nats", "gof_pass"]])
    # the extended model predicts held-out heights to within 1.5x the irreducible scatter
    assert verdict["extended_heldout_rmse_N"] <= 1.5 * truth["irreducible_rmse_N"]
    assert verdict["gain"] >= 1.0 - 1e-9
    lo, hi = verdict["gain_ci"]
    assert lo <= verdict["gain"] <= hi


@pytest.mark.parametrize("seed", [101, 102, 103, 104, 105])
def test_nothing_planted_gives_none(tmp_path, emulator, seed):
    verdict, _, table = run(tmp_path, emulator, "none", 0.0, seed)
    assert verdict["cause"] == "none", table[["candidate", "evidence_nats", "gof_pass"]]
    assert verdict["gain"] == pytest.approx(1.0)


def test_effect_outside_the_catalogue_is_unexplained(tmp_path, emulator):
    verdict, _, table = run(tmp_path, emulator, "force_offset", -0.25)
    assert verdict["cause"] == "unexplained", table[["candidate", "evidence_nats", "gof_pass"]]


def test_verdict_has_the_documented_keys(tmp_path, emulator):
    verdict, _, _ = run(tmp_path, emulator, "added_mass", 0.2)
    for key in ("cause", "ambiguous_with", "evidence", "baseline_heldout_rmse_N", "extended_heldout_rmse_N",
                "gain", "gain_ci", "parameters_before", "parameters_after"):
        assert key in verdict
    for name, ev in verdict["evidence"].items():
        assert {"score", "fitted_parameters"} <= set(ev)
    # the fitted added mass is the planted one (20 % of the pot) to within the noise
    assert verdict["parameters_after"]["added_mass_rel"] == pytest.approx(0.2, abs=0.05)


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
