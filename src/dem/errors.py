"""Exceptions raised by the DEM engine."""


class ScenarioError(ValueError):
    """Bad scenario input: the message names the key, the line or the particle."""


class TimeStepError(ScenarioError):
    """The requested time step exceeds the stability limit."""


class BlowUpError(RuntimeError):
    """The run became unstable (NaN, or energy growing without a source)."""


def exit_code(command, args) -> int:
    """Run a command-line action: 0 on success; bad input prints its message and gives 2, an unstable
    run 3 (the exit codes of ``python -m dem`` and ``potcal``)."""
    import sys

    try:
        command(args)
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except BlowUpError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    return 0
