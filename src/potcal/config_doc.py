"""``config/README.md``: every configuration key, by stage, written from the JSON schema (the one place
that describes and defaults them), so the page cannot drift from what the workflow accepts.

    python -m potcal.config_doc            # rewrite config/README.md
    python -m potcal.config_doc --check    # exit 1 if it is out of date (the tests run this)
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"
PAGE = ROOT / "config" / "README.md"

INTRO = """# Configuration: every key, by stage

*Written by `python -m potcal.config_doc` from `workflow/schemas/config.schema.yaml`; edit the schema,
not this page (a test checks the two agree).*

`config/config.yaml` is the study at the paper's resolution on the shipped sheets, on the bond-carried pot:
the conventions EDEM leaves unstated as identified on the paper's Table 4, and hysteretic bonds (beyond
EDEM's documented model); Snakemake reads it by itself. Four overlays change part of it and are merged over it:

* `config/quick.yaml`: a coarse pot (300 spheres, the touching-sphere conventions) and one seed, minutes
  instead of half an hour to an hour and a half: `snakemake --cores 2 --configfile config/quick.yaml`;
* `config/two_seeds.yaml`: the same study on packing seeds 1 and 2 instead of three (about a quarter less
  time, the same calibration), results in `results_two_seeds/`;
* `config/edem_like.yaml`: the Table 4 conventions with EDEM's documented elastic bonds, results in
  `results_edem_like/`;
* `config/touching_spheres.yaml`: our pot before issue 13 (touching spheres' Hertz contacts carry the
  load), results in `results_touching_spheres/`.

Any key can also be set on the command line, nested ones too:
`snakemake --cores 2 --config results_dir=mine 'dem={seeds: [1]}'` (values are read by
the type this page gives them). The configuration is checked against the schema and the cross-key rules
(`potcal/config.py`) before any job runs; a refusal names the key. Units are the paper's (mm, MPa,
MN/m³) where a key's name says so; everything inside the DEM engine is SI.
"""


def _type(node) -> str:
    t = node.get("type")
    if isinstance(t, list):
        return " or ".join(t)
    if t == "array" and isinstance(node.get("items"), dict) and node["items"].get("type"):
        return f"array of {node['items']['type']}"
    return t or "any"


def _default(node) -> str:
    if "default" not in node:
        return "(required)"
    return "`" + json.dumps(node["default"], ensure_ascii=False) + "`"


def _limits(node) -> str:
    out = []
    for k, word in (("minimum", ">="), ("exclusiveMinimum", ">"), ("maximum", "<="), ("exclusiveMaximum", "<")):
        if k in node:
            out.append(f"{word} {node[k]}")
    if "enum" in node:
        out.append("one of " + ", ".join(f"`{v}`" for v in node["enum"]))
    if "pattern" in node:
        out.append(f"matches `{node['pattern']}`")
    if node.get("minItems"):
        out.append(f"at least {node['minItems']} item(s)")
    if node.get("uniqueItems"):
        out.append("no repeats")
    return "; ".join(out)


def _cell(text) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _rows(node, path):
    for key, sub in (node.get("properties") or {}).items():
        p = f"{path}.{key}" if path else key
        yield p, sub
        if sub.get("type") == "object" and sub.get("properties"):
            yield from _rows(sub, p)
        items = sub.get("items")
        if sub.get("type") == "array" and isinstance(items, dict) and items.get("properties"):
            yield from _rows(items, p + "[]")


def _table(rows) -> list[str]:
    out = ["| key | type | default | allowed | what it is |", "|---|---|---|---|---|"]
    for p, n in rows:
        out.append(f"| `{p}` | {_cell(_type(n))} | {_cell(_default(n))} | {_cell(_limits(n))} | "
                   f"{_cell(n.get('description', ''))} |")
    return out + [""]


def render(schema: dict) -> str:
    props = schema.get("properties") or {}
    nested = {k: n for k, n in props.items() if n.get("type") in ("object", "array")}
    scalars = [(k, n) for k, n in props.items() if k not in nested]
    lines = [INTRO, "## Inputs, outputs and mode\n", *_table(scalars)]
    for top, node in nested.items():
        lines.append(f"## `{top}`\n")
        lines.append(_cell(node.get("description", "")) + "\n")
        if node.get("type") == "array":
            items = node.get("items") if isinstance(node.get("items"), dict) else {}
            lines += _table([(top, node)] + list(_rows(items, top + "[]")))
        else:
            lines += _table(list(_rows(node, top)))
    return "\n".join(lines).rstrip() + "\n"


def undocumented(schema: dict) -> list[str]:
    """Keys without a description, or (outside list items) without a default."""
    bad = []
    for p, n in _rows(schema, ""):
        if not n.get("description") or ("default" not in n and "[]" not in p):
            bad.append(p)
    return bad


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m potcal.config_doc", description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="exit 1 if config/README.md is out of date")
    args = ap.parse_args(argv)
    text = render(yaml.safe_load(SCHEMA.read_text()))
    if args.check:
        if not PAGE.exists() or PAGE.read_text() != text:
            print(f"{PAGE} is out of date: run python -m potcal.config_doc", file=sys.stderr)
            return 1
        return 0
    from .io import atomic_path
    with atomic_path(PAGE) as tmp:
        Path(tmp).write_text(text)
    print(f"wrote {PAGE}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
