from potcal import stages
from potcal.scripting import run


def step(sm):
    o = sm.output
    stages.screening_analysis(sm.input.responses, sm.params.screening, o.effects, o.selection, o.half_normal)


run(step, snakemake)  # noqa: F821
