"""The oracle of the solver tests: forward kinematics (``Robot.fk``, numpy, written independently
of the generated code) judges every solution a generated solver returns.

A solution is right when FK of it reproduces the pose: position within POS_TOL x robot.scale,
orientation within ORI_TOL rad (the angle of R_fk^T R, not an entry-wise difference). Two
configurations are the same when every joint agrees within SAME (rad, wrapped, for a revolute
joint; metres for a prismatic one).
"""

from __future__ import annotations

import os
import pickle
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import ikgen
from ikgen.robotfile import builtin_names

POS_TOL = 1e-9  # relative to robot.scale
ORI_TOL = 1e-9  # rad
SAME = 1e-6  # rad, every joint, wrapped
AGREE = 1e-12  # rad: C and Python give the same numbers

# The largest errors seen in this session, for the terminal summary (conftest.py).
FIGURES = {"poses": 0, "solutions": 0, "pos": 0.0, "ori": 0.0, "agree": 0.0, "agree_poses": 0}

_SOLVERS: dict = {}


def solver(robot: ikgen.Robot, backend: str):
    """ikgen.compile(robot, backend), once per session (generation costs a few hundred ms). A
    numba solver being compiled in the background (start_numba_warmup) is waited for first."""
    key = (robot, backend)
    if key not in _SOLVERS:
        if backend == "numba" and robot in _WARM:
            _wait_for(*_WARM.pop(robot))
        _SOLVERS[key] = ikgen.compile(robot, backend=backend)
    return _SOLVERS[key]


# -- numba's JIT in the background ---------------------------------------------------------------
# Compiling a generated module's ik_batch takes numba seconds per robot, and the tests need a few
# dozen robots. numba caches the machine code next to the generated file (cache=True), inside
# IKGEN_CACHE: a child process compiles the robots the selected tests will need while this one
# runs the C tests, and solver() then loads each from the cache. If the child fails or is slow,
# solver() compiles by itself: correctness never depends on it.
_WARM: dict = {}  # robot -> (ok marker, failed marker)
_WORKER: list = []

_WARM_SCRIPT = """
import pickle, sys, traceback
from pathlib import Path
import numpy as np
import ikgen
robots = pickle.loads(Path(sys.argv[1]).read_bytes())
done = Path(sys.argv[2])
for i, r in enumerate(robots):
    try:
        s = ikgen.compile(r, backend="numba")
        q = np.zeros((2, r.dof))
        poses = r.fk(q)
        s.ik_batch(poses)
        s.ik(poses[0])
        s.fk(q[0])
        (done / f"{i}.ok").write_text("")
    except BaseException:
        (done / f"{i}.failed").write_text(traceback.format_exc())
"""


def start_numba_warmup(robots, workdir: Path) -> None:
    """Compile the numba solvers of robots (in this order) in a background process."""
    robots = [r for r in dict.fromkeys(robots) if (r, "numba") not in _SOLVERS and r not in _WARM]
    if len(robots) < 2:
        return
    workdir.mkdir(parents=True, exist_ok=True)
    (workdir / "robots.pkl").write_bytes(pickle.dumps(robots))
    proc = subprocess.Popen([sys.executable, "-c", _WARM_SCRIPT, str(workdir / "robots.pkl"), str(workdir)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=dict(os.environ))
    _WORKER.append(proc)
    for i, r in enumerate(robots):
        _WARM[r] = (workdir / f"{i}.ok", workdir / f"{i}.failed", proc)


def _wait_for(ok: Path, failed: Path, proc) -> None:
    while not (ok.exists() or failed.exists()) and proc.poll() is None:
        time.sleep(0.02)


def stop_numba_warmup() -> None:
    """Stop the background compiler (if it is still running) and forget what it was doing."""
    while _WORKER:
        proc = _WORKER.pop()
        if proc.poll() is None:
            proc.kill()
        proc.wait()
    _WARM.clear()


def closed_form_builtins() -> list[str]:
    """The built-in robots classify gives a plan, in ``builtin_names()`` order, but for those it
    solves with a joint locked (the seven-joint arms, whose functions take the locked value:
    tests/test_lock.py)."""
    out = []
    for name in builtin_names():
        try:
            if not ikgen.classify(ikgen.load(name)).locked:
                out.append(name)
        except ikgen.NoClosedForm:
            pass
    return out


def configs(robot, n, seed):
    """n seeded random configurations: revolute joints in [-pi, pi], prismatic ones within their
    limits (or +-0.5 m)."""
    lo = np.array([(j.limits[0] if j.limits else -0.5) if j.prismatic else -np.pi for j in robot.joints])
    hi = np.array([(j.limits[1] if j.limits else 0.5) if j.prismatic else np.pi for j in robot.joints])
    return np.random.default_rng(seed).uniform(lo, hi, (n, robot.dof))


def jacobian(robot, q, eps=1e-6):
    """Geometric Jacobian (linear; angular velocity in the world) by central differences."""
    J = np.empty((6, robot.dof))
    R0 = robot.fk(q)[:3, :3]
    for k in range(robot.dof):
        dq = np.zeros(robot.dof)
        dq[k] = eps
        tp, tm = robot.fk(q + dq), robot.fk(q - dq)
        J[:3, k] = (tp[:3, 3] - tm[:3, 3]) / (2 * eps)
        w = (tp[:3, :3] - tm[:3, :3]) / (2 * eps) @ R0.T
        J[3:, k] = (w[2, 1], w[0, 2], w[1, 0])
    return J


def wrap(x):
    """Angles (or differences) to [-pi, pi)."""
    return (np.asarray(x) + np.pi) % (2 * np.pi) - np.pi


def joint_diff(robot, a, b):
    """|a - b| per joint: wrapped for revolute joints, plain for prismatic ones (broadcast over
    the last axis)."""
    d = np.asarray(a) - np.asarray(b)
    rev = np.array([not j.prismatic for j in robot.joints])
    return np.abs(np.where(rev, wrap(d), d))


def rotation_angle(ra, rb):
    """The angle of ra^T rb (batched over leading axes), accurate near 0: atan2(|v|, tr - 1) with v
    the axial vector of the skew part (|v| = 2 sin angle, tr - 1 = 2 cos angle)."""
    r = np.swapaxes(ra, -1, -2) @ rb
    v = np.stack([r[..., 2, 1] - r[..., 1, 2], r[..., 0, 2] - r[..., 2, 0], r[..., 1, 0] - r[..., 0, 1]], -1)
    return np.arctan2(np.linalg.norm(v, axis=-1), np.trace(r, axis1=-2, axis2=-1) - 1.0)


def pose_errors(robot, q, poses):
    """Position error / robot.scale and orientation error (rad) of FK(q) against poses."""
    f = robot.fk(q)
    pe = np.linalg.norm(f[..., :3, 3] - poses[..., :3, 3], axis=-1) / robot.scale
    return pe, rotation_angle(f[..., :3, :3], poses[..., :3, :3])


def random_rotations(rng, n):
    """n rotation matrices, uniform (from unit quaternions)."""
    q = rng.normal(size=(n, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def poses_from(rot, pos):
    p = np.zeros(rot.shape[:-2] + (4, 4))
    p[..., :3, :3] = rot
    p[..., :3, 3] = pos
    p[..., 3, 3] = 1.0
    return p


def check_solutions(robot, poses, sols, counts, qs=None, label="", same=SAME, max_solutions=None):
    """Assert, for every pose i: counts[i] in [0, max_solutions]; every returned solution is
    finite, has every joint in [-pi, pi] and reproduces poses[i]; no two are the same
    configuration; and, when qs is given, qs[i] (the configuration the pose came from) is among
    them. Returns (max position error / scale, max orientation error) over the solutions."""
    poses = np.asarray(poses)
    n, m, dof = sols.shape
    assert counts.shape == (n,)
    assert np.all(counts >= 0), f"{label}: negative counts {np.unique(counts[counts < 0])}"
    if max_solutions is not None:
        assert np.all(counts <= max_solutions), f"{label}: more than {max_solutions} solutions"
    valid = np.arange(m)[None, :] < counts[:, None]
    idx = np.nonzero(valid)[0]
    s = sols[valid]
    bad = ~np.isfinite(s).all(axis=1)
    assert not bad.any(), f"{label}: NaN/inf in a solution of pose {idx[bad][0]}: {s[bad][0]}"
    rev = np.array([not j.prismatic for j in robot.joints])
    out = (np.abs(s) > np.pi) & rev
    assert not out.any(), f"{label}: a joint outside [-pi, pi] for pose {idx[out.any(1)][0]}: {s[out.any(1)][0]}"
    pe = oe = np.zeros(0)
    if len(s):
        pe, oe = pose_errors(robot, s, poses[idx])
        worst = np.argmax(np.maximum(pe / POS_TOL, oe / ORI_TOL))
        i = idx[worst]
        assert pe[worst] < POS_TOL and oe[worst] < ORI_TOL, (
            f"{label}: pose {i}: solution {s[worst]!r} misses the pose by {pe[worst]:.3g} x scale "
            f"(position) and {oe[worst]:.3g} rad (orientation)"
            + ("" if qs is None else f"; the pose is FK of {qs[i]!r}"))
    # no two solutions of one pose are the same configuration
    d = joint_diff(robot, sols[:, :, None, :], sols[:, None, :, :]).max(-1)
    pair = valid[:, :, None] & valid[:, None, :] & np.triu(np.ones((m, m), bool), 1)[None]
    dup = pair & (d < same)
    if dup.any():
        i, a, b = np.argwhere(dup)[0]
        raise AssertionError(f"{label}: pose {i}: solutions {a} and {b} are the same configuration: "
                             f"{sols[i, a]!r} vs {sols[i, b]!r}")
    if qs is not None:
        qs = np.asarray(qs)
        dist = np.where(valid, joint_diff(robot, sols, qs[:, None, :]).max(-1), np.inf).min(1)
        miss = np.nonzero(dist > same)[0]
        if len(miss):
            i = miss[0]
            raise AssertionError(
                f"{label}: {len(miss)} of {n} poses: the configuration the pose came from is not among the "
                f"solutions; first: q = {qs[i]!r} (nearest solution {dist[i]:.3g} rad away), "
                f"{counts[i]} solutions {sols[i, :counts[i]]!r}")
    mp = float(pe.max()) if len(pe) else 0.0
    mo = float(oe.max()) if len(oe) else 0.0
    FIGURES["poses"] += n
    FIGURES["solutions"] += int(counts.sum())
    FIGURES["pos"] = max(FIGURES["pos"], mp)
    FIGURES["ori"] = max(FIGURES["ori"], mo)
    return mp, mo


def check_agree(a, b, label="", robot=None):
    """Two backends' ik_batch results: the same counts, the same solutions in the same order,
    to AGREE (rad, wrapped; metres for a prismatic joint of robot). Returns the largest difference."""
    (sa, ca), (sb, cb) = a, b
    diff = np.nonzero(ca != cb)[0]
    assert not len(diff), f"{label}: counts differ at pose {diff[0]}: {ca[diff[0]]} vs {cb[diff[0]]}"
    valid = np.arange(sa.shape[1])[None, :] < ca[:, None]
    d = np.abs(wrap(sa[valid] - sb[valid])) if robot is None else joint_diff(robot, sa[valid], sb[valid])
    worst = float(d.max()) if d.size else 0.0
    assert worst <= AGREE, f"{label}: solutions differ by {worst:.3g} rad"
    FIGURES["agree"] = max(FIGURES["agree"], worst)
    FIGURES["agree_poses"] += len(ca)
    return worst


def sigma_min(robot: ikgen.Robot, q: np.ndarray, h: float = 1e-7) -> np.ndarray:
    """How near singular configurations q (dof,) or (N, dof) are: the smallest singular value of
    the Jacobian of ``robot.fk`` (central differences; the rotation rows times the robot's size,
    so that every row is a length) over the size."""
    qb = np.atleast_2d(np.asarray(q, dtype=float))
    t0 = robot.fk(qb)
    cols = []
    for k in range(robot.dof):
        dq = np.zeros(robot.dof)
        dq[k] = h
        a, b = robot.fk(qb + dq), robot.fk(qb - dq)
        v = (a[:, :3, 3] - b[:, :3, 3]) / (2 * h)
        s = np.einsum("nik,njk->nij", (a - b)[:, :3, :3], t0[:, :3, :3]) / (2 * h)
        w = np.stack([s[:, 2, 1], s[:, 0, 2], s[:, 1, 0]], axis=1) * robot.scale
        cols.append(np.concatenate([v, w], axis=1))
    out = np.linalg.svd(np.stack(cols, axis=2), compute_uv=False)[:, -1] / robot.scale
    return out if np.ndim(q) == 2 else float(out[0])
