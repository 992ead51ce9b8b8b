"""The errors every layer of the toolkit raises, and how their messages print numbers.

Its own module, below everything else: the schema (``ccpj/config.py``), the geometry, the string
laws and the command-line wrapper (``ccpj/cli.py``) all raise ``ConfigError`` without importing
one another for it.
"""
from __future__ import annotations


class ConfigError(ValueError):
    """A configuration value that cannot be used; str() is the one-line message."""


def fmt_number(x: float) -> str:
    """A value as the error messages print it (6 significant digits)."""
    return f"{x:.6g}"
