"""Adapters that put ikgen and the other IK libraries behind one interface, for the benchmarks.

Every solver here is a ``Solver``: ``prepare(pose)`` turns a 4x4 tool pose into what the library
takes (outside the timed region), ``call(x)`` is the one call that is timed, and
``convert(raw)`` turns what it returned into an (n, dof) array of joint values q (radians,
wrapped to (-pi, pi], the robot's offsets taken off, least-squares answers dropped).

The peers (``pip install ikgen[bench]``), and how each takes a standard DH table (see also
shared/PEERS.md):

- EAIK (``eaik``): ``DhRobot(alpha, a, d)``, standard DH without theta offsets or tool rotation.
  Where a branch has no exact solution it pads with least-squares solutions flagged ``is_LS``:
  those are dropped.
- ik-geo (``ik-geo``): joint axes H and reference points P (product of exponentials) derived from
  the DH table, each point where the axis meets its neighbour (so a spherical wrist has
  P[4] = P[5] = 0). Its Python binding takes and returns rotations transposed and has no tool
  rotation: it gets ``(R R6^T)^T`` with R6 the last frame's rotation at q = 0. The constructor is
  the first of its closed-form ones that recovers the configuration of random poses.
- Robotics Toolbox (``roboticstoolbox-python[ik]``): ``DHRobot.analytic_ik()`` derives a solver
  symbolically (seconds to tens of seconds) and generates Python and C; both are timed, the C
  compiled with the same flags as ikgen's and called through ctypes like ``ikgen.compile(.., "c")``
  and from the same C loop. Its generated code accepts solutions with up to 1e-6 residual.

Robots whose base or tool transform is not the identity are handled by giving the peers the pose
of the last DH frame (base^-1 T tool^-1).
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import math
import os
import shutil
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

import ikgen
from ikgen.runtime.compile import C_FLAGS, cache_dir
from ikgen.model import Robot, dh_matrix

TWO_PI = 2.0 * math.pi


def wrap(q: np.ndarray) -> np.ndarray:
    """Angles brought into (-pi, pi]."""
    w = np.mod(np.asarray(q, dtype=float) + math.pi, TWO_PI) - math.pi
    return np.where(w == -math.pi, math.pi, w)


def _version(dist: str) -> str | None:
    from importlib import metadata

    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


@dataclass
class Solver:
    """One way of solving a pose: ``convert(call(prepare(T)))`` gives the solutions (n, dof)."""

    key: str            # short id: "ikgen-numba", "eaik", ...
    label: str          # for tables
    how: str            # how it is called: "Python call", "C loop", ...
    call: Callable[[Any], Any]
    prepare: Callable[[np.ndarray], Any] = lambda T: T
    convert: Callable[[Any], np.ndarray] = lambda raw: np.asarray(raw)
    peer: bool = True
    notes: list[str] = field(default_factory=list)

    def solve(self, T: np.ndarray) -> np.ndarray:
        return self.convert(self.call(self.prepare(T)))


class Unavailable(Exception):
    """A peer that cannot take this robot, or is not installed: the message says why. ``seconds``:
    how long the peer took to refuse, when it tried (the Toolbox's derivation)."""

    def __init__(self, message: str, seconds: float | None = None) -> None:
        super().__init__(message)
        self.seconds = seconds


# -- shared helpers ------------------------------------------------------------------------------
def dh_pose(robot: Robot) -> Callable[[np.ndarray], np.ndarray]:
    """T -> the pose of the last DH frame (base and tool removed); the identity when both are."""
    base, tool = robot.base, robot.tool
    if np.array_equal(base, np.eye(4)) and np.array_equal(tool, np.eye(4)):
        return lambda T: np.ascontiguousarray(T, dtype=float)
    bi, ti = np.linalg.inv(base), np.linalg.inv(tool)
    return lambda T: np.ascontiguousarray(bi @ T @ ti)


def _theta_to_q(robot: Robot) -> Callable[[np.ndarray], np.ndarray]:
    off = robot.offset
    if not off.any():
        return lambda th: wrap(th)
    return lambda th: wrap(np.asarray(th) - off)


# -- ikgen ---------------------------------------------------------------------------------------
def ikgen_solvers(robot: Robot) -> dict[str, Any]:
    """ikgen's compiled solvers of robot: {"numba": NumbaSolver, "c": CSolver}."""
    return {"numba": ikgen.compile(robot, "numba"), "c": ikgen.compile(robot, "c")}


def ikgen_python_solvers(compiled: dict[str, Any]) -> list[Solver]:
    nb, c = compiled["numba"], compiled["c"]
    return [
        Solver("ikgen-numba", "ikgen numba", "Python call: .ik(T)", nb.ik, peer=False),
        Solver("ikgen-c", "ikgen C (ctypes)", "Python call: .ik(T)", c.ik, peer=False),
    ]


# -- EAIK ----------------------------------------------------------------------------------------
def eaik_solver(robot: Robot) -> Solver:
    if _version("eaik") is None:
        raise Unavailable("eaik is not installed (pip install ikgen[bench])")
    from eaik.IK_DH import DhRobot

    if robot.dof != 6:
        raise Unavailable("EAIK solves 6-joint robots (and fewer with its own models) only")
    r = DhRobot(robot.alpha, robot.a, robot.d)
    if not r.hasKnownDecomposition():
        raise Unavailable(f"EAIK has no decomposition for this robot ({r.getKinematicFamily()})")
    to_q = _theta_to_q(robot)

    def convert(res) -> np.ndarray:
        q = np.asarray(res.Q, dtype=float).reshape(-1, robot.dof)
        ls = np.asarray(res.is_LS, dtype=bool).reshape(-1)
        return to_q(q[~ls]) if len(q) else q

    s = Solver("eaik", f"EAIK {_version('eaik')}", "Python call: IK(T)", r.IK, prepare=dh_pose(robot),
               convert=convert)
    s.notes.append(f"EAIK kinematic family {r.getKinematicFamily()}; its least-squares (is_LS) answers dropped")
    s.batch = r  # type: ignore[attr-defined]
    return s


def eaik_batch(s: Solver) -> Callable[[np.ndarray], Any]:
    """EAIK's own batch call on one thread (ikgen's ik_batch is single-threaded too)."""
    r = s.batch  # type: ignore[attr-defined]
    return lambda poses: r.IK_batched(poses, 1)


# -- ik-geo --------------------------------------------------------------------------------------
IKGEO_CONSTRUCTORS = ("three_parallel_two_intersecting", "spherical_two_parallel", "spherical_two_intersecting",
                      "three_parallel", "spherical", "two_parallel", "two_intersecting")
# gen_six_dof (a 2-D search) is left out: about 30 ms a pose here, and it found no solution of
# the UR5, the Puma or Bot1 on the poses tried.


def ikgeo_axes(robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """H (6, 3) joint axes, P (7, 3) offsets between their reference points, R6 (3, 3): the
    product-of-exponentials form of the DH chain at q = 0 (theta = offset), base and tool left out.
    Each axis' reference point is where it meets the next axis, else where it meets the previous
    one, else the origin of the DH frame it is the z axis of."""
    ts = [np.eye(4)]
    for j in robot.joints:
        ts.append(ts[-1] @ dh_matrix(j.offset, j.d, j.a, j.alpha))
    n = robot.dof
    h = [t[:3, 2] for t in ts[:n]]
    o = [t[:3, 3] for t in ts[:n]]

    def meet(i: int, k: int):
        a, b, w = h[i], h[k], o[i] - o[k]
        if np.linalg.norm(np.cross(a, b)) < 1e-9:
            return None
        m = np.array([[a @ a, -(a @ b)], [a @ b, -(b @ b)]])
        s, t = np.linalg.solve(m, [-(w @ a), -(w @ b)])
        p1, p2 = o[i] + s * a, o[k] + t * b
        return p1 if np.linalg.norm(p1 - p2) < 1e-9 else None

    pts = []
    for i in range(n):
        p = meet(i, i + 1) if i + 1 < n else None
        if p is None and i > 0:
            p = meet(i - 1, i)
        pts.append(o[i] if p is None else p)
    P = [pts[0]] + [pts[i] - pts[i - 1] for i in range(1, n)] + [ts[n][:3, 3] - pts[n - 1]]
    clean = lambda x: np.where(np.abs(x) < 1e-12, 0.0, x)  # noqa: E731
    return clean(np.array(h)), clean(np.array(P)), ts[n][:3, :3]


def ikgeo_solver(robot: Robot, trials: int = 20, seed: int = 12345) -> Solver:
    if _version("ik-geo") is None:
        raise Unavailable("ik-geo is not installed (pip install ikgen[bench])")
    import ik_geo

    if robot.dof != 6:
        raise Unavailable("ik-geo's closed-form solvers are for 6 joints")
    H, P, R6 = ikgeo_axes(robot)
    to_dh = dh_pose(robot)
    to_q = wrap  # H and P are taken at theta = offset, so ik-geo returns q itself

    def prepare(T):
        Td = to_dh(T)
        return np.ascontiguousarray((Td[:3, :3] @ R6.T).T), np.ascontiguousarray(Td[:3, 3])

    def convert(raw) -> np.ndarray:
        q = [s for s, ls in raw if not ls]
        return to_q(np.array(q, dtype=float)) if q else np.zeros((0, robot.dof))

    rng = np.random.default_rng(seed)
    qs = rng.uniform(-math.pi, math.pi, (trials, robot.dof))
    poses = robot.fk(qs)
    tried = []
    for ctor in IKGEO_CONSTRUCTORS:
        try:
            r = getattr(ik_geo.Robot, ctor)(H.tolist(), P.tolist())
        except Exception as e:  # noqa: BLE001 - a constructor that refuses the geometry
            tried.append(f"{ctor}: {e}")
            continue
        hits = 0
        for q, T in zip(qs, poses):
            sols = convert(r.get_ik(*prepare(T)))
            if len(sols) and np.min(np.max(np.abs(wrap(sols - q)), axis=1)) < 1e-6:
                hits += 1
        if hits >= 0.9 * trials:
            get_ik = r.get_ik
            s = Solver("ik-geo", f"ik-geo {_version('ik-geo')}", "Python call: get_ik(R, t)",
                       lambda x: get_ik(x[0], x[1]), prepare=prepare, convert=convert)
            s.notes.append(f"ik-geo constructor {ctor} (H, P from the DH table; rotation passed as (R R6^T)^T)")
            return s
        tried.append(f"{ctor}: original configuration of {hits}/{trials} random poses")
    raise Unavailable("no ik-geo closed-form constructor solves this robot (" + "; ".join(tried) + ")")


# -- Robotics Toolbox ----------------------------------------------------------------------------
@dataclass
class ToolboxDerived:
    python_source: str
    c_source: str
    seconds: float          # time of DHRobot.analytic_ik()
    method: str
    cached: bool            # read back from the cache, seconds is the recorded time
    when: str


def _toolbox_key(robot: Robot) -> str:
    data = json.dumps([_version("roboticstoolbox-python"),
                       [(j.d, j.a, j.alpha, j.offset) for j in robot.joints]])
    return f"{robot.name}-{hashlib.sha256(data.encode()).hexdigest()[:16]}"


def toolbox_derive(robot: Robot, use_cache: bool = False) -> ToolboxDerived:
    """DHRobot.analytic_ik() of robot (timed) and its generated Python and C. The sources are
    kept under $IKGEN_CACHE/bench; with use_cache they are read back without deriving again."""
    if _version("roboticstoolbox-python") is None:
        raise Unavailable("roboticstoolbox-python is not installed (pip install ikgen[bench])")
    if robot.dof != 6:
        raise Unavailable("the Toolbox's analytic_ik() is for 6-joint robots")
    d = cache_dir() / "bench" / ("toolbox-" + _toolbox_key(robot))
    meta = d / "meta.json"
    if use_cache and meta.exists():
        m = json.loads(meta.read_text())
        if "error" in m:
            raise Unavailable(m["error"] + " (cached)", m.get("seconds"))
        return ToolboxDerived((d / "ik.py").read_text(), (d / "ik.c").read_text(), m["seconds"], m["method"],
                              True, m["when"])
    try:
        import roboticstoolbox as rtb
    except ImportError as e:  # pragma: no cover - a broken install
        raise Unavailable(f"roboticstoolbox does not import: {e}") from e
    links = [rtb.RevoluteDH(d=j.d, a=j.a, alpha=j.alpha, offset=j.offset) for j in robot.joints]
    dh = rtb.DHRobot(links, name=robot.name)
    t0 = time.perf_counter()
    try:
        solver = dh.analytic_ik()
    except Exception as e:  # noqa: BLE001 - ValueError / NotImplementedError: not for this robot
        seconds = time.perf_counter() - t0
        msg = f"the Toolbox's analytic_ik() refused it after {seconds:.1f} s: {type(e).__name__}: {e}"
        d.mkdir(parents=True, exist_ok=True)
        meta.write_text(json.dumps({"error": msg, "seconds": seconds}))
        raise Unavailable(msg, seconds) from e
    seconds = time.perf_counter() - t0
    py_src = solver.generate("python", "ikine")
    c_src = solver.generate("c", f"{robot.name}_rtb")
    d.mkdir(parents=True, exist_ok=True)
    (d / "ik.py").write_text(py_src)
    (d / "ik.c").write_text(c_src)
    when = time.strftime("%Y-%m-%d %H:%M")
    meta.write_text(json.dumps({"seconds": seconds, "method": solver.method, "when": when}))
    return ToolboxDerived(py_src, c_src, seconds, solver.method, False, when)


def toolbox_cflags() -> list[str]:
    """ikgen's C flags (``ikgen.runtime.compile.C_FLAGS``) for the Toolbox's generated C, but GNU C99: that
    code uses M_PI_2, which <math.h> leaves out under strict -std=c99."""
    return [("-std=gnu99" if f == "-std=c99" else f) for f in C_FLAGS]


def _cc() -> str:
    return os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or "cc"


def toolbox_c_library(derived: ToolboxDerived, robot: Robot, work: Path) -> Path:
    """The Toolbox's generated C compiled as ikgen compiles its own (see toolbox_cflags)."""
    src = work / f"{robot.name}_rtb.c"
    src.write_text(derived.c_source)
    lib = work / f"lib{robot.name}_rtb.so"
    r = subprocess.run([_cc(), *toolbox_cflags(), "-o", str(lib), str(src), "-lm"], capture_output=True, text=True)
    if r.returncode != 0:
        raise Unavailable(f"the Toolbox's generated C does not compile: {r.stderr.strip()[:300]}")
    return lib


def toolbox_solvers(robot: Robot, derived: ToolboxDerived, lib: Path | None) -> list[Solver]:
    to_dh = dh_pose(robot)
    ns: dict = {}
    exec(compile(derived.python_source, f"<toolbox {robot.name}>", "exec"), ns)  # noqa: S102
    ikine = ns["ikine"]
    dof = robot.dof
    # The generated code already takes the offsets into account and returns q.
    conv = lambda q: wrap(np.asarray(q, dtype=float).reshape(-1, dof))  # noqa: E731
    version = _version("roboticstoolbox-python")
    out = [Solver("toolbox-py", f"Toolbox {version} generated Python", "Python call: ikine(T)", ikine,
                  prepare=to_dh, convert=lambda res: conv(res.solutions))]
    if lib is not None:
        c = ToolboxC(lib, f"{robot.name}_rtb", dof)
        out.append(Solver("toolbox-c", f"Toolbox {version} generated C (ctypes)", "Python call: ctypes",
                          c.ik, prepare=to_dh, convert=conv))
    return out


class ToolboxC:
    """The Toolbox's generated C through ctypes, wrapped the way ikgen's CSolver.ik is (check the
    pose, a fresh output array per call, the solutions as an (n, 6) view)."""

    MAX = 64

    def __init__(self, lib: Path, fn: str, dof: int) -> None:
        self.dof = dof
        self._lib = ctypes.CDLL(str(lib))
        f = getattr(self._lib, fn)
        dptr = ctypes.POINTER(ctypes.c_double)
        f.argtypes = [dptr, ctypes.c_double, dptr, ctypes.POINTER(ctypes.c_int)]
        f.restype = ctypes.c_int
        self._f = f

    def ik(self, pose) -> np.ndarray:
        p = np.ascontiguousarray(np.asarray(pose, dtype=np.float64))
        if p.shape != (4, 4) or not np.all(np.isfinite(p)):
            raise ValueError("pose must be a finite 4x4 array")
        out = np.empty((self.MAX, self.dof))
        count = ctypes.c_int(0)
        self._f(p.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), 1e-6,
                out.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), ctypes.byref(count))
        return out[:count.value]


# -- the C loop ----------------------------------------------------------------------------------
DRIVER = Path(__file__).with_name("c_driver.c")


def build_c_driver(robot: Robot, ikgen_c: Path, toolbox_c: Path | None, work: Path,
                   opt: list[str] | None = None) -> Path:
    """Compile c_driver.c with ikgen's generated C (and the Toolbox's, when given): cc with the
    flags opt (-O2 by default), each source in its own translation unit (ikgen's -std=c99, the
    Toolbox's -std=gnu99), then linked."""
    opt = opt or ["-O2"]
    exe = work / f"driver_{robot.name}"
    defs = [f"-DIKGEN_IK={robot.name}_ik", f"-DDOF={robot.dof}"]
    units = [(DRIVER, ["-std=c99"] + defs), (ikgen_c, ["-std=c99"])]
    if toolbox_c is not None:
        defs.append(f"-DRTB_IK={robot.name}_rtb")
        units = [(DRIVER, ["-std=c99"] + defs), (ikgen_c, ["-std=c99"]), (toolbox_c, ["-std=gnu99"])]
    objs = []
    for src, flags in units:
        obj = work / (Path(src).stem + ".o")
        cmd = [_cc(), *opt, *flags, "-c", str(src), "-o", str(obj)]
        r = subprocess.run(cmd, capture_output=True, text=True)
        if r.returncode != 0:
            raise RuntimeError(f"compiling the C driver failed ({' '.join(cmd)}):\n{r.stderr.strip()}")
        objs.append(str(obj))
    cmd = [_cc(), *opt, *objs, "-lm", "-o", str(exe)]
    r = subprocess.run(cmd, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"linking the C driver failed ({' '.join(cmd)}):\n{r.stderr.strip()}")
    return exe


def run_c_driver(exe: Path, poses: np.ndarray, passes: int, block: int, work: Path, nsolvers: int) -> dict:
    """Run the C loop: {"times_ns": (nsolvers, passes*N) per call, "counts": (nsolvers, N),
    "block_ns": (nsolvers, passes*blocks) mean per call of each block, "clock_ns": cost of an
    empty clock pair}."""
    n = len(poses)
    nb = passes * ((n + block - 1) // block)
    pin, pout = work / "poses.bin", work / "times.bin"
    np.ascontiguousarray(poses, dtype=np.float64).tofile(pin)
    r = subprocess.run([str(exe), str(pin), str(n), str(passes), str(block), str(pout)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"the C driver failed: {r.stderr.strip()}")
    data = np.fromfile(pout, dtype=np.float64)
    sizes = [nsolvers * passes * n, nsolvers * n, nsolvers * nb, 1]
    if len(data) != sum(sizes):
        raise RuntimeError(f"the C driver wrote {len(data)} numbers, expected {sum(sizes)}")
    t, c, b, clk = np.split(data, np.cumsum(sizes)[:-1])
    return {"times_ns": t.reshape(nsolvers, passes * n), "counts": c.reshape(nsolvers, n).astype(int),
            "block_ns": b.reshape(nsolvers, nb), "clock_ns": float(clk[0])}
