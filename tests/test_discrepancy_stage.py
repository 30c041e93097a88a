"""discrepancy/stage.py, the stage as the workflow runs it (issue 38): the emulator is fitted to the pot's
validation runs only (not the seedlings dropped with their shoot mass), with the plate contacts of the run
from the largest height, and names its runs; run_stage writes the verdict, its tables and the catalogue
from what analyse() returns (a stub here: analyse() is judged by test_selection.py and test_discrepancy.py)."""
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from potcal.discrepancy import build_emulator, damping_for_restitution
from potcal.discrepancy import stage
from potcal.discrepancy.catalogue import catalogue_table
from potcal.errors import InputError
from potcal.model.effective_contact import drop_response

ROOT = Path(__file__).resolve().parents[1]
MASS, K, N, E = 0.015, 1000.0, 1.2, 0.3


def _summary(h, added_mass_kg=None, k=K):
    beta = damping_for_restitution(E, N, MASS, k)
    r = drop_response(MASS, h * 1e-3, k, N, beta)
    s = {"drop_height_mm": h, "impact_force_N": r["peak_force"], "impact_force_definition": "peak_force_stored_N",
         "peak_force_N": r["peak_force"], "restitution": r["restitution"], "contact_duration_s": r["contact_duration"],
         "pot_mass_kg": MASS}
    if added_mass_kg is not None:
        s["added_mass_kg"] = added_mass_kg
    return s


def _contacts(path, loads):
    """One sample per list of (x, y, normal force) contacts."""
    offsets = np.cumsum([0] + [len(s) for s in loads])
    flat = [c for s in loads for c in s]
    np.savez(path, time=np.arange(len(loads)) * 1e-3, offsets=offsets, x=np.array([c[0] for c in flat]),
             y=np.array([c[1] for c in flat]), normal_force=np.array([c[2] for c in flat]))


def _runs(tmp_path, with_contacts=True):
    """Pot runs at 50-350 mm and seedling runs (added mass, a stiffer contact) at 100 and 500 mm, each with
    plate contacts; the seedlings' first, so that neither their order nor their larger height can choose."""
    paths = []
    for name, s in (("seedling_100", _summary(100.0, 0.002, k=5 * K)), ("seedling_500", _summary(500.0, 0.002, k=5 * K)),
                    ("pot_150", _summary(150.0, 0.0)), ("pot_350", _summary(350.0)), ("pot_50", _summary(50.0)),
                    ("pot_250", _summary(250.0))):
        d = tmp_path / name
        d.mkdir()
        (d / "summary.json").write_text(json.dumps(s))
        if with_contacts:
            # the 350 mm pot run's peak sample loads two sensels 3:1; every other run's loads one
            if name == "pot_350":
                _contacts(d / "plate_contacts.npz", [[(0.0, 0.0, 1.0)], [(-0.01, -0.01, 3.0), (0.01, 0.01, 1.0)]])
            else:
                _contacts(d / "plate_contacts.npz", [[(0.0, 0.0, 5.0)]])
        paths.append(d / "summary.json")
    return paths


def test_the_emulator_is_fitted_to_the_pots_runs_with_the_top_runs_contacts(tmp_path):
    paths = _runs(tmp_path)
    out = tmp_path / "emulator.json"
    em = stage.emulator_from_runs([str(p) for p in paths], out)
    pot = [json.loads(p.read_text()) for p in paths[2:]]
    expected = build_emulator(pot, tmp_path / "pot_350" / "plate_contacts.npz")
    assert em.stiffness == pytest.approx(K, rel=1e-3)            # the seedlings' stiffer contact left out
    assert em.stiffness == expected.stiffness and em.exponent == expected.exponent
    assert em.sensel_fractions == pytest.approx([0.75, 0.25], rel=1e-12)     # the 350 mm pot run's
    assert em.source["runs"] == ["pot_150", "pot_350", "pot_50", "pot_250"]
    assert em.source["heights_mm"] == pytest.approx([50.0, 150.0, 250.0, 350.0])
    written = json.loads(out.read_text())
    assert written == json.loads(json.dumps(em.to_dict()))


def test_without_plate_contacts_the_load_is_one_sensels(tmp_path):
    paths = _runs(tmp_path, with_contacts=False)
    em = stage.emulator_from_runs(paths, tmp_path / "emulator.json")
    assert em.sensel_fractions == [1.0]
    assert em.source["runs"] == ["pot_150", "pot_350", "pot_50", "pot_250"]


def test_seedlings_alone_are_no_emulator(tmp_path):
    paths = _runs(tmp_path)[:2]
    with pytest.raises(InputError) as exc:
        stage.emulator_from_runs(paths, tmp_path / "emulator.json")
    assert str(exc.value) == "discrepancy: expected DEM validation runs to build the emulator from"
    assert not (tmp_path / "emulator.json").exists()


def test_run_stage_writes_what_analyse_returns(tmp_path, monkeypatch):
    from potcal.discrepancy.selection import Settings
    from potcal.sheets import read_raw_dir
    from potcal.discrepancy.observations import observations
    raw = ROOT / "data" / "raw"
    emulator = ROOT / "data" / "emulator" / "reference.json"
    seen = {}
    table = pd.DataFrame({"candidate": ["none", "added_mass"], "evidence": [0.0, 2.5]})
    residuals = pd.DataFrame({"specimen": ["pot"], "residual": [0.125]})

    def analyse(obs, em, settings):
        seen.update(obs=obs, em=em, settings=settings)
        return {"verdict": "none"}, table, residuals

    monkeypatch.setattr(stage, "analyse", analyse)
    settings = Settings()
    out = {k: tmp_path / "o" / f"{k}.{ext}" for k, ext in (("verdict", "json"), ("candidates", "csv"),
                                                          ("residuals", "csv"), ("catalogue", "csv"))}
    verdict = stage.run_stage(raw, emulator, out, settings, assumed_trial_cv=0.08)
    em = json.loads(emulator.read_text())
    assert seen["settings"] is settings and seen["em"].exponent == em["exponent"]
    assert seen["em"].stiffness == em["stiffness_N_per_m_n"]
    direct = observations(read_raw_dir(raw), raw, 0.08)
    assert seen["obs"].notes == direct.notes and seen["obs"].sigma_force == direct.sigma_force
    pd.testing.assert_frame_equal(seen["obs"].trials, direct.trials)
    assert verdict["verdict"] == "none" and verdict["raw_dir"] == str(raw)
    assert verdict["emulator"] == {"path": str(emulator), "exponent": em["exponent"],
                                   "fit_to_dem": em["source"].get("relative_error")}
    assert 0.0 <= verdict["seconds"] < 600
    assert json.loads(out["verdict"].read_text()) == json.loads(json.dumps(verdict))
    pd.testing.assert_frame_equal(pd.read_csv(out["candidates"]), table)
    pd.testing.assert_frame_equal(pd.read_csv(out["residuals"]), residuals)
    pd.testing.assert_frame_equal(pd.read_csv(out["catalogue"]), catalogue_table().reset_index(drop=True),
                                  check_dtype=False)


def test_run_stage_assumes_the_configurations_trial_scatter_by_default(tmp_path, monkeypatch):
    import math
    import re
    from potcal.discrepancy.selection import Settings
    seen = {}
    monkeypatch.setattr(stage, "analyse", lambda obs, em, settings: (seen.update(obs=obs) or {}, pd.DataFrame(),
                                                                     pd.DataFrame()))
    out = {k: tmp_path / f"{k}.{ext}" for k, ext in (("verdict", "json"), ("candidates", "csv"),
                                                    ("residuals", "csv"), ("catalogue", "csv"))}
    stage.run_stage(ROOT / "data" / "raw", ROOT / "data" / "emulator" / "reference.json", out, Settings())
    # the shipped forces are the paper's condition means (not measured trials): the scatter is assumed, the log
    # scatter of the CV config.yaml gives the workflow (its default, what a caller without one gets too)
    cv = float(re.search(r"^\s*assumed_trial_cv:\s*([0-9.]+)", (ROOT / "config" / "config.yaml").read_text(),
                         re.M).group(1))
    assert seen["obs"].sigma_force == pytest.approx(math.sqrt(math.log1p(cv ** 2)), rel=1e-12)
