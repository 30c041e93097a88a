from pathlib import Path

from potcal import dem_stage
from potcal.scripting import run


def step(sm):
    dem_stage.pack(int(sm.wildcards.seed), sm.input.properties, sm.params.dem, Path(sm.output.particles).parent)


run(step, snakemake)  # noqa: F821
