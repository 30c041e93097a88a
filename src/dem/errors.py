"""Exceptions raised by the DEM engine."""


class ScenarioError(ValueError):
    """Bad scenario input: the message names the key, the line or the particle."""


class TimeStepError(ScenarioError):
    """The requested time step exceeds the stability limit."""


class BlowUpError(RuntimeError):
    """The run became unstable (NaN, or energy growing without a source)."""
