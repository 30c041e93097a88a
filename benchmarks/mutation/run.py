"""Mutation testing (issue 17): mutmut puts one small bug at a time into a module and runs the tests meant
for that module; a mutant that no test fails "survived".  Prints per module the mutants, killed, survived,
not covered by those tests, and the score killed / all, and writes benchmarks/mutation/results/<module>.json
with the survivors (mutmut's names and their changed lines).  Survivors judged equivalent (no test can tell
them from the original) or harmless are listed with the reason in benchmarks/mutation/equivalent.json, matched
by function and changed lines; the score without them is killed / (mutants - equivalent).

    .venv/bin/pip install -c requirements.lock -e '.[test,mutation]'
    .venv/bin/python benchmarks/mutation/run.py [screening rsm designs optimise properties discrepancy
                                                 selection naming sheets analyse]
                                                [--max-children 2] [--keep DIR [--rescore]]
                                                [--sample N --seed S]   # analyse: --sample 40, ~20-30 min

Each module runs in its own copy of the repository (git ls-files, in a temporary folder, or --keep DIR),
so the working tree is never mutated.  The engine's numba kernels (src/dem, e.g. bonds.py) are not mutated:
mutmut's trampolines replace functions by Python wrappers, which numba cannot compile, and with numba's
compiler off (NUMBA_DISABLE_JIT=1) the bond tests run as plain Python too slowly (10 of their 16 tests in
10 min, measured 2026-12-18), so every mutant would cost more than the whole module's run does now.
Slow: screening.py (215 mutants) takes about 5 min on one core.
"""
from __future__ import annotations

import argparse
import json
import math
import random
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
RESULTS = Path(__file__).resolve().parent / "results"

_HOSTILE = "tests/test_hostile_inputs.py::"
# the config files read by YAML 1.2 and the bounded readers (test_hostile_inputs.py's items 4 and 5, no dry runs)
_YAML_TESTS = [_HOSTILE + t for t in (
    "test_config_files_read_numbers_by_yaml_1_2", "test_a_leading_zero_integer_in_a_config_file_is_refused",
    "test_quoted_leading_zeros_stay_a_string_in_a_file",
    "test_command_line_values_read_by_yaml_1_2_and_leading_zeros_refused", "test_the_merge_is_snakemakes",
    "test_an_alias_bomb_is_refused_before_it_is_built",
    "test_an_absurdly_deep_or_large_document_is_refused_naming_the_limit",
    "test_a_device_is_read_no_further_than_the_limit", "test_command_line_values_are_bounded")]

# module -> (files mutated, tests meant for them)
MODULES = {
    "screening": (["src/potcal/screening.py"], ["tests/test_statistics.py"]),
    "rsm": (["src/potcal/rsm.py"], ["tests/test_statistics.py"]),
    "designs": (["src/potcal/designs.py"], ["tests/test_designs.py", "tests/test_statistics.py"]),
    "optimise": (["src/potcal/optimise.py"], ["tests/test_statistics.py"]),
    "properties": (["src/potcal/properties.py"], ["tests/test_properties.py", "tests/test_seedling_mass.py"]),
    "discrepancy": (["src/potcal/discrepancy/*"], ["tests/test_discrepancy.py"]),
    # the folds, held-out scheme, goodness-of-fit tests, bootstrap and units, on hand-made data (fast);
    # analyse(), which strings them together, is judged by test_discrepancy.py's planted data sets
    # (minutes per mutant), so its mutants show as "no tests" here
    "selection": (["src/potcal/discrepancy/selection.py"], ["tests/test_selection.py"]),
    # the rule that names a cause from the evidence (thresholds, ambiguity, penalty), on hand-made tables
    "naming": (["src/potcal/discrepancy/naming.py"], ["tests/test_naming.py"]),
    "sheets": (["src/potcal/sheets.py"], ["tests/test_sheets.py", "tests/test_malformed_inputs.py"]),
    # analyse() alone (selection.py's mutants of that function; the rest of the file is "selection"), against
    # the test that checks its verdict and tables are its parts put together (-m slow, 53 s) and the default
    # run's planted-effect tests; about a minute a mutant, so run with --sample
    "analyse": (["src/potcal/discrepancy/selection.py"],
                ["tests/test_selection.py::test_the_stage_composes_its_parts",
                 "tests/test_discrepancy.py::test_planted_cause_is_named[added_mass-clear]",
                 "tests/test_discrepancy.py::test_planted_cause_is_named[sensor_saturation-clear]",
                 "tests/test_discrepancy.py::test_nothing_planted_gives_none[108]"]),
    # the DEM candidate stage's reasoning (issue 36): scores, held-out fits, verdict, the sensor readings, the
    # extension's tables, on hand-made designs; the functions that drop the pot (_drop, recalibrate,
    # evaluate_design, run_stage) are judged by the slow planted-in-the-DEM tests and the workflow, not here
    # (physical_point and extended_model are mutated: their tests stub the drops)
    "dem_candidates": (["src/potcal/discrepancy/dem_candidates.py"], ["tests/test_dem_candidates.py",
                                                                      "tests/test_dem_candidates_joint.py"]),
    # the README's table of what the study reaches
    "study_table": (["src/potcal/study_table.py"], ["tests/test_study_table.py"]),
    # the time step by convergence (reference, analysis, the rule) and the workflow's fits
    "timestep": (["src/potcal/timestep.py"], ["tests/test_timestep.py"]),
    # the fits of issue 36: geometry, the search for u (step by step, on given functions), the fit's record on
    # stub drops, and one fit on a coarse pot in the DEM (test_calibration.py); the figures are left out (FUNCTIONS)
    "calibration": (["src/potcal/calibration.py"], ["tests/test_calibration.py", "tests/test_calibration_search.py"]),
    # run records, stale runs, what is hashed
    "provenance": (["src/potcal/provenance.py"], ["tests/test_provenance.py"]),
    # issue 38: the reproduction of EDEM's tables (points, design, ratios, alias, monotone fit, floors)
    "edem_reproduction": (["src/potcal/edem_reproduction.py"], ["tests/test_edem_reproduction.py"]),
    # the virtual Tekscan mat on hand-made records; test_sensor.py's stored drop (a DEM run) is left out
    "sensor": (["src/potcal/model/sensor.py"],
               ["tests/test_sensor_model.py", "tests/dem/test_sensor.py::test_tekscan_grid",
                "tests/dem/test_sensor.py::test_uniform_load_reads_p_times_a",
                "tests/dem/test_sensor.py::test_saturation_clips_and_threshold_cuts",
                "tests/dem/test_sensor.py::test_short_pulse_missed_or_under_read_by_phase",
                "tests/dem/test_sensor.py::test_sensor_cli_reads_a_stored_run"]),
    # the paper's printed cells against ours at printed precision
    "compare": (["src/potcal/compare.py"], ["tests/test_compare.py"]),
    # issue 39's checks, by the tests of test_hostile_inputs.py that call them (not its workflow dry runs)
    "safe_paths": (["src/potcal/safe_paths.py"], ["tests/test_input_checks.py"] + [_HOSTILE + t for t in (
        "test_a_results_folder_over_an_input_or_the_repo_is_refused",
        "test_a_results_folder_reached_through_a_symlink_is_refused",
        "test_a_results_folder_clear_of_the_inputs_is_accepted")]),
    "bounded_yaml": (["src/potcal/bounded_yaml.py"], ["tests/test_bounded_yaml.py"] + _YAML_TESTS),
    "config_files": (["src/potcal/config_files.py"], ["tests/test_config_files.py"] + _YAML_TESTS),
    "emulator_file": (["src/potcal/emulator_file.py"], ["tests/test_input_checks.py"] + [_HOSTILE + t for t in (
        "test_the_reference_emulator_passes", "test_a_malformed_emulator_is_refused_naming_the_key",
        "test_an_emulator_that_is_no_json_object_is_refused")]),
    # the likelihoods and fits on closed forms and a stub forward model; the forward model against the
    # effective contact called directly
    "likelihood": (["src/potcal/discrepancy/likelihood.py"], ["tests/test_likelihood.py"]),
    "forward": (["src/potcal/discrepancy/forward.py"], ["tests/test_forward.py"]),
    # the sheets as evidence (provenance, means, notes) and the catalogue's table, on hand-made sheets
    "observations": (["src/potcal/discrepancy/observations.py"], ["tests/test_observations.py"]),
    "catalogue": (["src/potcal/discrepancy/catalogue.py"], ["tests/test_observations.py::test_catalogue_table"]),
    # the planted data sets and the command's refusals (test_discrepancy.py's planted analyses left out: minutes)
    "synthesize": (["src/potcal/synthesize.py"], [
        "tests/test_synthesize_planted.py",
        "tests/test_discrepancy.py::test_synthesize_cli_keeps_the_truth_out_of_the_data",
        "tests/test_discrepancy.py::test_synthetic_scatter_is_the_requested_noise_cv",
        "tests/test_discrepancy.py::test_water_content_effect_is_the_stiffness_change_through_the_contact",
        "tests/test_discrepancy.py::test_every_catalogue_entry_has_magnitudes",
        _HOSTILE + "test_synthesize_never_writes_over_sheets_or_a_truth_it_did_not_write",
        _HOSTILE + "test_synthesize_refuses_what_numpy_or_memory_cannot_take"]),
    # the effective contact fitted to DEM runs, read and written
    "emulator": (["src/potcal/discrepancy/emulator.py"], ["tests/test_emulator.py"]),
    # the paper's tables rebuilt from the published data
    "reconstruct": (["src/potcal/reconstruct.py"], ["tests/test_reconstruct.py", "tests/test_reconstruct_branches.py"]),
    # the Snakemake scripts' wrapper: logging, one line on bad input, the rule's resources
    "scripting": (["src/potcal/scripting.py"], ["tests/test_scripting.py",
                                                "tests/test_limits.py::test_the_script_wrapper_applies_the_rules_resources"]),
    # the engine's atomic file output (plain Python, no kernels)
    "atomic": (["src/dem/atomic.py"], ["tests/test_atomic.py"]),
    # the engine's YAML 1.2 reader (numbers, booleans, source lines, errors)
    "yaml12": (["src/dem/yaml12.py"], ["tests/test_yaml12.py", "tests/dem/test_scenario_input.py::test_yaml_12_numbers"]),
    # the engine's material formulas (plain Python: the kernels take their results as numbers)
    "materials": (["src/dem/materials.py"], ["tests/test_materials_and_errors.py"]),
    # the two exception modules: InputError's message, the engine's exit codes
    "errors": (["src/potcal/errors.py", "src/dem/errors.py"], ["tests/test_materials_and_errors.py"]),
    # the configuration's cross-key rules and the command line's strings (not test_config.py's Snakemake plan)
    "config": (["src/potcal/config.py"], ["tests/test_config_rules.py", "tests/test_params.py",
                                          "tests/test_edem_reproduction.py::test_config_checks"] + [
        "tests/test_config.py::" + t for t in (
            "test_nested_values_take_the_schemas_types", "test_strings_the_schema_wants_stay_strings",
            "test_what_does_not_fit_is_refused_by_the_schema", "test_long_strings_are_not_read")]),
    # a long run's bar and log lines, on a stub simulation and clock
    "progress": (["src/dem/progress.py"], ["tests/test_progress.py"]),
    # ParaView frames from hand-made frames and a stub simulation, read back with meshio
    "vtk": (["src/dem/vtk.py"], ["tests/test_vtk_frames.py"]),
    # the command lines' help formatter and the check that every option has help, on a hand-made parser
    "cli_help": (["src/dem/cli_help.py"], ["tests/test_cli_help.py"]),
    # replay mode: each design row's response from the paper's tables, matched by levels or step
    "replay": (["src/potcal/replay.py"], ["tests/test_replay.py"]),
    # the effective contact's Python functions (its @njit kernels are kernels.py's): the saturated reading,
    # one drop, the power-law fit
    "effective_contact": (["src/potcal/model/effective_contact.py"],
                          ["tests/dem/test_effective_contact.py", "tests/test_forward.py", "tests/test_emulator.py"]),
    # config/README.md written from the schema (the page must be its rendering)
    "config_doc": (["src/potcal/config_doc.py"], ["tests/test_config_doc.py",
                                                  "tests/test_config.py::test_config_readme_is_the_schema",
                                                  "tests/test_config.py::test_config_doc_check_fails_when_out_of_date"]),
    # the report notebook executed with papermill and written as offline HTML (a tiny notebook)
    "render_report": (["src/potcal/render_report.py"], ["tests/test_render_report.py"]),
    # the CSV, JSON and figure writers
    "io": (["src/potcal/io.py"], ["tests/test_io.py"]),
    # run ids and the results tree
    "layout": (["src/potcal/layout.py"], ["tests/test_layout_paths.py"]),
    # the watchdog of a rule's runtime and memory
    "limits": (["src/potcal/limits.py"], ["tests/test_limits.py"]),
    # potcal drop's named models and the settings they give a drop (issue 37), against the configuration files
    "presets": (["src/potcal/model/presets.py"], ["tests/dem/test_presets.py"]),
    # the parameter table, its conversion to SI and the typed parameter set PotModel (issue 37)
    # the step for one drop of potcal drop, and the model check it shares with the workflow's (issue 37)
    "timestep_point": (["src/potcal/timestep.py"], ["tests/test_timestep.py", "tests/dem/test_presets.py"]),
    "params": (["src/potcal/model/params.py"], ["tests/test_params.py", "tests/dem/test_drop.py",
                                               "tests/dem/test_plastic_viscous.py::test_drop_optional_parameters_validated"]),
    # the engine's scenario reader (issue 38): SI values, each bad key named with its line, the particle file's
    # rules, overlaps, the mapping and array forms alike, and arbitrary malformed scenarios (hypothesis)
    "scenario": (["src/dem/scenario.py"], ["tests/dem/test_scenario_input.py", "tests/dem/test_scenario_messages.py",
                                           "tests/test_malformed_inputs.py::test_scenario_parses_or_names_the_key",
                                           "tests/test_malformed_inputs.py::test_scenario_yaml_text_reads_or_names_the_file"]),
    # the explicit step's stability limits against their formulas worked out by hand (approach speed, the stiffest
    # contact with and without Kuwabara-Kono damping, each bond mode), and the refusal of a step above them
    "stability": (["src/dem/stability.py"], ["tests/dem/test_stability.py",
                                             "tests/dem/test_scenario_input.py::test_time_step_above_stability_limit_refused",
                                             "tests/dem/test_plastic_viscous.py::test_kk_lowers_the_stability_limit"]),
    # the scenario runner (plain Python around the kernels): the time loop and its probes, the time-step refusal,
    # the blow-up and energy checks, the elastic energies, the outputs and the failure note, the laws' record
    "runner": (["src/dem/runner.py"], ["tests/dem/test_runner.py", "tests/dem/test_run_loop.py",
                                       "tests/dem/test_scenario_input.py", "tests/dem/test_plastic_viscous.py",
                                       "tests/dem/test_vtk.py", "tests/dem/test_examples.py"]),
    # the discrepancy stage as the workflow runs it: the emulator from the pot's runs and the top run's contacts,
    # the verdict and tables written from analyse()'s (a stub: analyse() is "analyse")
    "discrepancy_stage": (["src/potcal/discrepancy/stage.py"], ["tests/test_discrepancy_stage.py"]),
    # the report's browser check against a stand-in driver (the real browser is the workflow tests')
    "report_check": (["src/potcal/report_check.py"], ["tests/test_report_check.py"]),
    # potcal's command line: each option check's message, the bond radii and their bound, the files the bond table
    # may not overwrite, the parameter file's bounds, what each command hands the model (stand-ins), the help
    "cli": (["src/potcal/cli.py"], ["tests/test_potcal_cli.py", "tests/test_cli.py",
                                    _HOSTILE + "test_more_options_are_checked_before_the_model_builds_anything",
                                    _HOSTILE + "test_a_hostile_parameter_file_is_refused_before_the_drop"]),
    # the pot's geometry and files (frustum, wall distances, the packing check, density, bond counts, the counts and
    # radii that fill a pot, pot.json and particles.csv, the bond table) against closed forms; the packing itself
    # (pack_pot, the press protocol: seconds a run) is judged by test_pot.py's packings, not here (FUNCTIONS)
    "pot": (["src/potcal/model/pot.py"], ["tests/dem/test_pot_geometry.py", "tests/dem/test_pot.py"]),
    # the drop's parts that need no drop (parameter files, the pot-plate laws' keys, scaled bonds, packed plate
    # contacts, the look-ahead, the contact times between steps, the save grid's stored peaks, the runtime and
    # ParaView bounds, added mass) on hand-made inputs; run_drop and its recorder (a drop: seconds) are judged
    # by test_drop.py's drops and the workflow, not here (FUNCTIONS)
    "drop": (["src/potcal/model/drop.py"], ["tests/dem/test_drop_parts.py", "tests/dem/test_save_grid.py",
                                           "tests/dem/test_contact_times.py"] + [
        "tests/dem/test_drop.py::" + t for t in (
            "test_paper_units_converted_once", "test_params_file_yaml_and_json", "test_bad_parameters_named",
            "test_missing_parameter_named", "test_a_sphere_heading_for_the_plate_keeps_the_drop_going")] + [
        "tests/dem/test_plastic_viscous.py::test_add_top_mass_total_and_centre_of_mass",
        _HOSTILE + "test_paraview_frames_are_bounded_before_the_run",
        _HOSTILE + "test_a_drop_that_cannot_finish_within_its_rule_says_so_before_it_starts"]),
    # the DEM stage's bookkeeping (factor keys, the conventions and extras handed a drop, drop heights and added
    # masses, shared drops, the validation design and table, the per-point means, the runs table) on hand-made
    # designs and records and stub drops; pack and simulate_point (a packing, a drop) are the workflow's (FUNCTIONS)
    "dem_stage": (["src/potcal/dem_stage.py"], ["tests/test_dem_stage_parts.py", "tests/test_shared_drops.py",
                                               "tests/test_seedling_mass.py",
                                               "tests/test_provenance.py::test_an_edited_sealed_record_is_refused_by_the_gather"]),
    # the engine's command line in-process (a run's printed summary, potcal's commands sent there, bad input) and
    # the numba-cache guard of dem/__init__.py (stale kernels dropped when a source changed, and only then)
    "dem_main": (["src/dem/__main__.py"], ["tests/dem/test_dem_command.py", "tests/test_cli.py"]),
    "dem_init": (["src/dem/__init__.py"], ["tests/dem/test_dem_command.py"]),
    # the statistics' figures read back from their artists (bars, points, lines, bands, the chosen factors' colours,
    # the labels); the DEM, discrepancy, EDEM and contour figures are not tested here (FUNCTIONS)
    "plots": (["src/potcal/plots.py"], ["tests/test_plots.py"]),
    # some of the workflow's steps in-process (the factors' average values, the properties, the Plackett-Burman
    # design, the screening on planted effects, the steepest-ascent interval); the others are judged by the replay
    # and DEM workflows end to end, not here (FUNCTIONS)
    "stages": (["src/potcal/stages.py"], ["tests/test_stages_steps.py"]),
}
# the functions a module's mutants are drawn from (default: every function of its files)
FUNCTIONS = {"analyse": ["analyse"],
             "dem_candidates": ["interpolate", "fit_theta", "log_density", "held_out", "score", "_at_edge",
                                "_pair_row", "name_cause", "calibrated_keys", "sensor_readings", "sensor_reading",
                                "reading_scatter", "scaled_contacts", "measurement_points", "results_from_records",
                                "measured_means", "model_scatter", "stage_inputs", "extension_candidate",
                                "speed_exponent", "heldout_rmse", "heldout_gain", "extension_table",
                                "extension_account", "emulator_check", "_jsonable",
                                # the refined design (issue 36): flat ends, bounds, the next points, the
                                # refinement loop on a stub drop, the pair rule (in score), the mat's frames
                                "plateau", "range_edge", "next_point", "refinement_points", "design_and_score",
                                "clipped_peak_force", "_unclipped_frames",
                                # the physical x measurement pairs (issue 36): the joint design, its fit, its
                                # rows, a worker's readings and the pair's extension (on stubbed drops)
                                "physical_point", "measurement_design", "joint_results_from_records",
                                "xǁJointResultǁalong_physical", "xǁJointResultǁat", "xǁJointResultǁsearch",
                                "xǁJointResultǁbest", "xǁJointResultǁheld_out", "xǁPairGridǁbest",
                                "xǁPairGridǁheld_out", "xǁPairGridǁ__init__", "_span", "_joint_pair_row",
                                "pair_design_rows", "_read_through", "extended_model", "_theta_text"]}
FUNCTIONS["timestep_point"] = ["check_model", "study_ranges", "resolve", "resolve_for_point"]
FUNCTIONS["calibration"] = ["pair_distances", "_between", "fit_formation_distance", "count_curve",
                             "fit_unloading_ratio", "unloading_ratio_interval", "restitution_target",
                             "check_fit_settings", "fits_wanted", "resolve_yield_pressure", "with_fits",
                             "bond_formation_fit", "_drop_restitution", "unloading_ratio_fit"]
FUNCTIONS["effective_contact"] = ["saturated_fraction", "drop_response", "fit_power_law"]
FUNCTIONS["pot"] = ["wall_distances", "xǁFrustumǁhalf_width", "xǁFrustumǁplanes", "xǁFrustumǁvolume_below",
                    "check_packing", "particle_density", "count_bonds", "bond_count_table", "particles_csv_text",
                    "write_pot", "read_pot", "sphere_volume", "particle_count", "default_radius",
                    "frustum_from_properties", "write_bond_table"]
FUNCTIONS["drop"] = ["storage_step_after", "stored_peaks_by_phase", "stored_peak_over_phases", "heading_for_plate",
                     "_crossing", "xǁPlateContactTimesǁ__init__", "xǁPlateContactTimesǁobserve", "validate_params",
                     "load_params", "_plate_contact_extras", "check_declared_runtime", "vtk_frame_steps",
                     "add_top_mass", "scaled_bonds", "_pack_plate_contacts", "_require_positive", "_read_pot"]
FUNCTIONS["stages"] = ["fixed_values", "_lookup", "properties", "design_pb", "screening_analysis", "steepest_interval"]
FUNCTIONS["plots"] = ["pareto", "half_normal", "steepest_curve", "predicted_vs_actual", "force_by_height"]
FUNCTIONS["dem_stage"] = ["dem_parameter_name", "point_parameters", "model_conventions", "model_extras",
                          "plate_material", "added_mass_g", "drop_height_mm", "drop_key", "shared_drops", "same_drop",
                          "reuse_drop", "gather", "seedling_shoot_masses", "design_validation", "validation_table",
                          "runs_table"]
# pytest's marker expression for a module's tests (default: pyproject's, 'not slow')
MARKERS = {"analyse": "not slow or slow"}
STATES = ("killed", "survived", "no tests", "timeout", "suspicious", "skipped", "segfault", "not checked")


def copy_tree(dest: Path):
    files = subprocess.run(["git", "-C", str(ROOT), "ls-files", "-co", "--exclude-standard"], check=True,
                           capture_output=True, text=True).stdout.split("\n")
    for f in filter(None, files):
        src = ROOT / f
        if src.is_file():
            (dest / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / f)


def configure(work: Path, mutate, tests, markers=None):
    """[tool.mutmut] of the copy: mutate only `mutate`, run only `tests` (selected by the marker expression
    ``markers``, default pyproject's)."""
    py = work / "pyproject.toml"
    text = py.read_text()
    text += ("\n[tool.mutmut]\nsource_paths = [\"src/\"]\n"
             f"only_mutate = {json.dumps(mutate)}\n"
             "also_copy = [\"data/\", \"config/\", \"workflow/\", \"examples/\", \"Snakefile\", \"README.md\", \"benchmarks/results/\"]\n"
             f"pytest_add_cli_args_test_selection = {json.dumps(tests)}\n"
             # -n 0: pytest-xdist (the default run's -n 2) off; mutmut runs each mutant's tests itself
             "pytest_add_cli_args = [\"-p\", \"no:cacheprovider\", \"-q\", \"-x\", \"-n\", \"0\""
             + (f", \"-m\", {json.dumps(markers)}" if markers else "") + "]\n")
    py.write_text(text)


def _mutmut_status(mutmut, work, env) -> dict:
    res = subprocess.run(mutmut + ["results", "--all", "true"], cwd=work, env=env, capture_output=True, text=True)
    rows = [re.match(r"\s*(\S+): (.+)$", line) for line in res.stdout.splitlines()]
    return {m.group(1): m.group(2).strip() for m in rows if m}


def _of_functions(names, functions):
    """The mutants (mutmut's names, ``module.x_<function>__mutmut_<k>``) of the given functions."""
    return [n for n in names if re.sub(r"__mutmut_\d+$", "", n.split(".")[-1]).removeprefix("x_") in functions]


def wilson(k, n, z=1.96):
    """95 % (Wilson) interval of a proportion k / n."""
    if n == 0:
        return (None, None)
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return (centre - half, centre + half)


def run_module(name, work: Path, max_children: int, rescore: bool = False, sample=None, seed=0) -> dict:
    """Mutate and test one module in ``work``; with ``rescore``, only read the results of an earlier run kept
    there (after editing equivalent.json).  A module with FUNCTIONS, or ``sample`` N: the mutants are those of
    its functions, N of them drawn at random (seeded), and the score comes with its 95 % (Wilson) interval."""
    mutate, tests = MODULES[name]
    functions = FUNCTIONS.get(name)
    mutmut = [sys.executable, "-m", "mutmut"]
    env = {k: v for k, v in __import__("os").environ.items() if k != "PYTHONPATH"}
    # mutmut forks each mutant's test run from a process that has run the tests: with numba's OpenMP layer
    # there, a child that runs a kernel is terminated ("fork() called from a process already using GNU
    # OpenMP") with -15, which mutmut counts as "suspicious" (calibration.py's first run: 22 of 40); the
    # workqueue layer is safe to fork
    env.setdefault("NUMBA_THREADING_LAYER", "workqueue")
    picked = None
    if not rescore:
        copy_tree(work)
        configure(work, mutate, tests, MARKERS.get(name))

        def mutmut_run(names):
            run = subprocess.run(mutmut + ["run", "--max-children", str(max_children), *names], cwd=work, env=env,
                                 capture_output=True, text=True)
            if run.returncode != 0:
                raise RuntimeError(f"mutmut run ({name}) failed: {(run.stdout + run.stderr)[-2000:]}")

        if functions or sample:
            # mutmut makes every mutant (and the tests' coverage) on its first run: run one, then list them all
            first = f"*.x_{functions[0]}__mutmut_1" if functions else "*__mutmut_1"
            mutmut_run([first])
            population = sorted(_of_functions(_mutmut_status(mutmut, work, env), functions) if functions
                                else _mutmut_status(mutmut, work, env))
            picked = sorted(random.Random(seed).sample(population, sample)) if sample and sample < len(population) \
                else population
            (work / "picked.json").write_text(json.dumps({"population": len(population), "seed": seed,
                                                          "picked": picked}))
            mutmut_run(picked)
        else:
            mutmut_run([])
    elif (work / "picked.json").exists():
        picked = json.loads((work / "picked.json").read_text())["picked"]
    status = _mutmut_status(mutmut, work, env)
    population = len(_of_functions(status, functions)) if functions else len(status)
    if picked is not None:
        status = {k: status[k] for k in picked}
    counts = {s: sum(1 for v in status.values() if v == s) for s in STATES}
    total = len(status)
    survivors = [describe(mutmut, work, env, k) for k in sorted(k for k, v in status.items() if v == "survived")]
    triage = load_triage().get(name, [])
    for sv in survivors:
        sv["equivalent"] = next((t["reason"] for t in triage if matches(t, sv)), None)
    equivalent = sum(1 for sv in survivors if sv["equivalent"])
    row = {"module": name, "mutated": mutate, "tests": tests, "mutants": total, **counts,
           "equivalent": equivalent,
           "score": counts["killed"] / total if total else None,
           "score_of_covered": (counts["killed"] / (total - counts["no tests"])) if total > counts["no tests"] else None,
           # killed / (mutants - survivors triaged as equivalent in equivalent.json): the usual mutation score
           "score_without_equivalent": counts["killed"] / (total - equivalent) if total > equivalent else None,
           "survivors": survivors,
           "not_covered": sorted(k for k, v in status.items() if v == "no tests")}
    if picked is not None:
        row.update({"functions": functions, "population": population, "sample_seed": seed,
                    "score_ci95": wilson(counts["killed"], total),
                    "score_without_equivalent_ci95": wilson(counts["killed"], total - equivalent)})
    return row


def describe(mutmut, work, env, mutant):
    """A survivor by its function and its changed lines (``mutmut show``), which equivalent.json matches:
    mutant numbers shift when a function changes, the lines do not."""
    out = subprocess.run(mutmut + ["show", mutant], cwd=work, env=env, capture_output=True, text=True).stdout
    lines = [ln for ln in out.splitlines() if not ln.startswith(("---", "+++"))]
    function = re.sub(r"__mutmut_\d+$", "", mutant.split(".")[-1]).removeprefix("x_").removeprefix("_")
    return {"name": mutant, "function": function,
            "removed": " ".join(ln[1:].strip() for ln in lines if ln.startswith("-")),
            "added": " ".join(ln[1:].strip() for ln in lines if ln.startswith("+"))}


def load_triage():
    """benchmarks/mutation/equivalent.json: per module, survivors judged equivalent (or harmless), each as
    {function, removed, added, reason}; removed/added are the changed lines as ``describe`` joins them."""
    path = Path(__file__).resolve().parent / "equivalent.json"
    return json.loads(path.read_text()) if path.exists() else {}


def matches(entry, survivor):
    return all(entry[k] == survivor[k] for k in ("function", "removed", "added"))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("modules", nargs="*", default=[m for m in MODULES if m != "analyse"],
                    help=f"of {', '.join(MODULES)} (default: all but analyse, which is hours without --sample)")
    ap.add_argument("--max-children", type=int, default=2, help="mutants tested at once")
    ap.add_argument("--keep", default=None, help="work in DIR/<module> and keep it (for `mutmut show`)")
    ap.add_argument("--rescore", action="store_true",
                    help="with --keep: do not run mutmut again, score the run kept in DIR/<module> (after "
                         "editing equivalent.json)")
    ap.add_argument("--sample", type=int, default=None,
                    help="test this many of a module's mutants, drawn at random (analyse: about a minute each)")
    ap.add_argument("--seed", type=int, default=0, help="the sample's seed")
    args = ap.parse_args(argv)
    if args.rescore and not args.keep:
        ap.error("--rescore needs --keep DIR (the folder of the run to score)")
    RESULTS.mkdir(parents=True, exist_ok=True)
    table = []
    for name in args.modules:
        if name not in MODULES:
            ap.error(f"unknown module {name!r}; expected one of {', '.join(MODULES)}")
        work = Path(args.keep) / name if args.keep else Path(tempfile.mkdtemp(prefix=f"mutmut-{name}-"))
        work.mkdir(parents=True, exist_ok=True)
        try:
            row = run_module(name, work, args.max_children, rescore=args.rescore, sample=args.sample,
                             seed=args.seed)
        finally:
            if not args.keep:
                shutil.rmtree(work, ignore_errors=True)
        (RESULTS / f"{name}.json").write_text(json.dumps(row, indent=1) + "\n")
        table.append(row)
        print(json.dumps({k: row[k] for k in ("module", "mutants", "killed", "survived", "equivalent", "no tests",
                                              "timeout", "score", "score_without_equivalent")}), flush=True)
    print(f"\n{'module':12} {'mutants':>7} {'killed':>6} {'survived':>8} {'of them equivalent':>18} {'no tests':>8} "
          f"{'score':>6} {'without equivalent':>18}")
    for r in table:
        print(f"{r['module']:12} {r['mutants']:7d} {r['killed']:6d} {r['survived']:8d} {r['equivalent']:18d} "
              f"{r['no tests']:8d} {100 * r['score']:5.1f}% {100 * r['score_without_equivalent']:17.1f}%")


if __name__ == "__main__":
    main()
