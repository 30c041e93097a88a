"""Calibration workflow library: measurement sheets, bulk properties, designs, statistics."""

__version__ = "0.1.0"
