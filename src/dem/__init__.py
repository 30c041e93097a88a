"""Bonded-particle discrete element engine (Hertz-Mindlin with bonding), SI units throughout.

``dem.run_scenario(path_or_dict, outdir=None)`` runs a scenario (see docs/dem.md);
``python -m dem run SCENARIO.yaml -o OUTDIR`` does the same from the command line.
"""

__version__ = "0.1.0"

import os as _os  # noqa: E402

import numba as _numba  # noqa: E402

# Threading layer: OpenMP first.  On the 2-core machine one pot drop (two parallel regions per step)
# ran 1.82x faster on two threads with omp, 1.44x with tbb (numba's default pick here) and 1.5x
# slower in total with workqueue (docs/dem.md, Performance).  Only the priority is set, so a
# machine without OpenMP falls back to tbb or workqueue; NUMBA_THREADING_LAYER(_PRIORITY) win.
if "NUMBA_THREADING_LAYER" not in _os.environ and "NUMBA_THREADING_LAYER_PRIORITY" not in _os.environ:
    _numba.config.THREADING_LAYER_PRIORITY = ["omp", "tbb", "workqueue"]

# The per-chunk kernels (contacts.pair_chunk, bonds.bond_chunk, ...) are called from inside the
# parallel loops and are compiled with parallel=True although they have no parallel loop: numba's
# parallel pipeline keeps the arrays of their inner loops free of reference counting, which made
# the same code 25x slower when compiled without it (2.8 ms instead of 0.11 ms for the settling
# cluster's pairs).  numba warns that nothing was parallelised; for these kernels that is intended.
import warnings as _warnings  # noqa: E402

_warnings.filterwarnings("ignore", message=r"(?s).*parallel=True.*no transformation for parallel execution",
                         category=_numba.NumbaPerformanceWarning)



def _drop_stale_numba_cache():
    """numba's on-disk cache (cache=True) checks only the source file of the kernel it caches, not the
    files of the kernels it calls, so an edit to contacts.py could leave integrator.py's cached code
    stale. Keep a hash of every module of the package beside the cache; when it changes, drop the
    package's cache files so every kernel is compiled from the current sources."""
    import hashlib
    from pathlib import Path

    here = Path(__file__).resolve().parent
    cache = Path(_numba.config.CACHE_DIR) if _numba.config.CACHE_DIR else here / "__pycache__"
    digest = hashlib.sha1()
    for src in sorted(here.glob("*.py")):
        digest.update(src.name.encode())
        digest.update(src.read_bytes())
    stamp = cache / "dem_sources.sha1"
    try:
        if stamp.exists() and stamp.read_text() == digest.hexdigest():
            return
        for f in list(cache.rglob("*.nbi")) + list(cache.rglob("*.nbc")):
            if f.name.split(".")[0] in {p.stem for p in here.glob("*.py")}:
                f.unlink(missing_ok=True)
        cache.mkdir(parents=True, exist_ok=True)
        tmp = stamp.with_name(f"{stamp.name}.{_os.getpid()}.tmp")
        tmp.write_text(digest.hexdigest())
        _os.replace(tmp, stamp)
    except OSError:  # a read-only install: numba then recompiles or uses its own checks
        pass


_drop_stale_numba_cache()

from .errors import BlowUpError, ScenarioError, TimeStepError  # noqa: E402
from .runner import RunResult, run_scenario  # noqa: E402
from .scenario import load_scenario  # noqa: E402

__all__ = ["run_scenario", "load_scenario", "RunResult", "ScenarioError", "TimeStepError",
           "BlowUpError", "__version__"]
