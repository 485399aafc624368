"""Numbers as the generated model files (URDF, MJCF) print them."""

from __future__ import annotations

SIGNIFICANT_DIGITS = 14
"""Significant digits of every number written into a generated model file (URDF, MJCF).

Two digits short of a double's: a value computed one bit differently by another CPU or math
library prints the same but for one number in several hundred, and the files' robot closes
its loops to 1e-14 m. Tests compare these files by parsed values, never as text."""


def format_numbers(*values: float) -> str:
    """`values` as text for a model file: `SIGNIFICANT_DIGITS` digits, no negative zero."""
    return " ".join(f"{float(v) + 0.0:.{SIGNIFICANT_DIGITS}g}" for v in values)
