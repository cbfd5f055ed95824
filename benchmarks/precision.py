"""The single-precision C solvers (``ikgen generate --real float``) against the double-precision
ones, on random configurations of every closed-form built-in.

For each robot: N random configurations inside the joint limits (seeded), their poses by the
robot's own forward kinematics in double precision, solved by both C solvers (``ik_batch``).
Every single-precision solution is checked by the double-precision forward kinematics. Printed
per robot: the largest tool error (over the robot's size) and rotation error (largest entry of
R − R_target), the double-precision solutions that no single-precision one matches (lost), the
poses that lose every solution, and, for the lost ones, how near a singular configuration they
are: the smallest singular value of the Jacobian (position rows over the size), whose largest
value among the lost is printed with the share of all solutions below it.

    python benchmarks/precision.py [--poses N] [--robots ur5 bot2 ...] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

import ikgen
from ikgen.errors import NoClosedForm
from ikgen.robot.robotfile import builtin_names, load

MATCH = 1e-2  # rad (or m): a single-precision solution this close to a double one is that one


def _wrapped_gap(a: np.ndarray, b: np.ndarray, sliding: np.ndarray) -> np.ndarray:
    d = np.abs(a - b)
    return np.where(sliding, d, np.minimum(d % (2 * np.pi), 2 * np.pi - d % (2 * np.pi))).max(axis=-1)


def sigma_min(robot, q: np.ndarray) -> np.ndarray:
    """The smallest of the dof largest singular values of the Jacobian at each row of q (N, dof):
    position rows over the robot's size, rotation rows as angular velocity; central differences."""
    h = 1e-6
    n = robot.dof
    cols = []
    for k in range(n):
        dq = np.zeros(n)
        dq[k] = h
        tp, tm = robot.fk(q + dq), robot.fk(q - dq)
        dp = (tp[:, :3, 3] - tm[:, :3, 3]) / (2 * h * robot.scale)
        dr = (tp[:, :3, :3] - tm[:, :3, :3]) / (2 * h)
        w = np.einsum("nij,nkj->nik", dr, robot.fk(q)[:, :3, :3])  # dR R^T: skew(omega)
        cols.append(np.concatenate([dp, np.stack([w[:, 2, 1], w[:, 0, 2], w[:, 1, 0]], axis=1)], axis=1))
    jac = np.stack(cols, axis=2)
    return np.linalg.svd(jac, compute_uv=False)[:, min(n, 6) - 1]


def measure(name: str, poses_n: int, seed: int = 1) -> dict | None:
    robot = load(name)
    try:
        sd = ikgen.compile(robot, backend="c")
        sf = ikgen.compile(robot, backend="c", real="float")
    except NoClosedForm:
        return None
    rng = np.random.default_rng(seed)
    lo = np.array([j.limits[0] if j.limits else -np.pi for j in robot.joints])
    hi = np.array([j.limits[1] if j.limits else np.pi for j in robot.joints])
    q = rng.uniform(lo, hi, size=(poses_n, robot.dof))
    poses = robot.fk(q)
    locked = q[:, [j - 1 for j in sd.locked]] if sd.locked else None  # (a joint locked: at q's value)
    sol_f, cnt_f = sf.ik_batch(poses, locked)
    sol_d, cnt_d = sd.ik_batch(poses, locked)
    sliding = np.array([j.prismatic for j in robot.joints])
    # every single-precision solution through the double-precision forward kinematics
    keep = np.arange(sol_f.shape[1])[None, :] < cnt_f[:, None]
    flat = sol_f[keep]
    owner = np.nonzero(keep)[0]
    t = robot.fk(flat) if len(flat) else np.zeros((0, 4, 4))
    tool = np.abs(t[:, :3, 3] - poses[owner, :3, 3]).max(axis=1) / robot.scale if len(flat) else np.zeros(1)
    rot = np.abs(t[:, :3, :3] - poses[owner, :3, :3]).max(axis=(1, 2)) if len(flat) else np.zeros(1)
    # the double-precision solutions that no single-precision one matches
    lost = []
    for i in np.nonzero(cnt_f < cnt_d)[0]:
        for s in sol_d[i, :cnt_d[i]]:
            if cnt_f[i] == 0 or _wrapped_gap(sol_f[i, :cnt_f[i]], s, sliding).min() > MATCH:
                lost.append(s)
    out = dict(robot=name, dof=robot.dof, poses=poses_n, solutions=int(cnt_d.sum()), float_solutions=int(cnt_f.sum()),
               lost=len(lost), poses_without=int(((cnt_f == 0) & (cnt_d > 0)).sum()),
               tool_error=float(tool.max()), rotation_error=float(rot.max()))
    if lost:
        sig = sigma_min(robot, np.array(lost))
        every = sigma_min(robot, sol_d[np.arange(sol_d.shape[1])[None, :] < cnt_d[:, None]])
        out["lost_sigma_max"] = float(sig.max())
        out["share_below"] = float((every <= sig.max()).mean())
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--poses", type=int, default=100_000, help="random configurations per robot (default 100000)")
    ap.add_argument("--robots", nargs="+", default=None, help="built-in robots (default: every closed-form one)")
    ap.add_argument("--json", metavar="FILE", help="also write the figures as JSON")
    args = ap.parse_args(argv)
    rows = []
    print(f"{'robot':16s} {'poses':>7s} {'solutions':>9s} {'lost':>5s} {'none':>5s} {'tool/size':>9s} "
          f"{'rotation':>9s} {'lost: sigma_min <=':>18s} {'(share of all)':>14s}")
    for name in args.robots or builtin_names():
        r = measure(name, args.poses)
        if r is None:
            continue
        rows.append(r)
        sig = f"{r['lost_sigma_max']:.2g}" if r["lost"] else "-"
        share = f"{100 * r['share_below']:.2g} %" if r["lost"] else "-"
        print(f"{name:16s} {r['poses']:7d} {r['solutions']:9d} {r['lost']:5d} {r['poses_without']:5d} "
              f"{r['tool_error']:9.2g} {r['rotation_error']:9.2g} {sig:>18s} {share:>14s}", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
