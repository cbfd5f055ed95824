"""Following a path: the nearest solution step by step, with jumps flagged, never hidden."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_MAX_JUMP = 0.5  # rad per step: more than this is a branch switch, not motion


@dataclass(frozen=True)
class Trajectory:
    """The joint trajectory of a followed path.

    ``q[i]`` is the configuration for pose i (the previous one held where pose i has no
    solution in the limits); ``reached[i]`` says whether pose i was solved; ``jump[i]`` is the
    largest joint change from step i-1 (from ``q_start`` for the first); ``flagged`` lists the
    steps that were not reached or whose jump exceeded ``max_jump``.
    """

    q: np.ndarray
    reached: np.ndarray
    jump: np.ndarray
    flagged: tuple[int, ...]
    max_jump: float

    @property
    def ok(self) -> bool:
        """Every pose reached with no jump above the threshold."""
        return not self.flagged


def follow(solver, poses, q_start, max_jump: float = DEFAULT_MAX_JUMP, weights=None,
           progress=None) -> Trajectory:
    """Solve each pose of ``poses`` (N, 4, 4) with the in-limit solution nearest the previous
    configuration, starting from ``q_start`` (radians); ``solver`` is an ``ikgen.compile``
    object (or any with ``ik_nearest``). Steps that cannot be reached keep the previous
    configuration; they, and steps whose largest joint change exceeds ``max_jump`` radians,
    are flagged. ``progress``, if given, is called as ``progress(done, n)`` now and then and
    once at the end."""
    poses = np.asarray(poses, dtype=float)
    if poses.ndim != 3 or poses.shape[1:] != (4, 4):
        raise ValueError(f"poses must have shape (N, 4, 4), got {poses.shape}")
    cur = np.asarray(q_start, dtype=float)
    if cur.shape != (solver.dof,) or not np.all(np.isfinite(cur)):
        raise ValueError(f"q_start must be {solver.dof} finite numbers, got shape {cur.shape}")
    if not (max_jump > 0):
        raise ValueError(f"max_jump must be positive, got {max_jump}")
    n = poses.shape[0]
    q = np.empty((n, solver.dof))
    reached = np.zeros(n, dtype=bool)
    jump = np.zeros(n)
    flagged = []
    every = max(1, n // 200)
    for i in range(n):
        if progress is not None and i % every == 0:
            progress(i, n)
        nxt = solver.ik_nearest(poses[i], cur, weights)
        if nxt is None:
            q[i] = cur
            flagged.append(i)
            continue
        reached[i] = True
        jump[i] = float(np.max(np.abs(nxt - cur)))  # from q_start at the first step
        if jump[i] > max_jump:
            flagged.append(i)
        q[i] = cur = nxt
    if progress is not None:
        progress(n, n)
    return Trajectory(q, reached, jump, tuple(flagged), max_jump)
