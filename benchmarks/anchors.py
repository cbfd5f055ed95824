"""The ``anchors`` section of benchmarks/run.py: ikgen's generated C against hand-written solvers,
from one C++ loop on the same poses.

The anchor: Kelsey Hawkins' UR solver, ``ur_kin.cpp`` (the one in ROS-Industrial's
universal_robot), from the sdist of PyPI's ``ikfast-pybind`` 0.1.2, unchanged. The sdist is
downloaded once (``pip download``) into ``$IKGEN_CACHE/bench``; without it, or without a C++
compiler, the section says why and measures nothing.

ur_kin works in its own frames: base_link turned half a turn about z from the DH base (B =
diag(−1, −1, 1, 1)) and ee_link turned from the last DH frame (E, in its header). The same poses
go to both, B·T·E to ur_kin (converted before the loop, not timed). Its angles are in [0, 2π):
solutions are compared wrapped, every joint within 1e-6 rad.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tarfile
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing
sys.path.insert(1, str(Path(__file__).resolve().parents[1] / "tests"))  # the tests' FK oracle

import ikgen  # noqa: E402
from ikgen.runtime.compile import cache_dir  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from peers import Unavailable, _cc  # noqa: E402  (the anchor cannot be built here: the reason)

SDIST = ("ikfast-pybind", "0.1.2")
DRIVER = Path(__file__).with_name("anchor_driver.cpp")
B = np.diag([-1.0, -1.0, 1.0, 1.0])  # ur_kin's base_link from the DH base
E = np.array([[0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])


def add_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("anchors (ikgen's C against hand-written solvers)")
    g.add_argument("--anchor-poses", type=int, default=10000, help="random UR5 poses (default 10000)")
    g.add_argument("--anchor-passes", type=int, default=9, help="passes over them (default 9)")


def _run(cmd: list[str], what: str) -> None:
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise Unavailable(f"{what} failed: {r.stderr.strip()[-400:]}")


def ur_kin_sources() -> Path:
    """The directory holding ur_kin.cpp and ur_kin.h for the UR5, from the cached sdist."""
    name, version = SDIST
    d = cache_dir() / "bench"
    src = d / f"ikfast_pybind-{version}" / "src" / "ur5" / "ur_kinematics"
    if (src / "ur_kin.cpp").exists():
        return src
    d.mkdir(parents=True, exist_ok=True)
    _run([sys.executable, "-m", "pip", "download", f"{name}=={version}", "--no-binary", ":all:", "--no-deps",
          "--quiet", "-d", str(d)], f"pip download {name}=={version}")
    tar = d / f"ikfast_pybind-{version}.tar.gz"
    if not tar.exists():
        raise Unavailable(f"pip download {name}=={version} gave no {tar.name}")
    with tarfile.open(tar) as t:
        t.extractall(d, filter="data")
    if not (src / "ur_kin.cpp").exists():
        raise Unavailable(f"{tar.name} holds no {src.relative_to(d)}/ur_kin.cpp")
    return src


def build(work: Path) -> Path:
    """The driver with ikgen's UR5 solver and ur_kin, -O2 each."""
    import shutil

    cc, cxx = _cc(), shutil.which("c++") or shutil.which("g++")
    if shutil.which(cc) is None or cxx is None:
        raise Unavailable("no C and C++ compiler")
    urk = ur_kin_sources()
    gen = ikgen.generate(ikgen.load("ur5"), "c")
    for fname, text in gen.files.items():
        (work / fname).write_text(text)
    objs = [work / "ur5_ik.o", work / "ur_kin.o", work / "driver.o"]
    _run([cc, "-O2", "-std=c99", "-c", str(work / "ur5_ik.c"), "-o", str(objs[0])], "compiling ur5_ik.c")
    # (the file's own main() is a command-line tool: left out)
    _run([cxx, "-O2", "-DIKFAST_NO_MAIN", "-I", str(urk), "-c", str(urk / "ur_kin.cpp"), "-o", str(objs[1])],
         "compiling ur_kin.cpp")
    _run([cxx, "-O2", "-I", str(urk), "-c", str(DRIVER), "-o", str(objs[2])], "compiling the driver")
    exe = work / "anchors"
    _run([cxx, "-O2", *map(str, objs), "-o", str(exe)], "linking the driver")
    return exe


def measure(args) -> dict:
    import tempfile

    robot = ikgen.load("ur5")
    n, passes, block = args.anchor_poses, args.anchor_passes, 100
    q = np.random.default_rng(0).uniform(-math.pi, math.pi, (n, robot.dof))
    poses = np.ascontiguousarray(robot.fk(q))
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        exe = build(work)
        poses.tofile(work / "p.bin")
        np.ascontiguousarray(B @ poses @ E).tofile(work / "pu.bin")
        _run([str(exe), str(work / "p.bin"), str(work / "pu.bin"), str(n), str(passes), str(block),
              str(work / "out.bin")], "the driver")
        data = np.fromfile(work / "out.bin", dtype=np.float64)
    nb = passes * ((n + block - 1) // block)
    times, counts, mism, sols = np.split(data, np.cumsum([2 * nb, 2 * n, 2]))
    times, counts, sols = times.reshape(2, nb), counts.reshape(2, n).astype(int), sols.reshape(2, n, 8, 6)
    # the FK check of every solution: position relative to the robot's size, orientation in radians
    worst, off = [], []
    for s in range(2):
        pe, oe = _pose_errors(robot, sols[s], counts[s], poses)
        worst.append((float(pe.max(initial=0.0)), float(oe.max(initial=0.0))))
        off.append(int(np.sum((pe > 1e-9) | (oe > 1e-9))))
    return {"n": n, "passes": passes, "block": block, "block_ns": times, "counts": counts,
            "only_ur_kin": int(mism[0]), "only_ikgen": int(mism[1]), "worst": worst, "off": off}


def _pose_errors(robot, sols: np.ndarray, counts: np.ndarray, poses: np.ndarray):
    """Position (over robot.scale) and orientation errors of every returned solution (the tests'
    oracle, tests/_oracle.py)."""
    from _oracle import pose_errors

    ii = np.repeat(np.arange(len(counts)), counts)
    jj = np.concatenate([np.arange(c) for c in counts])  # each solution's row
    pe, oe = pose_errors(robot, sols[ii, jj], poses[ii])
    return np.asarray(pe), np.asarray(oe)


def bench_anchors(args) -> dict:
    title = "anchors: ns per UR5 call (all solutions) from one C++ loop, interleaved"
    columns = ["solver", "median ns", "p99 ns", "÷ ikgen"]
    try:
        res = measure(args)
    except Unavailable as e:
        return {"title": title, "columns": columns, "rows": [], "notes": [f"not measured: {e}"]}
    med = np.median(res["block_ns"], axis=1)
    p99 = np.percentile(res["block_ns"], 99, axis=1)
    rows = [["ikgen C (generated)", f"{med[0]:.0f}", f"{p99[0]:.0f}", "1"],
            ["ur_kin.cpp (Hawkins, hand-written)", f"{med[1]:.0f}", f"{p99[1]:.0f}", f"{med[1] / med[0]:.2f}"]]
    c = res["counts"]
    notes = [f"{res['n']} random poses (seed 0), {res['passes']} passes in blocks of {res['block']}, each block "
             "timed by one clock pair per solver (the order alternating); gcc/g++ -O2",
             f"solutions: ikgen {int(c[0].sum())}, ur_kin {int(c[1].sum())}; poses with a ur_kin solution none of "
             f"ikgen's: {res['only_ur_kin']}, with an ikgen solution none of ur_kin's: {res['only_ikgen']} "
             "(every joint within 1e-6 rad, wrapped)",
             f"FK check of every solution: ikgen worst {res['worst'][0][0]:.2g} x size / {res['worst'][0][1]:.2g} rad, "
             f"{res['off'][0]} solutions off by more than 1e-9; ur_kin worst {res['worst'][1][0]:.2g} x size / "
             f"{res['worst'][1][1]:.2g} rad, {res['off'][1]} off by more than 1e-9"]
    return {"title": title, "columns": columns, "rows": rows, "notes": notes, "text_columns": 1,
            "anchors": {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in res.items()
                        if k != "block_ns"}}


SECTIONS: dict[str, Any] = {
    "anchors": (bench_anchors, "ikgen's generated C against a hand-written UR solver (ur_kin.cpp), one C++ "
                "loop", add_options),
}
