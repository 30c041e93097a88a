import logging
from pathlib import Path

import pandas as pd

from potcal import calibration
from potcal.io import read_json, write_json
from potcal.scripting import run
from potcal.stages import fixed_values


def step(sm):
    # the model with its other fits; u is what this fit sets, evaluation by evaluation
    settings = calibration.with_fits(dict(sm.params.dem, bond_unloading_stiffness_ratio=None),
                                     [read_json(p) for p in sm.input.fits])
    target = calibration.restitution_target(pd.read_csv(sm.input.restitution_summary), "pot-steel",
                                            sm.params.target_drop_height_mm)
    folders = {int(s): Path(p).parent for s, p in zip(sm.params.seeds, sm.input.particles)}
    record = calibration.unloading_ratio_fit(folders, fixed_values(sm.params.factors, read_json(sm.input.properties)),
                                             sm.params.factors, settings, sm.params.target_drop_height_mm, target,
                                             workers=sm.threads)
    logging.getLogger("fit_unloading_ratio").info(
        "u = %.4g (%s): restitution %.4f against the measured %.4f +- %.4f, %d evaluations, %.0f s of drops",
        record["value"], "converged" if record["converged"] else "NOT converged", record["restitution_at_value"],
        target[0], target[1], len(record["evaluations"]), record["drop_seconds"])
    calibration.figure_unloading_ratio(record, sm.output.figure)
    write_json(record, sm.output.record)


run(step, snakemake)  # noqa: F821
