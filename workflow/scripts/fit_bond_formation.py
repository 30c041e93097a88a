from pathlib import Path

from potcal import calibration
from potcal.io import write_json
from potcal.scripting import run


def step(sm):
    folders = {int(s): Path(p).parent for s, p in zip(sm.params.seeds, sm.input.particles)}
    record, distances = calibration.bond_formation_fit(folders, int(sm.params.bond_count))
    calibration.figure_bond_formation(record, distances, sm.output.figure)
    write_json(record, sm.output.record)


run(step, snakemake)  # noqa: F821
