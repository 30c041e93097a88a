"""Where a DEM run record came from, and whether it can be reused (issue 14).

Every run record (``summary.json`` of a drop) carries a ``provenance`` block:

* ``config_sha256``: the hash of the configuration the run was computed under (the rule's parameters:
  the factors, the ``dem`` settings and the target drop height; the design point's own values are in the
  run id's hash);
* ``code_sha256``: the hash of the source that computes a run (the engine ``src/dem``, the pot model
  ``src/potcal/model`` and ``src/potcal/dem_stage.py``): a change there, and only there, makes old runs
  stale, so a commit that edits the report or the docs reuses them;
* ``git_describe`` (where the code is a git checkout), the engine version, and the versions of numpy,
  numba, pandas, scipy, snakemake, statsmodels, pyDOE3 and Python, for the record;
* ``files_sha256``: the sha256 of each file of the run, and ``record_sha256``, that of the record itself
  (canonical JSON without this field).

:func:`stale_runs` checks the records in a runs folder against the current configuration and code;
the workflow moves a stale or damaged one aside (``stale_runs/``) before it plans, so Snakemake reruns it
instead of aggregating it.
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CODE_PATHS = ("src/dem", "src/potcal/model", "src/potcal/dem_stage.py")
RUN_FILES = ("force_history.csv", "plate_contacts.npz", "final_particles.csv")
PACKAGES = ("numpy", "numba", "pandas", "scipy", "snakemake", "statsmodels", "pyDOE3")
RECORD = "summary.json"


def _sha256_bytes(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def file_sha256(path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def canonical(obj) -> bytes:
    """JSON with sorted keys and no spacing: the same object always gives the same bytes."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=True).encode()


def config_sha256(factor_entries, settings: dict, target_drop_height_mm) -> str:
    """The hash of what a run's rule passes it besides the design point (simulate_point's params)."""
    return _sha256_bytes(canonical({"factors": factor_entries, "dem": settings,
                                    "target_drop_height_mm": float(target_drop_height_mm)}))


def code_sha256(root=ROOT) -> str:
    """The hash of every .py file under :data:`CODE_PATHS` (relative path and content, in sorted order)."""
    h = hashlib.sha256()
    root = Path(root)
    files = []
    for rel in CODE_PATHS:
        p = root / rel
        files += sorted(p.rglob("*.py")) if p.is_dir() else ([p] if p.exists() else [])
    for f in sorted(set(files)):
        h.update(str(f.relative_to(root)).replace(os.sep, "/").encode() + b"\0")
        h.update(f.read_bytes() + b"\0")
    return h.hexdigest()


def git_describe(root=ROOT):
    """``git describe --always --dirty`` of the checkout, or None (not a git checkout, no git)."""
    try:
        out = subprocess.run(["git", "-C", str(root), "describe", "--always", "--dirty"], capture_output=True,
                             text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None if out.returncode == 0 else None


def package_versions() -> dict:
    from importlib.metadata import PackageNotFoundError, version
    import platform
    out = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def provenance(factor_entries, settings, target_drop_height_mm) -> dict:
    from dem import __version__ as engine_version
    return {"config_sha256": config_sha256(factor_entries, settings, target_drop_height_mm),
            "code_sha256": code_sha256(), "git_describe": git_describe(), "engine_version": engine_version,
            "versions": package_versions()}


def seal(outdir) -> dict:
    """Add ``files_sha256`` and ``record_sha256`` to a written run's record (atomically) and return it."""
    from .io import atomic_path
    outdir = Path(outdir)
    rec = json.loads((outdir / RECORD).read_text())
    rec.pop("record_sha256", None)
    rec["files_sha256"] = {name: file_sha256(outdir / name) for name in RUN_FILES if (outdir / name).exists()}
    rec["record_sha256"] = _sha256_bytes(canonical(rec))
    with atomic_path(outdir / RECORD) as tmp:
        Path(tmp).write_text(json.dumps(rec, indent=2) + "\n")
    return rec


def check_run(outdir, config_hash=None, code_hash=None):
    """Why the run in ``outdir`` cannot be reused, or None: its record unreadable, edited or unsealed,
    a file of it changed or missing, or computed under another configuration or code."""
    outdir = Path(outdir)
    try:
        rec = json.loads((outdir / RECORD).read_text())
    except (OSError, ValueError) as exc:
        return f"its record cannot be read ({type(exc).__name__})"
    if not isinstance(rec, dict) or "record_sha256" not in rec or "provenance" not in rec:
        return "its record has no provenance (written by an older version)"
    want = rec.pop("record_sha256")
    if _sha256_bytes(canonical(rec)) != want:
        return "its record was edited or damaged (checksum mismatch)"
    for name, digest in (rec.get("files_sha256") or {}).items():
        p = outdir / name
        if not p.exists():
            return f"{name} is missing"
        if file_sha256(p) != digest:
            return f"{name} was changed or damaged (checksum mismatch)"
    prov = rec["provenance"]
    if config_hash is not None and prov.get("config_sha256") != config_hash:
        return "it was computed under another configuration"
    if code_hash is not None and prov.get("code_sha256") != code_hash:
        return f"it was computed by other code (git {prov.get('git_describe')})"
    return None


def stale_runs(runs_dir, config_hash=None, code_hash=None) -> dict:
    """{run folder: reason} for every run in ``runs_dir`` with a record that cannot be reused."""
    runs_dir = Path(runs_dir)
    if not runs_dir.is_dir():
        return {}
    out = {}
    for d in sorted(p for p in runs_dir.iterdir() if p.is_dir() and not p.name.startswith(".")):
        if not (d / RECORD).exists():
            continue          # not run yet, or failed: Snakemake reruns it by itself
        why = check_run(d, config_hash, code_hash)
        if why:
            out[d] = why
    return out


def set_aside(stale: dict, into) -> list[str]:
    """Move each stale run folder into ``into`` (``<run>-<unix time>``), so that its outputs are missing and
    the workflow reruns it; returns one message per run."""
    into = Path(into)
    msgs = []
    for d, why in stale.items():
        into.mkdir(parents=True, exist_ok=True)
        target = into / f"{Path(d).name}-{int(time.time())}"
        shutil.move(str(d), str(target))
        msgs.append(f"run {Path(d).name} is rerun: {why} (the old one is kept in {target})")
    return msgs


def outdate(paths) -> None:
    """Date the existing ``paths`` back to 1970, so that Snakemake finds them older than their inputs and
    redoes them (and, through them, the set-aside runs they gather)."""
    for p in paths:
        if os.path.exists(p):
            os.utime(p, (0, 0))
