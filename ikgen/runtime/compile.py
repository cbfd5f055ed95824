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
import importlib.util
import math
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

from .._version import __version__
from ..errors import IkgenError
from ..robot.model import Robot
from ..method.structure import Tolerance

C_FLAGS = ["-std=c99", "-O2", "-fPIC", "-shared"]


def cache_dir() -> Path:
    return Path(os.environ.get("IKGEN_CACHE", Path.home() / ".cache" / "ikgen"))


def _write(d: Path, files: dict[str, str]) -> None:
    d.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        p = d / name
        if not p.exists() or p.read_text() != text:
            tmp = p.with_suffix(p.suffix + f".tmp{os.getpid()}")
            tmp.write_text(text)
            tmp.replace(p)


# A pose given to ik is a rigid transform: the generated Python's _as_poses checks the same.
ORTHO_TOL = 1e-6  # max |R^T R - I|, and det R > 0
ROW_TOL = 1e-9  # the bottom row against [0 0 0 1]


def _check_pose(pose, name: str) -> np.ndarray:
    """pose as a C-contiguous (4, 4) float64 array, or ValueError: wrong shape or dtype, NaN/inf,
    a rotation part that is not orthonormal (max |R^T R - I| > ORTHO_TOL) or is a reflection,
    a bottom row off [0 0 0 1] by more than ROW_TOL. (The C _ik itself refuses only NaN/inf.)"""
    try:
        a = np.asarray(pose)
    except ValueError:  # ragged nested lists
        raise ValueError(f"{name}: pose must be an array of shape (4, 4), got a ragged sequence") from None
    if a.dtype.kind not in "iuf":
        raise ValueError(f"{name}: pose must hold real numbers, got dtype {a.dtype}")
    if a.shape != (4, 4):
        raise ValueError(f"{name}: pose must have shape (4, 4), got {a.shape}")
    p = np.ascontiguousarray(a, dtype=np.float64)
    # plain floats: a few hundred ns, where numpy's small-array calls cost microseconds each
    (r00, r01, r02, _), (r10, r11, r12, _), (r20, r21, r22, _), bottom = p.tolist()
    if not all(map(math.isfinite, (r00, r01, r02, r10, r11, r12, r20, r21, r22, *p[:3, 3].tolist(), *bottom))):
        raise ValueError(f"{name}: pose holds NaN or infinite entries")
    if max(abs(bottom[0]), abs(bottom[1]), abs(bottom[2]), abs(bottom[3] - 1.0)) > ROW_TOL:
        raise ValueError(f"{name}: the bottom row of the pose must be [0 0 0 1] (within {ROW_TOL:g}), got {bottom}")
    err = max(abs(r00 * r00 + r10 * r10 + r20 * r20 - 1.0), abs(r01 * r01 + r11 * r11 + r21 * r21 - 1.0),
              abs(r02 * r02 + r12 * r12 + r22 * r22 - 1.0), abs(r00 * r01 + r10 * r11 + r20 * r21),
              abs(r00 * r02 + r10 * r12 + r20 * r22), abs(r01 * r02 + r11 * r12 + r21 * r22))
    if err > ORTHO_TOL:
        raise ValueError(f"{name}: the rotation part of the pose is not orthonormal: max |R^T R - I| = "
                         f"{err:.3g} > {ORTHO_TOL:g}")
    det = r00 * (r11 * r22 - r12 * r21) - r01 * (r10 * r22 - r12 * r20) + r02 * (r10 * r21 - r11 * r20)
    if det <= 0:
        raise ValueError(f"{name}: the rotation part of the pose is a reflection (det R = {det:.6g}), not a rotation")
    return p


def _check_poses(q: np.ndarray, name: str) -> None:
    """_check_pose's checks on an (N, 4, 4) float64 array, vectorised; ValueError names the first bad pose."""
    bad = ~np.isfinite(q).all(axis=(1, 2))
    if bad.any():
        raise ValueError(f"{name}: poses hold NaN or infinite entries (pose {int(np.argmax(bad))})")
    row = np.abs(q[:, 3, :] - np.array([0.0, 0.0, 0.0, 1.0])).max(axis=1)
    if (row > ROW_TOL).any():
        i = int(np.argmax(row > ROW_TOL))
        raise ValueError(f"{name}: the bottom row of the pose must be [0 0 0 1] (within {ROW_TOL:g}), "
                         f"got {q[i, 3].tolist()} (pose {i})")
    r = q[:, :3, :3]
    err = np.abs(np.swapaxes(r, 1, 2) @ r - np.eye(3)).max(axis=(1, 2)) if len(q) else np.zeros(0)
    if (err > ORTHO_TOL).any():
        i = int(np.argmax(err > ORTHO_TOL))
        raise ValueError(f"{name}: the rotation part of the pose is not orthonormal: max |R^T R - I| = "
                         f"{err[i]:.3g} > {ORTHO_TOL:g} (pose {i})")
    det = np.linalg.det(r) if len(q) else np.zeros(0)
    if (det <= 0).any():
        i = int(np.argmax(det <= 0))
        raise ValueError(f"{name}: the rotation part of the pose is a reflection (det R = {det[i]:.6g}), "
                         f"not a rotation (pose {i})")


def _check_q(q, dof: int, name: str, what: str) -> np.ndarray:
    qa = np.ascontiguousarray(np.asarray(q, dtype=np.float64))
    if qa.shape != (dof,) or not np.all(np.isfinite(qa)):
        raise ValueError(f"{name}: {what} must be {dof} finite numbers, got shape {qa.shape}")
    return qa


def _ptr(a: np.ndarray) -> int:
    # the buffer's address as a plain int for a c_void_p argument: data_as() builds ctypes
    # pointer objects and costs about a microsecond a call
    return a.ctypes.data


class CSolver:
    """A generated C solver, compiled into a shared library and called through ctypes."""

    def __init__(self, lib_path: Path, name: str, dof: int, max_solutions: int, plan) -> None:
        self.name, self.dof, self.max_solutions, self.plan = name, dof, max_solutions, plan
        self.backend = "c"
        self.path = lib_path
        lib = ctypes.CDLL(str(lib_path))
        dptr = ctypes.c_void_p  # arrays are passed by address (_ptr); their dtypes are checked here
        self._ik = getattr(lib, f"{name}_ik")
        self._ik.argtypes = [dptr, dptr]
        self._ik.restype = ctypes.c_int
        self._batch = getattr(lib, f"{name}_ik_batch")
        self._batch.argtypes = [ctypes.c_size_t, dptr, dptr, dptr]
        self._batch.restype = None
        self._limited = getattr(lib, f"{name}_ik_limited")
        self._limited.argtypes = [dptr, dptr]
        self._limited.restype = ctypes.c_int
        self._nearest = getattr(lib, f"{name}_ik_nearest")
        self._nearest.argtypes = [dptr, dptr, dptr, dptr]
        self._nearest.restype = ctypes.c_int
        self._fk = getattr(lib, f"{name}_fk")
        self._fk.argtypes = [dptr, dptr]
        self._fk.restype = None
        self._lib = lib
        self._out = np.empty((max_solutions, dof))

    def ik(self, pose) -> np.ndarray:
        """Every solution for a 4x4 tool pose: an (n, dof) array of radians in [-pi, pi]."""
        p = _check_pose(pose, self.name)
        out = np.empty((self.max_solutions, self.dof))
        n = self._ik(_ptr(p), _ptr(out))
        return out[:max(n, 0)]

    def ik_limited(self, pose) -> np.ndarray:
        """The solutions inside the joint limits: (n, dof), each joint at its in-range copy."""
        p = _check_pose(pose, self.name)
        out = np.empty((self.max_solutions, self.dof))
        n = self._limited(_ptr(p), _ptr(out))
        return out[:max(n, 0)]

    def ik_nearest(self, pose, q_current, weights=None):
        """The in-limit solution nearest q_current (radians; Equation 40), or None."""
        p = _check_pose(pose, self.name)
        q = _check_q(q_current, self.dof, self.name, "q_current")
        w = None if weights is None else _check_q(weights, self.dof, self.name, "weights")
        out = np.empty(self.dof)
        ok = self._nearest(_ptr(p), _ptr(q), None if w is None else _ptr(w), _ptr(out))
        return out if ok == 1 else None

    def ik_batch(self, poses):
        """Solve N poses (N, 4, 4): (solutions (N, max_solutions, dof), counts (N,))."""
        try:
            a = np.asarray(poses)
        except ValueError:  # ragged nested lists
            raise ValueError(f"{self.name}: poses must be an array of shape (N, 4, 4), got a ragged sequence") from None
        if a.dtype.kind not in "iuf":
            raise ValueError(f"{self.name}: poses must hold real numbers, got dtype {a.dtype}")
        p = np.ascontiguousarray(a, dtype=np.float64)
        if p.ndim != 3 or p.shape[1:] != (4, 4):
            raise ValueError(f"{self.name}: poses must have shape (N, 4, 4), got {p.shape}")
        _check_poses(p, self.name)
        sols = np.zeros((p.shape[0], self.max_solutions, self.dof))
        counts = np.zeros(p.shape[0], dtype=np.intc)
        self._batch(p.shape[0], _ptr(p), _ptr(sols), _ptr(counts))
        return sols, counts.astype(np.int64)

    def fk(self, q) -> np.ndarray:
        """The 4x4 tool pose for joint values q (dof,), radians."""
        qa = np.ascontiguousarray(np.asarray(q, dtype=np.float64))
        if qa.shape != (self.dof,) or not np.all(np.isfinite(qa)):
            raise ValueError(f"{self.name}: q must be {self.dof} finite numbers, got shape {qa.shape}")
        pose = np.empty(16)
        self._fk(_ptr(qa), _ptr(pose))
        return pose.reshape(4, 4)


class NumbaSolver:
    """A generated Python/numba solver module behind the same interface as CSolver."""

    def __init__(self, module, plan) -> None:
        self.module = module
        self.backend = "numba"
        self.name, self.dof, self.max_solutions, self.plan = module.NAME, module.DOF, module.MAX_SOLUTIONS, plan
        self.ik, self.ik_batch, self.fk = module.ik, module.ik_batch, module.fk
        self.ik_limited, self.ik_nearest = module.ik_limited, module.ik_nearest


def compile_c(src_dir: Path, name: str) -> Path:
    """Compile ``<name>_ik.c`` in src_dir into a shared library (once); returns its path."""
    lib = src_dir / f"lib{name}_ik.so"
    src = src_dir / f"{name}_ik.c"
    if lib.exists() and lib.stat().st_mtime >= src.stat().st_mtime:
        return lib
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if not cc:
        raise IkgenError("no C compiler found (set CC or install cc/gcc) to build the C backend")
    tmp = lib.with_suffix(f".tmp{os.getpid()}.so")
    r = subprocess.run([cc, *C_FLAGS, "-o", str(tmp), str(src), "-lm"], capture_output=True, text=True)
    if r.returncode != 0:
        raise IkgenError(f"compiling {src} failed:\n{r.stderr.strip()}")
    tmp.replace(lib)
    return lib


def compile(robot: Robot, backend: str = "numba", tol: Tolerance | None = None):  # noqa: A001
    """Generate, build and load the solver of ``robot``: an object with ik, ik_batch and fk."""
    from ..codegen.render import render, robot_hash
    from ..codegen.generate import build_program

    if backend not in ("numba", "c"):
        raise ValueError(f"unknown backend {backend!r}: choose numba or c")
    program = build_program(robot, tol)
    key = f"{robot.name}-{robot_hash(program)}-{__version__}"
    d = cache_dir() / key
    if backend == "c":
        _write(d, render(program, "c"))
        return CSolver(compile_c(d, robot.name), robot.name, robot.dof, program.max_solutions, program.plan)
    _write(d, render(program, "python"))
    modname = f"_ikgen_{robot.name}_{robot_hash(program)}"
    if modname in sys.modules:
        return NumbaSolver(sys.modules[modname], program.plan)
    spec = importlib.util.spec_from_file_location(modname, d / f"{robot.name}_ik.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[modname] = mod
    spec.loader.exec_module(mod)  # type: ignore[union-attr]
    return NumbaSolver(mod, program.plan)
