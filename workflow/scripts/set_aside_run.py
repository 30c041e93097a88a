import logging
from pathlib import Path

from potcal import provenance
from potcal.scripting import run


def step(sm):
    dest, run_dir = Path(sm.output.marker).parent, Path(sm.params.run_dir)
    marker = provenance.set_aside(run_dir, dest, sm.wildcards.tag, provenance.config_sha256_of(sm.config),
                                  provenance.code_hashes())
    if marker["moved"]:
        logging.info("set aside %s into %s: %s", run_dir, dest, marker["reason"])
    else:
        logging.info("nothing moved from %s: %s", run_dir, marker.get("note"))


run(step, snakemake)  # noqa: F821
