"""Where everything lives: the run-id format and the results tree (one home, read by the rules, the
scripts, the library and the report notebook).

Run ids.  A design point is ``<stage><row, 2 digits>-<8 hex digits>``: the stage (``pb``, ``sa``, ``bbd``,
``val``, ``edem``), its 1-based row and a hash of its physical factor values, so that a changed design point is a
new job and raw floats never appear in paths.  A DEM run is a point on one replicate packing,
``<point>-s<seed>``; in replay mode the run id is the point id.

Results tree (below ``results_dir``; ``mode`` is ``dem`` or ``paper``): :class:`Layout`.
"""
from __future__ import annotations

import hashlib
import json
import re
from dataclasses import dataclass

CALIBRATION_STAGES = ("pb", "sa", "bbd")            # the calibration's designs
STAGES = CALIBRATION_STAGES + ("val", "edem")      # ... the validation design and EDEM's points (DEM mode)
POINT_ID_PATTERN = r"(pb|sa|bbd|val|edem)\d+-[0-9a-f]{8}"
RUN_ID_PATTERN = POINT_ID_PATTERN + r"(-s\d+)?"     # the Snakemake wildcard constraint of run_id
_DEM_RUN_ID = re.compile(r"^(?P<point>(?P<stage>pb|sa|bbd|val|edem)\d+-[0-9a-f]{8})-s(?P<seed>\d+)$")


def id_value(v) -> float:
    """A factor value as point ids hash it, and as points are told apart: 12 significant digits (a value
    one ulp off a design level is the same point)."""
    return float(f"{v:.12g}")


def point_id(stage: str, index: int, values: dict) -> str:
    """Stable id: stage, 1-based row number and a hash of the physical values (:func:`id_value`)."""
    payload = json.dumps({"stage": stage, **{k: id_value(v) for k, v in sorted(values.items())}},
                         sort_keys=True)
    digest = hashlib.sha1(payload.encode()).hexdigest()[:8]
    return f"{stage}{index:02d}-{digest}"


def dem_run_id(point: str, seed: int) -> str:
    return f"{point}-s{int(seed)}"


def dem_run_ids(point_ids, seeds):
    return [dem_run_id(p, s) for p in point_ids for s in seeds]


def split_run_id(run_id: str):
    """(point id, stage, seed) of a DEM run id."""
    m = _DEM_RUN_ID.match(run_id)
    if not m:
        raise ValueError(f"not a DEM run id: {run_id}")
    return m["point"], m["stage"], int(m["seed"])


def stage_of(run_id: str) -> str:
    """The stage of a point or run id."""
    m = re.match(r"^(pb|sa|bbd|val|edem)\d", run_id)
    if not m:
        raise ValueError(f"not a point or run id: {run_id}")
    return m[1]


def packing_tag(dem: dict) -> str:
    """The packings' folder name: the pot's resolution (a quick pot is kept apart from the paper's)."""
    n = dem.get("n_particles")
    tag = f"n{int(n)}" if n is not None else "nfill"   # nfill: the count follows from the pot's geometry
    if dem.get("particle_radius_mm"):
        tag += f"-r{dem['particle_radius_mm']:g}mm"
    return tag + ("-bulk" if dem.get("use_bulk_density") else "")


@dataclass(frozen=True)
class Layout:
    """The results tree of one study (paths as strings, as Snakemake wants them)."""
    results_dir: str
    mode: str = "dem"

    @property
    def properties(self):          # properties.json and the per-trial tables
        return f"{self.results_dir}/properties"

    @property
    def out(self):                 # everything of this mode
        return f"{self.results_dir}/{self.mode}"

    @property
    def tables(self):
        return f"{self.out}/tables"

    @property
    def figures(self):
        return f"{self.out}/figures"

    @property
    def logs(self):
        return f"{self.results_dir}/logs/{self.mode}"

    @property
    def discrepancy(self):
        return f"{self.results_dir}/discrepancy"

    def design(self, stage):
        return f"{self.out}/designs/{stage}_design.csv"

    def run_dir(self, run_id):
        return f"{self.out}/runs/{run_id}"

    def responses(self, stage):
        return f"{self.out}/responses/{stage}.csv"

    @property
    def packings(self):            # one folder per pot resolution (packing_tag), one per seed in it
        return f"{self.results_dir}/dem/packings"

    def packing_dir(self, tag, seed):
        return f"{self.packings}/{tag}/seed{int(seed)}"

    @property
    def report(self):
        return f"{self.out}/report.html"

    def table_files(self):
        t = self.tables
        return {"effects": f"{t}/pb_effects.csv", "anova": f"{t}/bbd_anova.csv",
                "coefficients": f"{t}/rsm_coefficients.csv", "fit": f"{t}/rsm_fit.json",
                "optimum": f"{t}/optimum.csv", "comparison": f"{t}/paper_comparison.csv"}

    def figure_files(self):
        f = self.figures
        return {"pareto": f"{f}/pb_pareto.png", "half_normal": f"{f}/pb_half_normal.png",
                "steepest": f"{f}/steepest_ascent.png", "contours": f"{f}/rsm_contours.png",
                "predicted_vs_actual": f"{f}/rsm_predicted_vs_actual.png",
                "force_by_height": f"{f}/measured_force_by_height.png"}

    def dem_files(self):
        return {"validation": f"{self.tables}/validation.csv", "runs": f"{self.out}/runs.csv"}

    def dem_figures(self):
        f = self.figures
        return {"validation": f"{f}/validation.png", "histories": f"{f}/force_histories.png",
                "pot": f"{f}/pot.png", "bond_counts": f"{f}/bond_counts.png"}

    def edem_files(self):
        return {"table": f"{self.tables}/edem_reproduction.csv", "scores": f"{self.tables}/edem_reproduction.json",
                "figure": f"{self.figures}/edem_reproduction.png"}

    def discrepancy_files(self):
        d = self.discrepancy
        return {"verdict": f"{d}/verdict.json", "candidates": f"{d}/candidates.csv",
                "residuals": f"{d}/residuals.csv", "catalogue": f"{d}/catalogue.csv"}

    def dem_candidate_files(self):
        d = f"{self.discrepancy}/dem"
        return {"design": f"{d}/design.csv", "candidates": f"{d}/candidates.csv", "verdict": f"{d}/verdict.json"}

    def discrepancy_figures(self):
        d = f"{self.discrepancy}/figures"
        return {"by_height": f"{d}/force_residuals_by_height.png",
                "covariates": f"{d}/residuals_by_covariate.png",
                "evidence": f"{d}/candidate_evidence.png"}
