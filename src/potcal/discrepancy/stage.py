"""The stage as the workflow runs it: the emulator from the validation runs, the verdict and its tables from the sheets."""
from __future__ import annotations

from pathlib import Path

from ..errors import InputError
from .catalogue import catalogue_table
from .emulator import Emulator, build_emulator
from .observations import observations
from .selection import Settings, analyse


def emulator_from_runs(summary_paths, out_path):
    """Workflow step: fit the emulator to the calibrated DEM's validation runs (pot, every seed)."""
    from ..io import read_json, write_json

    # the pot's runs only: seedlings dropped with their shoot mass (added_mass_kg > 0) are not the pot
    pairs = [(p, s) for p, s in ((p, read_json(p)) for p in summary_paths) if not s.get("added_mass_kg")]
    summary_paths = [p for p, _ in pairs]
    summaries = [s for _, s in pairs]
    if not summaries:
        raise InputError("discrepancy", "DEM validation runs to build the emulator from")
    top = max(range(len(summaries)), key=lambda i: summaries[i]["drop_height_mm"])
    contacts = Path(summary_paths[top]).parent / "plate_contacts.npz"
    em = build_emulator(summaries, contacts if contacts.exists() else None)
    em.source["runs"] = [Path(p).parent.name for p in summary_paths]
    write_json(em.to_dict(), out_path)
    return em


def run_stage(raw_dir, emulator_path, out, settings: Settings, assumed_trial_cv=0.056):
    """Workflow step: the verdict and its tables.  out: dict of output paths (verdict, candidates,
    residuals, catalogue)."""
    import time

    from ..io import write_csv, write_json
    from ..sheets import read_raw_dir

    t0 = time.perf_counter()
    em = Emulator.read(emulator_path)
    obs = observations(read_raw_dir(raw_dir), raw_dir, assumed_trial_cv)
    verdict, table, residuals = analyse(obs, em, settings)
    verdict["emulator"] = {"path": str(emulator_path), "exponent": em.exponent,
                           "fit_to_dem": em.source.get("relative_error")}
    verdict["raw_dir"] = str(raw_dir)
    verdict["seconds"] = time.perf_counter() - t0
    write_csv(table, out["candidates"], index=False)
    write_csv(residuals, out["residuals"], index=False)
    write_csv(catalogue_table(), out["catalogue"], index=False)
    write_json(verdict, out["verdict"])
    return verdict
