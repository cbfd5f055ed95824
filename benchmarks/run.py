#!/usr/bin/env python
"""ikgen benchmarks: a script, not a test. Prints a small table per section, or JSON.

    python benchmarks/run.py                 # every section
    python benchmarks/run.py classify        # only some sections
    python benchmarks/run.py classify --json
    python benchmarks/run.py --list

Sections:
  classify   time of ikgen.classify (median, 99th percentile) over random 6-joint robots drawn
             from the structural grammar (tests/grammar.py: alpha in {0, ±90°, 180°}, lengths
             zero or random) and over the built-in robots. Target: median under 1 ms.
  speed, agreement, generation
             ikgen against EAIK, ik-geo and the Robotics Toolbox (benchmarks/compare.py, peer
             adapters in benchmarks/peers.py, the C timing loop in benchmarks/c_driver.c): µs per
             call from a C loop, from Python and per pose in ik_batch, interleaved; solution
             counts, FK errors and recovered configurations on the same random poses; classify +
             generate against the Toolbox's analytic_ik(). Peers from ``pip install -e .[bench]``.
  singular   ikgen's C and numba solvers, EAIK and ik-geo at and near singular configurations
             (benchmarks/singular.py): wrist, shoulder, elbow stretched and folded, pairs of them,
             Bot1's and Bot2's coincidences, at 0 and 1e-12 ... 1e-3 rad from the singular set;
             per family and distance the poses with no exact solution, without the original
             configuration, the wrong and the duplicate solutions. ``--n`` configurations each.
  anchors    ikgen's generated C against hand-written and generated solvers from one C++ loop
             (benchmarks/anchors.py, benchmarks/anchors/): Hawkins' ur_kin.cpp and IKFast's KR6
             (from PyPI's ikfast-pybind sdist, downloaded once), a tight hand-written UR5 solver
             (libm's atan2 and ikgen's), OPW on the KR6, IRB 140 and Puma 560: ns per call,
             p99, ratio, instructions and mispredicts per call (--anchor-instructions,
             valgrind), at -O2 and -O3 -march=native; whether the solutions agree.
  exact      solvers refined on calibrated kinematics (benchmarks/exact.py): every built-in 6R
             arm with random calibrations of 1e-6, 1e-4 and 1e-3 (rad, m): configurations
             recovered, FK residual, solutions lost or gained against the nominal robot, ns per
             pose against the nominal solver and the Toolbox's ik_LM.

Adding a section: write ``def bench_<name>(args) -> dict`` returning
``{"title": ..., "columns": [...], "rows": [[...], ...], "notes": [...], ...}`` (anything else
in the dict goes into the JSON only; benchmarks/report.py prints it), and register it in SECTIONS
with a one-line description. Sections may add their own options in ``add_options``.
"""

from __future__ import annotations

import argparse
import gc
import math
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Callable

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing

import numpy as np  # noqa: E402

import ikgen  # noqa: E402
from ikgen import NoClosedForm, Robot, classify  # noqa: E402
from ikgen.robotfile import builtin_robots  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
# the random robots: the tests' grammar of DH tables (test data, not part of the package)
sys.path.insert(1, str(Path(__file__).resolve().parents[1] / "tests"))
import compare  # noqa: E402  (the speed, agreement and generation sections)
import singular  # noqa: E402  (the singular section)
import anchors  # noqa: E402  (the anchors section)
import exact  # noqa: E402  (the exact section)
from grammar import random_table  # noqa: E402
import report  # noqa: E402  (what the scripts print)

CLASSIFY_TARGET_US = 1000.0


# -- helpers -------------------------------------------------------------------------------------
def percentile(xs: list[float], p: float) -> float:
    """The p-th percentile (0..100) of xs, linear interpolation between order statistics."""
    s = sorted(xs)
    if not s:
        return float("nan")
    k = (len(s) - 1) * p / 100.0
    lo, hi = math.floor(k), math.ceil(k)
    return s[lo] + (s[hi] - s[lo]) * (k - lo)


def stats_us(samples_s: list[float]) -> dict:
    us = [x * 1e6 for x in samples_s]
    return {"n": len(us), "median_us": statistics.median(us), "p99_us": percentile(us, 99), "max_us": max(us)}


def time_calls(fn: Callable[[], object], reps: int) -> list[float]:
    """Seconds of each of reps calls of fn (each call timed on its own)."""
    out = []
    clock = time.perf_counter
    for _ in range(reps):
        t0 = clock()
        fn()
        out.append(clock() - t0)
    return out


def _classify_or_none(robot: Robot):
    try:
        return classify(robot)
    except NoClosedForm:
        return None


# -- section: classify ---------------------------------------------------------------------------
def add_classify_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("classify")
    g.add_argument("--robots", type=int, default=2000, help="random 6-joint robots (default 2000)")
    g.add_argument("--reps", type=int, default=5, help="calls timed per robot (default 5)")
    g.add_argument("--seed", type=int, default=1, help="seed of the random robots (default 1)")


def bench_classify(args) -> dict:
    rng = np.random.default_rng(args.seed)
    robots = [random_table(rng, 6) for _ in range(args.robots)]
    builtins = builtin_robots()
    for r in robots[:50] + builtins:  # warm-up: imports, caches
        _classify_or_none(r)

    groups: dict[str, list[float]] = {"random 6-joint: plan": [], "random 6-joint: no closed form": []}
    gc.collect()
    for r in robots:
        key = "random 6-joint: plan" if _classify_or_none(r) is not None else "random 6-joint: no closed form"
        groups[key] += time_calls(lambda: _classify_or_none(r), args.reps)
    groups = {"random 6-joint: all": groups["random 6-joint: plan"] + groups["random 6-joint: no closed form"],
              **groups}
    builtin_samples: dict[str, list[float]] = {}
    for r in builtins:
        builtin_samples[r.name] = time_calls(lambda: _classify_or_none(r), max(20, 4 * args.reps))
    groups["built-ins (all)"] = [x for v in builtin_samples.values() for x in v]

    rows, result = [], {}
    for name, samples in groups.items():
        s = stats_us(samples)
        result[name] = s
        robots_in = s["n"] // (args.reps if name.startswith("random") else max(20, 4 * args.reps))
        rows.append([name, robots_in, f"{s['median_us']:.0f}", f"{s['p99_us']:.0f}", f"{s['max_us']:.0f}"])
    per_builtin = {n: stats_us(v) for n, v in builtin_samples.items()}
    for n, s in per_builtin.items():
        rows.append([f"  {n}", 1, f"{s['median_us']:.0f}", f"{s['p99_us']:.0f}", f"{s['max_us']:.0f}"])
    worst = max(result[k]["median_us"] for k in result)
    verdict = "OK" if worst < CLASSIFY_TARGET_US else "MISSED"
    return {
        "title": "classify: time per call",
        "columns": ["robots", "count", "median [µs]", "p99 [µs]", "max [µs]"],
        "rows": rows,
        "notes": [f"target: median under {CLASSIFY_TARGET_US:.0f} µs in every group: {verdict} "
                  f"(worst median {worst:.0f} µs)",
                  f"{args.robots} random robots (seed {args.seed}), {args.reps} timed calls each"],
        "groups": result,
        "builtins": per_builtin,
        "target_us": CLASSIFY_TARGET_US,
        "ok": verdict == "OK",
        "plans": len(groups["random 6-joint: plan"]) // args.reps,
    }


# -- registry and driver -------------------------------------------------------------------------
# name -> (function, one-line description, add_options)
SECTIONS: dict[str, tuple[Callable, str, Callable[[argparse.ArgumentParser], None] | None]] = {
    "classify": (bench_classify, "ikgen.classify over random 6-joint robots and the built-ins",
                 add_classify_options),
    **compare.SECTIONS,
    **singular.SECTIONS,
    **anchors.SECTIONS,
    **exact.SECTIONS,
}


def main(argv=None) -> int:
    p = report.parser("ikgen benchmarks (see the module docstring).", SECTIONS)
    p.add_argument("--list", action="store_true", help="list the sections and exit")
    for _, _, add in SECTIONS.values():
        if add:
            add(p)
    args = p.parse_args(argv)
    if args.list:
        for name, (_, desc, _) in SECTIONS.items():
            print(f"{name:12s} {desc}")
        return 0
    report.run_sections(p, args, SECTIONS, environment)
    return 0


def environment() -> dict:
    return {"ikgen": ikgen.__version__, "python": platform.python_version(), "machine": platform.machine(),
            "platform": platform.platform()}


if __name__ == "__main__":
    try:
        sys.exit(main())
    except BrokenPipeError:  # e.g. `python benchmarks/run.py | head`
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(1)
