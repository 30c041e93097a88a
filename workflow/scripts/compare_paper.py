from potcal import stages
from potcal.scripting import run

PAPER_KEYS = ("table1", "table2", "table5", "table6", "table7", "table9")


def step(sm):
    inputs = dict(sm.input)
    paper = {k: inputs.pop(k) for k in PAPER_KEYS}
    stages.compare_with_paper(paper, inputs, sm.output.comparison, mode=sm.params.mode)


run(step, snakemake)  # noqa: F821
