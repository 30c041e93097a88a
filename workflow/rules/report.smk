# Figures (from files the workflow wrote) and the papermill report rendered to HTML.

rule figures:
    input:
        effects=TABLE_FILES["effects"],
        selection=f"{TABLES}/screening_selection.json",
        interval=f"{TABLES}/steepest_interval.json",
        sa_responses=f"{OUT}/responses/sa.csv",
        bbd_responses=f"{OUT}/responses/bbd_runs.csv",
        properties=f"{PROPS}/properties.json",
        force_summary=f"{PROPS}/impact_force_summary.csv",
        forces=f"{PROPS}/impact_forces.csv",
        paper_table6=PAPER_TABLES["table6"],
    output:
        pareto=report(FIGURE_FILES["pareto"], caption="../report/pb_pareto.rst", category="Screening"),
        half_normal=report(FIGURE_FILES["half_normal"], caption="../report/pb_half_normal.rst",
                           category="Screening"),
        steepest=report(FIGURE_FILES["steepest"], caption="../report/steepest.rst", category="Steepest ascent"),
        contours=report(FIGURE_FILES["contours"], caption="../report/contours.rst", category="Response surface"),
        predicted_vs_actual=report(FIGURE_FILES["predicted_vs_actual"], caption="../report/pred_actual.rst",
                                   category="Response surface"),
        force_by_height=report(FIGURE_FILES["force_by_height"], caption="../report/force_by_height.rst",
                               category="Measurements"),
    params:
        factors=config["factors"],
    log:
        f"{LOGS}/figures.log",
    script:
        "../scripts/figures.py"


rule report:
    input:
        notebook=str(BASE / "workflow" / "notebooks" / "report.ipynb"),
        tables=list(TABLE_FILES.values()),
        figures=list(FIGURE_FILES.values()),
        level_set=f"{TABLES}/target_level_set.json",
        interval=f"{TABLES}/steepest_interval.json",
        selection=f"{TABLES}/screening_selection.json",
        designs=[design_csv(s) for s in STAGES],
        paper_tables=list(PAPER_TABLES.values()),
        dem=[*DEM_FILES.values(), *DEM_FIGURES.values()] if MODE == "dem" else [],
        discrepancy=[*DISC_FILES.values(), *DISC_FIGURES.values()] if MODE == "dem" else [],
        dem_candidates=([*DEM_CAND_FILES.values(), DEM_CAND_FIGURE] if MODE == "dem" and DEM_CANDIDATES else []),
        edem=[*EDEM_FILES.values()] if MODE == "dem" and EDEM_ENABLED else [],
        fits=[*FIT_RECORDS, *FIT_FIGURES],
        responses=[f"{OUT}/responses/{s}.csv" for s in STAGES],
        properties=f"{PROPS}/properties.json",
    output:
        html=report(f"{OUT}/report.html", caption="../report/report.rst", category="Report"),
    params:
        mode=MODE,
        results_dir=lambda wc, input: str(Path(input.properties).parent.parent),
        paper_dir=lambda wc, input: str(Path(input.paper_tables[0]).parent),
    log:
        notebook=f"{LOGS}/report.ipynb",
        log=f"{LOGS}/report.log",
    script:
        "../scripts/report.py"


if MODE == "dem":

    # what the study reaches, in one file: the README's table is rendered from it (potcal/study_table.py)
    rule study_summary:
        input:
            validation=DEM_FILES["validation"],
            edem=[EDEM_FILES["scores"]] if EDEM_ENABLED else [],
            discrepancy=DISC_FILES["verdict"],
            dem_candidates=[LAYOUT.dem_candidate_files()["verdict"]] if config["discrepancy"]["dem_candidates"] else [],
        output:
            summary=f"{RES}/study_summary.json",
        params:   # the results folder: results/dem/tables/validation.csv's
            results_dir=lambda wc, input: str(Path(input.validation).parents[2]),
        log:
            f"{LOGS}/study_summary.log",
        script:
            "../scripts/study_summary.py"
