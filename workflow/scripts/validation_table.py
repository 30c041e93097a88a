from potcal import dem_stage
from potcal.scripting import run


def step(sm):
    i = sm.input
    dem_stage.validation_table(i.responses, i.observations, i.force_summary, i.restitution_summary,
                               sm.output.validation)


run(step, snakemake)  # noqa: F821
