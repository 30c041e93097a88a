import logging

from potcal import edem_reproduction
from potcal.scripting import run


def step(sm):
    i = sm.input
    result = edem_reproduction.stage(sm.params.paper_dir, sm.params.factors, i.pb_design, i.pb_responses,
                                     i.edem_design, i.edem_responses, sm.output.table, sm.output.scores,
                                     sm.output.figure)
    for line in edem_reproduction.summary_lines(result):
        logging.info("%s", line)


run(step, snakemake)  # noqa: F821
