"""Helpers for the thin Snakemake scripts: logging and one clear message on bad input."""

from __future__ import annotations

import logging
import sys
import traceback
from pathlib import Path

from .errors import InputError


def run(step, snakemake):
    """Run ``step(snakemake)``; on InputError print one line to stderr and the log, then exit 1."""
    logs = dict(snakemake.log) if len(snakemake.log) else {}
    log = logs.get("log") or (snakemake.log[0] if len(snakemake.log) else None)
    handlers = [logging.StreamHandler(sys.stderr)]
    if log:
        Path(log).parent.mkdir(parents=True, exist_ok=True)
        handlers.append(logging.FileHandler(log, mode="w"))
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(levelname)s %(message)s", handlers=handlers,
                        force=True)
    try:
        step(snakemake)
    except InputError as exc:
        logging.error("bad input: %s", exc)
        sys.exit(1)
    except Exception:
        logging.error("step failed:\n%s", traceback.format_exc())
        raise
    logging.info("done")
