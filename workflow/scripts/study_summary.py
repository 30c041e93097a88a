from potcal import study_table
from potcal.io import write_json
from potcal.scripting import run


def step(sm):
    write_json(study_table.study_summary(sm.params.results_dir), sm.output.summary)


run(step, snakemake)  # noqa: F821
