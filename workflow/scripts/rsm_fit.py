from potcal import stages
from potcal.scripting import run


def step(sm):
    o = sm.output
    stages.rsm_fit(sm.input.responses, sm.params.factors, o.anova, o.coefficients, o.fit, o.fitted)


run(step, snakemake)  # noqa: F821
