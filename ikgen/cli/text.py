"""How the sub-commands print numbers, tables and poses."""

from __future__ import annotations

import numpy as np


def fmt(x: float, digits: int = 10) -> str:
    """A number with up to ``digits`` significant digits and no '-0'."""
    s = f"{x:.{digits}g}"
    return "0" if s in ("-0", "0") else s


def table(rows: list[list[str]], right: set[int]) -> list[str]:
    """Rows of cells as aligned lines: columns in ``right`` right-aligned, the others left."""
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    return ["  ".join(c.rjust(w) if i in right else c.ljust(w) for i, (c, w) in enumerate(zip(r, widths))).rstrip()
            for r in rows]


def pose_lines(pose: np.ndarray) -> list[str]:
    """A 4x4 pose, one line per row, to 4 decimals."""
    # Adding 0.0 turns a rounded -0.0 into 0.0, so no entry prints as "-0.0000".
    return [" ".join(f"{round(v, 4) + 0.0:9.4f}" for v in row) for row in pose]
