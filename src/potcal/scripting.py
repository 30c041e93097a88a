"""Helpers for the thin Snakemake scripts: logging and one clear message on bad input."""

from __future__ import annotations

import logging
import sys
import traceback
from pathlib import Path

from .errors import InputError
from .limits import ResourceLimitExceeded, declared_limits


def _number(value):
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) and value > 0 else None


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
    res = getattr(snakemake, "resources", None)
    runtime, mem_mb = (_number(res.get(k)) if res is not None and hasattr(res, "get") else None
                       for k in ("runtime", "mem_mb"))
    wildcards = getattr(snakemake, "wildcards", None)
    wc = ", ".join(f"{k}={v}" for k, v in (wildcards.items() if hasattr(wildcards, "items") else ()))
    what = f"rule {getattr(snakemake, 'rule', '?')}" + (f" ({wc})" if wc else "")
    try:
        with declared_limits(what, runtime_min=runtime, mem_mb=mem_mb):
            step(snakemake)
    except InputError as exc:
        logging.error("bad input: %s", exc)
        sys.exit(1)
    except ResourceLimitExceeded as exc:
        logging.error("%s", exc)
        sys.exit(1)
    except Exception:
        logging.error("step failed:\n%s", traceback.format_exc())
        raise
    logging.info("done")
