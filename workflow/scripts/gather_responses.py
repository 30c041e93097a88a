from potcal import stages
from potcal.scripting import run

run(lambda sm: stages.gather_responses(sm.input.design, list(sm.input.summaries), sm.output.responses),
    snakemake)  # noqa: F821
