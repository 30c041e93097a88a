import os

from potcal.render_report import render
from potcal.scripting import run


def step(sm):
    p = sm.params
    render(sm.input.notebook, sm.log.notebook, sm.output.html,
           {"mode": p.mode, "results_dir": os.path.abspath(p.results_dir), "paper_dir": os.path.abspath(p.paper_dir)},
           cwd=os.getcwd())


run(step, snakemake)  # noqa: F821
