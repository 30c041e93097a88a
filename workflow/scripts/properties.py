from potcal import stages
from potcal.scripting import run


def step(sm):
    t = sm.params.target
    stages.properties(sm.params.raw_dir, sm.params.out_dir, target_specimen=t["specimen"],
                      target_drop_height_mm=t["drop_height_mm"], confidence=t["confidence"])


run(step, snakemake)  # noqa: F821
