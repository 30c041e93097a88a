"""Shared helpers of the workflow tests (paths, a project copy, running Snakemake)."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "data" / "raw" / "paper"
RAW = ROOT / "data" / "raw"
# config ``dem``'s keys for the conventions EDEM leaves unstated and the model beyond EDEM's (what the
# overlays touching_spheres.yaml, edem_like.yaml and quick.yaml set)
DEM_CONVENTION_KEYS = ("bond_formation_distance_mm", "bond_count", "contact_while_bonded", "use_bulk_density", "peak_force",
                       "bond_compressive_strength_MPa", "bond_unloading_stiffness_ratio",
                       "yield_pressure_pot_steel_MPa", "rolling_friction_torque")


def paper_table(name, **kw):
    return pd.read_csv(PAPER / name, **kw)


def copy_project(dest: Path) -> Path:
    """A copy of what a user's clone holds that the workflow needs (not results or .snakemake)."""
    dest.mkdir(parents=True, exist_ok=True)
    for item in ("Snakefile", "config", "workflow", "data", "profiles", "examples",
                 "benchmarks/results/timestep_convergence.json"):   # the time step the default config reads
        src = ROOT / item
        if src.is_dir():
            shutil.copytree(src, dest / item)
        else:
            (dest / item).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dest / item)
    return dest


def snakemake(workdir: Path, *args, timeout=900, umask=None):
    """Run Snakemake in workdir: with workdir's own Snakefile (a project copy), else with the repo's
    (``-s /path/to/Snakefile --directory workdir``, a run started from another folder)."""
    snakefile = workdir / "Snakefile" if (workdir / "Snakefile").exists() else ROOT / "Snakefile"
    cmd = [sys.executable, "-m", "snakemake", "--cores", "2", "--directory", str(workdir),
           "--snakefile", str(snakefile), *args]
    preexec = None if umask is None else (lambda: os.umask(umask))
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, preexec_fn=preexec)


def ensure_chromium():
    """Debian's chromium and chromium-driver, installed with apt-get where missing (root only)."""
    if shutil.which("chromium") and shutil.which("chromedriver"):
        return
    if os.geteuid() != 0 or shutil.which("apt-get") is None:
        pytest.skip("needs chromium and chromium-driver (apt-get install -y chromium chromium-driver, as root)")
    res = subprocess.run(["apt-get", "install", "-y", "-q", "chromium", "chromium-driver"], capture_output=True,
                         text=True)
    if res.returncode != 0:
        pytest.skip(f"apt-get install chromium chromium-driver failed: {res.stderr[-500:]}")

