"""Checks on the configuration beyond the JSON schema (cross-key rules), with the key in the message."""

from __future__ import annotations

import re

from .errors import InputError

MEASURABLE = {"restitution.pot_pot", "restitution.pot_steel", "static_friction.pot_pot", "static_friction.pot_steel"}


# a command-line string longer than this is not read as YAML (no value of the schema needs more)
COMMAND_LINE_VALUE_MAX_CHARS = 2000
_JSON_TYPES = {"integer": (int,), "number": (int, float), "boolean": (bool,), "null": (type(None),),
               "array": (list,), "object": (dict,), "string": (str,)}


def _fits(value, types) -> bool:
    for t in types:
        if isinstance(value, bool) and t in ("integer", "number"):
            continue                      # YAML's true is not the number 1
        if isinstance(value, _JSON_TYPES.get(t, ())):
            return True
    return False


def coerce_command_line_strings(cfg, schema):
    """Snakemake reads a nested ``--config`` value (``dem={n_particles: 300}``) with YAML's base loader,
    so its leaves arrive as strings (``'300'``).  Where the schema wants anything but a string, a string
    leaf is read as YAML 1.2 (bounded, a leading-zero integer refused naming the key: potcal.bounded_yaml)
    and replaced by what it reads as when that has a type the schema allows; otherwise it is left for the
    schema to refuse with its own message.  Values the schema types as strings are never touched.  Returns
    ``cfg``, changed in place."""
    from dem.errors import ScenarioError
    from dem.yaml12 import load_yaml

    from .bounded_yaml import check_yaml_text, plain

    def walk(value, node, key=None):
        if not isinstance(node, dict):
            return value
        types = node.get("type")
        types = [types] if isinstance(types, str) else list(types or [])
        # a string where the schema wants another type, or a string its pattern refuses (a number for a key
        # that also takes one keyword): read it as YAML
        if isinstance(value, str) and types and ("string" not in types or (
                "pattern" in node and re.fullmatch(node["pattern"], value) is None)):
            if len(value) <= COMMAND_LINE_VALUE_MAX_CHARS:
                check_yaml_text(value, "--config", key)
                try:
                    read = plain(load_yaml(value))
                except ScenarioError:
                    return value
                if _fits(read, types):
                    value = read
            if not isinstance(value, (dict, list)):
                return value
        if isinstance(value, dict):
            props = node.get("properties") or {}
            extra = node.get("additionalProperties")
            for k in list(value):
                sub = props.get(k, extra if isinstance(extra, dict) else None)
                value[k] = walk(value[k], sub, f"{key}.{k}" if key else str(k))
        elif isinstance(value, list) and isinstance(node.get("items"), dict):
            for i, item in enumerate(value):
                value[i] = walk(item, node["items"], f"{key}[{i}]")
        return value

    return walk(cfg, schema)


def check_config(cfg: dict, source="config", base=None) -> None:
    """The cross-key rules; first, that the results folder is clear of the inputs and of the repository at
    ``base`` (the workflow's folder; default this clone): :func:`potcal.safe_paths.check_results_dir`."""
    from .safe_paths import check_results_dir

    check_results_dir(cfg, source, base)
    factors = cfg.get("factors") or []
    if len(factors) < 2:
        raise InputError(source, "at least two screening factors", key="factors", got=len(factors))
    seen = set()
    for i, f in enumerate(factors):
        key = f"factors[{i}]"
        if f["symbol"] in seen:
            raise InputError(source, "unique factor symbols", key=f"{key}.symbol", got=f["symbol"])
        seen.add(f["symbol"])
        if not float(f["low"]) < float(f["high"]):
            raise InputError(source, f"low < high for {f['symbol']}", key=f"{key}.low", got=(f["low"], f["high"]))
        if f.get("measured") and f["measured"] not in MEASURABLE:
            raise InputError(source, "one of " + ", ".join(sorted(MEASURABLE)), key=f"{key}.measured",
                             got=f["measured"])
    if cfg.get("responses", "dem") == "dem":
        _check_model_parameters(factors, source)
        _check_edem_reproduction(cfg, seen, source)
    for k in cfg["screening"].get("pin_factors") or []:
        if k not in seen:
            raise InputError(source, "symbols of configured factors", key="screening.pin_factors", got=k)
    sa = cfg["steepest_ascent"]
    for name in ("direction", "physical_bounds", "pin_interval"):
        for k, v in (sa.get(name) or {}).items():
            if k not in seen:
                raise InputError(source, "symbols of configured factors", key=f"steepest_ascent.{name}", got=k)
            if name != "direction" and not v[0] < v[1]:
                raise InputError(source, "[low, high] with low < high", key=f"steepest_ascent.{name}.{k}", got=v)
    for i, p in enumerate(cfg["optimisation"].get("named_points") or []):
        for k in p["values"]:
            if k not in seen:
                raise InputError(source, "symbols of configured factors",
                                 key=f"optimisation.named_points[{i}].values", got=k)


def _check_model_parameters(factors, source):
    """Each factor names a parameter of the pot model (potcal/model/params.py) in its unit, and both of
    its levels are valid values of it (a restitution in (0, 1], a positive stiffness, ...)."""
    from .model.params import BY_NAME, CHECKS, parameter_key

    for i, f in enumerate(factors):
        key = f"factors[{i}]"
        try:
            parameter_key(f["name"], f.get("unit", "-"))
        except ValueError as exc:
            raise InputError(source, "a parameter of the pot model (potcal/model/params.py) in its unit",
                             key=f"{key}.name", got=str(exc)) from None
        ok, what = CHECKS[BY_NAME[f["name"]].check]
        for level in ("low", "high"):
            if not ok(float(f[level])):
                raise InputError(source, f"a valid {f['name']}: {f[level]:g} {what}", key=f"{key}.{level}",
                                 got=f[level])


def _check_edem_reproduction(cfg, symbols, source):
    """The EDEM reproduction compares with the paper's points: its factors must be the paper's eleven,
    and its seeds packings the study makes."""
    er = cfg.get("edem_reproduction") or {}
    if not er.get("enabled", True):
        return
    paper = {f"X{i}" for i in range(1, 12)}
    if set(symbols) != paper:
        raise InputError(source, "the paper's eleven factors X1..X11 (Table 3), or edem_reproduction.enabled: "
                                 "false", key="edem_reproduction.enabled", got=", ".join(sorted(symbols)))
    seeds = [int(s) for s in cfg["dem"]["seeds"]]
    for s in er.get("seeds") or []:
        if int(s) not in seeds:
            raise InputError(source, f"seeds among dem.seeds {seeds} (their packings are reused)",
                             key="edem_reproduction.seeds", got=s)
