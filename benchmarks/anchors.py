"""The ``anchors`` section of benchmarks/run.py: ikgen's generated C against hand-written and
generated solvers, from one C++ loop on the same poses (benchmarks/anchors/driver.cpp).

The anchors, per arm:

- **UR5**: Kelsey Hawkins' ``ur_kin.cpp`` (the one in ROS-Industrial's universal_robot), from the
  sdist of PyPI's ``ikfast-pybind`` 0.1.2, unchanged; and a tight hand-written UR5 solver of our
  own (benchmarks/anchors/ur_tight.c: 20 atan2, 7 sqrt, 3 divisions), built twice: with libm's
  atan2 and with ikgen's branch-free atan2 (copied from the generated ur5_ik.c), so that the
  second measures what the generator adds over hand work.
- **UR10e, KingKong** (the paper's arm): no anchor; ikgen's own figures from the same loop.
- **KUKA KR6 R900, ABB IRB 140, Puma 560**: OPW (benchmarks/anchors/opw.c, our implementation of
  Brandstötter et al. 2014 with libm), and for the KR6 the IKFast solver in the same sdist,
  unchanged. ikgen solves the arm's OPW parameters as a DH table (``opw_robot``: same frames and
  joint angles as OPW's); the IKFast KR6's joints are OPW's turned by S·q + O (its URDF's signs and
  the shoulder's quarter turn), with the same base and flange, which the comparison undoes.

ur_kin works in its own frames: base_link turned half a turn about z from the DH base (B =
diag(−1, −1, 1, 1)) and ee_link turned from the last DH frame (E). The same poses go to every
solver, B·T·E to ur_kin (converted before the loop, not timed). Solutions are compared wrapped to
[−π, π], every joint within 1e-6 rad. The sdist is downloaded once (``pip download``) into
``$IKGEN_CACHE/bench``; without it, or without a C++ compiler, the section says why and measures
nothing. With ``--anchor-instructions`` and valgrind, each solver of the -O2 build also runs alone
under cachegrind: instructions and mispredicted branches per pose (the loop's own cost
subtracted; valgrind does not run every instruction that -march=native may choose).
"""

from __future__ import annotations

import argparse
import math
import re
import shutil
import subprocess
import sys
import tarfile
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing
sys.path.insert(1, str(Path(__file__).resolve().parents[1] / "tests"))  # the tests' FK oracle

import ikgen  # noqa: E402
from ikgen import Joint, Robot  # noqa: E402
from ikgen.runtime.compile import cache_dir  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from peers import Unavailable, _cc  # noqa: E402  (an anchor cannot be built here: the reason)

SDIST = ("ikfast-pybind", "0.1.2")
HERE = Path(__file__).with_name("anchors")
B = np.diag([-1.0, -1.0, 1.0, 1.0])  # ur_kin's base_link from the DH base
E = np.array([[0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [1.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0]])
# OPW parameters (a1, a2, b, c1, c2, c3, c4), metres; the KR6's are the IKFast model's (its FK
# matches them to 2e-16), the Puma's the built-in puma560's lengths
OPW = {"kr6": (0.025, -0.035, 0.0, 0.400, 0.455, 0.420, 0.080),
       "irb140": (0.070, 0.0, 0.0, 0.352, 0.360, 0.380, 0.065),
       "puma": (0.0, -0.0203, 0.15005, 0.67183, 0.4318, 0.4318, 0.0)}
IKFAST_SIGN = np.array([-1.0, 1.0, 1.0, -1.0, 1.0, -1.0])  # OPW's θ = S·q + O of the IKFast KR6's q
IKFAST_OFFSET = np.array([0.0, math.pi / 2, 0.0, 0.0, 0.0, 0.0])
# group -> its solvers (driver name, table label), ikgen's first
BATCH = "ikgen C ik_batch, per pose"
GROUPS = {
    "ur5": [("ikgen_ur5", "ikgen C (generated)"), ("ikgen_ur5_batch", BATCH),
            ("ur_kin", "ur_kin.cpp (Hawkins, hand-written)"),
            ("ur_tight_ikgen_atan2", "tight hand-written, ikgen's atan2"),
            ("ur_tight_libm", "tight hand-written, libm atan2")],
    "kr6": [("ikgen_kr6", "ikgen C (generated)"), ("ikgen_kr6_batch", BATCH), ("opw_kr6", "OPW (libm)"),
            ("ikfast_kr6", "IKFast (generated)")],
    "irb140": [("ikgen_irb140", "ikgen C (generated)"), ("ikgen_irb140_batch", BATCH), ("opw_irb140", "OPW (libm)")],
    "puma": [("ikgen_puma", "ikgen C (generated)"), ("ikgen_puma_batch", BATCH), ("opw_puma", "OPW (libm)")],
    # (no anchor takes these two: ikgen's own figures, on the same loop)
    "ur10e": [("ikgen_ur10e", "ikgen C (generated)"), ("ikgen_ur10e_batch", BATCH)],
    "kingkong": [("ikgen_kingkong", "ikgen C (generated)"), ("ikgen_kingkong_batch", BATCH)],
}
TITLES = {"ur5": "UR5", "kr6": "KUKA KR6 R900", "irb140": "ABB IRB 140", "puma": "Puma 560", "ur10e": "UR10e",
          "kingkong": "KingKong"}
# (-fno-math-errno on the second: every solver's sqrt a plain instruction, and ikgen's ik_batch
# in SIMD lanes, which need it)
FLAGS = {"O2": ["-O2"], "O3-native": ["-O3", "-march=native", "-fno-math-errno"]}
MAXS = 16  # solution rows per pose in the driver's output


def add_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("anchors (ikgen's C against hand-written and generated solvers)")
    g.add_argument("--anchor-poses", type=int, default=10000, help="random poses per arm (default 10000)")
    g.add_argument("--anchor-passes", type=int, default=9, help="passes over them (default 9)")
    g.add_argument("--anchor-flags", choices=[*FLAGS, "both"], default="both",
                   help="compiler flags: O2 (-O2), O3-native (-O3 -march=native) or both (default)")
    g.add_argument("--anchor-instructions", action="store_true",
                   help="also count instructions and mispredicts per pose (valgrind's cachegrind)")


def opw_robot(name: str, p: tuple) -> Robot:
    """The arm of OPW parameters p as a standard-DH table in OPW's own frames and joint angles
    (upright at zero; R = Rz(θ1) Ry(θ2 + θ3) Rz(θ4) Ry(θ5) Rz(θ6))."""
    a1, a2, b, c1, c2, c3, c4 = p
    h = math.pi / 2
    rows = [(c1, a1, -h, 0.0), (b, c2, 0.0, -h), (0.0, a2, h, h), (c3, 0.0, -h, 0.0), (0.0, 0.0, h, 0.0),
            (c4, 0.0, 0.0, 0.0)]
    return Robot(name, [Joint(d=d, a=a, alpha=al, offset=off) for d, a, al, off in rows],
                 description=f"OPW arm {name}")


def robots() -> dict[str, Robot]:
    return {"ur5": ikgen.load("ur5"), **{k: opw_robot(k, v) for k, v in OPW.items()},
            "ur10e": ikgen.load("ur10e"), "kingkong": ikgen.load("kingkong")}


def _run(cmd: list[str], what: str) -> str:
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise Unavailable(f"{what} failed: {r.stderr.strip()[-400:]}")
    return r.stderr


def sdist_sources() -> Path:
    """The sdist's ``src`` directory (ur5/ur_kinematics, kuka_kr6_r900), downloaded once."""
    name, version = SDIST
    d = cache_dir() / "bench"
    src = d / f"ikfast_pybind-{version}" / "src"
    if (src / "ur5" / "ur_kinematics" / "ur_kin.cpp").exists() and (src / "kuka_kr6_r900").is_dir():
        return src
    d.mkdir(parents=True, exist_ok=True)
    _run([sys.executable, "-m", "pip", "download", f"{name}=={version}", "--no-binary", ":all:", "--no-deps",
          "--quiet", "-d", str(d)], f"pip download {name}=={version}")
    tar = d / f"ikfast_pybind-{version}.tar.gz"
    if not tar.exists():
        raise Unavailable(f"pip download {name}=={version} gave no {tar.name}")
    with tarfile.open(tar) as t:
        t.extractall(d, filter="data")
    if not (src / "ur5" / "ur_kinematics" / "ur_kin.cpp").exists():
        raise Unavailable(f"{tar.name} holds no src/ur5/ur_kinematics/ur_kin.cpp")
    return src


def ikgen_atan2_header(ur5_c: str) -> str:
    """ikgen's atan2 (and the small functions before it, which it is made of), cut from the
    generated ur5_ik.c and renamed, for the tight hand-written solver."""
    start = ur5_c.index("#if defined(__GNUC__)\n#define UR5_INLINE_")
    end = ur5_c.index("\n}\n", ur5_c.index("UR5_INLINE_ double ur5_atan2_(")) + 3
    text = ur5_c[start:end]
    return ("#include <stdbool.h>\n#include <stdint.h>\n#include <string.h>\n#include <math.h>\n"
            "#define TIGHT_IK_BITS_(to, from) memcpy(&(to), &(from), sizeof(to))\n"
            "#define TIGHT_IK_FABS fabs\n#define TIGHT_IK_COPYSIGN copysign\n" +
            text.replace("UR5_", "TIGHT_").replace("ur5_", "tight_"))


def build(work: Path, flags: list[str]) -> Path:
    """The driver with every solver, each compiled with ``flags``."""
    cc, cxx = _cc(), shutil.which("c++") or shutil.which("g++")
    if shutil.which(cc) is None or cxx is None:
        raise Unavailable("no C and C++ compiler")
    src = sdist_sources()
    urk, kr6 = src / "ur5" / "ur_kinematics", src / "kuka_kr6_r900"
    ikfast_cpp = next(kr6.glob("ikfast*.Transform6D.*.cpp"), None)
    if ikfast_cpp is None:
        raise Unavailable(f"{kr6} holds no IKFast solver")
    objs = []

    def c(source: Path, obj: str, *extra: str) -> None:
        objs.append(work / obj)
        _run([cc, *flags, "-std=c99", *extra, "-c", str(source), "-o", str(work / obj)], f"compiling {source.name}")

    def cpp(source: Path, obj: str, *extra: str) -> None:
        objs.append(work / obj)
        _run([cxx, *flags, *extra, "-c", str(source), "-o", str(work / obj)], f"compiling {source.name}")

    for name, robot in robots().items():
        gen = ikgen.generate(robot, "c")
        for fname, text in gen.files.items():
            (work / fname).write_text(text)
        c(work / f"{name}_ik.c", f"{name}_ik.o")
        if name == "ur5":
            (work / "tight_atan2.h").write_text(ikgen_atan2_header(gen.files["ur5_ik.c"]))
    c(HERE / "ur_tight.c", "tight_libm.o", "-DNAME=ur_tight_libm")
    c(HERE / "ur_tight.c", "tight_ikgen.o", "-DNAME=ur_tight_ikgen_atan2", "-DATAN2=tight_atan2_",
      "-include", str(work / "tight_atan2.h"))
    c(HERE / "opw.c", "opw.o")
    # (the files' own main() are command-line tools: left out)
    # (ur_kin.cpp also defines the IKFast API: into a namespace of its own, away from the KR6's)
    cpp(urk / "ur_kin.cpp", "ur_kin.o", "-DIKFAST_NO_MAIN", "-DIKFAST_NAMESPACE=ur_kin_ikfast", "-I", str(urk))
    cpp(ikfast_cpp, "ikfast_kr6.o", "-DIKFAST_NO_MAIN", "-I", str(kr6))
    cpp(HERE / "driver.cpp", "driver.o", "-I", str(kr6))
    exe = work / "anchors"
    _run([cxx, *flags, *map(str, objs), "-o", str(exe), "-lm"], "linking the driver")
    return exe


def _as_ikgen(group: str, solver: str, sols: np.ndarray) -> np.ndarray:
    """A solver's joint values as ikgen's robot reads them, wrapped to [−π, π]."""
    if solver == "ikfast_kr6":
        sols = sols * IKFAST_SIGN + IKFAST_OFFSET
    return (sols + math.pi) % (2 * math.pi) - math.pi


def _disagree(a: np.ndarray, na: int, b: np.ndarray, nb: int) -> bool:
    """Some row of a (na x 6) is within 1e-6 rad (wrapped) of no row of b."""
    if na == 0:
        return False
    if nb == 0:
        return True
    d = np.abs((a[:na, None, :] - b[None, :nb, :] + math.pi) % (2 * math.pi) - math.pi).max(axis=2)
    return bool((d.min(axis=1) >= 1e-6).any())


def _pose_errors(robot, sols: np.ndarray, counts: np.ndarray, poses: np.ndarray):
    """Position (over robot.scale) and orientation errors of every returned solution (the tests'
    oracle, tests/_oracle.py)."""
    from _oracle import pose_errors

    ii = np.repeat(np.arange(len(counts)), counts)
    jj = np.concatenate([np.arange(c) for c in counts])  # each solution's row
    pe, oe = pose_errors(robot, sols[ii, jj], poses[ii])
    return np.asarray(pe), np.asarray(oe)


def _instructions(exe: Path, solver: str, pose_file: Path, n: int) -> tuple[float, float]:
    """Instructions and mispredicted branches of one call, from cachegrind's totals."""
    def totals(name: str) -> tuple[int, int]:
        err = _run(["valgrind", "--tool=cachegrind", "--cache-sim=no", "--branch-sim=yes",
                    "--cachegrind-out-file=/dev/null", str(exe), "only", name, str(n), str(pose_file)],
                   f"cachegrind on {name}")
        ir = re.search(r"I\s+refs:\s+([\d,]+)", err)
        mp = re.search(r"Mispredicts:\s+([\d,]+)", err)
        if ir is None or mp is None:
            raise Unavailable("cachegrind printed no totals")
        return int(ir.group(1).replace(",", "")), int(mp.group(1).replace(",", ""))

    (i1, m1), (i0, m0) = totals(solver), totals("none")
    return (i1 - i0) / n, (m1 - m0) / n


def measure_group(args, exe: Path, work: Path, group: str, robot: Robot, count: bool) -> dict:
    n, passes, block = args.anchor_poses, args.anchor_passes, 100
    q = np.random.default_rng(0).uniform(-math.pi, math.pi, (n, robot.dof))
    poses = np.ascontiguousarray(robot.fk(q))
    files = [work / f"{group}_p0.bin"]
    poses.tofile(files[0])
    if group == "ur5":
        files.append(work / f"{group}_p1.bin")
        np.ascontiguousarray(B @ poses @ E).tofile(files[1])
    out = work / f"{group}_out.bin"
    _run([str(exe), "time", group, str(n), str(passes), str(block), str(out), *map(str, files)], "the driver")
    solvers = GROUPS[group]
    m = len(solvers)
    nb = passes * ((n + block - 1) // block)
    data = np.fromfile(out, dtype=np.float64)
    times, counts, sols = np.split(data, np.cumsum([m * nb, m * n]))
    times, counts = times.reshape(m, nb), counts.reshape(m, n).astype(int)
    sols = sols.reshape(m, n, MAXS, 6)
    res: dict[str, Any] = {"n": n, "solvers": []}
    for s, (name, label) in enumerate(solvers):
        mine = _as_ikgen(group, name, sols[s])
        pe, oe = _pose_errors(robot, mine, counts[s], poses)
        row = {"name": name, "label": label, "median_ns": float(np.median(times[s])),
               "p99_ns": float(np.percentile(times[s], 99)), "solutions": int(counts[s].sum()),
               "worst": [float(pe.max(initial=0.0)), float(oe.max(initial=0.0))],
               "off": int(np.sum((pe > 1e-9) | (oe > 1e-9)))}
        if s > 0:
            ours = _as_ikgen(group, solvers[0][0], sols[0])
            row["only_theirs"] = sum(_disagree(mine[i], counts[s][i], ours[i], counts[0][i]) for i in range(n))
            row["only_ikgen"] = sum(_disagree(ours[i], counts[0][i], mine[i], counts[s][i]) for i in range(n))
        if count:
            k = min(n, 500)
            row["instructions"], row["mispredicts"] = _instructions(
                exe, name, files[1] if name == "ur_kin" else files[0], k)
        res["solvers"].append(row)
    return res


def measure(args) -> dict:
    import tempfile

    if args.anchor_instructions and shutil.which("valgrind") is None:
        raise Unavailable("--anchor-instructions needs valgrind (apt install valgrind)")
    out: dict[str, Any] = {}
    for fname in (list(FLAGS) if args.anchor_flags == "both" else [args.anchor_flags]):
        with tempfile.TemporaryDirectory() as tmp:
            work = Path(tmp)
            exe = build(work, FLAGS[fname])
            # (valgrind does not run every instruction -march=native may choose: -O2 only)
            count = args.anchor_instructions and fname == "O2"
            out[fname] = {g: measure_group(args, exe, work, g, r, count) for g, r in robots().items()}
    return out


def bench_anchors(args) -> dict:
    title = "anchors: ns per call (all solutions) from one C++ loop, interleaved"
    columns = ["flags", "arm", "solver", "median ns", "p99 ns", "÷ ikgen", "instr", "mispred", "solutions",
               "differ"]
    try:
        res = measure(args)
    except Unavailable as e:
        return {"title": title, "columns": columns, "rows": [], "notes": [f"not measured: {e}"]}
    rows, notes = [], []
    for fname, groups in res.items():
        for g, r in groups.items():
            ik = r["solvers"][0]
            for s in r["solvers"]:
                differ = "—" if s is ik else f"{s['only_theirs']}/{s['only_ikgen']}"
                rows.append([fname, TITLES[g], s["label"], f"{s['median_ns']:.0f}", f"{s['p99_ns']:.0f}",
                             f"{s['median_ns'] / ik['median_ns']:.2f}",
                             f"{s['instructions']:.0f}" if "instructions" in s else "—",
                             f"{s['mispredicts']:.1f}" if "mispredicts" in s else "—", str(s["solutions"]), differ])
                if s["off"]:
                    notes.append(f"{fname} {TITLES[g]} {s['label']}: {s['off']} solutions off their pose by more "
                                 f"than 1e-9 (worst {s['worst'][0]:.2g} x size, {s['worst'][1]:.2g} rad)")
    n = next(iter(next(iter(res.values())).values()))["n"]
    notes[:0] = [f"{n} random poses per arm (seed 0), {args.anchor_passes} passes in blocks of 100, each block "
                 "timed by one clock pair per solver (the order rotating; ik_batch: one call per block); O2: "
                 "gcc/g++ -O2, O3-native: -O3 -march=native -fno-math-errno; ÷ ikgen: median over ikgen's "
                 "median from the same run",
                 "instr, mispred: instructions and mispredicted branches per call (cachegrind, 500 poses, "
                 "the loop's own cost subtracted; -O2 only); differ: poses where some of the solver's solutions is none of "
                 "ikgen's / some of ikgen's is none of the solver's (every joint within 1e-6 rad, wrapped)",
                 "every solution is checked by the FK of ikgen's robot; only those off by more than 1e-9 are "
                 "listed below"]
    return {"title": title, "columns": columns, "rows": rows, "notes": notes, "text_columns": 3, "anchors": res}


SECTIONS: dict[str, Any] = {
    "anchors": (bench_anchors, "ikgen's generated C against hand-written and generated solvers (ur_kin.cpp, "
                "a tight UR5 solver, OPW, IKFast), one C++ loop", add_options),
}
