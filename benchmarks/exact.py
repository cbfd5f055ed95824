"""The ``exact`` section of benchmarks/run.py: solvers refined on calibrated kinematics.

For every built-in arm with six joints and a closed form, and for each deviation level (1e-6,
1e-4 and 1e-3: radians on every theta offset and alpha, and 1 µm, 0.1 mm and 1 mm on every d
and a, uniform and seeded), a random calibration is drawn and its solver generated; N random
configurations go through the calibrated FK (``Robot.fk``, numpy) to poses that the generated
C solver (``ik_batch``) solves. Per robot and level:

- recovered: configurations among their pose's solutions (every joint within 1e-9 rad), of all
  and of those away from singular ones (the smallest singular value of the exact Jacobian, its
  rotation rows times the robot's size, at least ``AWAY`` times the size);
- residual: the largest FK error (position in m, rotation in rad) of any returned solution
  against the calibrated FK;
- lost / gained: poses with fewer / more solutions than the nominal robot gives at the same
  configuration's nominal pose, and how many of those are near singular;
- time: ns per pose of ``ik_batch`` (a C loop) for the refined and the nominal solver, and the
  ratio; the Toolbox's ``ik_LM`` (one solution, from one seed) from Python when installed.

A second table takes the real URDFs that are installed (example-robot-data, rtb-data,
airo-models: the list of tests/test_urdf.py) with pinocchio (``pip install pin``) as the
independent FK: verdict, whether the solver is refined, solutions per pose, the largest
residual of a solution under pinocchio's FK of the URDF, configurations recovered.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
import ikgen  # noqa: E402
from ikgen import Calibration, NoClosedForm  # noqa: E402
from ikgen.robotfile import builtin_robots  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from _oracle import sigma_min  # noqa: E402  (the tests' measure of how near singular a configuration is)

LEVELS = ((1e-6, 1e-6), (1e-4, 1e-4), (1e-3, 1e-3))  # (rad, m)
SAME = 1e-9  # rad: the configuration is among the solutions
AWAY = 1e-2  # smallest singular value / size: away from singular configurations


def calibrated(robot: ikgen.Robot, rad: float, m: float, rng: np.random.Generator) -> ikgen.Robot:
    n = robot.dof
    cal = Calibration(n, delta_theta=rng.uniform(-rad, rad, n), delta_alpha=rng.uniform(-rad, rad, n),
                      delta_d=rng.uniform(-m, m, n), delta_a=rng.uniform(-m, m, n))
    return robot.replace(calibration=cal)


def residuals(robot: ikgen.Robot, sols: np.ndarray, poses: np.ndarray) -> tuple[float, float]:
    if not len(sols):
        return 0.0, 0.0
    t = robot.fk(sols)
    pos = float(np.linalg.norm(t[:, :3, 3] - poses[:, :3, 3], axis=1).max())
    s = np.einsum("nik,njk->nij", t[:, :3, :3], poses[:, :3, :3])
    rot = float(np.linalg.norm(np.stack([s[:, 2, 1] - s[:, 1, 2], s[:, 0, 2] - s[:, 2, 0],
                                         s[:, 1, 0] - s[:, 0, 1]], axis=1), axis=1).max() / 2)
    return pos, rot


def per_pose_ns(solver, poses: np.ndarray, reps: int = 5) -> float:
    out = []
    for _ in range(reps):
        t0 = time.perf_counter()
        solver.ik_batch(poses)
        out.append((time.perf_counter() - t0) / len(poses) * 1e9)
    return statistics.median(out)


def toolbox_ik_lm(robot: ikgen.Robot, poses: np.ndarray, q0: np.ndarray):
    """ns per call and solutions found by the Toolbox's ik_LM on the exact model's DH rows (the
    calibrated table), one seed each; None without the Toolbox."""
    try:
        import roboticstoolbox as rtb
        from spatialmath import SE3
    except ImportError:
        return None
    c = robot.calibration
    links = [rtb.RevoluteDH(d=j.d + c.delta_d[k], a=j.a + c.delta_a[k], alpha=j.alpha + c.delta_alpha[k],
                            offset=j.offset + c.delta_theta[k]) for k, j in enumerate(robot.joints)]
    bot = rtb.DHRobot(links, base=SE3(robot.base, check=False), tool=SE3(robot.tool, check=False))
    found, ts = 0, []
    for p, q in zip(poses, q0):
        t0 = time.perf_counter()
        sol = bot.ik_LM(p, q0=q)
        ts.append(time.perf_counter() - t0)
        found += bool(sol.success)
    return statistics.median(ts) * 1e9, found


def add_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("exact")
    g.add_argument("--exact-n", type=int, default=10000, help="configurations per robot and level (default 10000)")
    g.add_argument("--exact-robots", nargs="*", default=None, help="built-in robots (default: every 6-joint arm)")


def bench_exact(args) -> dict:
    rng = np.random.default_rng(18)
    robots = [r for r in builtin_robots() if r.dof == 6 and not any(j.prismatic for j in r.joints)]
    if args.exact_robots:
        robots = [r for r in robots if r.name in args.exact_robots]
    rows, data = [], []
    for r in robots:
        try:
            ikgen.classify(r)
        except NoClosedForm:
            continue
        nominal = ikgen.compile(r, "c")
        for rad, m in LEVELS:
            rc = calibrated(r, rad, m, rng)
            solver = ikgen.compile(rc, "c")
            q = rng.uniform(-math.pi, math.pi, (args.exact_n, 6))
            poses = rc.fk(q)
            sols, counts = solver.ik_batch(poses)
            nsols, ncounts = nominal.ik_batch(r.fk(q))
            near = sigma_min(rc, q) < AWAY
            found = np.zeros(len(q), bool)
            worst = [0.0, 0.0]
            for i in range(len(q)):
                s = sols[i, :counts[i]]
                if len(s):
                    d = np.abs((s - q[i] + math.pi) % (2 * math.pi) - math.pi).max(axis=1)
                    found[i] = d.min() < SAME
                    pr = residuals(rc, s, np.broadcast_to(poses[i], (len(s), 4, 4)))
                    worst = [max(worst[0], pr[0]), max(worst[1], pr[1])]
            lost, gained = counts < ncounts, counts > ncounts
            t_ref, t_nom = per_pose_ns(solver, poses), per_pose_ns(nominal, r.fk(q))
            lm = toolbox_ik_lm(rc, poses[:200], q[:200] + rng.uniform(-0.3, 0.3, (200, 6))) if rad == 1e-3 else None
            away = ~near
            rec = {"robot": r.name, "level_rad": rad, "level_m": m, "n": len(q), "near": int(near.sum()),
                   "recovered": int(found.sum()), "recovered_away": int(found[away].sum()), "away": int(away.sum()),
                   "residual_m": worst[0], "residual_rad": worst[1], "lost": int(lost.sum()),
                   "lost_near": int((lost & near).sum()), "gained": int(gained.sum()),
                   "gained_near": int((gained & near).sum()), "ns_refined": t_ref, "ns_nominal": t_nom,
                   "toolbox_lm": lm}
            data.append(rec)
            rows.append([r.name, f"{rad:g}", f"{100 * found.mean():.2f}",
                         f"{100 * found[away].mean():.3f}" if away.any() else "-",
                         f"{worst[0]:.1e}", f"{worst[1]:.1e}", f"{lost.sum()} ({(lost & near).sum()})",
                         f"{gained.sum()} ({(gained & near).sum()})", f"{t_ref:.0f}", f"{t_ref / t_nom:.2f}",
                         "-" if lm is None else f"{lm[0] / 1e3:.0f} µs, {lm[1]}/200"])
    real = real_urdfs(min(args.exact_n, 500))
    return {
        "title": "exact: solvers refined on calibrated kinematics (C, ik_batch)",
        **({"then": real} if real else {}),
        "columns": ["robot", "level", "recovered %", "away %", "residual m", "residual rad", "lost (near)",
                    "gained (near)", "ns/pose", "× nominal", "Toolbox ik_LM"],
        "rows": rows,
        "text_columns": 2,
        "notes": [f"{args.exact_n} configurations per robot and level; level: rad on every theta and alpha, "
                  "and as many metres on every d and a",
                  f"away: configurations whose exact Jacobian's smallest singular value is at least {AWAY:g} of the "
                  "size; near: the others",
                  "lost / gained: poses with fewer / more solutions than the nominal robot at the same configuration",
                  "Toolbox ik_LM: median per call from Python, solutions found of 200 (seeded within 0.3 rad)"],
        "results": data,
    }


def real_urdfs(n: int) -> dict | None:
    """The second table (module docstring); None without pinocchio."""
    try:
        import pinocchio as pin
    except ImportError:
        return None
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
    from _urdf import pinocchio_fk  # noqa: E402
    from test_urdf import REAL  # noqa: E402  (the URDFs the tests know, and where they are installed)

    from ikgen.robot import urdf

    rows = []
    for package, find, base, tip, _, outcome in REAL:
        path = find()
        if path is None or not isinstance(outcome, int):
            continue
        robot = urdf.load(path, base, tip)
        fk = pinocchio_fk(pin, path, urdf.read(path).chain(base, tip))

        plan = ikgen.classify(robot)
        solver = ikgen.compile(robot, "c")
        q = np.random.default_rng(5).uniform(-math.pi, math.pi, (n, robot.dof))
        worst, found, count = 0.0, 0, 0
        for x in q:
            pose = fk(x)
            sols = solver.ik(pose)
            count += len(sols)
            for s in sols:
                worst = max(worst, float(np.abs(fk(s) - pose).max()))
            found += bool(len(sols)) and np.abs((sols - x + math.pi) % (2 * math.pi) - math.pi).max(axis=1).min() < SAME
        dev = plan.deviation
        rows.append([f"{package}: {path.name}", f"{plan.max_solutions} max", "yes" if plan.refined else "no",
                     "-" if dev is None else f"{dev.position:.1e} m, {dev.rotation:.1e} rad",
                     f"{count / n:.2f}", f"{worst:.1e}", f"{found}/{n}"])
    return {"title": "exact: real URDFs, solved on their own kinematics (pinocchio's FK as the oracle)",
            "columns": ["URDF", "plan", "refined", "table vs URDF", "solutions/pose", "residual", "recovered"],
            "rows": rows, "notes": [f"{n} random configurations each (any angle); residual: largest entry of "
                                    "pinocchio's FK of a solution minus the target"]}


SECTIONS = {"exact": (bench_exact, "solvers refined on calibrated kinematics: recovery, residual, speed", add_options)}
