# Bulk properties from the raw measurement sheets (density, water content, restitution, friction, force).

rule properties:
    input:
        sheets=expand(f"{RAW}/{{sheet}}", sheet=SHEET_FILES),
    output:
        record=f"{PROPS}/properties.json",
        pots=f"{PROPS}/pots.csv",
        restitution=f"{PROPS}/restitution.csv",
        restitution_summary=f"{PROPS}/restitution_summary.csv",
        friction=f"{PROPS}/static_friction.csv",
        friction_summary=f"{PROPS}/static_friction_summary.csv",
        forces=f"{PROPS}/impact_forces.csv",
        force_summary=f"{PROPS}/impact_force_summary.csv",
        seedling_vs_pot=f"{PROPS}/seedling_vs_pot.csv",
    params:
        raw_dir=lambda wc, input: str(Path(input.sheets[0]).parent),
        out_dir=lambda wc, output: str(Path(output.record).parent),
        target=config["target"],
    log:
        f"{RES}/logs/properties.log",
    script:
        "../scripts/properties.py"
