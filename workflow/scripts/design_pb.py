from potcal import stages
from potcal.scripting import run

run(lambda sm: stages.design_pb(sm.params.factors, sm.output.design), snakemake)  # noqa: F821
