"""Classify, lower and render: the whole generator behind `ikgen generate` and ikgen.generate."""

from __future__ import annotations

import contextlib
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from typing import TYPE_CHECKING, Sequence

from ..method.classify import Plan, classify
from . import precision
from .backends import BACKENDS, languages, require_real
from ..robot.model import Robot
from ..robot.robotfile import load
from ..method.structure import Tolerance

if TYPE_CHECKING:
    from .ir import Program

# The lowering and the emitters (sympy, jinja2: half a second to import) load on first use, so
# that `import ikgen` and the commands that only read robots start at once.


@dataclass(frozen=True)
class Generated:
    """What a generation produced: the plan, the program, the files and how long it took."""

    plan: Plan
    program: Program
    files: dict[str, str]  # file name -> text
    seconds: float
    paths: tuple[Path, ...] = ()


def build_program(robot: Robot, tol: Tolerance | None = None, verify: bool | None = None,
                  real: str = "double", lock: Sequence[int] | None = None) -> Program:
    """The optimised straight-line program for ``robot`` (raises NoClosedForm), computing in the
    floating-point type ``real`` (double or float: ``ikgen.codegen.precision``). ``lock``: joints
    (1-based) whose values the solver takes at run time (``ikgen.method.lock``; a seven-joint
    robot without it gets the classifier's choice)."""
    from ..method.lock import lock as lock_joints
    from ..method.reverse import reversed_robot
    from ..method.structure import default_tolerance
    from .ir import optimize
    from .lower import lower

    tol = tol or default_tolerance(robot)
    plan = classify(robot, tol, lock)
    locked = lock_joints(robot, plan.locked) if plan.locked else None
    chain = locked.chain if locked else robot
    if plan.reversed:
        program = optimize(lower(reversed_robot(chain, tol.angle), plan, verify, real))
        program.original = chain  # the chain as given: the solver's interface, limits and fk
    else:
        program = optimize(lower(chain, plan, verify, real))
    program.lock = locked
    return program


def _langs(lang: str) -> list[str]:
    """The languages ``lang`` stands for: itself, or every backend's for "all"."""
    names = languages()
    if lang == "all":
        return names
    if lang not in names:
        raise ValueError(f"unknown language {lang!r}: choose from {', '.join(names)} or all")
    return [lang]


def generate(robot: "Robot | str | os.PathLike[str]", lang: str = "all", out: str | Path | None = None,
             tol: Tolerance | None = None, verify: bool | None = None, regenerate: str | None = None,
             real: str = "double", lock: Sequence[int] | None = None) -> Generated:
    """Generate the solver of ``robot`` (a Robot, a built-in's name or a path, as ``ikgen.load``
    takes) in ``lang`` (a language of ``ikgen.codegen.backends``:
    python, c, or all of them); write it into ``out``
    when given. ``regenerate`` is the command the files' headers say regenerates them (without
    ``--lang``; default: ``ikgen generate <name>`` for a built-in robot, else a note to run ikgen
    on the robot's own file). ``real``: the floating-point type the solver computes in, double or
    float (single precision, for a controller whose FPU has only that; C only, and its tolerances
    follow from the type: ``ikgen.codegen.precision``). ``lock``: joints (1-based) whose values
    the solver takes at run time (``ikgen.method.lock``); a robot with seven joints gets one
    locked without it (``classify``). Raises ``NoClosedForm`` when the robot is outside the
    method."""
    from .render import render

    t0 = time.perf_counter()
    robot = load(robot)
    langs = _langs(lang)
    precision.real(real)  # (an unknown type: ValueError naming the choices)
    if lang == "all":  # every language that writes this type
        langs = [lg for lg in langs if real == "double" or BACKENDS[lg].reals]
    for lg in langs:  # (before the lowering, which takes the time)
        require_real(lg, real)
    program = build_program(robot, tol, verify, real, lock)
    files: dict[str, str] = {}
    for lg in langs:
        files.update(render(program, lg, regenerate))
    seconds = time.perf_counter() - t0
    paths = write_files(Path(out), files) if out is not None else []
    return Generated(program.plan, program, files, seconds, tuple(paths))


def write_files(directory: Path, files: dict[str, str], keep_same: bool = False) -> list[Path]:
    """Write ``files`` ({file name: text}) into ``directory`` and return their paths.

    A file name is a bare name (never a path: no separator, no ``..``, no NUL), so nothing is
    written outside ``directory``. Each file is written beside its final name and then renamed
    over it, so an interrupted generation leaves the old file or the new one, never half of
    one. With ``keep_same``, a file that already holds the same text is left untouched.
    """
    for name in files:
        if (not name or name in (".", "..") or "\0" in name or "/" in name or "\\" in name
                or Path(name).name != name):
            raise ValueError(f"refusing to write {name!r}: a generated file name must be a bare file name")
    directory.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, text in files.items():
        path = directory / name
        paths.append(path)
        if keep_same and path.is_file() and path.read_text(encoding="utf-8") == text:
            continue
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=directory)
        try:
            with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
                f.write(text)
            os.replace(tmp, path)
        except BaseException:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
            raise
    return paths
