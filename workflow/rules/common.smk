# Shared set-up: configuration (validated against the schema), sheet validation, paths and helpers.
import sys
from pathlib import Path

from snakemake.utils import validate

sys.path.insert(0, str(Path(workflow.basedir) / "src"))  # importable without an install, too

from potcal.config import check_config  # noqa: E402
from potcal.errors import InputError  # noqa: E402
from potcal.sheets import read_raw_dir  # noqa: E402


BASE = Path(workflow.basedir)  # the workflow's folder (Snakefile, config/, data/raw/, workflow/)

configfile: str(BASE / "config" / "config.yaml")


validate(config, schema="../schemas/config.schema.yaml", set_default=True)
check_config(config)


def input_path(path):
    """An input path of the config: absolute as given; a relative one is taken from the working directory
    (`--directory`, default the current one) where it exists there, else from the workflow's folder, which
    holds the shipped data (so `snakemake -s /path/to/Snakefile --directory elsewhere` runs on it)."""
    p = Path(path)
    if p.is_absolute() or p.exists() or not (BASE / p).exists():
        return str(p)
    return str(BASE / p)


MODE = config["responses"]
RAW = input_path(config["raw_dir"])
RES = config["results_dir"]
PAPER = input_path(config["paper_dir"])
PROPS = f"{RES}/properties"
OUT = f"{RES}/{MODE}"
TABLES = f"{OUT}/tables"
FIGS = f"{OUT}/figures"
LOGS = f"{RES}/logs/{MODE}"
STAGES = ["pb", "sa", "bbd"]  # the calibration's designs; "val" (validation) follows in DEM mode
DEM = config["dem"]
SEEDS = [int(x) for x in DEM["seeds"]]
# packings depend on the pot's resolution; the tag keeps a quick pot apart from the paper's
DEM_TAG = f"n{int(DEM['n_particles'])}" + (f"-r{DEM['particle_radius_mm']:g}mm" if DEM.get("particle_radius_mm") else "") \
    + ("-bulk" if DEM.get("use_bulk_density") else "")
SHEET_FILES = ["pots.csv", "bounce.csv", "tilt.csv", "impacts.csv"]

wildcard_constraints:
    run_id=r"(pb|sa|bbd|val)\d+-[0-9a-f]{8}(-s\d+)?",
    stage="pb|sa|bbd|val",
    seed=r"\d+",

# Validate the measurement sheets before any job runs: bad input stops the workflow with one message
# naming the file, the line and the column, and nothing is written.
read_raw_dir(RAW)


def design_csv(stage):
    return f"{OUT}/designs/{stage}_design.csv"


def run_ids(stage):
    """Run ids of a design, known once its checkpoint has run."""
    import pandas as pd

    name = {"pb": "design_pb", "sa": "design_steepest", "bbd": "design_bbd", "val": "design_validation"}[stage]
    ck = getattr(checkpoints, name)  # design_validation exists in DEM mode only
    path = ck.get().output.design
    points = pd.read_csv(path).run_id.tolist()
    if MODE == "dem":
        return [f"{p}-s{s}" for p in points for s in SEEDS]
    return points


def run_summaries(wildcards):
    return [f"{OUT}/runs/{r}/summary.json" for r in run_ids(wildcards.stage)]


def stage_of(run_id):
    for s in STAGES + ["val"]:
        if run_id.startswith(s) and run_id[len(s)].isdigit():
            return s
    raise ValueError(run_id)


def packing_of(run_id):
    seed = int(run_id.rsplit("-s", 1)[1])
    return f"{RES}/dem/packings/{DEM_TAG}/seed{seed}/particles.csv"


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


DEM_FILES = {
    "validation": f"{TABLES}/validation.csv",
    "runs": f"{OUT}/runs.csv",
}
DEM_FIGURES = {
    "validation": f"{FIGS}/validation.png",
    "histories": f"{FIGS}/force_histories.png",
    "pot": f"{FIGS}/pot.png",
    "bond_counts": f"{FIGS}/bond_counts.png",
}


def all_outputs():
    out = [f"{PROPS}/properties.json", *TABLE_FILES.values(), *FIGURE_FILES.values(), f"{OUT}/report.html"]
    if MODE == "dem":
        out += [*DEM_FILES.values(), *DEM_FIGURES.values(), *DISC_FILES.values(), *DISC_FIGURES.values()]
    return out
