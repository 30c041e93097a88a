"""potcal.layout: run ids and the results tree, as the rules, scripts and report read them (issue 38)."""
import hashlib
import json
import re

import pytest

from potcal import layout
from potcal.layout import Layout, dem_run_id, dem_run_ids, id_value, packing_tag, point_id, split_run_id, stage_of


def test_id_value_keeps_twelve_significant_digits():
    assert id_value(0.1 + 0.2) == 0.3 and id_value(1 / 3) == 0.333333333333 and id_value(123456789012345) == \
        123456789012000.0
    assert id_value(2) == 2.0 and type(id_value(2)) is float


def test_point_id_hashes_stage_and_values():
    values = {"X9": 0.4, "X5": 0.37}
    payload = json.dumps({"stage": "pb", "X5": 0.37, "X9": 0.4}, sort_keys=True)
    expected = "pb03-" + hashlib.sha1(payload.encode()).hexdigest()[:8]
    assert point_id("pb", 3, values) == expected
    assert point_id("pb", 3, {"X5": 0.37, "X9": 0.4 + 1e-16}) == expected        # an ulp off: the same point
    assert point_id("sa", 3, values) != expected and point_id("pb", 12, values).startswith("pb12-")
    assert point_id("bbd", 123, values).startswith("bbd123-")
    assert re.fullmatch(layout.POINT_ID_PATTERN, expected)


def test_run_ids_split_and_stage():
    assert dem_run_id("val02-0123abcd", 7.0) == "val02-0123abcd-s7"
    assert dem_run_ids(["a", "b"], [1, 2]) == ["a-s1", "a-s2", "b-s1", "b-s2"]
    assert split_run_id("edem05-deadbeef-s12") == ("edem05-deadbeef", "edem", 12)
    for bad in ("edem05-deadbeef", "xx05-deadbeef-s1", "pb05-deadbee-s1", "pb05-deadbeef-s1x", " pb05-deadbeef-s1"):
        with pytest.raises(ValueError, match=f"not a DEM run id: {re.escape(bad)}$"):
            split_run_id(bad)
    assert stage_of("bbd01-0123abcd") == "bbd" and stage_of("sa10-0123abcd-s3") == "sa"
    for bad in ("pbx", "val", "x-pb01"):
        with pytest.raises(ValueError, match=f"^not a point or run id: {bad}$"):
            stage_of(bad)
    assert re.fullmatch(layout.RUN_ID_PATTERN, "pb01-0123abcd-s3") and re.fullmatch(layout.RUN_ID_PATTERN,
                                                                                    "pb01-0123abcd")


def test_packing_tag():
    assert packing_tag({}) == "nfill"
    assert packing_tag({"n_particles": 1200.0}) == "n1200"
    assert packing_tag({"n_particles": 1200, "particle_radius_mm": 1.50, "use_bulk_density": True}) == \
        "n1200-r1.5mm-bulk"
    assert packing_tag({"particle_radius_mm": 0, "use_bulk_density": False}) == "nfill"


def test_the_results_tree():
    lay = Layout("R")
    assert (lay.properties, lay.out, lay.tables, lay.figures, lay.logs, lay.discrepancy) == (
        "R/properties", "R/dem", "R/dem/tables", "R/dem/figures", "R/logs/dem", "R/discrepancy")
    paper = Layout("R", "paper")
    assert (paper.out, paper.logs, paper.packings, paper.report) == ("R/paper", "R/logs/paper", "R/dem/packings",
                                                                     "R/paper/report.html")
    assert lay.design("bbd") == "R/dem/designs/bbd_design.csv" and lay.run_dir("x") == "R/dem/runs/x"
    assert lay.responses("pb") == "R/dem/responses/pb.csv" and lay.packing_dir("n10", 3.0) == "R/dem/packings/n10/seed3"
    t, f, d = "R/dem/tables", "R/dem/figures", "R/discrepancy"
    assert lay.table_files() == {"effects": f"{t}/pb_effects.csv", "anova": f"{t}/bbd_anova.csv",
                                 "coefficients": f"{t}/rsm_coefficients.csv", "fit": f"{t}/rsm_fit.json",
                                 "optimum": f"{t}/optimum.csv", "comparison": f"{t}/paper_comparison.csv"}
    assert lay.figure_files() == {"pareto": f"{f}/pb_pareto.png", "half_normal": f"{f}/pb_half_normal.png",
                                  "steepest": f"{f}/steepest_ascent.png", "contours": f"{f}/rsm_contours.png",
                                  "predicted_vs_actual": f"{f}/rsm_predicted_vs_actual.png",
                                  "force_by_height": f"{f}/measured_force_by_height.png"}
    assert lay.dem_files() == {"validation": f"{t}/validation.csv", "runs": "R/dem/runs.csv"}
    assert lay.dem_figures() == {"validation": f"{f}/validation.png", "histories": f"{f}/force_histories.png",
                                 "pot": f"{f}/pot.png", "bond_counts": f"{f}/bond_counts.png"}
    assert lay.edem_files() == {"table": f"{t}/edem_reproduction.csv", "scores": f"{t}/edem_reproduction.json",
                                "figure": f"{f}/edem_reproduction.png"}
    assert lay.discrepancy_files() == {"verdict": f"{d}/verdict.json", "candidates": f"{d}/candidates.csv",
                                       "residuals": f"{d}/residuals.csv", "catalogue": f"{d}/catalogue.csv"}
    assert lay.dem_candidate_files() == {"design": f"{d}/dem/design.csv", "candidates": f"{d}/dem/candidates.csv",
                                         "verdict": f"{d}/dem/verdict.json"}
    assert lay.discrepancy_figures() == {"by_height": f"{d}/figures/force_residuals_by_height.png",
                                         "covariates": f"{d}/figures/residuals_by_covariate.png",
                                         "evidence": f"{d}/figures/candidate_evidence.png"}
