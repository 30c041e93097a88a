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

from .errors import BlowUpError, ScenarioError, TimeStepError  # noqa: E402
from .runner import RunResult, run_scenario  # noqa: E402
from .scenario import load_scenario  # noqa: E402

__all__ = ["run_scenario", "load_scenario", "RunResult", "ScenarioError", "TimeStepError",
           "BlowUpError", "__version__"]
