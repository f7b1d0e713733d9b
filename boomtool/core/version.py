"""boomtool's version (one place: the package root, the exports' provenance and the wheel's
metadata read it)."""

__version__ = "0.1.0"
