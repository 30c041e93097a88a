# Beyond the paper (DEM mode): what the calibrated model gets wrong, which candidate mechanism explains
# it, the extended model and its gain on held-out drop heights.  The emulator stage reuses the validation
# runs (no new DEM); the DEM candidate stage (dem_candidates) drops each candidate in the engine itself.

if MODE == "dem":
    DISC = LAYOUT.discrepancy
    DISC_FILES = LAYOUT.discrepancy_files()
    DISC_FIGURES = LAYOUT.discrepancy_figures()
    EMULATOR = config["discrepancy"]["emulator"]
    EMULATOR_FILE = f"{DISC}/emulator.json" if EMULATOR == "dem" else input_path(EMULATOR)
    if EMULATOR != "dem":  # a given emulator JSON is checked whole now, not after every DEM run
        from potcal.emulator_file import check_emulator_json  # noqa: E402

        check_emulator_json(EMULATOR_FILE, key="discrepancy.emulator")

    rule discrepancy_emulator:
        input:
            summaries=lambda wc: [f"{OUT}/runs/{r}/summary.json" for r in run_ids("val")],
            contacts=lambda wc: [f"{OUT}/runs/{r}/plate_contacts.npz" for r in run_ids("val")],
        output:
            emulator=f"{DISC}/emulator.json",
        log:
            f"{LOGS}/discrepancy_emulator.log",
        script:
            "../scripts/discrepancy_emulator.py"

    rule discrepancy:
        input:
            sheets=[f"{RAW}/{s}" for s in SHEET_FILES],
            provenance=[p for p in [f"{RAW}/provenance.csv"] if Path(p).exists()],
            emulator=EMULATOR_FILE,
        output:
            verdict=report(DISC_FILES["verdict"], caption="../report/verdict.rst", category="Discrepancy"),
            candidates=DISC_FILES["candidates"],
            residuals=DISC_FILES["residuals"],
            catalogue=DISC_FILES["catalogue"],
        params:
            raw_dir=lambda wc, input: str(Path(input.sheets[0]).parent),
            settings=config["discrepancy"],
        log:
            f"{LOGS}/discrepancy.log",
        script:
            "../scripts/discrepancy.py"

    rule discrepancy_figures:
        input:
            residuals=DISC_FILES["residuals"],
            candidates=DISC_FILES["candidates"],
            verdict=DISC_FILES["verdict"],
            validation=DEM_FILES["validation"],
        output:
            by_height=report(DISC_FIGURES["by_height"], caption="../report/disc_by_height.rst",
                             category="Discrepancy"),
            covariates=report(DISC_FIGURES["covariates"], caption="../report/disc_covariates.rst",
                              category="Discrepancy"),
            evidence=report(DISC_FIGURES["evidence"], caption="../report/disc_evidence.rst",
                            category="Discrepancy"),
        log:
            f"{LOGS}/discrepancy_figures.log",
        script:
            "../scripts/discrepancy_figures.py"

    DEM_CANDIDATES = bool(config["discrepancy"]["dem_candidates"])
    DEM_CAND_FILES = LAYOUT.dem_candidate_files() if DEM_CANDIDATES else {}
    DEM_CAND_FIGURE = f"{DISC}/figures/dem_candidates.png" if DEM_CANDIDATES else None

    rule dem_candidates:
        input:
            summaries=lambda wc: [f"{OUT}/runs/{r}/summary.json" for r in run_ids("val")],
            contacts=lambda wc: [f"{OUT}/runs/{r}/plate_contacts.npz" for r in run_ids("val")],
            particles=[f"{RES}/dem/packings/{DEM_TAG}/seed{s}/particles.csv" for s in SEEDS],
            fits=FIT_RECORDS,
            restitution_summary=f"{PROPS}/restitution_summary.csv",
            sheets=[f"{RAW}/{s}" for s in SHEET_FILES],
            provenance=[p for p in [f"{RAW}/provenance.csv"] if Path(p).exists()],
            emulator=EMULATOR_FILE,
        output:
            design=DEM_CAND_FILES.get("design", f"{DISC}/dem/design.csv"),
            candidates=DEM_CAND_FILES.get("candidates", f"{DISC}/dem/candidates.csv"),
            verdict=report(DEM_CAND_FILES.get("verdict", f"{DISC}/dem/verdict.json"),
                           caption="../report/dem_candidates.rst", category="Discrepancy"),
            figure=report(DEM_CAND_FIGURE or f"{DISC}/figures/dem_candidates.png",
                          caption="../report/dem_candidates_fig.rst", category="Discrepancy"),
        params:
            raw_dir=lambda wc, input: str(Path(input.sheets[0]).parent),
            settings=config["discrepancy"],
            dem=config["dem"],
            seeds=SEEDS,
            target_drop_height_mm=config["target"]["drop_height_mm"],
        threads: 2   # the design's drops in parallel processes
        resources:
            mem_mb=2000,
            runtime=60,
        log:
            f"{LOGS}/dem_candidates.log",
        script:
            "../scripts/dem_candidates.py"
