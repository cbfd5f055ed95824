#!/usr/bin/env python
"""Seven-joint arms with one joint locked: ikgen against EAIK, solutions and time per call.

For each robot (default Panda and iiwa14, both with joint 7 locked: ``ikgen.compile(r, "c")``
gives ``s.locked == (7,)``) and ``--poses`` seeded random configurations drawn uniformly inside
the joint limits, the pose of each through ikgen's FK is solved with joint 7 at the value it had:

1. ikgen (the generated C through ``CSolver.ik_batch``; the numba solver checked against it):
   the share of configurations recovered (the one the pose came from is among the solutions,
   every joint within 1e-6 rad, wrapped), the largest FK error of any returned solution (position
   in m, largest rotation-matrix entry difference), and the histogram of solution counts.
2. EAIK (``DhRobot(alpha, a, d, fixed_axes=[(6, q7)])``: the joint index is 0-based, the value is
   the joint angle in radians and is fixed when the robot is built, so there is one DhRobot per
   pose): the same figures over its exact solutions (``is_LS`` ones dropped), and the counts
   compared pose by pose with ikgen's, plus the poses where one has an exact solution the other
   lacks.
3. Time per call: ikgen's generated C from a C loop (cc -O2, median over passes of the mean ns
   per call), ikgen from Python (``CSolver.ik`` and the numba solver's ``ik``), EAIK from Python
   (``IK`` alone, and the ``DhRobot`` construction each new locked value needs), median µs over
   ``--calls`` calls, interleaved call by call so a slow spell of the machine hits all alike.

    python benchmarks/locked.py                   # Panda and iiwa14, 10000 poses each
    python benchmarks/locked.py --robot panda --poses 2000 --json

EAIK is fast enough (a few µs to build and a few to solve) that ``--peer-poses`` defaults to all
of ``--poses``; lower it to shorten a run.
"""

from __future__ import annotations

import argparse
import gc
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import time
from importlib import metadata
from pathlib import Path
from typing import Any, Callable

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

import ikgen  # noqa: E402
import report  # noqa: E402  (what the benchmark scripts print)
from peers import _cc, wrap  # noqa: E402

DEFAULT_ROBOTS = ("panda", "iiwa14")
RECOVER_TOL = 1e-6   # rad: the original configuration is among the solutions (every joint, wrapped)
MATCH_TOL = 1e-6     # rad: a solution of one solver is also one of the other's
EXACT_TOL = 1e-9     # m and rotation entries: a solution counts as exact below this FK error
EXAMPLES = 3         # differing poses kept per robot and kind

# The C loop: solves N poses (each with its locked value) PASSES times, one clock pair per pass,
# after a warm-up pass whose solution counts it writes out (checked against CSolver's).
C_DRIVER = r"""
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

int IK_FN(const double pose[16], const double locked[NLOCK], double solutions[MAXSOL][DOF]);

static double sols_[MAXSOL][DOF];
static volatile double sink_;

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double *read_doubles(const char *path, size_t n)
{
    double *p = malloc(n * sizeof(double));
    FILE *f = fopen(path, "rb");
    if (!p || !f || fread(p, sizeof(double), n, f) != n) {
        fprintf(stderr, "driver: cannot read %zu doubles from %s\n", n, path);
        exit(2);
    }
    fclose(f);
    return p;
}

int main(int argc, char **argv)
{
    if (argc != 6) {
        fprintf(stderr, "usage: %s poses.bin locked.bin N PASSES counts.bin\n", argv[0]);
        return 2;
    }
    const size_t n = (size_t)strtoul(argv[3], NULL, 10);
    const int passes = atoi(argv[4]);
    double *poses = read_doubles(argv[1], 16 * n);
    double *locked = read_doubles(argv[2], NLOCK * n);
    int *counts = malloc(n * sizeof(int));
    double *pass_ns = malloc((size_t)(passes > 0 ? passes : 1) * sizeof(double));
    if (!counts || !pass_ns || passes < 1 || n == 0) {
        fprintf(stderr, "driver: bad arguments or out of memory\n");
        return 2;
    }
    for (size_t i = 0; i < n; ++i) { /* warm-up: caches, branch predictors; keeps the counts */
        counts[i] = IK_FN(poses + 16 * i, locked + NLOCK * i, sols_);
        sink_ = sols_[0][0];
    }
    for (int p = 0; p < passes; ++p) {
        const double t0 = now_ns();
        for (size_t i = 0; i < n; ++i) {
            IK_FN(poses + 16 * i, locked + NLOCK * i, sols_);
            sink_ = sols_[0][0];
        }
        pass_ns[p] = (now_ns() - t0) / (double)n;
    }
    FILE *f = fopen(argv[5], "wb");
    if (!f || fwrite(counts, sizeof(int), n, f) != n) {
        fprintf(stderr, "driver: cannot write %s\n", argv[5]);
        return 2;
    }
    fclose(f);
    printf("pass_ns");
    for (int p = 0; p < passes; ++p) printf(" %.3f", pass_ns[p]);
    qsort(pass_ns, (size_t)passes, sizeof(double), cmp_double);
    printf("\nmedian_ns %.3f\n",
           passes % 2 ? pass_ns[passes / 2] : 0.5 * (pass_ns[passes / 2 - 1] + pass_ns[passes / 2]));
    return 0;
}
"""


# -- helpers -------------------------------------------------------------------------------------
def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def random_configurations(robot: Any, n: int, seed: int) -> np.ndarray:
    """n configurations (n, dof) uniform inside the joint limits (±pi for a joint without any)."""
    lim = [j.limits if j.limits is not None else (-math.pi, math.pi) for j in robot.joints]
    lo, hi = np.array([x[0] for x in lim]), np.array([x[1] for x in lim])
    return np.random.default_rng(seed).uniform(lo, hi, (n, robot.dof))


def fk_errors(robot: Any, sols: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    """Largest position error (m) and largest rotation-matrix entry error of sols against target."""
    if len(sols) == 0:
        return 0.0, 0.0
    t = robot.fk(sols).reshape(-1, 4, 4)
    pos = np.linalg.norm(t[:, :3, 3] - target[:3, 3], axis=1)
    rot = np.max(np.abs(t[:, :3, :3] - target[:3, :3]), axis=(1, 2))
    return float(pos.max()), float(rot.max())


def unmatched(a: np.ndarray, b: np.ndarray, tol: float = MATCH_TOL) -> np.ndarray:
    """The rows of a with no row of b within tol on every joint (wrapped)."""
    if len(a) == 0 or len(b) == 0:
        return a
    d = np.max(np.abs(wrap(a[:, None, :] - b[None, :, :])), axis=2)
    return a[np.min(d, axis=1) >= tol]


def duplicates(sols: np.ndarray, tol: float = MATCH_TOL) -> int:
    """How many rows of sols repeat an earlier row within tol (wrapped)."""
    n = 0
    for i in range(1, len(sols)):
        if np.min(np.max(np.abs(wrap(sols[:i] - sols[i])), axis=1)) < tol:
            n += 1
    return n


def stats_us(samples_ns: list[int]) -> dict:
    a = np.asarray(samples_ns, dtype=float) / 1000.0
    return {"n": int(a.size), "median_us": float(np.median(a)), "p90_us": float(np.percentile(a, 90)),
            "p99_us": float(np.percentile(a, 99))}


def histogram(counts: np.ndarray) -> dict[int, int]:
    vals, n = np.unique(np.asarray(counts, dtype=int), return_counts=True)
    return {int(v): int(k) for v, k in zip(vals, n)}


def fmt_hist(h: dict) -> str:
    return " ".join(f"{k}:{v}" for k, v in sorted(h.items(), key=lambda kv: int(kv[0])))


def fmt_q(q: np.ndarray) -> str:
    return "[" + ", ".join(f"{x:.4f}" for x in q) + "]"


# -- the solvers ---------------------------------------------------------------------------------
def eaik_robot(robot: Any, index: int, value: float):
    """EAIK's DhRobot of robot with joint index (0-based) locked at value (rad). An index outside
    0..dof-1 is not checked by EAIK 1.2.2: it raises MemoryError or corrupts the heap."""
    from eaik.IK_DH import DhRobot

    if not 0 <= index < robot.dof:
        raise ValueError(f"joint index {index} outside 0..{robot.dof - 1}")
    return DhRobot(robot.alpha, robot.a, robot.d, fixed_axes=[(index, float(value))])


def eaik_exact(res: Any, dof: int) -> np.ndarray:
    """EAIK's solutions without its least-squares (is_LS) ones, wrapped: (n, dof)."""
    q = np.asarray(res.Q, dtype=float).reshape(-1, dof)
    ls = np.asarray(res.is_LS, dtype=bool).reshape(-1)
    return wrap(q[~ls]) if len(q) else q


def check_eaik_input(robot: Any) -> str | None:
    """Why EAIK cannot be compared on robot as given here (None when it can)."""
    if _version("eaik") is None:
        return "eaik is not installed (pip install eaik==1.2.2)"
    if not (np.allclose(robot.base, np.eye(4)) and np.allclose(robot.tool, np.eye(4))):
        return "base or tool transform is not the identity (EAIK's DhRobot has neither)"
    if np.any(robot.offset != 0):
        return "nonzero theta offsets (EAIK's DhRobot has none)"
    return None


# -- the C loop ----------------------------------------------------------------------------------
def c_loop(robot: Any, solver: Any, poses: np.ndarray, locked: np.ndarray, passes: int, opt: list[str],
           work: Path) -> dict:
    """ikgen's generated C of robot timed from a C loop: {"median_ns", "pass_ns", "counts"}."""
    ikgen.generate(robot, "c", work)
    src = work / f"{robot.name}_ik.c"
    drv = work / "locked_driver.c"
    drv.write_text(C_DRIVER)
    exe = work / f"locked_driver_{robot.name}"
    defs = [f"-DIK_FN={robot.name}_ik", f"-DDOF={robot.dof}", f"-DMAXSOL={solver.max_solutions}",
            f"-DNLOCK={len(solver.locked)}"]
    # Separate translation units, so the driver cannot inline the solver into the loop.
    objs = []
    for s, flags in ((drv, defs), (src, [])):
        obj = work / (s.stem + ".o")
        cmd = [_cc(), *opt, "-std=c99", *flags, "-c", str(s), "-o", str(obj)]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"compiling failed ({' '.join(cmd)}):\n{r.stderr.strip()}")
        objs.append(str(obj))
    r = subprocess.run([_cc(), *opt, *objs, "-lm", "-o", str(exe)], capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"linking the C driver failed:\n{r.stderr.strip()}")
    pin, lin, cout = work / "poses.bin", work / "locked.bin", work / "counts.bin"
    np.ascontiguousarray(poses, dtype=np.float64).tofile(pin)
    np.ascontiguousarray(locked, dtype=np.float64).tofile(lin)
    r = subprocess.run([str(exe), str(pin), str(lin), str(len(poses)), str(passes), str(cout)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"the C driver failed: {r.stderr.strip()}")
    out = dict(line.split(" ", 1) for line in r.stdout.strip().splitlines())
    return {"median_ns": float(out["median_ns"]), "pass_ns": [float(x) for x in out["pass_ns"].split()],
            "counts": np.fromfile(cout, dtype=np.intc)}


# -- one robot -----------------------------------------------------------------------------------
def measure_robot(name: str, args: argparse.Namespace, work: Path) -> dict:
    robot = ikgen.load(name)
    c = ikgen.compile(robot, "c")
    if tuple(c.locked) != (robot.dof,):
        raise SystemExit(f"{name}: ikgen locks joints {c.locked}, this script compares joint {robot.dof} locked")
    lk = robot.dof - 1  # the locked joint, 0-based (its column in the solutions, EAIK's index)
    qs = random_configurations(robot, args.poses, args.seed)
    poses = robot.fk(qs)
    q7 = qs[:, lk].copy()
    res: dict[str, Any] = {"robot": name, "dof": robot.dof, "locked_joint": robot.dof, "poses": args.poses,
                           "seed": args.seed,
                           "dh": [(j.d, j.a, j.alpha, j.offset) for j in robot.joints]}

    # 1. ikgen: all poses in one batch (the same C as CSolver.ik), the numba solver checked against it
    sols, counts = c.ik_batch(poses, q7[:, None])
    ik_sols = [wrap(sols[i, :counts[i]]) for i in range(len(poses))]
    nb = ikgen.compile(robot, "numba")
    t0 = time.perf_counter()
    nb.warmup()
    res["numba_warmup_s"] = time.perf_counter() - t0
    nsols, ncounts = nb.ik_batch(poses, q7[:, None])
    same = bool(np.array_equal(ncounts, counts))
    diff = max((float(np.max(np.abs(wrap(nsols[i, :counts[i]] - sols[i, :counts[i]]))))
                for i in range(len(poses)) if counts[i]), default=0.0) if same else float("nan")
    res["numba_vs_c"] = {"counts_equal": same, "max_joint_difference": diff}
    res["ikgen"] = summarise(robot, qs, poses, ik_sols)

    # 2. EAIK: one DhRobot per pose, since the locked value is part of the robot
    why = check_eaik_input(robot)
    npeer = min(args.peer_poses if args.peer_poses is not None else args.poses, args.poses)
    res["peer_poses"] = npeer
    if why is None and args.no_eaik:
        why = "--no-eaik"
    if why is None:
        ea_sols, ea_ls_only, ea_ls = [], 0, 0
        for i in range(npeer):
            r = eaik_robot(robot, lk, q7[i]).IK(poses[i])
            s = eaik_exact(r, robot.dof)
            ea_sols.append(s)
            ea_ls += int(np.sum(np.asarray(r.is_LS, dtype=bool)))
            ea_ls_only += int(len(s) == 0 and len(np.asarray(r.Q)) > 0)
        e = eaik_robot(robot, lk, 0.0)
        res["eaik"] = summarise(robot, qs[:npeer], poses[:npeer], ea_sols)
        res["eaik"]["family"] = e.getKinematicFamily()
        res["eaik"]["poses_only_least_squares"] = ea_ls_only
        res["eaik"]["least_squares_dropped"] = ea_ls
        res["compare"] = compare_counts(robot, qs[:npeer], poses[:npeer], ik_sols[:npeer], ea_sols)
    else:
        res["eaik_skipped"] = why

    # 3. time per call
    ncalls = min(args.calls, args.poses)
    res["c_loop"] = c_loop(robot, c, poses, q7[:, None], args.c_passes, args.c_opt.split(), work)
    res["c_loop"]["counts_equal"] = bool(np.array_equal(res["c_loop"].pop("counts"), counts))
    res["python"] = time_python(robot, c, nb, poses[:ncalls], q7[:ncalls], lk, eaik=why is None)
    t = []
    for _ in range(5):
        t0 = time.perf_counter_ns()
        c.ik_batch(poses, q7[:, None])
        t.append((time.perf_counter_ns() - t0) / len(poses))
    res["python"]["ikgen-c-batch"] = {"n": len(t), "median_us": float(np.median(t)) / 1000.0}
    return res


def summarise(robot: Any, qs: np.ndarray, poses: np.ndarray, sols: list[np.ndarray]) -> dict:
    """Recovered share, largest FK errors, wrong and duplicate solutions, count histogram."""
    rec, pos, rot, wrong, dup = 0, 0.0, 0.0, 0, 0
    for q, T, s in zip(qs, poses, sols):
        if len(s) and np.min(np.max(np.abs(wrap(s - q)), axis=1)) < RECOVER_TOL:
            rec += 1
        if len(s):
            t = robot.fk(s).reshape(-1, 4, 4)
            p = np.linalg.norm(t[:, :3, 3] - T[:3, 3], axis=1)
            o = np.max(np.abs(t[:, :3, :3] - T[:3, :3]), axis=(1, 2))
            pos, rot = max(pos, float(p.max())), max(rot, float(o.max()))
            wrong += int(np.sum((p > 1e-6) | (o > 1e-6)))
            dup += duplicates(s)
    n = len(sols)
    return {"poses": n, "recovered": rec, "recovered_pct": 100.0 * rec / n if n else float("nan"),
            "max_pos_err_m": pos, "max_rot_err": rot, "wrong_solutions": wrong, "duplicate_solutions": dup,
            "solutions": int(sum(len(s) for s in sols)),
            "histogram": histogram([len(s) for s in sols])}


def compare_counts(robot: Any, qs: np.ndarray, poses: np.ndarray, ik: list[np.ndarray],
                   ea: list[np.ndarray]) -> dict:
    """ikgen's and EAIK's solutions pose by pose: counts equal / more / fewer, and the poses where
    one has an exact solution (FK error under EXACT_TOL) that the other lacks, with examples."""
    ci, ce = np.array([len(s) for s in ik]), np.array([len(s) for s in ea])
    out: dict[str, Any] = {"equal": int(np.sum(ci == ce)), "ikgen_more": int(np.sum(ci > ce)),
                           "ikgen_fewer": int(np.sum(ci < ce)), "eaik_extra_poses": 0, "ikgen_extra_poses": 0,
                           "examples": []}
    for i, (a, b) in enumerate(zip(ik, ea)):
        for key, mine, other in (("eaik_extra_poses", b, a), ("ikgen_extra_poses", a, b)):
            extra = [s for s in unmatched(mine, other) if max(fk_errors(robot, s[None], poses[i])) < EXACT_TOL]
            if extra:
                out[key] += 1
                if sum(e["kind"] == key for e in out["examples"]) < EXAMPLES:
                    out["examples"].append({"kind": key, "pose": i, "q": qs[i].tolist(), "ikgen_count": len(a),
                                            "eaik_count": len(b), "extra": [s.tolist() for s in extra]})
    return out


def time_python(robot: Any, c: Any, nb: Any, poses: np.ndarray, q7: np.ndarray, lk: int,
                eaik: bool) -> dict:
    """Median µs per call from Python, interleaved call by call (the order rotating): CSolver.ik,
    the numba solver's ik, EAIK's DhRobot construction and its IK on a robot built beforehand."""
    prebuilt = [eaik_robot(robot, lk, v) for v in q7] if eaik else []
    clock = time.perf_counter_ns
    steps: list[tuple[str, Callable[[int], Any]]] = [
        ("ikgen-c", lambda i: c.ik(poses[i], q7[i])),
        ("ikgen-numba", lambda i: nb.ik(poses[i], q7[i])),
    ]
    if eaik:
        steps += [("eaik-construct", lambda i: eaik_robot(robot, lk, q7[i])),
                  ("eaik-ik", lambda i: prebuilt[i].IK(poses[i]))]
    samples: dict[str, list[int]] = {k: [] for k, _ in steps}
    for i in range(min(200, len(poses))):  # warm-up
        for _, f in steps:
            f(i)
    gc.collect()
    gc.disable()
    try:
        for i in range(len(poses)):
            for j in range(len(steps)):
                key, f = steps[(i + j) % len(steps)]
                t0 = clock()
                f(i)
                samples[key].append(clock() - t0)
    finally:
        gc.enable()
    out = {k: stats_us(v) for k, v in samples.items()}
    if eaik:  # what a caller pays per new locked value: a fresh robot, then IK
        both = np.asarray(samples["eaik-construct"]) + np.asarray(samples["eaik-ik"])
        out["eaik-construct+ik"] = stats_us(both.tolist())
    return out


# -- report --------------------------------------------------------------------------------------
def tables(results: list[dict], args: argparse.Namespace) -> list[dict]:
    acc_rows, cmp_rows, t_rows, acc_notes, cmp_notes = [], [], [], [], []
    ev = _version("eaik")
    for r in results:
        for key, label in (("ikgen", "ikgen C"), ("eaik", f"EAIK {ev}")):
            if key not in r:
                continue
            a = r[key]
            acc_rows.append([r["robot"], label, a["poses"], f"{a['recovered_pct']:.2f}",
                             f"{a['max_pos_err_m']:.1e}", f"{a['max_rot_err']:.1e}", a["wrong_solutions"],
                             a["duplicate_solutions"], fmt_hist(a["histogram"])])
        nv = r["numba_vs_c"]
        agree = "gives the same counts as the C one" if nv["counts_equal"] else "DIFFERS from the C one in counts"
        acc_notes.append(f"{r['robot']}: numba solver {agree}"
                         f" (largest joint difference {nv['max_joint_difference']:.1e} rad); C loop counts "
                         f"{'equal' if r['c_loop']['counts_equal'] else 'DIFFER from'} ik_batch's")
        if "eaik" in r:
            acc_notes.append(f"{r['robot']}: EAIK family {r['eaik']['family']}; least-squares answers dropped: "
                             f"{r['eaik']['least_squares_dropped']}, poses with nothing else: "
                             f"{r['eaik']['poses_only_least_squares']}")
            m = r["compare"]
            cmp_rows.append([r["robot"], r["peer_poses"], m["equal"], m["ikgen_more"], m["ikgen_fewer"],
                             m["eaik_extra_poses"], m["ikgen_extra_poses"]])
            for e in m["examples"]:
                who = "EAIK" if e["kind"] == "eaik_extra_poses" else "ikgen"
                cmp_notes.append(f"{r['robot']} pose {e['pose']}: q = {fmt_q(np.array(e['q']))}: ikgen "
                                 f"{e['ikgen_count']}, EAIK {e['eaik_count']}; only {who}: "
                                 + "; ".join(fmt_q(np.array(x)) for x in e["extra"][:2]))
        else:
            acc_notes.append(f"{r['robot']}: EAIK skipped: {r['eaik_skipped']}")
        p = r["python"]
        cl = r["c_loop"]
        t_rows.append([r["robot"], "ikgen C", "C loop (cc " + args.c_opt + ")", f"{cl['median_ns']:.0f} ns",
                       f"{min(cl['pass_ns']):.0f} ns", f"{r['poses']} × {args.c_passes} passes"])
        labels = {"ikgen-c": ("ikgen C", "Python: CSolver.ik(T, q7)"),
                  "ikgen-numba": ("ikgen numba", "Python: NumbaSolver.ik(T, q7)"),
                  "ikgen-c-batch": ("ikgen C", "Python: ik_batch, per pose"),
                  "eaik-ik": ("EAIK", "Python: IK(T), robot prebuilt"),
                  "eaik-construct": ("EAIK", "Python: DhRobot(.., fixed_axes)"),
                  "eaik-construct+ik": ("EAIK", "Python: construct + IK")}
        for k, (who, how) in labels.items():
            if k in p:
                s = p[k]
                t_rows.append([r["robot"], who, how, f"{s['median_us']:.2f} µs",
                               f"{s['p90_us']:.2f} µs" if "p90_us" in s else "",
                               f"{s['n']} calls" if k != "ikgen-c-batch" else f"{s['n']} × {r['poses']} poses"])
    npeer = {r["peer_poses"] for r in results}
    cmp_notes.insert(0, f"EAIK solved {', '.join(map(str, sorted(npeer)))} of the poses (--peer-poses; default: "
                        "all of --poses, since it takes a few µs per pose)")
    return [
        {"title": f"Locked joint 7: solutions on {args.poses} random configurations inside the limits "
                  f"(seed {args.seed})",
         "columns": ["robot", "solver", "poses", "recovered [%]", "max pos err [m]", "max rot err",
                     "wrong", "dups", "solutions:poses"],
         "text_columns": 2, "rows": acc_rows,
         "notes": [f"recovered: the original configuration among the solutions, every joint within "
                   f"{RECOVER_TOL:g} rad (wrapped); errors: largest over every returned solution (ikgen's "
                   "FK), rotation as the largest matrix-entry difference; wrong: FK error above 1e-6; "
                   f"dups: solutions repeating another within {MATCH_TOL:g} rad; EAIK's is_LS answers "
                   "dropped"] + acc_notes},
        {"title": "ikgen against EAIK, pose by pose",
         "columns": ["robot", "poses", "equal counts", "ikgen more", "ikgen fewer", "EAIK has extra",
                     "ikgen has extra"],
         "rows": cmp_rows,
         "notes": [f"'has extra': poses where that solver has an exact solution (FK error < {EXACT_TOL:g}) "
                   f"the other lacks (no solution within {MATCH_TOL:g} rad)"] + cmp_notes},
        {"title": "Time per call (median; p90 / fastest pass)",
         "columns": ["robot", "solver", "how", "median", "p90 / min", "samples"],
         "text_columns": 3, "rows": t_rows,
         "notes": ["C loop: one clock pair per pass over all poses, median of the passes' mean ns per call",
                   "Python calls interleaved call by call; EAIK's locked value is fixed when its DhRobot is "
                   "built, so a new value costs construct + IK"]},
    ]


# --singular: configurations with one joint at a singular value (0, ±90°), then moved off it
SINGULAR_VALUES = (0.0, math.pi / 2, -math.pi / 2)
SINGULAR_OFFSETS = (0.0, 1e-9, 1e-6)


def singular(args: argparse.Namespace) -> dict:
    """For each robot and each of joints 1-6 at 0 or ±90° (inside its limits), ``--singular-poses``
    random configurations with that joint there, then moved 1e-9 and 1e-6 rad: configurations
    recovered and wrong solutions (FK error above 1e-6), ikgen against EAIK. Only the rows where a
    solver misses a configuration or returns a wrong solution are kept."""
    rows = []
    skipped = set()
    for name in args.robot or DEFAULT_ROBOTS:
        robot = ikgen.load(name)
        eaik_why = "--no-eaik" if args.no_eaik else check_eaik_input(robot)
        if eaik_why:
            skipped.add(eaik_why)
        solver = ikgen.compile(robot, "c")
        (lk,) = solver.locked
        base = random_configurations(robot, args.singular_poses, 5)
        for j in range(robot.dof):
            if j + 1 == lk:
                continue
            for v in SINGULAR_VALUES:
                lim = robot.joints[j].limits
                if lim is not None and not lim[0] <= v <= lim[1]:
                    continue
                for eps in SINGULAR_OFFSETS:
                    q = base.copy()
                    q[:, j] = v + eps
                    poses = robot.fk(q)
                    ik = [solver.ik(t, x[lk - 1]) for t, x in zip(poses, q)]
                    mine = summarise(robot, q, poses, ik)
                    theirs = None
                    if eaik_why is None:
                        theirs = summarise(robot, q, poses, [eaik_exact(eaik_robot(robot, lk - 1, x[lk - 1]).IK(t),
                                                                         robot.dof) for t, x in zip(poses, q)])
                    n = len(q)
                    if (mine["recovered"] < n or mine["wrong_solutions"]
                            or (theirs and (theirs["recovered"] < n or theirs["wrong_solutions"]))):
                        rows.append([name, f"q{j + 1} = {math.degrees(v):g}° + {eps:g}", n,
                                     mine["recovered"], theirs["recovered"] if theirs else "",
                                     mine["wrong_solutions"], theirs["wrong_solutions"] if theirs else "",
                                     f"{mine['max_pos_err_m']:.1e}"])
    return {"title": f"Near singular configurations: {args.singular_poses} random configurations per row, "
                     "one joint at a singular value and moved off it",
            "columns": ["robot", "configurations", "poses", "recovered ikgen", "recovered EAIK", "wrong ikgen",
                        "wrong EAIK", "max FK err ikgen [m]"],
            "text_columns": 2, "rows": rows,
            "notes": [f"recovered: within {RECOVER_TOL:g} rad; wrong: FK error above 1e-6; rows where both "
                      "recover every configuration and return nothing wrong are left out"
                      + "".join(f"; EAIK skipped: {why}" for why in sorted(skipped))]}


def environment() -> dict:
    return {"ikgen": ikgen.__version__, "eaik": _version("eaik"), "numba": _version("numba"),
            "numpy": _version("numpy"), "python": platform.python_version(), "cores": os.cpu_count(),
            "platform": platform.platform(), "cc": _cc()}


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description="ikgen against EAIK on 7-joint arms with joint 7 locked "
                                            "(see the module docstring).")
    p.add_argument("--robot", action="append", metavar="NAME",
                   help=f"robot (repeatable; default {' '.join(DEFAULT_ROBOTS)})")
    p.add_argument("--poses", type=int, default=10000, help="random configurations per robot (default 10000)")
    p.add_argument("--peer-poses", type=int, default=None,
                   help="of those, how many EAIK solves (default all)")
    p.add_argument("--seed", type=int, default=0, help="seed of the random configurations (default 0)")
    p.add_argument("--calls", type=int, default=2000, help="calls timed from Python per solver (default 2000)")
    p.add_argument("--c-passes", type=int, default=7, help="timed passes of the C loop (default 7)")
    p.add_argument("--c-opt", default="-O2", metavar="FLAGS", help="optimisation flags of the C loop (default -O2)")
    p.add_argument("--no-eaik", action="store_true", help="ikgen only")
    p.add_argument("--work", metavar="DIR", help="keep the generated C and the driver in DIR")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.add_argument("--singular", action="store_true",
                   help="instead: configurations near singular ones (each joint at 0 or ±90°, then moved off)")
    p.add_argument("--singular-poses", type=int, default=300, help="configurations per --singular row (default 300)")
    args = p.parse_args(argv)
    if args.singular:
        t0 = time.perf_counter()
        table = singular(args)
        if args.json:
            print(json.dumps({"environment": environment(), "args": vars(args), "singular": table}, indent=2,
                             ensure_ascii=False))
        else:
            report.print_table(table)
            print(f"({time.perf_counter() - t0:.0f} s)")
        return 0
    if args.poses < 1 or args.calls < 1 or args.c_passes < 1:
        p.error("--poses, --calls and --c-passes must be positive")

    t0 = time.perf_counter()
    results = []
    with tempfile.TemporaryDirectory(prefix="ikgen-locked-") as tmp:
        for name in args.robot or DEFAULT_ROBOTS:
            work = Path(args.work) / name if args.work else Path(tmp) / name
            work.mkdir(parents=True, exist_ok=True)
            results.append(measure_robot(name, args, work))
    elapsed = time.perf_counter() - t0
    if args.json:
        print(json.dumps({"environment": environment(), "args": vars(args), "seconds": elapsed,
                          "robots": results, "tables": tables(results, args)}, indent=2, ensure_ascii=False))
    else:
        for t in tables(results, args):
            report.print_table(t)
        print(f"({elapsed:.0f} s; ikgen {ikgen.__version__}, EAIK {_version('eaik')}, "
              f"numba {_version('numba')}, Python {platform.python_version()})")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BrokenPipeError:  # e.g. `python benchmarks/locked.py | head`
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(1)
