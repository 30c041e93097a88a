"""Bonded-particle discrete element engine (Hertz-Mindlin with bonding), SI units throughout.

``dem.run_scenario(path_or_dict, outdir=None)`` runs a scenario (see docs/dem.md);
``python -m dem run SCENARIO.yaml -o OUTDIR`` does the same from the command line.
"""

__version__ = "0.1.0"

from .errors import BlowUpError, ScenarioError, TimeStepError  # noqa: E402
from .runner import RunResult, run_scenario  # noqa: E402
from .scenario import load_scenario  # noqa: E402

__all__ = ["run_scenario", "load_scenario", "RunResult", "ScenarioError", "TimeStepError",
           "BlowUpError", "__version__"]
