from potcal import stages
from potcal.scripting import run

run(lambda sm: stages.figures(dict(sm.input), sm.params.factors, dict(sm.output)), snakemake)  # noqa: F821
