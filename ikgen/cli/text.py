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


def pose_lines(pose: np.ndarray, decimals: int = 4) -> list[str]:
    """A 4x4 pose, one line per row, to ``decimals`` decimals (4: as the paper prints poses)."""
    # Adding 0.0 turns a rounded -0.0 into 0.0, so no entry prints as "-0.0000".
    return [" ".join(f"{round(float(v), decimals) + 0.0:{decimals + 5}.{decimals}f}" for v in row) for row in pose]


def exact(x: float) -> str:
    """The shortest text that reads back as the float x (``repr``), "0" for ±0, no ".0"."""
    s = repr(float(x))
    if s in ("0.0", "-0.0"):
        return "0"
    return s[:-2] if s.endswith(".0") else s


def exact_pose_lines(pose: np.ndarray) -> list[str]:
    """A 4x4 pose, one line per row, every entry at full precision (it reads back bit for bit),
    each column aligned on its decimal points."""
    cells = [[exact(v).partition(".") for v in row] for row in pose]
    cols = []
    for j in range(len(cells[0])):
        left = max(len(c[j][0]) for c in cells)
        right = max(len(c[j][2]) for c in cells)
        cols.append([whole.rjust(left + 2) + (dot + frac).ljust(right + 1) for whole, dot, frac in
                     (c[j] for c in cells)])
    return ["".join(col[i] for col in cols).rstrip() for i in range(len(cells))]
