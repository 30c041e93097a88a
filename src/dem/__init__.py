"""Bonded-particle discrete element engine (Hertz-Mindlin with bonding), SI units throughout."""

__version__ = "0.1.0"
