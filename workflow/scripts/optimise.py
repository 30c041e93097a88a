from potcal import stages
from potcal.scripting import run


def step(sm):
    o = sm.output
    stages.optimisation(sm.input.responses, sm.params.factors, sm.input.properties, sm.params.optimisation,
                        o.optimum, o.level_set, o.level_summary)


run(step, snakemake)  # noqa: F821
