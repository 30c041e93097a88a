"""Where a DEM run record came from, and whether it can be reused (issue 14).

Every run record (``summary.json`` of a drop) carries a ``provenance`` block:

* ``config_sha256``: the hash of the configuration the run was computed under (the rule's parameters:
  the factors, the ``dem`` settings and the target drop height; the design point's own values are in the
  run id's hash);
* ``code_sha256``: the hash of the source that computes a run (the engine ``src/dem``, the pot model
  ``src/potcal/model`` and ``src/potcal/dem_stage.py``): a change there, and only there, makes old runs
  stale, so a commit that edits the report or the docs reuses them.  It covers what computes, not how it
  is written: each file's relative path and its syntax tree (``ast.dump`` without line numbers, the
  module's, classes' and functions' docstrings removed), so that a comment, a docstring or a reformatted
  line leaves it unchanged while a changed constant, operator, name or an added file changes it (a file
  that does not parse counts by its bytes).  The tree's dump depends on the Python version, so the record
  also holds ``code_bytes_sha256``, the hash of the files' bytes, and a run is reusable when either
  matches (records written before the syntax-tree hash hold the bytes hash as ``code_sha256``);
* ``git_describe`` (where the code is a git checkout), the engine version, and the versions of numpy,
  numba, pandas, scipy, snakemake, statsmodels, pyDOE3 and Python, for the record;
* ``files_sha256``: the sha256 of each file of the run, and ``record_sha256``, that of the record itself
  (canonical JSON without this field).

:func:`stale_runs` checks the records in a runs folder against the current configuration and code,
read-only.  The workflow reads them while it parses (and says which runs are rerun and why) and leaves
the move to a job of its plan (rule ``set_aside_run``, :func:`set_aside`): the stale run's folder goes to
``stale_runs/<run>-<tag>/`` with a marker ``set_aside.json``, which the run's job takes as input, so
Snakemake reruns it, and what aggregates it, instead of reusing it.  A dry run moves nothing.
"""
from __future__ import annotations

import ast
import hashlib
import json
import os
import re
import shutil
import subprocess
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CODE_PATHS = ("src/dem", "src/potcal/model", "src/potcal/dem_stage.py")
RUN_FILES = ("force_history.csv", "plate_contacts.npz", "final_particles.csv")
PACKAGES = ("numpy", "numba", "pandas", "scipy", "snakemake", "statsmodels", "pyDOE3")
RECORD = "summary.json"
MARKER = "set_aside.json"                       # what rule set_aside_run leaves in stale_runs/<run>-<tag>/
TAG_PATTERN = r"[0-9a-f]{12}(-\d+)?"           # <tag>: 12 hex digits of the record's hash, then -2, -3 ...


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


def config_sha256_of(config) -> str:
    """:func:`config_sha256` of the workflow's configuration (what simulate_point passes a run)."""
    return config_sha256(config["factors"], config["dem"], config["target"]["drop_height_mm"])


def _code_files(root):
    root = Path(root)
    files = []
    for rel in CODE_PATHS:
        p = root / rel
        files += sorted(p.rglob("*.py")) if p.is_dir() else ([p] if p.exists() else [])
    return [(str(f.relative_to(root)).replace(os.sep, "/"), f) for f in sorted(set(files))]


def _without_docstrings(tree):
    """The tree with the docstring (a first statement that is a string constant) of the module and of
    every class and function removed."""
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                node.body = body[1:]
    return tree


def source_digest(source: bytes) -> bytes:
    """What of a Python file the code hash takes: its syntax tree without docstrings, dumped without
    line numbers (so comments and formatting vanish), or, where it does not parse, its bytes."""
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError):       # ValueError: null bytes in the source
        return b"bytes\0" + source
    return b"ast\0" + ast.dump(_without_docstrings(tree), annotate_fields=True,
                                include_attributes=False).encode()


def code_sha256(root=ROOT) -> str:
    """The hash of what computes a run: each .py file under :data:`CODE_PATHS` (in sorted order), its
    relative path and :func:`source_digest` (the syntax tree without docstrings)."""
    h = hashlib.sha256()
    for rel, f in _code_files(root):
        h.update(rel.encode() + b"\0")
        h.update(source_digest(f.read_bytes()) + b"\0")
    return h.hexdigest()


def code_bytes_sha256(root=ROOT) -> str:
    """The hash of the bytes of every .py file under :data:`CODE_PATHS` (relative path and content, in
    sorted order): the code hash of the records written before :func:`code_sha256` hashed syntax trees."""
    h = hashlib.sha256()
    for rel, f in _code_files(root):
        h.update(rel.encode() + b"\0")
        h.update(f.read_bytes() + b"\0")
    return h.hexdigest()


def code_hashes(root=ROOT) -> tuple[str, str]:
    """(:func:`code_sha256`, :func:`code_bytes_sha256`) of the code: a record matching either is current."""
    return code_sha256(root), code_bytes_sha256(root)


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


def provenance(factor_entries, settings, target_drop_height_mm, inputs=None) -> dict:
    """A run's provenance block; ``inputs``: {name: path} of the files it was computed from (the packing's
    particles.csv, the fit records), whose sha256 it records under ``inputs_sha256`` (those that exist)."""
    from dem import __version__ as engine_version
    out = {"config_sha256": config_sha256(factor_entries, settings, target_drop_height_mm),
           "code_sha256": code_sha256(), "code_bytes_sha256": code_bytes_sha256(), "git_describe": git_describe(),
           "engine_version": engine_version,
           "versions": package_versions()}
    present = {name: path for name, path in (inputs or {}).items() if Path(path).is_file()}
    if present:   # (a caller without the file, such as a stubbed drop, records none)
        out["inputs_sha256"] = {name: file_sha256(path) for name, path in sorted(present.items())}
    return out


def check_packing(folder):
    """Why the packing in ``folder`` cannot be used, or None: pot.json unreadable, or particles.csv not the
    file it records (``particles_sha256``, ``n_particles``): changed, truncated or damaged by hand."""
    folder = Path(folder)
    try:
        info = json.loads((folder / "pot.json").read_text())
        data = (folder / "particles.csv").read_bytes()
    except (OSError, ValueError) as exc:
        return f"its pot.json or particles.csv cannot be read ({type(exc).__name__})"
    want = info.get("particles_sha256") if isinstance(info, dict) else None
    if want is not None and _sha256_bytes(data) != want:
        return "particles.csv is not the file its pot.json records (changed, truncated or damaged)"
    rows = max(data.count(b"\n") - 1, 0)
    if isinstance(info, dict) and "n_particles" in info and rows != int(info["n_particles"]):
        return f"particles.csv has {rows} spheres where its pot.json records {info['n_particles']}"
    return None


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


def record_seal_ok(rec) -> bool:
    """Whether a record (a dict read from summary.json) is as sealed: no ``record_sha256`` (unsealed) or one
    that matches the rest of it."""
    if not isinstance(rec, dict) or "record_sha256" not in rec:
        return True
    rest = {k: v for k, v in rec.items() if k != "record_sha256"}
    return _sha256_bytes(canonical(rest)) == rec["record_sha256"]


def check_run(outdir, config_hash=None, code_hash=None, inputs=None):
    """Why the run in ``outdir`` cannot be reused, or None: its record unreadable, edited or unsealed,
    another run's (copied into this folder), a file of it changed or missing, computed under another
    configuration or code, or from inputs that have changed since.  ``code_hash``: one hash, or several
    (:func:`code_hashes`), any of which the record's code hashes may match; ``inputs``: {name: path} of the
    files the run is computed from now, compared with the record's ``inputs_sha256``."""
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
    if rec.get("run_id") not in (None, outdir.name):
        return f"its record is run {rec.get('run_id')}'s (copied into this folder)"
    for name, digest in (rec.get("files_sha256") or {}).items():
        p = outdir / name
        if not p.exists():
            return f"{name} is missing"
        if file_sha256(p) != digest:
            return f"{name} was changed or damaged (checksum mismatch)"
    prov = rec["provenance"]
    if config_hash is not None and prov.get("config_sha256") != config_hash:
        return "it was computed under another configuration"
    current = {code_hash} if isinstance(code_hash, str) else set(code_hash or ())
    if code_hash is not None and not current & {prov.get("code_sha256"), prov.get("code_bytes_sha256")} - {None}:
        return f"it was computed by other code (git {prov.get('git_describe')})"
    for name, digest in (prov.get("inputs_sha256") or {}).items():
        path = (inputs or {}).get(name)
        if path is not None and Path(path).exists() and file_sha256(path) != digest:
            return f"its input {name} ({path}) has changed since it ran"
    return None


def stale_runs(runs_dir, config_hash=None, code_hash=None, inputs_of=None) -> dict:
    """{run folder: reason} for every run in ``runs_dir`` with a record that cannot be reused;
    ``inputs_of``: run id -> {name: path} of its inputs now (:func:`check_run`)."""
    runs_dir = Path(runs_dir)
    if not runs_dir.is_dir():
        return {}
    out = {}
    for d in sorted(p for p in runs_dir.iterdir() if p.is_dir() and not p.name.startswith(".")):
        if not (d / RECORD).exists():
            continue          # not run yet, failed or deleted: the workflow's rule all asks for it
        why = check_run(d, config_hash, code_hash, inputs_of(d.name) if inputs_of else None)
        if why:
            out[d] = why
    return out


def record_tag(run_dir) -> str:
    """The tag a stale run's folder is set aside under: the first 12 hex digits of its record's
    ``record_sha256`` where it has one, else of the sha256 of the record's bytes."""
    try:
        data = (Path(run_dir) / RECORD).read_bytes()
    except OSError:
        data = b""
    try:
        rec = json.loads(data)
    except ValueError:
        rec = None
    claimed = rec.get("record_sha256") if isinstance(rec, dict) else None
    if isinstance(claimed, str) and re.fullmatch(r"[0-9a-f]{64}", claimed):
        return claimed[:12]
    return _sha256_bytes(data)[:12]


def set_aside_markers(into) -> dict:
    """{run id: [markers]}: the ``<run>-<tag>/set_aside.json`` in ``into`` (read-only; sorted), each path
    ``into`` as given, then ``/<run>-<tag>/set_aside.json``, the workflow's spelling of it; folders without a
    marker, such as the ``<run>-<unix time>`` of earlier versions, are left out."""
    from .layout import RUN_ID_PATTERN
    name = re.compile(rf"^(?P<run>{RUN_ID_PATTERN})-(?P<tag>{TAG_PATTERN})$")
    out = {}
    if not Path(into).is_dir():
        return out
    for d in sorted(Path(into).iterdir()):
        m = name.match(d.name)
        if m and (d / MARKER).is_file():
            out.setdefault(m["run"], []).append(f"{into}/{d.name}/{MARKER}")
    return out


def unique_tag(into, run_id, tag) -> str:
    """``tag``, or where ``into/<run>-<tag>/set_aside.json`` already exists (a record set aside before
    that is stale again), the first of ``<tag>-2``, ``<tag>-3`` ... without one."""
    into = Path(into)
    k, out = 1, tag
    while (into / f"{run_id}-{out}" / MARKER).exists():
        k += 1
        out = f"{tag}-{k}"
    return out


def set_aside(run_dir, dest, tag=None, config_hash=None, code_hash=None) -> dict:
    """Move the contents of the run folder ``run_dir`` into ``dest`` (its record last, so that an
    interrupted move is found stale again and finished) and write ``dest/set_aside.json`` (reason,
    source, what was moved, time) atomically; returns the marker.

    Moves only a record that is stale now (:func:`check_run` with the hashes given) and, with ``tag``,
    the one tagged ``tag`` (:func:`record_tag`, less a ``-2`` suffix): a job redone later (its script
    edited) finds the rerun's record, or none, and moves nothing."""
    from .io import atomic_path
    run_dir, dest = Path(run_dir), Path(dest)
    why, note = None, None
    if not (run_dir / RECORD).exists():
        note = "no record to set aside"
    elif tag is not None and record_tag(run_dir) != tag.split("-")[0]:
        note = f"the record in {run_dir} is not the one tagged {tag}: left in place"
    else:
        why = check_run(run_dir, config_hash, code_hash)
        if why is None:
            note = f"the record in {run_dir} can be reused: left in place"
    moved = []
    dest.mkdir(parents=True, exist_ok=True)
    if why is not None:
        for p in sorted((p for p in run_dir.iterdir()), key=lambda p: (p.name == RECORD, p.name)):
            target = dest / p.name
            if target.is_dir() and not target.is_symlink():
                shutil.rmtree(target)      # left by an interrupted move of this record
            elif target.exists() or target.is_symlink():
                target.unlink()
            shutil.move(str(p), str(target))
            moved.append(p.name)
        try:
            run_dir.rmdir()
        except OSError:
            pass
    if note and any(p.name != MARKER for p in dest.iterdir()):
        note += "; what this job set aside before is in this folder (the job was redone)"
    marker = {"run_id": run_dir.name, "reason": why, "source": str(run_dir), "moved": moved,
              "set_aside_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    if note:
        marker["note"] = note
    with atomic_path(dest / MARKER) as tmp:
        Path(tmp).write_text(json.dumps(marker, indent=2) + "\n")
    return marker
