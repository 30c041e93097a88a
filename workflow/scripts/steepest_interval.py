from potcal import stages
from potcal.scripting import run


def step(sm):
    i = sm.input
    stages.steepest_interval(i.responses, i.selection, i.properties, sm.params.steepest_ascent, sm.output.interval)


run(step, snakemake)  # noqa: F821
