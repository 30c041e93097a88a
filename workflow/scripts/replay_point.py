from potcal import stages
from potcal.scripting import run


def step(sm):
    stages.replay_point(sm.input.design, sm.wildcards.run_id, sm.params.stage, sm.input.paper_table,
                        sm.output.summary)


run(step, snakemake)  # noqa: F821
