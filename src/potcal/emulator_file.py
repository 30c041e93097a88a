"""An emulator JSON given in the config (``discrepancy.emulator: PATH``) checked whole while the workflow
is parsed, so that a malformed one is refused before any DEM run instead of after all of them (issue 39).

What it must hold is what :class:`potcal.discrepancy.emulator.Emulator` reads and the discrepancy stage
uses: the effective contact's stiffness and exponent, the damping ratio (EDEM's beta, in (-1, 0]), the pot's
mass, the share of the peak on each loaded sensel (summing to 1) and a sensel's area, and optionally the
reference height and a ``source`` mapping.
"""
from __future__ import annotations

import json
import math

from .bounded_yaml import read_text_bounded
from .errors import InputError

MAX_SENSELS = 10_000          # the Tekscan 5250 has 44 x 44 = 1936

# key: (what it must be, the check of a finite number)
NUMBERS = {
    "stiffness_N_per_m_n": ("a positive stiffness K (N/m^n)", lambda v: v > 0),
    "exponent": ("a positive exponent n", lambda v: 0 < v <= 10),
    "damping_ratio": ("a damping ratio beta in (-1, 0]", lambda v: -1 < v <= 0),
    "pot_mass_kg": ("a positive pot mass (kg)", lambda v: v > 0),
    "sensel_area_m2": ("a positive sensel area (m^2)", lambda v: v > 0),
}
OPTIONAL_NUMBERS = {"reference_height_m": ("a positive reference drop height (m)", lambda v: v > 0)}


def _is_number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def check_emulator_json(path, key="discrepancy.emulator") -> dict:
    """The emulator JSON at ``path`` read and checked whole; any fault is an :class:`InputError` naming the
    file, the config key (``key``, then the JSON's own key) and the value.  Returns the parsed dict."""
    text = read_text_bounded(path, "emulator JSON", key)
    try:
        data = json.loads(text)
    except (json.JSONDecodeError, RecursionError) as exc:
        raise InputError(path, "an emulator JSON (written by the discrepancy_emulator rule)", key=key,
                         got=str(exc)[:200]) from None
    if not isinstance(data, dict):
        raise InputError(path, "a JSON object", key=key, got=type(data).__name__)
    for name, (what, ok) in {**NUMBERS, **OPTIONAL_NUMBERS}.items():
        if name not in data and name in OPTIONAL_NUMBERS:
            continue
        value = data.get(name, "missing")
        if not (_is_number(value) and ok(value)):
            raise InputError(path, f"its key '{name}' to be {what}", key=key, got=_short(value))
    _check_sensel_fractions(data.get("sensel_fractions"), path, key)
    if not isinstance(data.get("source", {}), dict):
        raise InputError(path, "its key 'source' to be a mapping (where the emulator came from)", key=key,
                         got=_short(data["source"]))
    return data


def _check_sensel_fractions(fractions, path, key):
    """The share of the peak on each loaded sensel: 1 to MAX_SENSELS numbers in [0, 1] summing to 1."""
    if not isinstance(fractions, list) or not 1 <= len(fractions) <= MAX_SENSELS:
        raise InputError(path, f"its key 'sensel_fractions' to be a list of 1 to {MAX_SENSELS} sensel shares",
                         key=key, got=_short(fractions))
    for i, v in enumerate(fractions):
        if not (_is_number(v) and 0 <= v <= 1):
            raise InputError(path, f"sensel_fractions[{i}] to be a share in [0, 1]", key=key, got=_short(v))
    if abs(sum(fractions) - 1) > 1e-6:
        raise InputError(path, "sensel_fractions summing to 1", key=key, got=f"sum {sum(fractions):.9g}")


def _short(value, limit=80):
    """A value for a message: itself, or where its repr is longer than ``limit``, that repr cut short."""
    text = repr(value)
    return value if len(text) <= limit else text[:limit] + "..."
