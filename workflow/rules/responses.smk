# Responses: one job per run id. In replay mode a run is a design point and its response is the paper's;
# in DEM mode a run is a design point on one replicate packing (run id: the point id, then "-s<seed>"); a run
# whose drop an earlier run computes (a repeated centre point, a step taken up again: common.smk,
# same_drop_as) copies that run's outputs instead of dropping the pot again.

from potcal.replay import PAPER_FILES as REPLAY_FILES

if MODE == "paper":

    rule replay_point:
        input:
            design=lambda wc: design_csv(stage_of(wc.run_id)),
            paper_table=lambda wc: f"{PAPER}/{REPLAY_FILES[stage_of(wc.run_id)]}",
        output:
            summary=f"{OUT}/runs/{{run_id}}/summary.json",
        params:
            stage=lambda wc: stage_of(wc.run_id),
        log:
            f"{LOGS}/runs/{{run_id}}.log",
        script:
            "../scripts/replay_point.py"


rule gather_responses:
    input:
        design=lambda wc: design_csv(wc.stage),
        summaries=run_summaries,
    output:
        responses=f"{OUT}/responses/{{stage}}.csv",
        observations=f"{OUT}/responses/{{stage}}_runs.csv",
    log:
        f"{LOGS}/gather_{{stage}}.log",
    script:
        "../scripts/gather_responses.py"


if MODE == "dem":

    rule pack_pot:
        input:
            properties=f"{PROPS}/properties.json",
        output:
            particles=f"{RES}/dem/packings/{DEM_TAG}/seed{{seed}}/particles.csv",
            info=f"{RES}/dem/packings/{DEM_TAG}/seed{{seed}}/pot.json",
        params:
            # what the packing reads (potcal.dem_stage.PACKING_KEYS): another time step or bond law repacks nothing
            dem={k: config["dem"][k] for k in PACKING_KEYS},
        threads: 1
        resources:  # enforced (potcal/limits.py) and sent to a cluster; measured: 45 s, 300 MB at paper resolution
            mem_mb=1000,
            runtime=20,
        log:
            f"{LOGS}/packings/seed{{seed}}.log",
        benchmark:  # wall time, memory and I/O of the job (Snakemake's benchmark TSV)
            f"{LOGS}/benchmarks/packings/seed{{seed}}.tsv"
        script:
            "../scripts/pack_pot.py"

    rule simulate_point:
        input:
            design=lambda wc: design_csv(stage_of(wc.run_id)),
            particles=lambda wc: packing_of(wc.run_id),
            same_drop=same_drop_as,   # a drop an earlier run computes: its outputs are copied
            set_aside=set_aside_markers,   # where this run's record was found stale: its folder set aside
            fits=FIT_RECORDS,   # the model's fitted numbers (fits.smk)
        output:
            summary=f"{OUT}/runs/{{run_id}}/summary.json",
            history=f"{OUT}/runs/{{run_id}}/force_history.csv",
            contacts=f"{OUT}/runs/{{run_id}}/plate_contacts.npz",
        params:
            factors=config["factors"],
            dem=config["dem"],
            target_drop_height_mm=config["target"]["drop_height_mm"],
            # ParaView frames for the validation runs only (a switch that changes no result)
            vtk_frame_interval_ms=lambda wc: (config["paraview"]["vtk_frame_interval_ms"]
                                              if stage_of(wc.run_id) == "val" else None),
        threads: 1
        resources:  # enforced (potcal/limits.py) and sent to a cluster; measured: <= 2 min, 300 MB per drop
            mem_mb=1000,
            runtime=30,
        log:
            f"{LOGS}/runs/{{run_id}}.log",
        benchmark:  # wall time, memory and I/O of the job (Snakemake's benchmark TSV)
            f"{LOGS}/benchmarks/runs/{{run_id}}.tsv"
        script:
            "../scripts/simulate_point.py"

    # A stale run record (common.smk, potcal/provenance.py) is moved aside by a job of the plan, not while
    # the workflow is parsed: its folder's contents go to stale_runs/<run>-<tag>/ beside the marker, the
    # input of the run's simulate_point.  Its one parameter is the run's folder, so a changed setting never
    # redoes a marker's job; one redone all the same (its script edited) moves only a record that is stale
    # and has the marker's tag (provenance.set_aside), and its run takes the marker as ancient.
    rule set_aside_run:
        output:
            marker=f"{OUT}/stale_runs/{{run_id}}-{{tag}}/set_aside.json",
        params:
            run_dir=lambda wc: LAYOUT.run_dir(wc.run_id),
        wildcard_constraints:
            tag=provenance.TAG_PATTERN,
        log:
            f"{LOGS}/stale_runs/{{run_id}}-{{tag}}.log",
        localrule: True
        script:
            "../scripts/set_aside_run.py"
