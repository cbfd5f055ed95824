"""The classifier's numerical check: a robot whose Jacobian has rank below its joint count at
generic configurations is degenerate (coincident axes, a joint that moves nothing): each
reachable pose then has a continuum of solutions, and no finite list is the answer. The basic
problems' structural conditions do not all exclude that, so it is checked numerically, at a few
seeded configurations, on the robot as the plan sees it (``structure.snapped_rows``: alpha
snapped, and a, d within the length tolerance of 0 set to 0, so that a robot within tolerance of
a degenerate one is refused rather than given a plan whose structural zeros its real lengths
break).
"""

from __future__ import annotations

import math

import numpy as np

from ..robot.model import Robot


def degenerate(robot: Robot, rows: list[tuple[float, float, float]]) -> str | None:
    """Why ``robot`` with the DH ``rows`` (d, a, alpha; ``structure.snapped_rows``) is degenerate,
    in words, or None when its Jacobian has full rank at one of the seeded configurations."""
    n = robot.dof
    rows = [(d, a, al, j.offset if j.prismatic else None) for (d, a, al), j in zip(rows, robot.joints)]
    scale = sum(abs(d) + abs(a) for d, a, _, _ in rows) or 1.0
    rank = 0
    for q in _RANK_CONFIGS:
        rank = max(rank, _rank_at(rows, scale, q))
        if rank == min(n, 6):
            return None
    return (f"the robot is degenerate: its Jacobian has rank {rank} < {n} at generic configurations "
            f"(coinciding axes or a joint that does not move the tool), so every reachable pose has a "
            f"continuum of solutions")


# The seeded generic configurations at which ``degenerate`` evaluates the Jacobian (7 joints at most).
_RANK_CONFIGS = np.random.default_rng(12345).uniform(-math.pi, math.pi, (3, 7)).tolist()


def _rank_at(rows, scale: float, q) -> int:
    """Numerical rank (relative tolerance 1e-9) of the geometric Jacobian of the DH rows
    (d, a, alpha) at q, linear part divided by scale. Plain floats for the forward kinematics
    and one small SVD: this is most of the classifier's time, which should stay well under 1 ms."""
    r = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]  # row-major 3x3
    p = [0.0, 0.0, 0.0]
    axes, origins = [], []
    slides = []
    for (d, a, alpha, theta), qk in zip(rows, q):
        # a prismatic row (theta given) slides: d + q at its fixed theta
        th, d = (qk, d) if theta is None else (theta, d + qk)
        slides.append(theta is not None)
        axes.append((r[2], r[5], r[8]))
        origins.append(tuple(p))
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(alpha), math.sin(alpha)
        # A = Rotz(th) Transz(d) Transx(a) Rotx(alpha): rotation columns and translation
        c0, c1, c2, t = (ct, st, 0.0), (-st * ca, ct * ca, sa), (st * sa, -ct * sa, ca), (a * ct, a * st, d)
        p = [p[i] + r[3 * i] * t[0] + r[3 * i + 1] * t[1] + r[3 * i + 2] * t[2] for i in range(3)]
        r = [r[3 * i] * c[0] + r[3 * i + 1] * c[1] + r[3 * i + 2] * c[2] for i in range(3) for c in (c0, c1, c2)]
    cols = []
    for (zx, zy, zz), (ox, oy, oz), slide in zip(axes, origins, slides):
        if slide:  # a sliding joint moves the tool along its axis and does not turn it
            cols.append((zx, zy, zz, 0.0, 0.0, 0.0))
            continue
        vx, vy, vz = p[0] - ox, p[1] - oy, p[2] - oz
        cols.append(((zy * vz - zz * vy) / scale, (zz * vx - zx * vz) / scale, (zx * vy - zy * vx) / scale,
                     zx, zy, zz))
    sv = np.linalg.svd(np.array(cols), compute_uv=False)
    return int(np.sum(sv > 1e-9 * sv[0]))


def _jacobian_rank(robot: Robot, q) -> int:
    """Numerical rank of the geometric Jacobian of ``robot`` at q (relative tolerance 1e-9)."""
    rows = [(j.d, j.a, j.alpha, j.offset if j.prismatic else None) for j in robot.joints]
    return _rank_at(rows, robot.scale, [qk if j.prismatic else qk + j.offset for qk, j in zip(q, robot.joints)])
