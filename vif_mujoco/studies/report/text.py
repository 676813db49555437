"""Formatting the report's numbers and tables (Markdown)."""

from __future__ import annotations

import math


def fmt(v: float | None, nd: int = 3) -> str:
    """A number for the report, ``nd`` significant digits; ``-`` for None or nan."""
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return f"{v:.{nd}g}"


def table(header: list[str], rows: list[list[str]]) -> str:
    """A Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return "\n".join(lines)
