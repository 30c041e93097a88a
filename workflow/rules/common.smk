# Shared set-up: configuration (validated against the schema), sheet validation, paths and helpers.
import sys
from pathlib import Path

from snakemake.utils import validate

sys.path.insert(0, str(Path(workflow.basedir) / "src"))  # importable without an install, too

from potcal.config import check_config  # noqa: E402
from potcal.errors import InputError  # noqa: E402
from potcal.sheets import read_raw_dir  # noqa: E402


configfile: "config/config.yaml"


validate(config, schema="../schemas/config.schema.yaml", set_default=True)
check_config(config)

MODE = config["responses"]
RAW = config["raw_dir"]
RES = config["results_dir"]
PAPER = config["paper_dir"]
PROPS = f"{RES}/properties"
OUT = f"{RES}/{MODE}"
TABLES = f"{OUT}/tables"
FIGS = f"{OUT}/figures"
LOGS = f"{RES}/logs/{MODE}"
STAGES = ["pb", "sa", "bbd"]
SHEET_FILES = ["pots.csv", "bounce.csv", "tilt.csv", "impacts.csv"]

wildcard_constraints:
    run_id=r"(pb|sa|bbd)\d+-[0-9a-f]{8}",
    stage="pb|sa|bbd",

# Validate the measurement sheets before any job runs: bad input stops the workflow with one message
# naming the file, the line and the column, and nothing is written.
read_raw_dir(RAW)


def design_csv(stage):
    return f"{OUT}/designs/{stage}_design.csv"


def run_ids(stage):
    """Run ids of a design, known once its checkpoint has run."""
    import pandas as pd

    ck = {"pb": checkpoints.design_pb, "sa": checkpoints.design_steepest, "bbd": checkpoints.design_bbd}[stage]
    path = ck.get().output.design
    return pd.read_csv(path).run_id.tolist()


def run_summaries(wildcards):
    return [f"{OUT}/runs/{r}/summary.json" for r in run_ids(wildcards.stage)]


def stage_of(run_id):
    for s in STAGES:
        if run_id.startswith(s) and run_id[len(s)].isdigit():
            return s
    raise ValueError(run_id)


PAPER_TABLES = {
    "table1": f"{PAPER}/table1_pot_basic_properties.csv",
    "table2": f"{PAPER}/table2_impact_force_by_height.csv",
    "table5": f"{PAPER}/table5_pb_significance.csv",
    "table6": f"{PAPER}/table6_steepest_ascent.csv",
    "table7": f"{PAPER}/table7_bbd_levels.csv",
    "table9": f"{PAPER}/table9_bbd_anova.csv",
}

TABLE_FILES = {
    "effects": f"{TABLES}/pb_effects.csv",
    "anova": f"{TABLES}/bbd_anova.csv",
    "coefficients": f"{TABLES}/rsm_coefficients.csv",
    "fit": f"{TABLES}/rsm_fit.json",
    "optimum": f"{TABLES}/optimum.csv",
    "comparison": f"{TABLES}/paper_comparison.csv",
}

FIGURE_FILES = {
    "pareto": f"{FIGS}/pb_pareto.png",
    "half_normal": f"{FIGS}/pb_half_normal.png",
    "steepest": f"{FIGS}/steepest_ascent.png",
    "contours": f"{FIGS}/rsm_contours.png",
    "predicted_vs_actual": f"{FIGS}/rsm_predicted_vs_actual.png",
    "force_by_height": f"{FIGS}/measured_force_by_height.png",
}


def all_outputs():
    return [f"{PROPS}/properties.json", *TABLE_FILES.values(), *FIGURE_FILES.values(), f"{OUT}/report.html"]
