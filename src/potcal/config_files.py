"""The configuration Snakemake was given, read again by YAML 1.2 and bounded (issue 39).

Snakemake reads config files with PyYAML, which follows YAML 1.1: ``1e-2`` and ``1.0e9`` are strings there
(a valid value refused by the schema), ``010`` is octal 8, ``yes`` is true.  The workflow (common.smk) reads
every config file it was given once more with :func:`potcal.bounded_yaml.read_yaml12`, before Snakemake's
own ``configfile:`` reading of ``config/config.yaml``, and merges them as Snakemake does (the workflow's
file, then each ``--configfile`` in order, then ``--config``): :func:`config_as_yaml12`.  That reading then
replaces Snakemake's (:func:`replace_config`).  On the way each file is bounded (size, aliases, depth) and a
leading-zero integer is refused, with the file and the key named; ``--config`` values are bounded too
(:func:`check_command_line_config`).

What this cannot reach: Snakemake loads each ``--configfile`` itself before the workflow is parsed, so a
file too deep for PyYAML's recursive reader fails there, in Snakemake's own words.
"""
from __future__ import annotations

import copy
import json
from collections.abc import Mapping
from pathlib import Path

from .bounded_yaml import check_tree, load_yaml12, plain, read_text_bounded
from .errors import InputError


def read_config_file(path) -> dict:
    """One config file as Snakemake would take it, but with YAML 1.2 numbers: JSON where it parses as JSON
    (Snakemake tries JSON first), else bounded YAML 1.2; a YTE template (``__use_yte__``) is left to
    Snakemake's reader, which renders it."""
    text = read_text_bounded(path, "config file")
    try:
        data = json.loads(text)
    except (ValueError, RecursionError):
        data = load_yaml12(text, path)
    if isinstance(data, Mapping) and data.get("__use_yte__"):
        from snakemake.common.configfile import load_configfile
        data = load_configfile(str(path))
    if not isinstance(data, Mapping):
        raise InputError(path, "a mapping of config keys at the top level", got=type(data).__name__)
    return plain(data)


def merge_config(config: dict, overrides: Mapping) -> dict:
    """``overrides`` merged into ``config`` in place the way Snakemake's ``update_config`` does: mappings
    key by key, anything else replaced.  Returns ``config``."""
    for key, value in overrides.items():
        if isinstance(value, Mapping):
            base = config.get(key)
            config[key] = merge_config(base if isinstance(base, dict) else {}, value)
        else:
            config[key] = value
    return config


def check_command_line_config(values: Mapping, max_chars) -> dict:
    """The ``--config`` values as plain objects, bounded as a document is (potcal.bounded_yaml.check_tree):
    what Snakemake read from one command-line word is never walked past the limits, and no value is longer
    than ``max_chars`` characters (potcal.config.COMMAND_LINE_VALUE_MAX_CHARS)."""
    check_tree(values, "--config", max_chars=max_chars)
    return plain(values)


def config_as_yaml12(workflow_configfile, configfiles=(), command_line=None, replace_workflow_config=False,
                     max_chars=None) -> dict:
    """The configuration as Snakemake merges it, each file read by :func:`read_config_file`, keys in the
    same order: the ``--configfile`` files (``configfiles``) in order, then the ``--config`` values
    (``command_line``) make the overrides; the workflow's ``configfile:`` (``workflow_configfile``; skipped
    where it does not exist, or with ``--replace-workflow-config`` and overrides) is merged into a copy of
    them and the overrides once more on top."""
    overrides: dict = {}
    for path in configfiles:
        merge_config(overrides, read_config_file(path))
    merge_config(overrides, check_command_line_config(command_line or {}, max_chars))
    merged = copy.deepcopy(overrides)
    if Path(workflow_configfile).exists():
        merge_config(merged, read_config_file(workflow_configfile))
        if overrides and replace_workflow_config:
            merged = {}
    return merge_config(merged, copy.deepcopy(overrides))


def replace_config(config: dict, reading: dict) -> dict:
    """Snakemake's ``config`` replaced in place by ``reading`` (:func:`config_as_yaml12`); returns it."""
    config.clear()
    config.update(copy.deepcopy(reading))
    return config


def check_cores(cores) -> None:
    """``--cores`` (or ``--jobs`` standing for it) of at least 1: with 0 Snakemake waits for a free core
    forever.  None (a cluster run, where jobs are counted instead) is fine."""
    if cores is not None and not (isinstance(cores, int) and cores >= 1):
        raise InputError(None, "at least 1 core (with 0, Snakemake waits forever for a free one)",
                         option="--cores", got=cores)
