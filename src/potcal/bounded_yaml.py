"""Bounded YAML 1.2 reading for what a user writes by hand: config files, ``--config`` values, parameter files.

A YAML document can be small and still stand for a huge one: an anchor used ten times in a list that is
anchored and used ten times again (an "alias bomb") is read in microseconds as shared objects, but anything
that walks it (a schema check, an error message that prints it) visits every copy.  So before a document is
built, its event stream (linear in the text, nothing built) is checked against three limits, each named in
the refusal with the file and the key where it was passed:

* ``MAX_BYTES``: the text's size (read no further than that);
* ``MAX_NODES``: the nodes it stands for, each alias counted as the whole subtree it repeats;
* ``MAX_DEPTH``: the nesting of mappings and lists (PyYAML builds them recursively).

The same walk refuses integers written with a leading zero (``010``): YAML 1.1, which Snakemake's loader
follows, reads them as octal (8), YAML 1.2 as decimal (10); either may be what the user meant.

A document that passes is read by :func:`dem.yaml12.load_yaml` (YAML 1.2 numbers: ``1e-2`` is a number) and
returned as plain dicts and lists.  :func:`check_tree` bounds an object that is already built (a ``--config``
value Snakemake has read) in the same terms.
"""
from __future__ import annotations

import re
from collections.abc import Mapping
from pathlib import Path

import yaml

from .errors import InputError

MAX_BYTES = 1_000_000       # config/config.yaml is about 8 kB, a parameter file under 1 kB
MAX_NODES = 100_000         # config/config.yaml stands for about 400
MAX_DEPTH = 64              # config/config.yaml nests 4 deep
LEADING_ZERO_INTEGER = re.compile(r"[-+]?0[0-9]+")
_PARSER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def read_text_bounded(path, what="file", key=None) -> str:
    """The text of ``path``, refused past ``MAX_BYTES`` (read no further: a device or a pipe is safe too);
    a refusal names the file and, where given, the config ``key`` that named it."""
    path = Path(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_BYTES + 1)
    except OSError as exc:
        raise InputError(path, f"a readable {what}", key=key, got=exc.strerror or str(exc)) from None
    if len(data) > MAX_BYTES:
        raise InputError(path, f"a {what} of at most {MAX_BYTES} bytes", key=key,
                         got=f"more than {MAX_BYTES} bytes")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise InputError(path, f"a {what} in UTF-8", key=key, got=str(exc)) from None


class _Frame:
    """One open mapping or list of the event walk: where it is and how many nodes it stands for so far."""
    __slots__ = ("is_map", "anchor", "nodes", "key", "expect_key", "index")

    def __init__(self, is_map, anchor):
        self.is_map, self.anchor, self.nodes = is_map, anchor, 1
        self.key, self.expect_key, self.index = None, True, 0

    def label(self):
        return self.key if self.is_map else self.index

    def child_done(self, key_value):
        """A child node ended: in a mapping it was a key (its scalar value, else '?') or a value."""
        if not self.is_map:
            self.index += 1
        elif self.expect_key:
            self.key, self.expect_key = ("?" if key_value is None else str(key_value)), False
        else:
            self.expect_key = True


def _key_path(stack, prefix=None) -> str | None:
    """The config-style key of the node being read: ``dem.seeds[1]``."""
    out = prefix or ""
    for frame in stack:
        label = frame.label()
        if frame.is_map and not frame.expect_key:
            out = f"{out}.{label}" if out else str(label)
        elif not frame.is_map:
            out = f"{out}[{label}]"
    return out or None


def check_yaml_text(text: str, source, key=None) -> None:
    """Refuse, before anything is built, a document past ``MAX_BYTES``, ``MAX_NODES`` (aliases expanded) or
    ``MAX_DEPTH``, or one with a leading-zero integer; the message names ``source``, the key (``key``
    prefixes the document's own keys) and the limit.  A syntax error is left to the reader that follows."""
    if len(text) > MAX_BYTES:
        raise InputError(source, f"at most {MAX_BYTES} characters", key=key, got=f"{len(text)} characters")
    stack: list[_Frame] = []
    anchors: dict[str, int] = {}
    total = 0
    try:
        for event in yaml.parse(text, Loader=_PARSER):
            if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
                if len(stack) >= MAX_DEPTH:
                    raise InputError(source, f"nesting at most {MAX_DEPTH} deep", key=_key_path(stack, key),
                                     got=f"more than {MAX_DEPTH} levels")
                stack.append(_Frame(isinstance(event, yaml.MappingStartEvent), event.anchor))
                total += 1
            elif isinstance(event, (yaml.ScalarEvent, yaml.AliasEvent)):
                nodes = anchors.get(event.anchor, 1) if isinstance(event, yaml.AliasEvent) else 1
                total += nodes
                if total > MAX_NODES:
                    raise InputError(source, f"a document of at most {MAX_NODES} nodes, each alias counted as "
                                             "what it repeats", key=_key_path(stack, key),
                                     got=f"more than {MAX_NODES} nodes")
                is_value = not stack or not (stack[-1].is_map and stack[-1].expect_key)
                if isinstance(event, yaml.ScalarEvent):
                    _check_leading_zero(event, is_value, source, _key_path(stack, key))
                    if event.anchor:
                        anchors[event.anchor] = 1
                if stack:
                    stack[-1].nodes += nodes
                    stack[-1].child_done(event.value if isinstance(event, yaml.ScalarEvent) else None)
            elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
                frame = stack.pop()
                if frame.anchor:
                    anchors[frame.anchor] = frame.nodes
                if stack:
                    stack[-1].nodes += frame.nodes
                    stack[-1].child_done(None)
    except yaml.YAMLError as exc:
        # libyaml refuses flow collections nested past its own limit (1000) while scanning, before their first
        # event; the recursive reader that follows would crash on them (RecursionError)
        if getattr(exc, "problem", None) == "exceeded maximum nesting depth":
            raise InputError(source, f"nesting at most {MAX_DEPTH} deep", key=_key_path(stack, key),
                             got="more levels than the YAML parser takes") from None
        return            # the reader names the line of a syntax error


def _check_leading_zero(event, is_value, source, key):
    if is_value and not event.style and event.implicit[0] and LEADING_ZERO_INTEGER.fullmatch(event.value):
        raise InputError(source, "an integer without leading zeros (YAML 1.1 reads 010 as octal 8, YAML 1.2 "
                                 "as 10: write the number you mean)", key=key, got=event.value)


def plain(value):
    """dicts and lists in place of :mod:`dem.yaml12`'s line-tracking subclasses (and of any mapping)."""
    if isinstance(value, Mapping):
        return {k: plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


def load_yaml12(text: str, source, key=None):
    """``text`` read as YAML 1.2 into plain objects, after :func:`check_yaml_text`; a syntax error is an
    :class:`InputError` naming ``source`` and the line."""
    from dem.errors import ScenarioError
    from dem.yaml12 import load_yaml

    check_yaml_text(text, source, key)
    try:
        return plain(load_yaml(text, str(source)))
    except ScenarioError as exc:
        raise InputError(source, "valid YAML", key=key, got=str(exc)) from None


def read_yaml12(path, what="YAML file"):
    """A YAML file read bounded (:func:`read_text_bounded`, :func:`check_yaml_text`) as YAML 1.2."""
    return load_yaml12(read_text_bounded(path, what), path)


def check_tree(value, source, key=None, max_chars=None) -> None:
    """Bound an object already built (what Snakemake made of a ``--config`` value) as a document is
    bounded: at most ``MAX_NODES`` nodes (a shared object counted each time it is reached; the walk stops
    there), ``MAX_DEPTH`` deep, and, where ``max_chars`` is given, no string longer than that."""
    todo = [(value, key, 0)]
    seen = 0
    while todo:
        node, where, depth = todo.pop()
        seen += 1
        if seen > MAX_NODES:
            raise InputError(source, f"at most {MAX_NODES} values", key=where, got=f"more than {MAX_NODES}")
        if depth > MAX_DEPTH:
            raise InputError(source, f"nesting at most {MAX_DEPTH} deep", key=where,
                             got=f"more than {MAX_DEPTH} levels")
        if isinstance(node, Mapping):
            todo += [(v, f"{where}.{k}" if where else str(k), depth + 1) for k, v in node.items()]
        elif isinstance(node, (list, tuple)):
            todo += [(v, f"{where}[{i}]", depth + 1) for i, v in enumerate(node)]
        elif max_chars is not None and isinstance(node, str) and len(node) > max_chars:
            raise InputError(source, f"a value of at most {max_chars} characters", key=where,
                             got=f"{len(node)} characters")
