# Responses: one job per design point (run id). In replay mode the response is the paper's; the DEM
# stage adds a rule producing the same summary.json from a simulation.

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
    log:
        f"{LOGS}/gather_{{stage}}.log",
    script:
        "../scripts/gather_responses.py"
