# Beyond the paper (DEM mode): our DEM at the paper's 35 published design points beside EDEM's responses
# (issue 13). Table 4's points are the screening design's runs; the distinct points of Tables 6 and 8 are
# the `edem` stage's design, run on the seeds of edem_reproduction.seeds.

EDEM_FILES = LAYOUT.edem_files()
EDEM_PAPER = {k: f"{PAPER}/{v}" for k, v in EDEM_PAPER_FILES.items()}

if MODE == "dem" and EDEM_ENABLED:

    checkpoint design_edem:
        input:
            **EDEM_PAPER,
        output:
            design=design_csv("edem"),
        params:
            paper_dir=lambda wc, input: str(Path(input.table4).parent),  # from the inputs: no shared-path assumption
            factors=config["factors"],
        log:
            f"{LOGS}/design_edem.log",
        script:
            "../scripts/design_edem.py"

    rule edem_reproduction:
        input:
            **EDEM_PAPER,
            pb_design=design_csv("pb"),
            pb_responses=LAYOUT.responses("pb"),
            edem_design=design_csv("edem"),
            edem_responses=LAYOUT.responses("edem"),
        output:
            table=report(EDEM_FILES["table"], caption="../report/edem_reproduction.rst", category="EDEM reproduction"),
            scores=EDEM_FILES["scores"],
            figure=report(EDEM_FILES["figure"], caption="../report/edem_reproduction.rst", category="EDEM reproduction"),
        params:
            paper_dir=lambda wc, input: str(Path(input.table4).parent),  # from the inputs: no shared-path assumption
            factors=config["factors"],
        log:
            f"{LOGS}/edem_reproduction.log",
        script:
            "../scripts/edem_reproduction.py"
