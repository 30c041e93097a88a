from potcal import stages
from potcal.scripting import run


def step(sm):
    i, p = sm.input, sm.params
    stages.figures(p.props_dir, p.tables_dir, p.responses_dir, i.selection, i.interval, i.bbd_responses,
                   p.factors, i.properties, p.paper_dir, dict(sm.output))


run(step, snakemake)  # noqa: F821
