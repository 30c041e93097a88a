from potcal import dem_stage
from potcal.scripting import run

run(lambda sm: dem_stage.runs_table(list(sm.input.summaries), sm.output.runs), snakemake)  # noqa: F821
