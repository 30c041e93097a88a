# DEM mode only: the calibrated model at every measured drop height (the 350 mm pot run is the
# verification), the table of all DEM runs, and the DEM figures.

if MODE == "dem":

    checkpoint design_validation:
        input:
            optimum=TABLE_FILES["optimum"],
            properties=f"{PROPS}/properties.json",
        output:
            design=f"{OUT}/designs/val_design.csv",
        params:
            factors=config["factors"],
            drop_heights_mm=config["validation"]["drop_heights_mm"],
        log:
            f"{LOGS}/design_validation.log",
        script:
            "../scripts/design_validation.py"

    rule validation_table:
        input:
            responses=f"{OUT}/responses/val.csv",
            observations=f"{OUT}/responses/val_runs.csv",
            force_summary=f"{PROPS}/impact_force_summary.csv",
            restitution_summary=f"{PROPS}/restitution_summary.csv",
        output:
            validation=report(DEM_FILES["validation"], caption="../report/validation.rst", category="Validation"),
        log:
            f"{LOGS}/validation_table.log",
        script:
            "../scripts/validation_table.py"

    rule runs_table:
        input:
            summaries=lambda wc: [f"{OUT}/runs/{r}/summary.json" for s in STAGES + ["val"] for r in run_ids(s)],
        output:
            runs=DEM_FILES["runs"],
        log:
            f"{LOGS}/runs_table.log",
        script:
            "../scripts/runs_table.py"

    rule dem_figures:
        input:
            validation=DEM_FILES["validation"],
            val_observations=f"{OUT}/responses/val_runs.csv",
            histories=lambda wc: [f"{OUT}/runs/{r}/force_history.csv" for r in run_ids("val")],
            particles=f"{RES}/dem/packings/{DEM_TAG}/seed{SEEDS[0]}/particles.csv",
            pot_info=f"{RES}/dem/packings/{DEM_TAG}/seed{SEEDS[0]}/pot.json",
        output:
            validation=report(DEM_FIGURES["validation"], caption="../report/validation_fig.rst",
                              category="Validation"),
            histories=report(DEM_FIGURES["histories"], caption="../report/histories.rst", category="Validation"),
            pot=report(DEM_FIGURES["pot"], caption="../report/pot.rst", category="DEM model"),
            bond_counts=report(DEM_FIGURES["bond_counts"], caption="../report/bond_counts.rst",
                               category="DEM model"),
        log:
            f"{LOGS}/dem_figures.log",
        script:
            "../scripts/dem_figures.py"
