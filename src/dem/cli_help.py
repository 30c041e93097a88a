"""Help text for the command lines (``python -m dem``, ``potcal``): every option says its default."""
from __future__ import annotations

import argparse


class HelpWithDefaults(argparse.ArgumentDefaultsHelpFormatter):
    """``--help`` appends "(default: X)" to each option's help, except where the help already says
    what the default is (it contains the word "default") or the default is None (the help says what
    leaving the option out means)."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "default" in text or action.default is None or action.default is argparse.SUPPRESS:
            return text
        return super()._get_help_string(action)


def options_without_help(parser: argparse.ArgumentParser) -> list[str]:
    """The options and positionals of ``parser`` and its sub-commands that have no help text."""
    missing = []

    def walk(p, prefix):
        for a in p._actions:
            if isinstance(a, argparse._SubParsersAction):
                for name, sub in a.choices.items():
                    walk(sub, f"{prefix} {name}")
            elif not isinstance(a, (argparse._HelpAction, argparse._VersionAction)) and not a.help:
                missing.append(f"{prefix} {'/'.join(a.option_strings) or a.dest}")
    walk(parser, parser.prog)
    return missing
