"""The argument checks of the compiled solvers' Python wrappers: a pose is a rigid transform.

A pose given to ik is a (4, 4) array of real numbers, finite, with a rotation part that is
orthonormal (max |R^T R - I| within ORTHO_TOL) and not a reflection, and a bottom row
[0 0 0 1] within ROW_TOL; anything else is a ValueError saying what is wrong. The generated
Python module makes the same checks in its own code (it imports nothing of ikgen), with the
same tolerances, rendered into it from ``ikgen.runtime.tolerances``.

``nearest_pose`` is the one way to turn a nearly rigid pose (typed by hand, printed to a few
decimals) into one they accept: the command line solves its poses through it too.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from .tolerances import ORTHO_TOL, ROW_TOL, TYPED_POSE_TOL


def _array(x, name: str, noun: str, shape: str) -> np.ndarray:
    """x as a numpy array of real numbers, or ValueError (ragged, or not numbers)."""
    try:
        a = np.asarray(x)
    except ValueError:  # ragged nested lists
        raise ValueError(f"{name}: {noun} must be an array of shape {shape}, got a ragged sequence") from None
    if a.dtype.kind not in "iuf":
        raise ValueError(f"{name}: {noun} must hold real numbers, got dtype {a.dtype}")
    return a


def _is_rigid(p: np.ndarray) -> bool:
    """Whether the (4, 4) float64 array p is a rigid transform within the tolerances."""
    # plain floats: a few hundred ns, where numpy's small-array calls cost microseconds each
    (r00, r01, r02, px), (r10, r11, r12, py), (r20, r21, r22, pz), bottom = p.tolist()
    if not all(map(math.isfinite, (r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz, *bottom))):
        return False
    if max(abs(bottom[0]), abs(bottom[1]), abs(bottom[2]), abs(bottom[3] - 1.0)) > ROW_TOL:
        return False
    err = max(abs(r00 * r00 + r10 * r10 + r20 * r20 - 1.0), abs(r01 * r01 + r11 * r11 + r21 * r21 - 1.0),
              abs(r02 * r02 + r12 * r12 + r22 * r22 - 1.0), abs(r00 * r01 + r10 * r11 + r20 * r21),
              abs(r00 * r02 + r10 * r12 + r20 * r22), abs(r01 * r02 + r11 * r12 + r21 * r22))
    if err > ORTHO_TOL:
        return False
    return r00 * (r11 * r22 - r12 * r21) - r01 * (r10 * r22 - r12 * r20) + r02 * (r10 * r21 - r11 * r20) > 0


def _refuse(q: np.ndarray, name: str, batch: bool) -> None:
    """ValueError naming the first fault of the (N, 4, 4) float64 poses q (a batch names the
    pose too); nothing when every pose is a rigid transform."""
    which = (lambda i: f" (pose {i})") if batch else (lambda i: "")
    bad = ~np.isfinite(q).all(axis=(1, 2))
    if bad.any():
        raise ValueError(f"{name}: {'poses hold' if batch else 'pose holds'} NaN or infinite entries"
                         f"{which(int(np.argmax(bad)))}")
    # entry by entry on the (N,) columns: batched 3x3 matmul, np.linalg.det and small-axis
    # reductions cost more per pose than solving it
    e = np.ascontiguousarray(q.reshape(len(q), 16).T)  # (16, N): each entry's values side by side
    row = np.maximum(np.maximum(np.abs(e[12]), np.abs(e[13])), np.maximum(np.abs(e[14]), np.abs(e[15] - 1.0)))
    if (row > ROW_TOL).any():
        i = int(np.argmax(row > ROW_TOL))
        raise ValueError(f"{name}: the bottom row of the pose must be [0 0 0 1] (within {ROW_TOL:g}), "
                         f"got {q[i, 3].tolist()}{which(i)}")
    col = [[e[4 * k + j] for k in range(3)] for j in range(3)]  # col[j][k] = R[k, j]
    err = np.zeros(len(q))
    for i in range(3):
        for j in range(i, 3):
            g = col[i][0] * col[j][0] + col[i][1] * col[j][1] + col[i][2] * col[j][2]
            err = np.maximum(err, np.abs(g - 1.0) if i == j else np.abs(g))
    if (err > ORTHO_TOL).any():
        i = int(np.argmax(err > ORTHO_TOL))
        raise ValueError(f"{name}: the rotation part of the pose is not orthonormal: max |R^T R - I| = "
                         f"{err[i]:.3g} > {ORTHO_TOL:g}{which(i)}")
    (a0, a1, a2), (b0, b1, b2), (c0, c1, c2) = col
    det = a0 * (b1 * c2 - b2 * c1) - b0 * (a1 * c2 - a2 * c1) + c0 * (a1 * b2 - a2 * b1)
    if (det <= 0).any():
        i = int(np.argmax(det <= 0))
        raise ValueError(f"{name}: the rotation part of the pose is a reflection (det R = {det[i]:.6g}), "
                         f"not a rotation{which(i)}")


def rotation_error(pose: np.ndarray) -> float:
    """max |R^T R - I| of the rotation part of the finite (4, 4) float array ``pose``: inf where
    it overflows."""
    r = pose[:3, :3]
    with np.errstate(over="ignore", invalid="ignore"):  # entries near 1e154 and beyond square to inf
        err = float(np.abs(r.T @ r - np.eye(3)).max())
    return err if math.isfinite(err) else math.inf


def nearest_pose(pose, tol: float = TYPED_POSE_TOL) -> np.ndarray:
    """The rigid transform nearest ``pose``, a (4, 4) array: its rotation part replaced by the
    nearest rotation (the polar factor U V^T of its SVD U S V^T), its bottom row set to [0 0 0 1],
    its translation kept. A pose that the solvers accept already (max |R^T R - I| within
    ``ORTHO_TOL``) keeps its rotation part bit for bit.

    ValueError, saying what is wrong, for: a shape other than (4, 4), entries that are not real
    numbers, NaN or infinite entries, a bottom row off [0 0 0 1] by more than ``ROW_TOL``, a
    rotation part more than ``tol`` from orthonormal (max |R^T R - I|, named in the message), or a
    reflection (det R <= 0). ``tol`` defaults to ``TYPED_POSE_TOL``, which every rotation printed
    to 4 decimals is within."""
    if isinstance(tol, bool) or not isinstance(tol, numbers.Real) or not (math.isfinite(tol) and tol >= 0):
        raise ValueError(f"tol must be a finite number >= 0, got {tol!r}")
    a = _array(pose, "nearest_pose", "pose", "(4, 4)")
    if a.shape != (4, 4):
        raise ValueError(f"nearest_pose: pose must have shape (4, 4), got {a.shape}")
    p = np.array(a, dtype=np.float64)
    if not np.isfinite(p).all():
        raise ValueError("the pose holds NaN or infinite entries")
    if np.abs(p[3] - [0.0, 0.0, 0.0, 1.0]).max() > ROW_TOL:
        raise ValueError(f"the bottom row of the pose must be [0 0 0 1] (within {ROW_TOL:g}), "
                         f"got [{' '.join(f'{v:g}' for v in p[3])}]")
    err = rotation_error(p)
    if err > tol:
        raise ValueError(f"the rotation part of the pose is {err:.3g} from orthonormal (max |R^T R - I|), "
                         f"beyond the tolerance {tol:g}")
    det = float(np.linalg.det(p[:3, :3]))
    if not det > 0:
        raise ValueError(f"the rotation part of the pose is a reflection (det R = {det:.6g}), not a rotation")
    if err > ORTHO_TOL:
        u, _, vt = np.linalg.svd(p[:3, :3])
        p[:3, :3] = u @ vt  # det +1: det R > 0 and the singular values are positive
    p[3] = [0.0, 0.0, 0.0, 1.0]
    return p


def as_pose(pose, name: str) -> np.ndarray:
    """pose as a C-contiguous (4, 4) float64 array, or ValueError naming what makes it not a
    pose: shape, dtype, NaN/inf, a rotation part off orthonormal or a reflection, a bottom row
    off [0 0 0 1]. ``name`` (the robot's) starts the message."""
    a = _array(pose, name, "pose", "(4, 4)")
    if a.shape != (4, 4):
        many = " (N poses at once: ik_batch)" if a.ndim == 3 and a.shape[1:] == (4, 4) else ""
        raise ValueError(f"{name}: pose must have shape (4, 4), got {a.shape}{many}")
    p = np.ascontiguousarray(a, dtype=np.float64)
    if not _is_rigid(p):
        _refuse(p[None], name, batch=False)
        raise ValueError(f"{name}: pose is not a rigid transform")
    return p


def as_poses(poses, name: str) -> np.ndarray:
    """poses as a C-contiguous (N, 4, 4) float64 array, or ValueError naming the first pose
    that is not one (see ``as_pose``)."""
    a = _array(poses, name, "poses", "(N, 4, 4)")
    p = np.ascontiguousarray(a, dtype=np.float64)
    if p.ndim != 3 or p.shape[1:] != (4, 4):
        raise ValueError(f"{name}: poses must have shape (N, 4, 4), got {p.shape}")
    _refuse(p, name, batch=True)
    return p


def turn_bounds(limits) -> tuple[tuple[int, float, float], ...]:
    """For ``as_q``: (joint k, lowest, highest value) of each joint with limits in ``limits``
    (each joint's (lower, upper) in radians, None for a joint without them or a prismatic one),
    a turn beyond them."""
    return tuple((k, lim[0] - 2 * math.pi, lim[1] + 2 * math.pi) for k, lim in enumerate(limits) if lim is not None)


def as_q(q, dof: int, name: str, what: str, turns: tuple = ()) -> np.ndarray:
    """q as a C-contiguous (dof,) float64 array of finite numbers, or ValueError: ``what`` names
    the argument. ``turns`` (``turn_bounds``): a joint's value beyond its bounds, more than a
    turn outside its limits, is refused, as degrees where radians are due."""
    qa = np.ascontiguousarray(np.asarray(q, dtype=np.float64))
    if qa.shape != (dof,) or not np.all(np.isfinite(qa)):
        raise ValueError(f"{name}: {what} must be {dof} finite numbers, got shape {qa.shape}")
    values = qa.tolist() if turns else ()  # (Python floats compare several times faster than numpy's)
    for k, lo, hi in turns:
        if not lo <= values[k] <= hi:
            raise ValueError(f"{name}: {what}[{k}] = {qa[k]:g} rad is more than a turn outside joint {k + 1}'s "
                             f"limits [{lo + 2 * math.pi:.4g}, {hi - 2 * math.pi:.4g}] rad: joint values are in "
                             "radians (degrees given?)")
    return qa


def as_locked(locked, joints: tuple[int, ...], name: str, turns: tuple = (), poses: int | None = None) -> np.ndarray:
    """The locked joints' values (``joints``: their 1-based numbers) as a C-contiguous float64
    array: (L,) for one pose, (poses, L) for a batch (one row for every pose, or a single (L,)
    row for all of them; with one locked joint, (poses,) too). ValueError for a missing value, a
    wrong shape, a value that is not finite, or one more than a turn outside its joint's limits
    (``turns``, from ``turn_bounds``, indexed by the robot's joints)."""
    if poses is None:  # the usual calls, at once: a number, or a float64 array of the values
        if len(joints) == 1 and isinstance(locked, (float, int)):
            x = float(locked)
            if math.isfinite(x) and all(lo <= x <= hi for k, lo, hi in turns if k + 1 == joints[0]):
                return np.full(1, x)
        elif (type(locked) is np.ndarray and locked.dtype == np.float64 and locked.shape == (len(joints),)
              and locked.flags.c_contiguous):
            vals = locked.tolist()
            if all(math.isfinite(x) for x in vals) and all(lo <= vals[joints.index(k + 1)] <= hi
                                                           for k, lo, hi in turns if k + 1 in joints):
                return locked
    n = len(joints)
    which = f"joint{'s' * (n > 1)} {', '.join(map(str, joints))}"
    if locked is None:
        raise ValueError(f"{name}: the solver locks {which}: pass {'their values' if n > 1 else 'its value'} "
                         f"(locked, {n} number{'s' * (n > 1)} in joint order)")
    try:
        v = np.asarray(locked, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: locked must be numbers (the values of {which}), got {locked!r}") from None
    if v.ndim == 0 and n == 1:
        v = v.reshape(1)
    if poses is None:
        ok = v.shape == (n,)
        want = f"({n},)"
    else:
        if v.ndim == 1 and n == 1 and v.shape[0] == poses:
            v = v.reshape(poses, 1)
        if v.shape == (n,):
            v = np.broadcast_to(v, (poses, n))
        ok = v.shape == (poses, n)
        want = f"({poses}, {n}) or ({n},)"
    if not ok:
        raise ValueError(f"{name}: locked must have shape {want} (the values of {which}), got {np.shape(locked)}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{name}: locked holds NaN or infinite values")
    for k, lo, hi in turns:
        if k + 1 in joints:
            col = v[..., joints.index(k + 1)]
            if not (np.all(col >= lo) and np.all(col <= hi)):
                raise ValueError(f"{name}: the value of locked joint {k + 1} is more than a turn outside its limits "
                                 f"[{lo + 2 * math.pi:.4g}, {hi - 2 * math.pi:.4g}] rad: joint values are in radians "
                                 "(degrees given?)")
    return np.ascontiguousarray(v)
