from potcal import stages
from potcal.scripting import run


def step(sm):
    i = sm.input
    stages.design_steepest(sm.params.factors, i.effects, i.selection, i.properties, i.pb_responses,
                           sm.params.steepest_ascent, sm.output.design)


run(step, snakemake)  # noqa: F821
