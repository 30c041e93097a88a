# Designs: Plackett-Burman screening, the steepest-ascent path, Box-Behnken. Each is a checkpoint, since
# the later ones depend on results and every design row becomes a job through its run id.

checkpoint design_pb:
    output:
        design=f"{OUT}/designs/pb_design.csv",
    params:
        factors=config["factors"],
    log:
        f"{LOGS}/design_pb.log",
    script:
        "../scripts/design_pb.py"


checkpoint design_steepest:
    input:
        effects=TABLE_FILES["effects"],
        selection=f"{TABLES}/screening_selection.json",
        properties=f"{PROPS}/properties.json",
        pb_responses=f"{OUT}/responses/pb.csv",
    output:
        design=f"{OUT}/designs/sa_design.csv",
    params:
        factors=config["factors"],
        steepest_ascent=config["steepest_ascent"],
    log:
        f"{LOGS}/design_steepest.log",
    script:
        "../scripts/design_steepest.py"


checkpoint design_bbd:
    input:
        interval=f"{TABLES}/steepest_interval.json",
        properties=f"{PROPS}/properties.json",
    output:
        design=f"{OUT}/designs/bbd_design.csv",
    params:
        factors=config["factors"],
        centre_points=config["box_behnken"]["centre_points"],
    log:
        f"{LOGS}/design_bbd.log",
    script:
        "../scripts/design_bbd.py"
