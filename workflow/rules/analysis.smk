# Statistics: screening effects, steepest-ascent interval, quadratic surface and ANOVA, optimisation,
# and the cell-by-cell comparison with the paper's tables.

rule screening:
    input:
        responses=f"{OUT}/responses/pb.csv",
    output:
        effects=report(TABLE_FILES["effects"], caption="../report/pb_effects.rst", category="Screening"),
        selection=f"{TABLES}/screening_selection.json",
        half_normal=f"{TABLES}/pb_half_normal.csv",
    params:
        screening=config["screening"],
    log:
        f"{LOGS}/screening.log",
    script:
        "../scripts/screening.py"


rule steepest_interval:
    input:
        responses=f"{OUT}/responses/sa.csv",
        selection=f"{TABLES}/screening_selection.json",
        properties=f"{PROPS}/properties.json",
    output:
        interval=f"{TABLES}/steepest_interval.json",
    params:
        steepest_ascent=config["steepest_ascent"],
    log:
        f"{LOGS}/steepest_interval.log",
    script:
        "../scripts/steepest_interval.py"


rule rsm_fit:
    input:
        responses=f"{OUT}/responses/bbd_runs.csv",
    output:
        anova=report(TABLE_FILES["anova"], caption="../report/bbd_anova.rst", category="Response surface"),
        coefficients=TABLE_FILES["coefficients"],
        fit=TABLE_FILES["fit"],
        fitted=f"{TABLES}/bbd_fitted.csv",
    params:
        factors=config["factors"],
    log:
        f"{LOGS}/rsm_fit.log",
    script:
        "../scripts/rsm_fit.py"


rule optimise:
    input:
        responses=f"{OUT}/responses/bbd_runs.csv",
        properties=f"{PROPS}/properties.json",
    output:
        optimum=report(TABLE_FILES["optimum"], caption="../report/optimum.rst", category="Optimisation"),
        level_set=f"{TABLES}/target_level_set.csv",
        level_summary=f"{TABLES}/target_level_set.json",
    params:
        factors=config["factors"],
        optimisation=config["optimisation"],
    log:
        f"{LOGS}/optimise.log",
    script:
        "../scripts/optimise.py"


rule compare_paper:
    input:
        **PAPER_TABLES,
        properties=f"{PROPS}/properties.json",
        force_summary=f"{PROPS}/impact_force_summary.csv",
        seedling_vs_pot=f"{PROPS}/seedling_vs_pot.csv",
        effects=TABLE_FILES["effects"],
        sa_responses=f"{OUT}/responses/sa.csv",
        anova=TABLE_FILES["anova"],
        coefficients=TABLE_FILES["coefficients"],
        fit=TABLE_FILES["fit"],
        interval=f"{TABLES}/steepest_interval.json",
        selection=f"{TABLES}/screening_selection.json",
    output:
        comparison=report(TABLE_FILES["comparison"], caption="../report/paper_comparison.rst",
                          category="Paper comparison"),
    params:
        mode=MODE,
    log:
        f"{LOGS}/compare_paper.log",
    script:
        "../scripts/compare_paper.py"
