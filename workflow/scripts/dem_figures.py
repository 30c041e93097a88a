from potcal import plots
from potcal.scripting import run


def step(sm):
    plots.dem_figures(dict(sm.input), list(sm.input.histories), dict(sm.output))


run(step, snakemake)  # noqa: F821
