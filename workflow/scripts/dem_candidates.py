from pathlib import Path

import pandas as pd

from potcal import calibration
from potcal.discrepancy import dem_candidates
from potcal.io import read_json
from potcal.scripting import run


def step(sm):
    s = dict(sm.params.settings)
    settings = calibration.with_fits(dict(sm.params.dem), [read_json(p) for p in sm.input.fits])
    target = calibration.restitution_target(pd.read_csv(sm.input.restitution_summary), "pot-steel",
                                            sm.params.target_drop_height_mm)[0]
    out = {k: sm.output[k] for k in ("design", "candidates", "verdict")}
    verdict = dem_candidates.run_stage(
        list(sm.input.summaries), {int(k): Path(p).parent for k, p in zip(sm.params.seeds, sm.input.particles)},
        settings, sm.params.raw_dir, target,
        float(sm.params.target_drop_height_mm), out, threshold_nats=s["threshold_nats"], gof_alpha=s["gof_alpha"],
        assumed_trial_cv=s["assumed_trial_cv"], n_grid=int(s["dem_design_points"]), workers=sm.threads,
        n_grid_measurement=int(s["dem_measurement_design_points"]),
        refinement_rounds=int(s["dem_refinement_rounds"]), emulator=sm.input.emulator)
    dem_candidates.figure(out["design"], verdict, sm.output.figure)


run(step, snakemake)  # noqa: F821
