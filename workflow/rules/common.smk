# Shared set-up: configuration (validated against the schema), sheet validation, paths and helpers.
import functools
import os
import re
import sys
from pathlib import Path

import yaml
from snakemake.utils import validate

sys.path.insert(0, str(Path(workflow.basedir) / "src"))  # importable without an install, too

from potcal.config import check_config, coerce_command_line_strings  # noqa: E402
from potcal.errors import InputError  # noqa: E402
from potcal.calibration import fits_wanted  # noqa: E402
from potcal.dem_stage import PACKING_KEYS  # noqa: E402
from potcal.layout import CALIBRATION_STAGES, RUN_ID_PATTERN, Layout, dem_run_ids, packing_tag, stage_of  # noqa: E402
from potcal.sheets import SHEETS, read_raw_dir  # noqa: E402
from potcal.edem_reproduction import TABLE_FILES as EDEM_TABLE_FILES  # noqa: E402


BASE = Path(workflow.basedir)  # the workflow's folder (Snakefile, config/, data/raw/, workflow/)

# --cores 0 would wait forever; every config file given is read again, bounded (size, aliases, depth) and by
# YAML 1.2 (1e-2 a number, 010 refused), before anything walks it, and replaces Snakemake's YAML 1.1 reading
from potcal import config_files  # noqa: E402
from potcal.config import COMMAND_LINE_VALUE_MAX_CHARS  # noqa: E402

config_files.check_cores(workflow.resource_settings.cores)
CONFIG_AS_YAML12 = config_files.config_as_yaml12(
    BASE / "config" / "config.yaml", workflow.overwrite_configfiles, workflow.config_settings.config,
    workflow.config_settings.replace_workflow_config, COMMAND_LINE_VALUE_MAX_CHARS)

configfile: str(BASE / "config" / "config.yaml")

config_files.replace_config(config, CONFIG_AS_YAML12)


# nested --config values arrive as strings: read them by the type the schema gives them
coerce_command_line_strings(config, yaml.safe_load((BASE / "workflow" / "schemas" / "config.schema.yaml").read_text()))
validate(config, schema="../schemas/config.schema.yaml", set_default=True)
check_config(config, base=BASE)   # results_dir clear of the inputs and the repo (potcal/safe_paths.py)


def input_path(path):
    """An input path of the config: absolute as given; a relative one is taken from the working directory
    (`--directory`, default the current one) where it exists there, else from the workflow's folder, which
    holds the shipped data (so `snakemake -s /path/to/Snakefile --directory elsewhere` runs on it)."""
    p = Path(path)
    if p.is_absolute() or p.exists() or not (BASE / p).exists():
        return str(p)
    return str(BASE / p)


MODE = config["responses"]
if MODE == "dem":
    # the model's numbers that the configuration derives rather than states (potcal/calibration.py): the plate's
    # limiting pressure as the pot's ultimate stress; the fits (bond formation distance, unloading ratio) are
    # jobs (fits.smk).  The drop's time step: dem.rayleigh_fraction, or (null) the one the convergence study
    # chose for this model (potcal/timestep.py).  The numbers go into the runs' parameters, so another choice
    # reruns them.
    from potcal.calibration import check_fit_settings, resolve_yield_pressure  # noqa: E402
    from potcal.timestep import resolve as _resolve_time_step  # noqa: E402

    config["dem"] = resolve_yield_pressure(config["dem"], config["factors"])
    check_fit_settings(config["dem"])
    config["dem"]["rayleigh_fraction"], _ = _resolve_time_step(config["dem"], config["factors"],
                                                               input_path(config["dem"]["time_step_study"]))
RAW = input_path(config["raw_dir"])
RES = config["results_dir"]
PAPER = input_path(config["paper_dir"])
LAYOUT = Layout(RES, MODE)  # the results tree: potcal/layout.py
PROPS = LAYOUT.properties
OUT = LAYOUT.out
TABLES = LAYOUT.tables
FIGS = LAYOUT.figures
LOGS = LAYOUT.logs
STAGES = list(CALIBRATION_STAGES)  # "val" (validation) follows in DEM mode
DEM = config["dem"]
SEEDS = [int(x) for x in DEM["seeds"]]
DEM_TAG = packing_tag(DEM)  # packings depend on the pot's resolution
SHEET_FILES = [s.filename for s in SHEETS.values()]  # potcal/sheets.py: the sheets and their columns
EDEM_ENABLED = bool(config["edem_reproduction"]["enabled"])
EDEM_SEEDS = [int(x) for x in config["edem_reproduction"]["seeds"]]
EDEM_PAPER_FILES = dict(EDEM_TABLE_FILES)  # the paper tables it reads: potcal/edem_reproduction.py

# DEM run records that cannot be reused (computed under another configuration or code, edited, damaged:
# potcal/provenance.py) are found here, read-only: parsing the workflow (a dry run, --unlock, --list-rules,
# --lint ...) moves, deletes and re-dates nothing.  The move is a job of the plan, rule set_aside_run
# (responses.smk): it moves the run's folder to {OUT}/stale_runs/<run>-<tag>/ and leaves a marker there,
# set_aside.json, which the run's simulate_point job takes as input (set_aside_markers), so Snakemake
# reruns the run, and through it what aggregates it.
STALE_RUNS = {}     # run id: (tag, why): the runs found stale now
SET_ASIDE = {}      # run id: [the markers in {OUT}/stale_runs/], listed once per parse
if MODE == "dem":
    from snakemake.exceptions import WorkflowError  # noqa: E402

    from potcal import provenance  # noqa: E402

    SET_ASIDE = provenance.set_aside_markers(f"{OUT}/stale_runs")
    if workflow.is_main_process:   # a job's own parse (a cluster job) finds its run already set aside
        # a packing changed or truncated by hand is refused here, before any run uses it
        for _seed in SEEDS:
            _packing = LAYOUT.packing_dir(DEM_TAG, _seed)
            if Path(_packing, "pot.json").exists():
                _why = provenance.check_packing(_packing)
                if _why:
                    raise WorkflowError(f"the packing {_packing}: {_why}. Delete that folder and rerun the same "
                                        "command: the packing and every run on it are redone.")
        # a run is stale when its packing's particles.csv or a fit record it used has changed since
        def _inputs_of(run_id):
            if not re.fullmatch(RUN_ID_PATTERN, run_id):
                return {}
            seed = int(run_id.rsplit("-s", 1)[1])
            return {"particles.csv": f"{LAYOUT.packing_dir(DEM_TAG, seed)}/particles.csv",
                    **{f"{name}.json": f"{OUT}/fits/{name}.json" for name in fits_wanted(DEM)}}
        for _d, _why in provenance.stale_runs(f"{OUT}/runs", provenance.config_sha256_of(config),
                                              provenance.code_hashes(), inputs_of=_inputs_of).items():
            if not re.fullmatch(RUN_ID_PATTERN, _d.name):
                continue           # not a run of this workflow (no job reads it)
            _tag = provenance.unique_tag(f"{OUT}/stale_runs", _d.name, provenance.record_tag(_d))
            STALE_RUNS[_d.name] = (_tag, _why)
            print(f"run {_d.name} is rerun: {_why} (its folder is set aside into {OUT}/stale_runs/{_d.name}-{_tag}/ "
                  "when the workflow runs)", file=sys.stderr)


def set_aside_marker(run_id, tag):
    return f"{OUT}/stale_runs/{run_id}-{tag}/set_aside.json"


def set_aside_markers(wildcards):
    """The markers of this run's folder set aside: every earlier one (so that the run's set of input files
    stays what it was when it was rerun) and, where its record is stale now, the new one; none for a run
    that was never set aside.  Ancient: a marker written again (its job redone) does not redo the run."""
    run_id = wildcards.run_id
    markers = set(SET_ASIDE.get(run_id, []))
    if run_id in STALE_RUNS:
        markers.add(set_aside_marker(run_id, STALE_RUNS[run_id][0]))
    return [ancient(m) for m in sorted(markers)]


def stale_run_markers():
    """The markers of the runs found stale now (rule all's input: they are set aside even where no job of
    the plan needs them, and their runs rerun even without Snakemake's metadata of them)."""
    return [set_aside_marker(r, tag) for r, (tag, _) in sorted(STALE_RUNS.items())]


wildcard_constraints:
    run_id=RUN_ID_PATTERN,
    stage="pb|sa|bbd|val|edem",
    seed=r"\d+",

# Validate the measurement sheets before any job runs: bad input stops the workflow with one message
# naming the file, the line and the column, and nothing is written.
read_raw_dir(RAW)


def design_csv(stage):
    return LAYOUT.design(stage)


# each stage's design checkpoint (design_validation and design_edem exist in DEM mode only)
DESIGN_CHECKPOINTS = {"pb": "design_pb", "sa": "design_steepest", "bbd": "design_bbd", "val": "design_validation",
                      "edem": "design_edem"}


def checked_design(stage):
    """The design CSV of a stage, once its checkpoint has run."""
    return getattr(checkpoints, DESIGN_CHECKPOINTS[stage]).get().output.design


def run_ids(stage):
    """Run ids of a design, known once its checkpoint has run."""
    import pandas as pd

    path = checked_design(stage)
    points = pd.read_csv(path).run_id.tolist()
    if MODE != "dem":
        return points
    return dem_run_ids(points, EDEM_SEEDS if stage == "edem" else SEEDS)


# The designs a stage's drops may coincide with, its own included: a stage and the stages it was built from
# (the validation none: its runs write ParaView frames; the EDEM stage's design leaves out Table 4's points,
# which are the screening's, and merges its own repeats).
SHARES_DROPS_WITH = {"pb": ["pb"], "sa": ["pb", "sa"], "bbd": ["pb", "sa", "bbd"], "val": [], "edem": []}


def same_drop_as(wildcards):
    """The summary of the run that already computes this run's drop (potcal.dem_stage.same_drop), or none:
    the job then copies that run's outputs instead of dropping the pot again."""
    from potcal.dem_stage import same_drop

    stages = SHARES_DROPS_WITH[stage_of(wildcards.run_id)]
    if MODE != "dem" or not stages:
        return []
    designs = [checked_design(s) for s in stages]
    shared = _shared_drops(tuple((d, os.stat(d).st_mtime_ns) for d in designs))
    source = same_drop(wildcards.run_id, designs, config["factors"], config["target"]["drop_height_mm"], shared)
    return [] if source is None else [f"{LAYOUT.run_dir(source)}/summary.json"]


@functools.lru_cache(maxsize=None)
def _shared_drops(designs):
    """potcal.dem_stage.shared_drops of the designs, once per version of them (path, mtime) and run."""
    from potcal.dem_stage import shared_drops

    return shared_drops([d for d, _ in designs], config["factors"], config["target"]["drop_height_mm"])


def run_summaries(wildcards):
    return [f"{LAYOUT.run_dir(r)}/summary.json" for r in run_ids(wildcards.stage)]


def every_run_summary(wildcards):
    """The record of every run of every design (rule all's input).  Snakemake rebuilds a missing file only
    where a job that needs it has to run, or where it is a target: without this, a run folder deleted by
    hand would not be redone while the tables that gather it are newer than what they read."""
    stages = STAGES + (["val"] + (["edem"] if EDEM_ENABLED else []) if MODE == "dem" else [])
    return [f"{LAYOUT.run_dir(r)}/summary.json" for s in stages for r in run_ids(s)]


def packing_of(run_id):
    seed = int(run_id.rsplit("-s", 1)[1])
    return f"{LAYOUT.packing_dir(DEM_TAG, seed)}/particles.csv"


PAPER_TABLES = {
    "table1": f"{PAPER}/table1_pot_basic_properties.csv",
    "table2": f"{PAPER}/table2_impact_force_by_height.csv",
    "table5": f"{PAPER}/table5_pb_significance.csv",
    "table6": f"{PAPER}/table6_steepest_ascent.csv",
    "table7": f"{PAPER}/table7_bbd_levels.csv",
    "table9": f"{PAPER}/table9_bbd_anova.csv",
}

TABLE_FILES = LAYOUT.table_files()
FIGURE_FILES = LAYOUT.figure_files()
DEM_FILES = LAYOUT.dem_files()
DEM_FIGURES = LAYOUT.dem_figures()


def all_outputs():
    out = [f"{PROPS}/properties.json", *TABLE_FILES.values(), *FIGURE_FILES.values(), f"{OUT}/report.html"]
    if MODE == "dem":
        out += [*DEM_FILES.values(), *DEM_FIGURES.values(), *DISC_FILES.values(), *DISC_FIGURES.values(),
                f"{RES}/study_summary.json"]
        if config["discrepancy"]["dem_candidates"]:
            out += [*LAYOUT.dem_candidate_files().values(), f"{LAYOUT.discrepancy}/figures/dem_candidates.png"]
        if EDEM_ENABLED:
            out += [*EDEM_FILES.values()]
    return out
