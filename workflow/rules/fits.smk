# The model's numbers beyond the paper's factors, fitted to the data before any design point is dropped
# (potcal/calibration.py): the bond formation distance to dem.bond_count on the packings, then the bonds'
# unloading ratio u to the measured pot-steel restitution at the calibration height.  Every DEM run takes
# their records (FIT_RECORDS) as input and uses their values; a refit reruns the runs.

FIT_DIR = f"{OUT}/fits"
FIT_RECORDS = [f"{FIT_DIR}/{name}.json" for name in fits_wanted(DEM)] if MODE == "dem" else []
FIT_FIGURES = [f"{FIGS}/fit_{name}.png" for name in fits_wanted(DEM)] if MODE == "dem" else []


def all_packings(wildcards=None):
    return [f"{LAYOUT.packing_dir(DEM_TAG, s)}/particles.csv" for s in SEEDS]


if MODE == "dem":

    rule fit_bond_formation:
        input:
            particles=all_packings,
        output:
            record=f"{FIT_DIR}/bond_formation.json",
            figure=report(f"{FIGS}/fit_bond_formation.png", caption="../report/fit_bond_formation.rst",
                          category="Fits beyond the paper"),
        params:
            bond_count=DEM["bond_count"],
            seeds=SEEDS,
        log:
            f"{LOGS}/fit_bond_formation.log",
        script:
            "../scripts/fit_bond_formation.py"

    rule fit_unloading_ratio:
        input:
            particles=all_packings,
            properties=f"{PROPS}/properties.json",
            restitution_summary=f"{PROPS}/restitution_summary.csv",
            fits=[f for f in FIT_RECORDS if not f.endswith("unloading_ratio.json")],
        output:
            record=f"{FIT_DIR}/unloading_ratio.json",
            figure=report(f"{FIGS}/fit_unloading_ratio.png", caption="../report/fit_unloading_ratio.rst",
                          category="Fits beyond the paper"),
        params:
            factors=config["factors"],
            dem=config["dem"],
            seeds=SEEDS,
            target_drop_height_mm=config["target"]["drop_height_mm"],
        threads: 2
        resources:  # measured: about 6 evaluations of one drop per seed, 2.5 s a drop at the chosen step
            mem_mb=2000,
            runtime=30,
        log:
            f"{LOGS}/fit_unloading_ratio.log",
        script:
            "../scripts/fit_unloading_ratio.py"
