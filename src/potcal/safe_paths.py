"""Where the workflow and the commands may write: never over an input or the project itself (issue 39).

The results folder (config ``results_dir``) is refused when it is the file system's root, or is, contains
or sits inside the measurement sheets' folder (``raw_dir``), the paper's tables (``paper_dir``) or one of
the repository's own folders (:data:`REPO_FOLDERS`): Snakemake removes the outputs of a failed or cyclic job,
and a results tree over an input would remove the input.  Paths are compared as the file system resolves
them (symlinks followed), whether or not they exist yet.
"""
from __future__ import annotations

import os
from pathlib import Path

from .errors import InputError

REPO_ROOT = Path(__file__).resolve().parents[2]      # the clone: src/potcal/safe_paths.py -> the repo
REPO_FOLDERS = ("src", "workflow", "config", "data", "tests", "benchmarks", "docs", "examples", ".git")


def real(path) -> Path:
    """``path`` absolute, with symlinks and ``..`` resolved as far as it exists (the rest as written)."""
    return Path(os.path.realpath(str(path)))


def overlaps(a, b) -> bool:
    """Whether folder ``a`` is ``b``, contains it or sits inside it."""
    a, b = real(a), real(b)
    return a == b or a in b.parents or b in a.parents


def inside(path, folder) -> bool:
    """Whether ``path`` is ``folder`` or below it."""
    path, folder = real(path), real(folder)
    return path == folder or folder in path.parents


def input_location(path, base) -> str:
    """Where the workflow reads an input path of the config: absolute as given; a relative one from the
    working directory where it exists there, else from the workflow's folder ``base`` where it exists there
    (the shipped data, for `snakemake -s /path/to/Snakefile --directory elsewhere`), else as given."""
    p = Path(path)
    if p.is_absolute() or p.exists() or not (Path(base) / p).exists():
        return str(p)
    return str(Path(base) / p)


def protected_folders(cfg, base) -> dict:
    """The folders the results must stay clear of: {what it is (a config key or the repo's folder): path}."""
    out = {key: input_location(cfg[key], base) for key in ("raw_dir", "paper_dir") if cfg.get(key)}
    out.update({f"the repository's {name}/ folder": Path(base) / name for name in REPO_FOLDERS})
    return out


def check_results_dir(cfg, source="config", base=None) -> None:
    """Refuse a ``results_dir`` that is ``/`` or overlaps a protected folder (:func:`protected_folders`);
    the message names the key, the results folder and the folder it overlaps."""
    results = cfg.get("results_dir")
    if not results:
        return
    where = real(results)
    if where.parent == where:
        raise InputError(source, "a results folder below the file system's root (every result is written "
                                 "below it)", key="results_dir", got=str(results))
    for what, folder in protected_folders(cfg, base or REPO_ROOT).items():
        if overlaps(where, folder):
            raise InputError(source, f"a results folder that neither is, contains nor sits inside {what} "
                                     f"({real(folder)})", key="results_dir", got=f"{results} ({where})")
