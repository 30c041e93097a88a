from potcal import edem_reproduction
from potcal.scripting import run


def step(sm):
    edem_reproduction.design_edem(sm.params.paper_dir, sm.params.factors, sm.output.design)


run(step, snakemake)  # noqa: F821
