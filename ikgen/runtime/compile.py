"""Load a generated solver into Python: ``ikgen.compile(robot, backend="numba"|"c")``.

Both backends give the same object: ``.ik(pose)``, ``.ik_batch(poses)``, ``.ik_limited(pose)``,
``.ik_nearest(pose, q_current, weights=None)``, ``.fk(q)``, and the
constants ``dof``, ``max_solutions``, ``name``, ``plan``. The numba backend imports the generated
Python module; the C backend compiles the generated C with the system compiler (``$CC``,
default ``cc``) into a shared library and calls it through ctypes. Both are cached under
``$IKGEN_CACHE`` (default ``~/.cache/ikgen``), keyed by the robot's hash and ikgen's version.
"""

from __future__ import annotations

import ctypes
import functools
import importlib.util
import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING, Sequence

import numpy as np

from .._version import __version__
from ..codegen import precision
from ..codegen.backends import BACKENDS, DEFAULT_COMPILE_RUNTIME, runtimes
from ..errors import IkgenError
from ..robot.model import Robot
from ..method.structure import Tolerance
from .poses import as_locked, as_pose, as_poses, as_q, turn_bounds
from .tolerances import ORTHO_TOL, ROW_TOL  # noqa: F401  (ikgen.build.ORTHO_TOL, as before)

if TYPE_CHECKING:
    from ..codegen.ir import Program

# (-fno-math-errno: the solver never reads errno, and with it sqrt can be a vector instruction,
# which ik_batch's SIMD lanes need)
C_FLAGS = ["-std=c99", "-O2", "-fno-math-errno", "-fPIC", "-shared"]
# ik_batch(parallel=True) gives each thread at least this many poses (fewer: one thread does all)
PARALLEL_MIN = 500


def cache_dir() -> Path:
    """Where compiled solvers are cached: ``$IKGEN_CACHE``, default ``~/.cache/ikgen``."""
    return Path(os.environ.get("IKGEN_CACHE", Path.home() / ".cache" / "ikgen"))


def _write(d: Path, files: dict[str, str]) -> None:
    from ..codegen.generate import write_files

    write_files(d, files, keep_same=True)  # the cache: a file already there is kept


@functools.cache
def _pool() -> ThreadPoolExecutor:
    """One thread per core, made on the first parallel batch and kept."""
    return ThreadPoolExecutor(os.cpu_count() or 1, thread_name_prefix="ikgen-batch")


def _ptr(a: np.ndarray) -> int:
    # the buffer's address as a plain int for a c_void_p argument: data_as() builds ctypes
    # pointer objects and costs about a microsecond a call
    return a.ctypes.data


class Solver:
    """A compiled solver of one robot, as ``ikgen.compile`` returns it (``CSolver`` for the C
    backend, ``NumbaSolver`` for numba: the same methods and attributes).

    Attributes: ``name`` (the robot's), ``dof``, ``max_solutions``, ``plan`` (the classifier's
    ``Plan``), ``backend`` ("c" or "numba"), ``real`` (the type it computes in: "double", or
    "float" for a single-precision C solver), ``locked`` (the joints, 1-based, whose values
    ``ik``, ``ik_limited`` and ``ik_batch`` take as ``locked``, in joint order; () for none). Poses
    are 4x4 (row-major, the tool in the world frame, metres); joint values radians (metres for a
    prismatic joint)."""

    name: str
    dof: int
    max_solutions: int
    backend: str
    real: str
    locked: tuple[int, ...] = ()

    def ik(self, pose, locked=None) -> np.ndarray:
        """Every solution for a 4x4 tool pose: an (n, dof) array, each revolute joint in [-pi, pi]
        (a locked joint at its given value); (0, dof) for a pose out of reach; ValueError for one
        that is not a rigid transform. ``locked``: the locked joints' values, for a solver with
        any (a numba solver without locked joints takes the pose alone)."""
        raise NotImplementedError

    def ik_limited(self, pose, locked=None) -> np.ndarray:
        """The solutions inside the joint limits: (n, dof), each joint at its in-range copy."""
        raise NotImplementedError

    def ik_nearest(self, pose, q_current, weights=None) -> np.ndarray | None:
        """The solution inside the limits nearest q_current (the paper's Equation 40: the smallest
        sum of weights[k] * |q_k - q_current_k|), or None when no solution is inside them. Locked
        joints stay at their values in q_current."""
        raise NotImplementedError

    def ik_batch(self, poses, locked=None, parallel: bool = False) -> tuple[np.ndarray, np.ndarray]:
        """Solve N poses (N, 4, 4): (solutions (N, max_solutions, dof), counts (N,)); row j of
        pose i is a solution for j < counts[i] and NaN beyond. ``locked``: (N, L) values of the
        locked joints, or (L,) for every pose. parallel=True shares the poses out over the cores."""
        raise NotImplementedError

    def ik_sampled(self, pose, n: int) -> np.ndarray:
        """For a solver with one locked joint: every solution with that joint at n values across
        its limits (both ends included; without limits, n values a turn apart divided), an (m, dof)
        array (IKFast's discretised free joint). AttributeError for any other solver."""
        many = len(self.locked)
        raise AttributeError(f"{self.name}: ik_sampled needs a solver with one locked joint; this one locks "
                             f"{'no joint' if not many else f'{many} joints'}")

    def fk(self, q) -> np.ndarray:
        """The 4x4 tool pose in the world frame for joint values q (dof,)."""
        raise NotImplementedError

    def warmup(self, parallel: bool = False) -> float:
        """Make every function ready now, so that no later call pays for compiling it; returns
        the seconds it took. numba compiles each at its first call (seconds, or a fraction of
        one from its cache); the C library is built already (0 s)."""
        raise NotImplementedError

    def __repr__(self) -> str:
        single = "" if self.real == "double" else f", {self.real}"
        many = len(self.locked) > 1
        lock = f", joint{'s' * many} {', '.join(map(str, self.locked))} locked" if self.locked else ""
        return (f"<{type(self).__name__} {self.name}: {self.dof} joints{lock}, up to {self.max_solutions} solutions "
                f"({self.backend}{single})>")

    def _no_locked(self, locked) -> None:
        if locked is not None:
            raise ValueError(f"{self.name}: the solver locks no joint: locked must be None, got {locked!r}")


class CSolver(Solver):
    """A generated C solver, compiled into a shared library and called through ctypes. A
    single-precision solver (``real="float"``) takes and gives float64 arrays like the others:
    its inputs are rounded to float32 for the call, its outputs are the float32 values exactly."""

    def __init__(self, lib_path: Path, name: str, dof: int, max_solutions: int, plan, real: str = "double",
                 limits: tuple = (), locked: tuple[int, ...] = ()) -> None:
        self.name, self.dof, self.max_solutions, self.plan = name, dof, max_solutions, plan
        self.locked = tuple(locked)
        self._turns = turn_bounds(limits)  # (limits: each revolute joint's, None for none or a slide)
        self.backend = "c"
        self.real = real
        self._dtype = np.float32 if real == "float" else np.float64
        self.path = lib_path
        lib = ctypes.CDLL(str(lib_path))
        dptr = ctypes.c_void_p  # arrays are passed by address (_ptr); their dtypes are checked here
        lk = [dptr] if self.locked else []  # the locked values' argument
        self._ik = getattr(lib, f"{name}_ik")
        self._ik.argtypes = [dptr, *lk, dptr]
        self._ik.restype = ctypes.c_int
        self._batch = getattr(lib, f"{name}_ik_batch")
        self._batch.argtypes = [ctypes.c_size_t, dptr, *lk, dptr, dptr]
        self._batch.restype = None
        self._limited = getattr(lib, f"{name}_ik_limited")
        self._limited.argtypes = [dptr, *lk, dptr]
        self._limited.restype = ctypes.c_int
        self._nearest = getattr(lib, f"{name}_ik_nearest")
        self._nearest.argtypes = [dptr, dptr, dptr, dptr]
        self._nearest.restype = ctypes.c_int
        self._fk = getattr(lib, f"{name}_fk")
        self._fk.argtypes = [dptr, dptr]
        self._fk.restype = None
        if len(self.locked) == 1:
            self._sampled = getattr(lib, f"{name}_ik_sampled")
            self._sampled.argtypes = [dptr, ctypes.c_int, dptr]
            self._sampled.restype = ctypes.c_int
        self._lib = lib

    def _in(self, a: np.ndarray) -> np.ndarray:
        # a C-contiguous float64 array (as_pose, as_poses and as_q give one) in the solver's type:
        # as it is for a double-precision solver, a float32 copy for a single-precision one
        return a if self._dtype is np.float64 else np.ascontiguousarray(a, dtype=self._dtype)

    def _real(self, a: np.ndarray) -> np.ndarray:
        return a if self._dtype is np.float64 else a.astype(np.float64)

    def _locked(self, locked, poses: int | None = None) -> tuple:
        """The locked values' argument: () for a solver without locked joints."""
        if not self.locked:
            self._no_locked(locked)
            return ()
        v = self._in(as_locked(locked, self.locked, self.name, self._turns, poses))
        return (_ptr(v), v)

    def ik(self, pose, locked=None) -> np.ndarray:
        """Every solution for a 4x4 tool pose: an (n, dof) array of radians in [-pi, pi]."""
        p = self._in(as_pose(pose, self.name))
        out = np.empty((self.max_solutions, self.dof), dtype=self._dtype)
        if self.locked:
            v = self._in(as_locked(locked, self.locked, self.name, self._turns))
            n = self._ik(_ptr(p), _ptr(v), _ptr(out))
        else:
            if locked is not None:
                self._no_locked(locked)
            n = self._ik(_ptr(p), _ptr(out))
        return self._real(out[:max(n, 0)])

    def ik_limited(self, pose, locked=None) -> np.ndarray:
        """The solutions inside the joint limits: (n, dof), each joint at its in-range copy."""
        p = self._in(as_pose(pose, self.name))
        lk = self._locked(locked)
        out = np.empty((self.max_solutions, self.dof), dtype=self._dtype)
        n = self._limited(_ptr(p), *lk[:1], _ptr(out))
        return self._real(out[:max(n, 0)])

    def ik_nearest(self, pose, q_current, weights=None):
        """The in-limit solution nearest q_current (radians; Equation 40), or None."""
        p = self._in(as_pose(pose, self.name))
        q = self._in(as_q(q_current, self.dof, self.name, "q_current", self._turns))
        w = None if weights is None else self._in(as_q(weights, self.dof, self.name, "weights"))
        out = np.empty(self.dof, dtype=self._dtype)
        ok = self._nearest(_ptr(p), _ptr(q), None if w is None else _ptr(w), _ptr(out))
        return self._real(out) if ok == 1 else None

    def ik_batch(self, poses, locked=None, parallel=False):
        """Solve N poses (N, 4, 4): (solutions (N, max_solutions, dof), counts (N,)); row j of
        pose i is a solution for j < counts[i] and NaN beyond (zeros would read as a configuration).
        With parallel=True the poses are shared out over one thread per core (the C call releases
        the GIL)."""
        p = self._in(as_poses(poses, self.name))
        n = p.shape[0]
        lk = self._locked(locked, n)
        lv = lk[1] if lk else None
        sols = np.full((n, self.max_solutions, self.dof), np.nan, dtype=self._dtype)
        counts = np.zeros(n, dtype=np.intc)
        workers = min(os.cpu_count() or 1, n // PARALLEL_MIN) if parallel else 1
        if workers <= 1:
            self._batch(n, _ptr(p), *lk[:1], _ptr(sols), _ptr(counts))
            return self._real(sols), counts.astype(np.int64)
        edges = np.linspace(0, n, workers + 1).astype(int)
        list(_pool().map(lambda a, b: self._batch(b - a, _ptr(p[a:b]), *([] if lv is None else [_ptr(lv[a:b])]),
                                                  _ptr(sols[a:b]), _ptr(counts[a:b])),
                         edges[:-1], edges[1:]))
        return self._real(sols), counts.astype(np.int64)

    def ik_sampled(self, pose, n: int) -> np.ndarray:
        """Every solution with the one locked joint at n values across its limits: (m, dof)."""
        if len(self.locked) != 1:
            return super().ik_sampled(pose, n)
        n = int(n)
        if n < 0:
            raise ValueError(f"{self.name}: n must be a count >= 0, got {n}")
        p = self._in(as_pose(pose, self.name))
        out = np.empty((n * self.max_solutions, self.dof), dtype=self._dtype)
        m = self._sampled(_ptr(p), n, _ptr(out)) if n else 0
        return self._real(out[:max(m, 0)])

    def fk(self, q) -> np.ndarray:
        """The 4x4 tool pose for joint values q (dof,), radians."""
        qa = self._in(as_q(q, self.dof, self.name, "q", self._turns))
        pose = np.empty(16, dtype=self._dtype)
        self._fk(_ptr(qa), _ptr(pose))
        return self._real(pose.reshape(4, 4))

    def warmup(self, parallel: bool = False) -> float:
        """The library is compiled and loaded already: nothing to do (0 s)."""
        return 0.0


class NumbaSolver(Solver):
    """A generated Python module (numba) behind the same interface as CSolver; ``module`` is the
    module itself. (Its functions are bound on the instance, so that a call costs no more than
    the module's own; the methods of ``Solver`` document them.)"""

    def __init__(self, module, plan) -> None:
        self.module = module
        self.backend = "numba"
        self.real = "double"
        self.name, self.dof, self.max_solutions, self.plan = module.NAME, module.DOF, module.MAX_SOLUTIONS, plan
        self.locked = tuple(getattr(module, "LOCKED", ()))
        self.ik, self.ik_batch, self.fk = module.ik, module.ik_batch, module.fk  # type: ignore[method-assign]
        self.ik_limited, self.ik_nearest = module.ik_limited, module.ik_nearest  # type: ignore[method-assign]
        self.warmup = module.warmup  # type: ignore[method-assign]
        if hasattr(module, "ik_sampled"):
            self.ik_sampled = module.ik_sampled  # type: ignore[method-assign]


@functools.cache
def vector_flags() -> tuple[str, ...]:
    """The flags for this machine's 256-bit vectors, which ik_batch's SIMD lanes run in: AVX2
    and FMA where the processor has both (read from /proc/cpuinfo once a process), else none."""
    try:
        text = Path("/proc/cpuinfo").read_text(errors="replace")
    except OSError:
        return ()
    flags = next((line.split(":", 1)[1].split() for line in text.splitlines() if line.startswith("flags")), [])
    return ("-mavx2", "-mfma") if {"avx2", "fma"} <= set(flags) else ()


def compile_c(src_dir: Path, name: str) -> Path:
    """Compile ``<name>_ik.c`` in src_dir into a shared library (once); returns its path. A
    library built for this machine's vectors is named for them, so that a cache shared with a
    machine without them never loads it there."""
    vec = vector_flags()
    lib = src_dir / f"lib{name}_ik{'.avx2' if vec else ''}.so"
    src = src_dir / f"{name}_ik.c"
    if lib.exists() and lib.stat().st_mtime >= src.stat().st_mtime:
        return lib
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise IkgenError("no C compiler found (set CC or install cc/gcc) to build the C backend")
    tmp = lib.with_suffix(f".tmp{os.getpid()}.so")
    r = subprocess.run([cc, *C_FLAGS, *vec, "-o", str(tmp), str(src), "-lm"], capture_output=True, text=True)
    if r.returncode != 0:
        raise IkgenError(f"compiling {src} failed:\n{r.stderr.strip()}")
    tmp.replace(lib)
    return lib


def load_c(program: Program, directory: Path) -> CSolver:
    """The C backend's loader: compile the C rendered into ``directory`` and load it."""
    r = program.user
    limits = tuple(None if j.prismatic else j.limits for j in r.joints)
    return CSolver(compile_c(directory, r.name), r.name, r.dof, program.max_solutions, program.plan, program.real,
                   limits, program.lock.numbers if program.lock else ())


def load_numba(program: Program, directory: Path) -> NumbaSolver:
    """The numba backend's loader: import the Python module rendered into ``directory`` (once
    per robot hash and process; numba caches the machine code beside it)."""
    from ..codegen.render import robot_hash

    r = program.user
    modname = f"_ikgen_{r.name}_{robot_hash(program)}"
    if modname in sys.modules:
        return NumbaSolver(sys.modules[modname], program.plan)
    spec = importlib.util.spec_from_file_location(modname, directory / f"{r.name}_ik.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[modname] = mod
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    return NumbaSolver(mod, program.plan)


def compile(robot: "Robot | str | os.PathLike[str]", backend: str = DEFAULT_COMPILE_RUNTIME,  # noqa: A001
            tol: Tolerance | None = None, real: str = "double", lock: "Sequence[int] | None" = None) -> Solver:
    """Generate, build and load the solver of ``robot`` (a Robot, a built-in's name or a path, as
    ``ikgen.load`` takes) with the runtime ``backend`` (numba or c; see
    ``ikgen.codegen.backends``): a ``Solver`` with ik, ik_batch, ik_limited, ik_nearest and fk.
    The default, numba, needs no compiler and its solvers run inside Python; its first call of
    each function compiles it (seconds; cached on disk after). The CLI's default is C, which a
    command that runs once builds faster than numba compiles.
    ``real="float"`` builds the single-precision C solver (backend "c" only), to test from Python
    what a controller without a double-precision FPU will run. ``lock``: joints (1-based) whose
    values the solver's ik, ik_limited and ik_batch take as ``locked`` (``ikgen.method.lock``; a
    seven-joint robot gets one locked without it: ``solver.locked`` says which)."""
    from ..codegen.generate import build_program
    from ..codegen.render import render, robot_hash
    from ..robot.robotfile import load

    robot = load(robot)

    names = runtimes()
    if backend not in names:
        choices = " or ".join([", ".join(names[:-1]), names[-1]] if len(names) > 1 else names)
        raise ValueError(f"unknown backend {backend!r}: choose {choices}")
    spec = next(b for b in BACKENDS.values() if b.runtime == backend)
    precision.real(real)
    if real != "double" and not spec.reals:
        raise ValueError(f"the {backend} backend computes in double precision only: real={real!r} needs backend='c'")
    program = build_program(robot, tol, real=real, lock=lock)
    d = cache_dir() / f"{robot.name}-{robot_hash(program)}-{__version__}{'' if real == 'double' else '-' + real}"
    _write(d, render(program, spec.name))
    return spec.loader_function()(program, d)
