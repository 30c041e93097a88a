from potcal import stages
from potcal.scripting import run


def step(sm):
    i = sm.input
    stages.compare_with_paper(sm.params.paper_dir, sm.params.props_dir, sm.params.tables_dir, i.interval,
                              i.selection, sm.output.comparison)


run(step, snakemake)  # noqa: F821
