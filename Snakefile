# Calibration of a bonded-particle DEM model of a plug-seedling pot (Zeng et al. 2022, INMATEH 68).
# Run: snakemake --cores 2        (see README.md)

include: "workflow/rules/common.smk"
include: "workflow/rules/properties.smk"
include: "workflow/rules/fits.smk"
include: "workflow/rules/designs.smk"
include: "workflow/rules/responses.smk"
include: "workflow/rules/analysis.smk"
include: "workflow/rules/validation.smk"
include: "workflow/rules/edem.smk"
include: "workflow/rules/discrepancy.smk"
include: "workflow/rules/report.smk"


rule all:
    default_target: True
    input:
        all_outputs(),
        runs=every_run_summary,            # a run deleted by hand is redone (common.smk)
        set_aside=stale_run_markers(),     # a stale run is set aside and rerun (common.smk)


# On a cluster (profiles/slurm) only the DEM runs are jobs; every other rule runs in the head process.
workflow.localrules(*(r.name for r in workflow.rules if r.name not in {"pack_pot", "simulate_point"}))
