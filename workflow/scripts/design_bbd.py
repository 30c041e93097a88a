from potcal import stages
from potcal.scripting import run


def step(sm):
    stages.design_bbd(sm.params.factors, sm.input.interval, sm.input.properties, sm.params.centre_points,
                      sm.output.design)


run(step, snakemake)  # noqa: F821
