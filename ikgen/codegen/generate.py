"""Classify, lower and render: the whole generator behind `ikgen generate` and ikgen.generate."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from typing import TYPE_CHECKING

from ..method.classify import Plan, classify
from .backends import languages
from ..robot.model import Robot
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


def build_program(robot: Robot, tol: Tolerance | None = None, verify: bool | None = None) -> Program:
    """The optimised straight-line program for ``robot`` (raises NoClosedForm)."""
    from .ir import optimize
    from .lower import lower

    plan = classify(robot, tol)
    return optimize(lower(robot, plan, verify))


def _langs(lang: str) -> list[str]:
    """The languages ``lang`` stands for: itself, or every backend's for "all"."""
    names = languages()
    if lang == "all":
        return names
    if lang not in names:
        raise ValueError(f"unknown language {lang!r}: choose from {', '.join(names)} or all")
    return [lang]


def generate(robot: Robot, lang: str = "all", out: str | Path | None = None,
             tol: Tolerance | None = None, verify: bool | None = None) -> Generated:
    """Generate the solver of ``robot`` in ``lang`` (a language of ``ikgen.codegen.backends``:
    python, c, or all of them); write it into ``out``
    when given. Raises ``NoClosedForm`` when the robot is outside the method."""
    from .render import render

    t0 = time.perf_counter()
    langs = _langs(lang)
    program = build_program(robot, tol, verify)
    files: dict[str, str] = {}
    for lg in langs:
        files.update(render(program, lg))
    seconds = time.perf_counter() - t0
    paths: list[Path] = []
    if out is not None:
        d = Path(out)
        d.mkdir(parents=True, exist_ok=True)
        for name, text in files.items():
            p = d / name
            p.write_text(text)
            paths.append(p)
    return Generated(program.plan, program, files, seconds, tuple(paths))
