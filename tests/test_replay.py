"""potcal.replay on hand-made designs against the paper's tables (issue 38: its mutation run)."""
import pandas as pd
import pytest

from potcal.replay import PAPER_FILES, replay_response
from support import ROOT

PAPER = ROOT / "data" / "raw" / "paper"


def test_a_screening_row_gets_the_paper_run_with_its_levels():
    t4 = pd.read_csv(PAPER / PAPER_FILES["pb"])
    symbols = [f"X{i}" for i in range(1, 12)]
    # the paper's runs 3 and 1, in that order, with coded levels as floats
    rows = t4.iloc[[2, 0]]
    design = pd.DataFrame({"run_id": ["pb01-a", "pb02-b"],
                           **{f"{s}_coded": rows[s].to_numpy(float) + 1e-9 for s in symbols}})
    got = replay_response(design, "pb02-b", "pb", PAPER / PAPER_FILES["pb"])
    assert got == {"impact_force_N": 5.39, "source": "table4_pb_design_results.csv run 1"}
    got = replay_response(design, "pb01-a", "pb", PAPER / PAPER_FILES["pb"])
    assert got == {"impact_force_N": float(t4.impact_force_N[2]), "source": "table4_pb_design_results.csv run 3"}


def test_repeated_centre_points_take_the_papers_in_turn():
    t8 = pd.read_csv(PAPER / PAPER_FILES["bbd"])
    centre = t8[(t8.X5 == 0) & (t8.X9 == 0) & (t8.X11 == 0)]
    assert len(centre) >= 2
    design = pd.DataFrame({"run_id": ["c1", "e", "c2"], "X5_coded": [0.0, -1.0, 0.0], "X9_coded": [0.0, 0.0, 0.0],
                           "X11_coded": [0.0, 1.0, 0.0]}, index=[10, 11, 12])
    first = replay_response(design, "c1", "bbd", PAPER / PAPER_FILES["bbd"])
    second = replay_response(design, "c2", "bbd", PAPER / PAPER_FILES["bbd"])
    assert first["source"] == f"table8_bbd_design_results.csv run {int(centre.run.iloc[0])}"
    assert second["source"] == f"table8_bbd_design_results.csv run {int(centre.run.iloc[1])}"
    assert second["impact_force_N"] == float(centre.impact_force_N.iloc[1])
    assert replay_response(design, "e", "bbd", PAPER / PAPER_FILES["bbd"])["impact_force_N"] == 9.67
    many = pd.DataFrame({"run_id": [f"c{k}" for k in range(len(centre) + 1)], "X5_coded": 0.0, "X9_coded": 0.0,
                         "X11_coded": 0.0})
    with pytest.raises(KeyError, match=r"the paper's table for bbd has no \(further\) run at coded levels \(0, 0, 0\)"):
        replay_response(many, f"c{len(centre)}", "bbd", PAPER / PAPER_FILES["bbd"])


def test_a_steepest_ascent_step_by_its_number():
    design = pd.DataFrame({"run_id": ["s1", "s2"], "step": [2.0, 9.0], "X5_coded": [0.1, 0.2], "X9_coded": [0.3, 0.4]})
    got = replay_response(design, "s1", "sa", PAPER / PAPER_FILES["sa"])
    assert got == {"impact_force_N": 7.67, "source": "Table 6 step 2", "paper_levels": {"X5": 0.37, "X9": 0.4}}
    design["X11_coded"] = [0.5, 0.6]
    got = replay_response(design, "s1", "sa", PAPER / PAPER_FILES["sa"])
    assert got["paper_levels"] == {"X5": 0.37, "X9": 0.4, "X11": 1.77}
    with pytest.raises(KeyError, match="the paper's Table 6 has no step 9"):
        replay_response(design, "s2", "sa", PAPER / PAPER_FILES["sa"])


def test_what_cannot_be_matched_is_named():
    design = pd.DataFrame({"run_id": ["a", "a", "b"], "X5_coded": [0.0, 0.0, 0.0], "X12_coded": [1.0, 1.0, 1.0]})
    with pytest.raises(KeyError, match="run id a is not in the bbd design"):
        replay_response(design, "a", "bbd", PAPER / PAPER_FILES["bbd"])
    with pytest.raises(KeyError, match="run id z is not in the bbd design"):
        replay_response(design, "z", "bbd", PAPER / PAPER_FILES["bbd"])
    with pytest.raises(KeyError, match=r"the paper's table for bbd has no factor \['X12'\]: replay needs the paper's"):
        replay_response(design, "b", "bbd", PAPER / PAPER_FILES["bbd"])
