from potcal import stages
from potcal.scripting import run


def step(sm):
    stages.gather_responses(sm.input.design, list(sm.input.summaries), sm.output.responses, sm.output.observations)


run(step, snakemake)  # noqa: F821
