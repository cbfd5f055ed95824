#!/usr/bin/env python
"""ikgen against the other IK libraries: speed, agreement of the solutions, generation time.

The three sections are sections of benchmarks/run.py (``python benchmarks/run.py speed agreement
generation`` takes the same options); this file also runs them alone:

    python benchmarks/compare.py                      # speed, agreement, generation; 6 robots
    python benchmarks/compare.py --robot ur5 --json   # one robot, JSON for machines
    python benchmarks/compare.py --no-toolbox         # skip the Toolbox (its derivation takes minutes)
    python benchmarks/compare.py --toolbox-cached     # reuse the Toolbox's derived sources
    python benchmarks/compare.py --markdown run.json  # a --json run as the README's tables

Sections (each also a section of benchmarks/run.py):
  speed       median and 99th percentile µs per call, and the ratio to ikgen, of
              - ikgen's generated C and the Toolbox's generated C called from a C loop (c_driver.c,
                cc -O2, each call timed with clock_gettime);
              - one call from Python of ikgen's numba and C (ctypes) solvers, EAIK, ik-geo, the
                Toolbox's generated Python and its generated C through ctypes;
              - ik_batch per pose (numba and C, one thread and parallel=True over all cores) over
                --batch-poses poses, and EAIK's IK_batched on one thread, in chunks of --batch-chunk
                poses.
              Everything is interleaved: small blocks of poses go to each solver in turn (the order
              alternating), so a slow spell of this noisy machine hits every solver alike.
  agreement   on the same --poses random poses (random configurations, seeded, through ikgen's
              FK): the distribution of distinct solution counts, the max position and orientation
              error of the solutions (by FK), the fraction of poses whose original configuration
              is among them, and every pose where a peer's solutions differ from ikgen's (a few
              printed: counts, configurations one has and the other has not, whether those are
              exact solutions).
  generation  ikgen's classify + generate (C and Python, in a fresh process) against the
              Toolbox's DHRobot.analytic_ik() derivation.

The peers come from ``pip install -e .[bench]``; a peer that is not installed, or cannot take a
robot, is skipped with a note saying why. See benchmarks/peers.py for how each takes the DH table.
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
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

import ikgen  # noqa: E402
import peers  # noqa: E402
from peers import Solver, Unavailable, wrap  # noqa: E402
import report  # noqa: E402  (what the scripts print)

DEFAULT_ROBOTS = ("ur5", "puma560", "puma560_paper", "kingkong", "bot1", "bot2")
MATCH_TOL = 1e-5        # rad: two solutions are the same configuration (max joint difference)
EXACT_TOL = 1e-9        # a solution is exact when its FK error is below this (m and rad)
TARGET_C_US = 0.5       # generated C from a C loop, UR5 and Puma
TARGET_BATCH_US = 1.0   # ik_batch per pose
TARGET_GEN_S = 1.0      # classify + generate
TARGET_RATIO = 10.0     # C loop vs EAIK from Python and vs the Toolbox's C from C
C_TARGET_ROBOTS = ("ur5", "puma560", "puma560_paper")


# -- options -------------------------------------------------------------------------------------
def add_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("speed, agreement, generation (ikgen against the other IK libraries)")
    g.add_argument("--robot", action="append", metavar="NAME",
                   help=f"robot to compare (repeatable; default {' '.join(DEFAULT_ROBOTS)})")
    g.add_argument("--poses", type=int, default=10000, help="random poses timed and compared (default 10000)")
    g.add_argument("--pose-seed", type=int, default=0, help="seed of the random configurations (default 0)")
    g.add_argument("--batch-poses", type=int, default=100000, help="poses for ik_batch (default 100000)")
    g.add_argument("--batch-chunk", type=int, default=1000, help="poses per timed ik_batch call (default 1000)")
    g.add_argument("--block", type=int, default=20, help="poses per solver turn, Python calls (default 20)")
    g.add_argument("--c-passes", type=int, default=5, help="passes over the poses in the C loop (default 5)")
    g.add_argument("--c-block", type=int, default=100, help="poses per solver turn in the C loop (default 100)")
    g.add_argument("--c-opt", default="-O2", metavar="FLAGS",
                   help="optimisation flags of the C loop, e.g. '-O3 -march=native' (default -O2)")
    g.add_argument("--no-peers", action="store_true", help="ikgen only: no EAIK, ik-geo or Toolbox")
    g.add_argument("--no-toolbox", action="store_true",
                   help="skip the Robotics Toolbox (its analytic_ik() derivation takes 5-40 s per robot)")
    g.add_argument("--toolbox-cached", action="store_true",
                   help="reuse the Toolbox's derived sources from $IKGEN_CACHE/bench (generation time "
                        "then as recorded when derived)")
    g.add_argument("--show-diffs", type=int, default=3, help="differing poses printed per peer (default 3)")
    g.add_argument("--work", metavar="DIR", help="keep the generated sources and the C driver in DIR")


def _robots(args) -> list[str]:
    return list(args.robot or DEFAULT_ROBOTS)


# -- statistics ----------------------------------------------------------------------------------
def _stats(samples_us: np.ndarray) -> dict:
    a = np.asarray(samples_us, dtype=float)
    return {"n": int(a.size), "median_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99)),
            "mean_us": float(a.mean())}


def _distinct(sols: np.ndarray, tol: float = MATCH_TOL) -> np.ndarray:
    out: list[np.ndarray] = []
    for s in sols:
        if not any(np.max(np.abs(wrap(s - o))) < tol for o in out):
            out.append(s)
    return np.array(out).reshape(-1, sols.shape[1] if sols.ndim == 2 else 6)


def _unmatched(a: np.ndarray, b: np.ndarray, tol: float = MATCH_TOL) -> np.ndarray:
    """The rows of a with no row of b within tol (wrapped)."""
    if len(a) == 0 or len(b) == 0:
        return a
    d = np.max(np.abs(wrap(a[:, None, :] - b[None, :, :])), axis=2)
    return a[np.min(d, axis=1) >= tol]


def _fk_errors(robot, sols: np.ndarray, target: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Position (m) and orientation (rad) error of each solution's FK against target."""
    if len(sols) == 0:
        return np.zeros(0), np.zeros(0)
    t = robot.fk(sols)
    pos = np.linalg.norm(t[:, :3, 3] - target[:3, 3], axis=1)
    fro = np.linalg.norm(t[:, :3, :3] - target[:3, :3], axis=(1, 2))
    ori = 2.0 * np.arcsin(np.minimum(1.0, fro / (2.0 * math.sqrt(2.0))))
    return pos, ori


# -- timing --------------------------------------------------------------------------------------
def _time_python_calls(solvers: list[Solver], inputs: dict[str, list], n: int, block: int):
    """Interleaved: blocks of `block` poses, each solver in turn (order rotating). Returns the call
    times in µs and the raw results, per solver key."""
    times = {s.key: np.empty(n) for s in solvers}
    raw: dict[str, list] = {s.key: [None] * n for s in solvers}
    clock = time.perf_counter_ns
    for s in solvers:  # warm-up: JIT, caches
        for i in range(min(n, 50)):
            s.call(inputs[s.key][i])
    gc.collect()
    gc.disable()
    try:
        for bi, b0 in enumerate(range(0, n, block)):
            b1 = min(b0 + block, n)
            k = bi % len(solvers)
            for s in solvers[k:] + solvers[:k]:
                f, xs, ts, rs = s.call, inputs[s.key], times[s.key], raw[s.key]
                for i in range(b0, b1):
                    x = xs[i]
                    t0 = clock()
                    r = f(x)
                    t1 = clock()
                    ts[i] = t1 - t0
                    rs[i] = r
    finally:
        gc.enable()
    pairs = []
    for _ in range(1001):
        t0 = clock()
        t1 = clock()
        pairs.append(t1 - t0)
    clock_ns = float(np.median(pairs))
    return {k: v / 1000.0 for k, v in times.items()}, raw, clock_ns


def _time_batches(batchers: dict[str, Any], poses: np.ndarray, chunk: int) -> dict[str, np.ndarray]:
    """Interleaved ik_batch calls of `chunk` poses: µs per pose of every call, per batcher."""
    n = len(poses)
    chunks = [np.ascontiguousarray(poses[i:i + chunk]) for i in range(0, n, chunk)]
    out: dict[str, list[float]] = {k: [] for k in batchers}
    keys = list(batchers)
    for k in keys:  # warm-up
        batchers[k](chunks[0])
    gc.collect()
    gc.disable()
    try:
        for ci, c in enumerate(chunks):
            j = ci % len(keys)
            for k in keys[j:] + keys[:j]:
                t0 = time.perf_counter_ns()
                batchers[k](c)
                out[k].append((time.perf_counter_ns() - t0) / 1000.0 / len(c))
    finally:
        gc.enable()
    return {k: np.array(v) for k, v in out.items()}


# -- generation ----------------------------------------------------------------------------------
_GEN_CODE = r"""
import json, statistics, sys, time
import ikgen
r = ikgen.load(sys.argv[1])
t0 = time.perf_counter()
g = ikgen.generate(r, "all", sys.argv[2])
t1 = time.perf_counter()
cl = []
for _ in range(5):
    a = time.perf_counter(); ikgen.classify(r); cl.append(time.perf_counter() - a)
a = time.perf_counter(); ikgen.generate(r, "all"); warm = time.perf_counter() - a
print(json.dumps({"generate_s": t1 - t0, "classify_s": statistics.median(cl), "generate_warm_s": warm,
                  "files": [str(p) for p in g.paths]}))
"""


def ikgen_generation(name: str, out: Path) -> dict:
    """ikgen.generate(robot, "all") timed in a fresh process (sympy's caches cold), the files in out."""
    r = subprocess.run([sys.executable, "-c", _GEN_CODE, name, str(out)], capture_output=True, text=True,
                       cwd=str(Path(__file__).resolve().parents[1]))
    if r.returncode != 0:
        raise RuntimeError(f"ikgen generate {name} failed: {r.stderr.strip()[-500:]}")
    return json.loads(r.stdout.strip().splitlines()[-1])


# -- one robot -----------------------------------------------------------------------------------
def measure_robot(name: str, args, work: Path) -> dict:
    robot = ikgen.load(name)
    res: dict[str, Any] = {"robot": name, "dof": robot.dof, "notes": [], "skipped": {}}
    rdir = work / name
    rdir.mkdir(parents=True, exist_ok=True)
    # generation
    gen = ikgen_generation(name, rdir / "ikgen")
    res["generation"] = {"ikgen": gen}
    ikgen_c = rdir / "ikgen" / f"{name}_ik.c"

    derived = None
    if not args.no_peers and not args.no_toolbox:
        try:
            derived = peers.toolbox_derive(robot, use_cache=args.toolbox_cached)
            res["generation"]["toolbox"] = {"seconds": derived.seconds, "method": derived.method,
                                            "cached": derived.cached, "when": derived.when}
        except Unavailable as e:
            res["skipped"]["toolbox"] = str(e)
            if e.seconds is not None:
                res["generation"]["toolbox"] = {"seconds": e.seconds, "refused": str(e),
                                                "cached": args.toolbox_cached, "method": "refused", "when": ""}

    # poses
    n_max = max(args.poses, args.batch_poses)
    rng = np.random.default_rng(args.pose_seed)
    q_all = rng.uniform(-math.pi, math.pi, (n_max, robot.dof))
    poses_all = robot.fk(q_all)
    q0, poses = q_all[:args.poses], np.ascontiguousarray(poses_all[:args.poses])
    pose_list = [np.ascontiguousarray(p) for p in poses]

    # solvers
    compiled = peers.ikgen_solvers(robot)
    solvers = peers.ikgen_python_solvers(compiled)
    eaik = None
    toolbox_lib = None
    if not args.no_peers:
        for make in (peers.eaik_solver, peers.ikgeo_solver):
            try:
                s = make(robot)
                solvers.append(s)
                res["notes"] += s.notes
                if s.key == "eaik":
                    eaik = s
            except Unavailable as e:
                res["skipped"][make.__name__.replace("_solver", "")] = str(e)
        if derived is not None:
            try:
                toolbox_lib = peers.toolbox_c_library(derived, robot, rdir)
            except Unavailable as e:
                res["skipped"]["toolbox-c"] = str(e)
            solvers += peers.toolbox_solvers(robot, derived, toolbox_lib)
    inputs = {s.key: [s.prepare(T) for T in pose_list] for s in solvers}

    # one call from Python, interleaved
    call_us, raw, py_clock_ns = _time_python_calls(solvers, inputs, args.poses, args.block)
    res["python_clock_ns"] = py_clock_ns
    timing: dict[str, dict] = {}
    for s in solvers:
        timing[s.key] = {"label": s.label, "how": s.how, **_stats(call_us[s.key])}

    # ik_batch, interleaved
    nb, cs = compiled["numba"], compiled["c"]
    batchers: dict[str, Any] = {"ikgen-numba-batch": nb.ik_batch, "ikgen-c-batch": cs.ik_batch,
                                "ikgen-numba-batch-par": lambda p: nb.ik_batch(p, parallel=True),
                                "ikgen-c-batch-par": lambda p: cs.ik_batch(p, parallel=True)}
    if eaik is not None:
        batchers["eaik-batch"] = peers.eaik_batch(eaik)
    bposes = np.ascontiguousarray(poses_all[:args.batch_poses])
    b_us = _time_batches(batchers, bposes, args.batch_chunk)
    labels = {"ikgen-numba-batch": ("ikgen numba", "ik_batch, per pose"),
              "ikgen-c-batch": ("ikgen C (ctypes)", "ik_batch, per pose"),
              "ikgen-numba-batch-par": ("ikgen numba", f"ik_batch(parallel=True), {os.cpu_count()} cores, per pose"),
              "ikgen-c-batch-par": ("ikgen C (ctypes)", f"ik_batch(parallel=True), {os.cpu_count()} cores, per pose"),
              "eaik-batch": (eaik.label if eaik else "EAIK", "IK_batched(1 thread), per pose")}
    for k, v in b_us.items():
        timing[k] = {"label": labels[k][0], "how": labels[k][1], **_stats(v),
                     "poses": len(bposes), "chunk": args.batch_chunk}
    _, nb_counts = nb.ik_batch(bposes)
    _, c_counts = cs.ik_batch(bposes)
    res["batch_counts_agree"] = bool(np.array_equal(nb_counts, c_counts))

    # the C loop, interleaved
    tb_c_src = (rdir / f"{name}_rtb.c") if toolbox_lib is not None else None
    exe = peers.build_c_driver(robot, ikgen_c, tb_c_src, rdir, args.c_opt.split())
    nsolv = 2 if tb_c_src is not None else 1
    drv = peers.run_c_driver(exe, poses, args.c_passes, args.c_block, rdir, nsolv)
    res["c_clock_ns"] = drv["clock_ns"]
    c_labels = ["ikgen C"]
    if nsolv == 2:
        c_labels.append(next(s.label for s in solvers if s.key == "toolbox-c").replace(" (ctypes)", ""))
    for j, (key, label) in enumerate(zip(("ikgen-c-loop", "toolbox-c-loop"), c_labels)):
        timing[key] = {"label": label, "how": "C loop, clock_gettime per call", **_stats(drv["times_ns"][j] / 1000.0)}
        timing[key + "-blocks"] = {"label": label, "how": f"C loop, per call in blocks of {args.c_block}",
                                   **_stats(drv["block_ns"][j] / 1000.0)}
    res["timing"] = timing

    # agreement, from the timed calls' own results
    sols = {s.key: [s.convert(r) for r in raw[s.key]] for s in solvers}
    ref = [_distinct(x) for x in sols["ikgen-numba"]]
    ref_counts = np.array([len(x) for x in ref])
    drv_ik_counts = drv["counts"][0]
    res["c_loop_counts_agree"] = bool(np.array_equal(drv_ik_counts, np.array([len(x) for x in sols["ikgen-c"]])))
    agreement = {}
    for s in solvers:
        agreement[s.key] = _agreement(robot, s, sols[s.key], ref, ref_counts, q0, poses, args.show_diffs)
    if nsolv == 2:
        agreement["toolbox-c"]["c_loop_counts_agree"] = bool(np.array_equal(
            drv["counts"][1], np.array([len(x) for x in sols["toolbox-c"]])))
    res["agreement"] = agreement
    return res


def _agreement(robot, s: Solver, sols: list[np.ndarray], ref: list[np.ndarray], ref_counts: np.ndarray,
               q0: np.ndarray, poses: np.ndarray, show: int) -> dict:
    n = len(sols)
    raw_counts = np.array([len(x) for x in sols])
    dist = [_distinct(x) for x in sols]
    counts = np.array([len(x) for x in dist])
    allsol = [x for x in sols if len(x)]
    idx = np.concatenate([np.full(len(x), i) for i, x in enumerate(sols) if len(x)]) if allsol else np.zeros(0, int)
    if allsol:
        flat = np.concatenate(allsol)
        t = robot.fk(flat)
        pos = np.linalg.norm(t[:, :3, 3] - poses[idx, :3, 3], axis=1)
        fro = np.linalg.norm(t[:, :3, :3] - poses[idx, :3, :3], axis=(1, 2))
        ori = 2.0 * np.arcsin(np.minimum(1.0, fro / (2.0 * math.sqrt(2.0))))
    else:
        pos = ori = np.zeros(0)
    recovered = sum(1 for x, q in zip(dist, q0) if len(x) and np.min(np.max(np.abs(wrap(x - q)), axis=1)) < MATCH_TOL)
    differ = []
    n_missing_ikgen = n_missing_peer = 0
    for i in range(n):
        extra = _unmatched(dist[i], ref[i])   # the peer has, ikgen has not
        lack = _unmatched(ref[i], dist[i])    # ikgen has, the peer has not
        if counts[i] != ref_counts[i] or len(extra) or len(lack):
            n_missing_ikgen += len(extra)
            n_missing_peer += len(lack)
            e_pos, e_ori = _fk_errors(robot, extra, poses[i])
            differ.append({"pose_index": i, "q_original": q0[i].tolist(), "pose": poses[i].tolist(),
                           "ikgen_count": int(ref_counts[i]), "count": int(counts[i]),
                           "peer_only": extra.tolist(),
                           "peer_only_exact": [bool(a < EXACT_TOL and b < EXACT_TOL) for a, b in zip(e_pos, e_ori)],
                           "peer_only_fk_error": [[float(a), float(b)] for a, b in zip(e_pos, e_ori)],
                           "ikgen_only": lack.tolist()})
    hist = {int(k): int(v) for k, v in zip(*np.unique(counts, return_counts=True))}
    return {
        "label": s.label, "poses": n, "counts": hist,
        "duplicates": int((raw_counts - counts).sum()),
        "max_pos_err": float(pos.max()) if len(pos) else 0.0,
        "max_ori_err": float(ori.max()) if len(ori) else 0.0,
        "recovered": recovered / n if n else float("nan"),
        "poses_differing": len(differ),
        "poses_count_differs": int(np.sum(counts != ref_counts)),
        "solutions_ikgen_lacks": n_missing_ikgen,
        "solutions_ikgen_lacks_exact": int(sum(sum(d["peer_only_exact"]) for d in differ)),
        "solutions_peer_lacks": n_missing_peer,
        # the poses where the peer has solutions ikgen has not come first
        "differing": sorted(differ, key=lambda d: not d["peer_only"])[:max(show, 0)],
        "differing_all_indices": [d["pose_index"] for d in differ],
    }


# -- all robots, once per run ---------------------------------------------------------------------
_RUNS: dict[tuple, dict] = {}


def measure(args) -> dict:
    key = tuple(sorted((k, str(v)) for k, v in vars(args).items()))
    if key in _RUNS:
        return _RUNS[key]
    results: dict[str, Any] = {"robots": {}, "environment": environment()}
    tmp = None
    if args.work:
        work = Path(args.work)
        work.mkdir(parents=True, exist_ok=True)
    else:
        tmp = tempfile.TemporaryDirectory(prefix="ikgen-bench-")
        work = Path(tmp.name)
    try:
        for name in _robots(args):
            print(f"[compare] {name} ...", file=sys.stderr, flush=True)
            t0 = time.perf_counter()
            results["robots"][name] = measure_robot(name, args, work)
            print(f"[compare] {name} done in {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    finally:
        if tmp is not None:
            tmp.cleanup()
    _RUNS[key] = results
    return results


def environment() -> dict:
    model = ""
    try:
        for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
            if line.startswith("Model name:"):
                model = line.split(":", 1)[1].strip()
    except OSError:
        pass
    import os

    return {"ikgen": ikgen.__version__, "python": platform.python_version(), "cpu": model,
            "cores": os.cpu_count(), "platform": platform.platform(),
            "peers": {d: peers._version(d) for d in ("eaik", "ik-geo", "roboticstoolbox-python")},
            "numba": peers._version("numba"), "numpy": peers._version("numpy")}


# -- sections ------------------------------------------------------------------------------------
SPEED_ORDER = [("C loop", ["ikgen-c-loop", "toolbox-c-loop"]),
               ("C loop, blocks", ["ikgen-c-loop-blocks", "toolbox-c-loop-blocks"]),
               ("Python call", ["ikgen-numba", "ikgen-c", "eaik", "ik-geo", "toolbox-c", "toolbox-py"]),
               ("batch", ["ikgen-numba-batch", "ikgen-c-batch", "ikgen-numba-batch-par", "ikgen-c-batch-par",
                          "eaik-batch"])]


def _fmt_us(x: float) -> str:
    return f"{x:.3f}" if x < 1 else f"{x:.2f}" if x < 100 else f"{x:.0f}"


def bench_speed(args) -> dict:
    res = measure(args)
    rows, notes, out = [], [], {}
    for name, r in res["robots"].items():
        t = r["timing"]
        out[name] = t
        c_ref = t["ikgen-c-loop"]["median_us"]
        for group, keys in SPEED_ORDER:
            ref = t[keys[0]]["median_us"]
            for k in keys:
                if k not in t:
                    continue
                x = t[k]
                ratio = x["median_us"] / ref
                rows.append([name, x["label"], x["how"], _fmt_us(x["median_us"]), _fmt_us(x["p99_us"]),
                             "1" if k == keys[0] else f"{ratio:.1f}", f"{x['median_us'] / c_ref:.1f}"])
        notes += _speed_targets(name, r)
        for peer, why in r["skipped"].items():
            notes.append(f"{name}: {peer} skipped: {why}")
    first = next(iter(res["robots"].values()), None)
    if first:
        notes.append(f"cost of one clock pair: {first['c_clock_ns']:.0f} ns in C (clock_gettime), "
                     f"{first['python_clock_ns']:.0f} ns in Python (perf_counter_ns); included in the per-call figures; "
                     f"'blocks': each block of calls timed by one clock pair, median and p99 over the blocks")
    notes.append(f"{args.poses} random poses (seed {args.pose_seed}); C loop ({args.c_opt}): {args.c_passes} passes, "
                 f"blocks of {args.c_block}; Python calls: blocks of {args.block}; ik_batch: "
                 f"{args.batch_poses} poses in calls of {args.batch_chunk}")
    return {"title": "speed: µs per call (per pose for ik_batch), interleaved",
            "columns": ["robot", "solver", "called", "median µs", "p99 µs", "÷ ikgen same way", "÷ ikgen C loop"],
            "rows": rows, "notes": notes, "text_columns": 3, "timing": out, "environment": res["environment"]}


def _speed_targets(name: str, r: dict) -> list[str]:
    t, out = r["timing"], []
    c = t["ikgen-c-loop"]["median_us"]
    parts = []
    if name in C_TARGET_ROBOTS:
        parts.append(f"C loop {c:.3f} µs < {TARGET_C_US} µs: {'OK' if c < TARGET_C_US else 'MISSED'}")
    for k, what in (("eaik", "EAIK from Python"), ("toolbox-c-loop", "Toolbox C from C")):
        if k in t:
            ratio = t[k]["median_us"] / c
            parts.append(f"{what} / ikgen C loop = {ratio:.0f}x: {'OK' if ratio >= TARGET_RATIO else 'MISSED'}")
    b = t["ikgen-numba-batch"]["median_us"]
    parts.append(f"ik_batch {b:.3f} µs/pose: {'OK' if b < TARGET_BATCH_US else 'MISSED'}")
    if "eaik" in t:
        a, e = t["ikgen-numba"]["median_us"], t["eaik"]["median_us"]
        parts.append(f"one ik call {a:.2f} vs EAIK {e:.2f} µs: {'OK' if a < e else 'MISSED'}")
    out.append(f"{name} targets: " + "; ".join(parts))
    return out


def _hist(h: dict) -> str:
    return " ".join(f"{k}:{v}" for k, v in sorted(h.items(), key=lambda kv: int(kv[0])))


def bench_agreement(args) -> dict:
    res = measure(args)
    rows, notes, out = [], [], {}
    for name, r in res["robots"].items():
        a = r["agreement"]
        out[name] = a
        for k, x in a.items():
            rows.append([name, x["label"], _hist(x["counts"]), f"{x['max_pos_err']:.1e}", f"{x['max_ori_err']:.1e}",
                         f"{100 * x['recovered']:.2f} %", x["poses_differing"] if k != "ikgen-numba" else "-",
                         f"{x['solutions_ikgen_lacks']}/{x['solutions_peer_lacks']}" if k != "ikgen-numba" else "-"])
        if not r["c_loop_counts_agree"] or not r["batch_counts_agree"]:
            notes.append(f"{name}: ikgen's counts differ between the C loop, ctypes and ik_batch!")
        for k, x in a.items():
            if k == "ikgen-numba" or not x["poses_differing"]:
                continue
            lacks_exact = x["solutions_ikgen_lacks_exact"]
            notes.append(f"{name} / {x['label']}: {x['poses_differing']} poses differ "
                         f"({x['poses_count_differs']} in count); {x['solutions_ikgen_lacks']} of its solutions "
                         f"not in ikgen's ({lacks_exact} of them exact, FK error < {EXACT_TOL:g}), "
                         f"{x['solutions_peer_lacks']} of ikgen's not in its")
            for d in x["differing"]:
                notes.append(f"    pose {d['pose_index']}: ikgen {d['ikgen_count']}, peer {d['count']}; q = "
                             + np.array2string(np.array(d["q_original"]), precision=6, separator=", ",
                                               max_line_width=200))
                for q, (ep, eo), ex in zip(d["peer_only"], d["peer_only_fk_error"], d["peer_only_exact"]):
                    notes.append(f"      only the peer: {np.round(q, 6).tolist()} (FK error {ep:.1e} m, {eo:.1e} rad"
                                 f"{', exact' if ex else ''})")
                for q in d["ikgen_only"]:
                    notes.append(f"      only ikgen:    {np.round(q, 6).tolist()}")
        if "eaik" in a:
            x = a["eaik"]
            ok = x["poses_differing"] == 0
            notes.append(f"{name} target: same solutions as EAIK on all {x['poses']} poses: "
                         f"{'OK' if ok else 'MISSED (%d poses differ)' % x['poses_differing']}")
    notes.append(f"counts: distinct solutions (joint difference < {MATCH_TOL:g} rad) : poses; "
                 f"differ: poses whose solutions differ from ikgen's; solutions a/b: a of the peer's not "
                 f"in ikgen's, b of ikgen's not in the peer's")
    return {"title": f"agreement on {args.poses} random poses (seed {args.pose_seed})",
            "columns": ["robot", "solver", "distinct solutions (count:poses)", "max pos err m", "max ori err rad",
                        "original recovered", "differ", "solutions a/b"],
            "rows": rows, "notes": notes, "text_columns": 3, "agreement": out}


def bench_generation(args) -> dict:
    res = measure(args)
    rows, notes, out = [], [], {}
    for name, r in res["robots"].items():
        g = r["generation"]
        out[name] = g
        ik = g["ikgen"]
        tb = g.get("toolbox")
        if tb:
            t_tb = f"{tb['seconds']:.1f}" + (" (refused)" if "refused" in tb else "") + (" (cached)" if tb["cached"] else "")
            ratio = "-" if "refused" in tb else f"{tb['seconds'] / ik['generate_s']:.0f}"
        else:
            t_tb = ratio = "-"
        rows.append([name, f"{1000 * ik['classify_s']:.1f}", f"{ik['generate_s']:.2f}", f"{ik['generate_warm_s']:.2f}",
                     t_tb, ratio])
        ok = ik["generate_s"] < TARGET_GEN_S
        notes.append(f"{name}: generation {ik['generate_s']:.2f} s < {TARGET_GEN_S:g} s: {'OK' if ok else 'MISSED'}"
                     + (f"; Toolbox: {tb['method']}" + (f", derived {tb['when']}" if tb["cached"] and tb["when"] else "")
                        if tb else ""))
    notes.append("ikgen: generate(robot, 'all') (classify, lower, C and Python) in a fresh process; "
                 "warm: again in the same process. Toolbox: DHRobot.analytic_ik()")
    return {"title": "generation time",
            "columns": ["robot", "ikgen classify ms", "ikgen classify+generate s", "warm s", "Toolbox analytic_ik s",
                        "ratio"],
            "rows": rows, "notes": notes, "generation": out}


SECTIONS = {
    "speed": (bench_speed, "ikgen vs EAIK, ik-geo, the Toolbox: µs per call, interleaved (C loop, Python, batch)",
              add_options),
    "agreement": (bench_agreement, "solution counts, FK errors, recovered configurations vs the peers", None),
    "generation": (bench_generation, "ikgen classify + generate vs the Toolbox's analytic_ik()", None),
}


# -- markdown for the README -------------------------------------------------------------------------
MD_ROWS = [("ikgen-c-loop", "ikgen C, from a C loop"), ("toolbox-c-loop", "Toolbox generated C, from a C loop"),
           ("ikgen-numba", "ikgen numba `ik`, from Python"), ("ikgen-c", "ikgen C via ctypes `ik`, from Python"),
           ("eaik", "EAIK `IK`, from Python"), ("ik-geo", "ik-geo `get_ik`, from Python"),
           ("toolbox-c", "Toolbox generated C via ctypes, from Python"),
           ("toolbox-py", "Toolbox generated Python, from Python"),
           ("ikgen-numba-batch", "ikgen numba `ik_batch`, per pose"), ("ikgen-c-batch", "ikgen C `ik_batch`, per pose"),
           ("ikgen-numba-batch-par", "ikgen numba `ik_batch(parallel=True)`, all cores, per pose"),
           ("ikgen-c-batch-par", "ikgen C `ik_batch(parallel=True)`, all cores, per pose"),
           ("eaik-batch", "EAIK `IK_batched` (1 thread), per pose")]
MD_REF = {"ikgen-c-loop": "ikgen-c-loop", "toolbox-c-loop": "ikgen-c-loop", "ikgen-numba-batch": "ikgen-numba-batch",
          "ikgen-c-batch": "ikgen-numba-batch", "ikgen-numba-batch-par": "ikgen-numba-batch",
          "ikgen-c-batch-par": "ikgen-numba-batch", "eaik-batch": "ikgen-numba-batch"}


def markdown(sections: dict) -> str:
    """The speed, agreement and generation results (run.py's or this file's --json) as markdown."""
    out = []
    sp = sections.get("speed", {}).get("timing", {})
    if sp:
        robots = list(sp)
        out.append("| median µs per call (×: ÷ ikgen the same way) | " + " | ".join(robots) + " |")
        out.append("|---|" + "---:|" * len(robots))
        for key, label in MD_ROWS:
            if not any(key in sp[r] for r in robots):
                continue
            cells = []
            for r in robots:
                t = sp[r]
                if key not in t:
                    cells.append("–")
                    continue
                ref = t[MD_REF.get(key, "ikgen-numba")]["median_us"]
                m = t[key]["median_us"]
                cells.append(_fmt_us(m) + ("" if key.startswith("ikgen-") and key in (
                    "ikgen-c-loop", "ikgen-numba", "ikgen-numba-batch") else f" ({m / ref:.1f}×)"))
            out.append(f"| {label} | " + " | ".join(cells) + " |")
        out.append("")
        out.append("| p99 µs per call | " + " | ".join(robots) + " |")
        out.append("|---|" + "---:|" * len(robots))
        for key, label in MD_ROWS[:2] + MD_ROWS[2:3] + MD_ROWS[4:5]:
            if any(key in sp[r] for r in robots):
                out.append(f"| {label} | " + " | ".join(_fmt_us(sp[r][key]["p99_us"]) if key in sp[r] else "–"
                                                       for r in robots) + " |")
        out.append("")
    ag = sections.get("agreement", {}).get("agreement", {})
    if ag:
        out.append("| robot | solver | distinct solutions (count:poses) | max position / orientation error "
                   "| original recovered | poses differing from ikgen |")
        out.append("|---|---|---|---|---:|---:|")
        for r, a in ag.items():
            for k, x in a.items():
                if k == "ikgen-c":
                    continue
                diff = "–" if k == "ikgen-numba" else str(x["poses_differing"])
                out.append(f"| {r} | {x['label']} | {_hist(x['counts'])} | {x['max_pos_err']:.0e} m / "
                           f"{x['max_ori_err']:.0e} rad | {100 * x['recovered']:.2f} % | {diff} |")
        out.append("")
    gen = sections.get("generation", {}).get("generation", {})
    if gen:
        out.append("| robot | ikgen classify + generate (fresh process) | Toolbox `analytic_ik()` |")
        out.append("|---|---:|---:|")
        for r, g in gen.items():
            tb = g.get("toolbox")
            tbs = "–" if not tb else (f"{tb['seconds']:.0f} s, refused" if "refused" in tb else f"{tb['seconds']:.1f} s")
            out.append(f"| {r} | {g['ikgen']['generate_s']:.2f} s | {tbs} |")
        out.append("")
    return "\n".join(out)


# -- standalone driver ------------------------------------------------------------------------------
def main(argv=None) -> int:
    p = report.parser("ikgen against the other IK libraries (see the module docstring).", SECTIONS)
    p.add_argument("--markdown", metavar="JSON", help="print the results of an earlier --json run (this "
                   "file's or run.py's) as the README's markdown tables, and exit")
    add_options(p)
    args = p.parse_args(argv)
    if args.markdown:
        print(markdown(json.loads(Path(args.markdown).read_text())["sections"]))
        return 0
    report.run_sections(p, args, SECTIONS, environment)
    return 0


if __name__ == "__main__":
    sys.exit(main())
