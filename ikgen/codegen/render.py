"""Emitters: render a lowered Program as source files, one template folder per language.

The templates (``templates/<lang>/``) lay out each file; the sympy printers in
``ikgen.codegen.printers`` print the maths. A language is a template folder plus an entry in
``LANGUAGES`` naming its printer and the files it writes.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Callable

import jinja2
import sympy as sp

from .._version import __version__
from .ir import Assign, Branch, Comment, Program, Reject, Select, Store, Wrap, _node_exprs
from .printers import CPrinter, PyPrinter


@dataclass(frozen=True)
class Language:
    printer: Callable[[], object]
    files: tuple[tuple[str, str], ...]  # (template, output name pattern with {name})


LANGUAGES: dict[str, Language] = {
    "python": Language(PyPrinter, (("solver.py.j2", "{name}_ik.py"),)),
    "c": Language(CPrinter, (("solver.h.j2", "{name}_ik.h"), ("solver.c.j2", "{name}_ik.c"))),
}


def templates_dir() -> Path:
    """The template folder: the installed ``ikgen.templates``, or, when ikgen runs from its
    source tree (where ``templates/`` sits beside the package), that folder."""
    repo = Path(__file__).resolve().parent.parent.parent
    if (repo / "pyproject.toml").is_file() and (repo / "templates" / "__init__.py").is_file():
        return repo / "templates"
    return Path(str(resources.files("ikgen.templates")))


def _env() -> jinja2.Environment:
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(templates_dir())),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
    )


def robot_hash(program: Program) -> str:
    """A short hash of everything about the robot that the solver depends on."""
    r = program.robot
    data = {
        "joints": [[j.d, j.a, j.alpha, j.offset, j.type] for j in r.joints],
        "base": r.base_,
        "tool": r.tool_,
        "tol": [program.plan.tolerance.angle, program.plan.tolerance.length],
    }
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def _lines(program: Program, printer) -> list[dict]:
    """The program's nodes as printed lines with nesting depth, for the templates."""
    out = []
    depth = 0
    p = printer.doprint
    for nd in program.nodes:
        if isinstance(nd, Assign):
            out.append(dict(kind="assign", depth=depth, var=str(nd.var), expr=p(nd.expr), comment=nd.comment))
        elif isinstance(nd, Select):
            out.append(dict(kind="select", depth=depth, var=str(nd.var), cond=p(nd.cond), then=p(nd.then),
                            other=p(nd.other), comment=nd.comment))
        elif isinstance(nd, Reject):
            out.append(dict(kind="reject", depth=depth, cond=p(nd.cond), comment=nd.comment))
        elif isinstance(nd, Branch):
            out.append(dict(kind="branch", depth=depth, sign=str(nd.sign), comment=nd.comment))
            depth += 1
        elif isinstance(nd, Comment):
            out.append(dict(kind="comment", depth=depth, comment=nd.text))
        elif isinstance(nd, Store):
            out.append(dict(kind="store", depth=depth, values=[p(v) for v in nd.values]))
    out.append(dict(kind="end", depth=depth))
    return out


def _fk_lines(program: Program, printer) -> tuple[list[tuple[str, str]], list[str]]:
    """Straight-line FK from q for the generated fk(): frame after frame (one 4x4 product per
    joint, the same exact-alpha DH matrices the solver was derived from), not one expansion."""
    from ..robot.symbolic import dh as _dh, exact_matrix, exact_trig as _exact_trig

    r = program.robot
    pre: list[tuple[str, str]] = []
    M = exact_matrix(r.base)
    for k, j in enumerate(r.joints):
        q = sp.Symbol(f"q{k}")
        d, a, al = program.rows[k]
        if j.prismatic:  # theta fixed, d + q slides
            c, s = _exact_trig(j.offset)
            M = M * _dh(c, s, sp.Float(d) + q if d else q, a, al)
        else:
            th = q + sp.Float(j.offset) if j.offset else q
            c, s = sp.Symbol(f"c{k + 1}"), sp.Symbol(f"s{k + 1}")
            pre += [(str(c), printer.doprint(sp.cos(th))), (str(s), printer.doprint(sp.sin(th)))]
            M = M * _dh(c, s, d, a, al)
        if k == r.dof - 1:
            break
        nxt = sp.zeros(4, 4)
        for i in range(4):
            for jj in range(4):
                e = sp.expand(M[i, jj])
                if e.is_Number or e.is_Symbol:
                    nxt[i, jj] = e
                else:
                    v = sp.Symbol(f"m{k + 1}_{i + 1}{jj + 1}")
                    pre.append((str(v), printer.doprint(e)))
                    nxt[i, jj] = v
        M = nxt
    M = M * exact_matrix(r.tool)
    return pre, [printer.doprint(sp.expand(M[i, jj])) for i in range(3) for jj in range(4)]


def _used_inputs(program: Program) -> list[tuple[str, int]]:
    """The pose entries the program reads (name, row-major index): loading the others would be
    dead code (and a warning in C)."""
    used: set = set()
    for nd in program.nodes:
        for e in _node_exprs(nd):
            used |= e.free_symbols
    return [(str(s), (k // 4) * 4 + k % 4) for k, s in enumerate(program.inputs) if s in used]


def _used_hints(program: Program) -> list[tuple[str, int]]:
    """The hint entries (cos, sin of each joint's theta) the program reads, with their index."""
    used: set = set()
    for nd in program.nodes:
        for e in _node_exprs(nd):
            used |= e.free_symbols
    return [(str(h), 2 * k + i) for k, pair in enumerate(program.hints) for i, h in enumerate(pair) if h in used]


def render(program: Program, lang: str) -> dict[str, str]:
    """Source files for ``program`` in ``lang``: {file name: text}."""
    if lang not in LANGUAGES:
        raise ValueError(f"unknown language {lang!r}: choose from {', '.join(LANGUAGES)}")
    spec = LANGUAGES[lang]
    printer = spec.printer(f"{program.robot.name}_") if spec.printer is CPrinter else spec.printer()
    r = program.robot
    fk_pre, fk_out = _fk_lines(program, printer)
    ctx = dict(
        version=__version__,
        name=r.name,
        NAME=r.name.upper(),
        description=r.description,
        dof=r.dof,
        max_solutions=program.max_solutions,
        hash=robot_hash(program),
        plan_lines=program.plan.describe().splitlines(),
        relations=program.plan.relations,
        rows=[(k + 1, j.d, j.a, math.degrees(j.alpha), math.degrees(j.offset), j.type) for k, j in enumerate(r.joints)],
        base=r.base_,
        tool=r.tool_,
        base_is_identity=r.base_ == tuple(tuple(float(i == j) for j in range(4)) for i in range(4)),
        tool_is_identity=r.tool_ == tuple(tuple(float(i == j) for j in range(4)) for i in range(4)),
        inputs=[str(s) for s in program.inputs],
        used_inputs=_used_inputs(program),
        used_hints=_used_hints(program),
        uses_atan2=any(any(e.has(sp.atan2) for e in _node_exprs(nd)) for nd in program.nodes),
        uses_wrap=any(isinstance(nd, Store) and any(v.has(Wrap) for v in nd.values) for nd in program.nodes),
        hint0=[repr(v) for j in r.joints for v in (math.cos(j.offset), math.sin(j.offset))],
        offsets=[repr(j.offset) for j in r.joints],
        limited=[("1" if j.limits else "0") for j in r.joints],
        sliding=[("1" if j.prismatic else "0") for j in r.joints],
        lower=[repr(j.limits[0]) if j.limits else "-1e300" for j in r.joints],
        upper=[repr(j.limits[1]) if j.limits else "1e300" for j in r.joints],
        lines=_lines(program, printer),
        fk_pre=fk_pre,
        fk_out=fk_out,
        verify=program.verify,
        tolerance=program.plan.tolerance,
    )
    env = _env()
    return {pat.format(name=r.name): env.get_template(f"{lang}/{tpl}").render(**ctx) for tpl, pat in spec.files}
