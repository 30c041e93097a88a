"""YAML loading with YAML 1.2 core-schema numbers and line numbers for every mapping key.

PyYAML implements YAML 1.1, whose float resolver needs a dot and a signed exponent, so ``1e-7``
is read as the string ``"1e-7"``.  The loader below resolves numbers the YAML 1.2 core-schema way
and records, for each mapping, the source line of each key (``LineDict.lines``), so that error
messages can name the line.  Duplicate keys are refused.
"""
from __future__ import annotations

import re

import yaml

from .errors import ScenarioError

_FLOAT_12 = re.compile(
    r"""^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?
        |[-+]?\.(?:inf|Inf|INF)
        |\.(?:nan|NaN|NAN))$""",
    re.X,
)
_INT_12 = re.compile(r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$")


class LineDict(dict):
    """A dict that remembers the 1-based source line of each key (``lines``) and of itself (``line``)."""

    def __init__(self, *args, **kw):
        super().__init__(*args, **kw)
        self.lines: dict = {}
        self.line: int | None = None


class LineList(list):
    """A list that remembers the 1-based source line of each item."""

    def __init__(self, *args):
        super().__init__(*args)
        self.lines: list = []
        self.line: int | None = None


class Yaml12Loader(yaml.SafeLoader):
    """SafeLoader with YAML 1.2 core-schema int/float/bool resolution and line tracking."""


# Replace the YAML 1.1 implicit resolvers for int, float and bool with YAML 1.2 core-schema ones.
Yaml12Loader.yaml_implicit_resolvers = {
    k: [(tag, rx) for tag, rx in v if tag not in (
        "tag:yaml.org,2002:float", "tag:yaml.org,2002:int", "tag:yaml.org,2002:bool")]
    for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()
}
Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:int", _INT_12, list("-+0123456789"))
Yaml12Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789."))
Yaml12Loader.add_implicit_resolver(
    "tag:yaml.org,2002:bool", re.compile(r"^(?:true|True|TRUE|false|False|FALSE)$"), list("tTfF"))


def _construct_int(loader, node):
    s = loader.construct_scalar(node)
    if s.startswith("0o"):
        return int(s[2:], 8)
    if s.startswith("0x"):
        return int(s[2:], 16)
    return int(s)


def _construct_float(loader, node):
    s = loader.construct_scalar(node).lower()
    if s.endswith("nan"):
        return float("nan")
    if s.endswith("inf"):
        return float("-inf") if s.startswith("-") else float("inf")
    return float(s)


def _construct_bool(loader, node):
    return loader.construct_scalar(node).lower() == "true"


def _construct_mapping(loader, node):
    loader.flatten_mapping(node)
    out = LineDict()
    out.line = node.start_mark.line + 1
    for key_node, value_node in node.value:
        key = loader.construct_object(key_node, deep=True)
        if key in out:
            raise ScenarioError(
                f"line {key_node.start_mark.line + 1}: duplicate key {key!r}")
        out[key] = loader.construct_object(value_node, deep=True)
        out.lines[key] = key_node.start_mark.line + 1
    return out


def _construct_sequence(loader, node):
    out = LineList(loader.construct_object(child, deep=True) for child in node.value)
    out.lines = [child.start_mark.line + 1 for child in node.value]
    out.line = node.start_mark.line + 1
    return out


Yaml12Loader.add_constructor("tag:yaml.org,2002:int", _construct_int)
Yaml12Loader.add_constructor("tag:yaml.org,2002:float", _construct_float)
Yaml12Loader.add_constructor("tag:yaml.org,2002:bool", _construct_bool)
Yaml12Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
Yaml12Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_SEQUENCE_TAG, _construct_sequence)


def load_yaml(text: str, source: str = "<string>"):
    """Parse YAML text with YAML 1.2 numbers; syntax errors become ScenarioError naming the line."""
    try:
        return yaml.load(text, Loader=Yaml12Loader)
    except ScenarioError as exc:
        raise ScenarioError(f"{source}: {exc}") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ScenarioError(f"{source}{where}: YAML syntax error: {problem}") from None
