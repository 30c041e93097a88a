from pathlib import Path

from potcal import dem_stage
from potcal.scripting import run


def step(sm):
    if sm.input.same_drop:   # an earlier run computes this drop (dem_stage.same_drop)
        dem_stage.reuse_drop(Path(sm.input.same_drop[0]).parent, sm.wildcards.run_id, sm.params.factors,
                             sm.params.dem, sm.params.target_drop_height_mm, Path(sm.output.summary).parent)
        return
    dem_stage.simulate_point(sm.input.design, sm.wildcards.run_id, Path(sm.input.particles).parent,
                             sm.params.factors, sm.params.dem, sm.params.target_drop_height_mm,
                             Path(sm.output.summary).parent,
                             vtk_frame_interval_ms=sm.params.vtk_frame_interval_ms, fits=list(sm.input.fits))


run(step, snakemake)  # noqa: F821
