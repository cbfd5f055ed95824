"""Emitters: render a lowered Program as source files, one template folder per backend.

The templates (``templates/<lang>/``) lay out each file; the sympy printers in
``ikgen.codegen.printers`` print the maths. Which languages there are, and each one's printer,
template folder and files, is the registry ``ikgen.codegen.backends``. IR nodes become line
records here, once for every language; each language prints a node kind with the macro of that
name in its ``_nodes.j2``.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections import Counter
from dataclasses import fields
from importlib import resources
from pathlib import Path
from types import SimpleNamespace

import jinja2
import sympy as sp

from .._version import __version__
from ..method.structure import axis_relations
from ..runtime import tolerances
from . import escape
from .backends import BACKENDS, require_real
from .escape import Untrusted
from .precision import REALS
from .printers import C_MATH
from .fk import exact_fk_nodes, exact_frames, fk_nodes
from .ir import HINT, POSE, Assign, Program, Wrap, _node_exprs, _uses


def templates_dir() -> Path:
    """The template folder: the installed ``ikgen.templates``, or, when ikgen runs from its
    source tree (where ``templates/`` sits beside the package), that folder."""
    repo = Path(__file__).resolve().parent.parent.parent
    if (repo / "pyproject.toml").is_file() and (repo / "templates" / "__init__.py").is_file():
        return repo / "templates"
    return Path(str(resources.files("ikgen.templates")))


def _env(escape_text) -> jinja2.Environment:
    """The templates' environment. Text from input files reaches the context only as
    ``Untrusted``, and the environment prints such a value through ``escape_text`` (the
    backend's escaper for its comments and docstrings) unless a template asks for a literal
    with the ``c_string`` or ``py_string`` filter: no template can print it raw by forgetting."""
    env = jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(templates_dir())),
        undefined=jinja2.StrictUndefined,
        keep_trailing_newline=True,
        trim_blocks=True,
        lstrip_blocks=True,
        finalize=lambda v: escape_text(v) if isinstance(v, Untrusted) else v,
    )
    env.filters.update(c_string=escape.c_string, py_string=escape.py_string)
    return env


def robot_hash(program: Program) -> str:
    """A short hash of everything about the robot that the solver depends on."""
    r = program.user
    data = {
        "joints": [[j.d, j.a, j.alpha, j.offset, j.type] for j in r.joints],
        "base": r.base_,
        "tool": r.tool_,
        "tol": [program.plan.tolerance.angle, program.plan.tolerance.length],
    }
    if r.has_exact:
        data["exact"] = [f.tolist() for f in r.frames()]
    if program.plan.reversed:
        data["reversed"] = True
    if program.lock is not None:
        data["locked"] = list(program.lock.numbers)
        data["free"] = program.plan.free
    if program.real != "double":
        data["real"] = program.real
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def _lines(nodes: list, printer) -> list[SimpleNamespace]:
    """The nodes as records for the templates' node macros: ``kind``, nesting ``depth``, ``n``
    (the node's ordinal among those of its kind, from 1) and every field of the node, printed:
    the names a node defines as names, expressions by ``printer``, text as it is (a node that
    closes a block is printed at the depth outside it). A last record of kind ``end`` closes the
    loops still open."""
    out = []
    depth = 0
    seen: Counter = Counter()
    for nd in nodes:
        seen[nd.kind] += 1
        depth -= nd.closes
        rec = dict(kind=nd.kind, depth=depth, n=seen[nd.kind])
        for f in fields(nd):
            v = getattr(nd, f.name)
            if f.name == "cond" and getattr(nd, "unless", False):
                v = sp.Not(v, evaluate=False)  # (not folded into the opposite test, which a NaN passes)
            if isinstance(v, sp.Symbol) and f.metadata.get("defines"):
                rec[f.name] = str(v)
            elif isinstance(v, sp.Basic):
                rec[f.name] = printer.doprint(v)
            elif isinstance(v, list):
                rec[f.name] = [printer.doprint(e) for e in v]
            else:
                rec[f.name] = v
        out.append(SimpleNamespace(**rec))
        depth += nd.opens
    out.append(SimpleNamespace(kind="end", depth=depth, n=1))
    return out


def _used(nodes: list) -> set:
    """Every symbol that ``nodes`` read."""
    return set().union(*(_uses(nd) for nd in nodes))


def _loads(program: Program, nodes: list) -> list[Assign]:
    """The solver's first nodes: read the pose entries (row-major) and the hint entries (cos,
    sin of each joint's theta) that ``nodes`` use; loading the others would be dead code (and a
    warning in C)."""
    used = _used(nodes)
    pose = [Assign(s, POSE[k // 4, k % 4]) for k, s in enumerate(program.inputs) if s in used]
    hint = [Assign(h, HINT[2 * k + i]) for k, pair in enumerate(program.hints) for i, h in enumerate(pair) if h in used]
    return pose + hint


def default_regenerate(robot) -> str:
    """The command that regenerates a built-in robot's solver; for any other robot, what to run it on."""
    from ..robot.robotfile import builtin_names, load

    if robot.name in builtin_names() and load(robot.name) == robot:
        return f"ikgen generate {robot.name}"
    return "ikgen generate <the robot file or URDF this was made from>"


def render(program: Program, lang: str, regenerate: str | None = None) -> dict[str, str]:
    """Source files for ``program`` in the language ``lang`` (a key of ``BACKENDS``):
    {file name: text}. ``regenerate``: the command the headers name (``default_regenerate``)."""
    if lang not in BACKENDS:
        raise ValueError(f"unknown language {lang!r}: choose from {', '.join(BACKENDS)}")
    spec = BACKENDS[lang]
    r = program.user  # the robot as the user sees it; program.robot is the chain the steps solve
    require_real(lang, program.real)
    real = REALS[program.real]
    printer = spec.printer_class()(f"{r.name}_")
    printer.suffix = real.suffix
    printer.ints = frozenset(nd.index for nd in program.nodes if getattr(nd, "index", ""))

    def lit(v: float) -> str:  # a number for an initialiser of the type's arrays
        return repr(float(v)) + real.suffix

    identity = tuple(tuple(float(i == j) for j in range(4)) for i in range(4))
    ctx = dict(
        version=__version__,
        regenerate=Untrusted(regenerate or default_regenerate(r)),
        name=r.name,
        NAME=r.name.upper(),
        description=Untrusted(r.description),
        dof=r.dof,
        max_solutions=program.max_solutions,
        hash=robot_hash(program),
        plan_lines=program.plan.describe().splitlines(),
        # (the robot's own axes; the plan's are those of the chain it solves)
        relations=(axis_relations(r, program.plan.tolerance) if program.plan.reversed or program.lock
                   else program.plan.relations),
        rows=[(k + 1, j.d, j.a, math.degrees(j.alpha), math.degrees(j.offset), j.type) for k, j in enumerate(r.joints)],
        base=r.base_,
        tool=r.tool_,
        base_is_identity=r.base_ == identity,
        tool_is_identity=r.tool_ == identity,
        inputs=[str(s) for s in program.inputs],
        uses_atan2=any(any(e.has(sp.atan2) for e in _node_exprs(nd)) for nd in program.nodes),
        uses_wrap=any(any(e.has(Wrap) for e in _node_exprs(nd)) for nd in program.nodes),
        math_macros=[(m, fn + real.suffix) for m, fn in C_MATH.items()],
        real=real.name,
        f=real.suffix,
        bits=real.bits,
        exp=SimpleNamespace(shift=real.exp_shift, mask=hex(real.exp_mask), top=hex(real.exp_mask + 1)),
        tiny=real.tiny + real.suffix,
        hint0=[lit(v) for j in r.joints for v in (math.cos(j.offset), math.sin(j.offset))],
        offsets=[lit(j.offset) for j in r.joints],
        limited=[("1" if j.limits else "0") for j in r.joints],
        sliding=[("1" if j.prismatic else "0") for j in r.joints],
        slides=[str(k + 1) for k, j in enumerate(r.joints) if j.prismatic],
        # the chain the closed form solves (the robot itself, unless joints are locked)
        chain_dof=program.chain.dof,
        chain_sliding=[("1" if j.prismatic else "0") for j in program.chain.joints],
        # (a joint without limits: 0 in C, whose float would overflow ±1e300; the Python module's
        # LOWER and UPPER keep ±1e300, which read as no limit)
        lower=[lit(j.limits[0]) if j.limits else ("0.0" + real.suffix if spec.reals else "-1e300") for j in r.joints],
        upper=[lit(j.limits[1]) if j.limits else ("0.0" + real.suffix if spec.reals else "1e300") for j in r.joints],
        lines=_lines(_loads(program, program.nodes) + program.nodes, printer),
        usual_lines=program.usual and _lines(_loads(program, program.usual) + program.usual, printer),
        fk_lines=_lines(exact_fk_nodes(r) if program.plan.reversed or program.lock else fk_nodes(program), printer),
        verify=program.verify,
        tolerance=program.plan.tolerance,
        tol=SimpleNamespace(**{k: printer.constant(v) for k, v in tolerances.template_values(real.tol).items()}),
        sing=printer.constant(real.tol.sing),
        verify_tol=printer.constant(real.tol.verify),
        size=f"{program.robot.scale:.4g}",
        far=printer.constant(tolerances.far(program.robot)),
        refine=program.plan.refined and SimpleNamespace(**{k: printer.constant(v) if isinstance(v, float) else v
                                                             for k, v in tolerances.refine_values(program.robot,
                                                                                                  real.tol).items()}),
        exact=([[lit(x) for x in f[:3].ravel()] for f in exact_frames(program.robot)]
               if program.plan.refined else []),
        reverse=_reverse(program, lit),
        lock=_lock(program, printer),
        # (the lanes are for double precision's 64-bit words; a single-precision batch runs _ik)
        lanes=_lanes(program, spec.printer_class()(f"{r.name}_"), printer.ints) if real.name == "double" else None,
    )
    env = _env(spec.text_escaper())
    # a literal in a comment reads as a number, without its type suffix (2.39 m, not 2.39f m)
    env.filters["text"] = lambda literal: literal.removesuffix(real.suffix) if real.suffix else literal
    return {pat.format(name=r.name): _unused_math_dropped(env.get_template(f"{spec.templates}/{tpl}").render(**ctx),
                                                          r.name.upper())
            for tpl, pat in spec.files}


def _lanes(program: Program, printer, ints: frozenset) -> SimpleNamespace | None:
    """The lane program of the usual pose's solver (``ikgen.codegen.lanes``), printed for the
    batch by ``printer`` (set to print lanes): None for a solver without one (refined, reversed,
    or no usual path)."""
    from .lanes import lanes

    if (not hasattr(printer, "lanes") or program.usual is None or program.plan.refined or program.plan.reversed
            or program.lock is not None):
        return None  # (a printer without ``lanes`` prints no lane program)
    printer.lanes, printer.ints = True, ints
    ln = lanes(program.usual)
    if ln is None:
        return None
    used = _used(ln.nodes)
    lines = _lines(ln.nodes, printer)[:-1]
    for rec in lines:  # (inside the loop over the lanes)
        rec.depth = rec.depth + 1 if getattr(printer, "blocks", True) else 1
    exprs = [e for nd in ln.nodes for e in _node_exprs(nd)]
    return SimpleNamespace(candidates=ln.candidates, lines=lines,
                           loads=[(str(s), k) for k, s in enumerate(program.inputs) if s in used],
                           max=any(e.has(sp.Max) for e in exprs), min=any(e.has(sp.Min) for e in exprs),
                           atan2=any(e.has(sp.atan2) for e in exprs))


def _reverse(program: Program, lit=repr) -> SimpleNamespace | None:
    """For a plan on the chain read from tool to base: what the solver's wrapper needs to turn a
    hint of the robot's joints into one of that chain's (its joint k is the robot's joint
    dof - 1 - k, 0-based, turned the other way: theta'_k = -theta_j + offset_j + offset'_k, so
    cos and sin of theta'_k are those of theta_j mixed by the constant's), and back."""
    if not program.plan.reversed:
        return None
    n = program.dof
    shift = [program.chain.joints[n - 1 - k].offset + program.robot.joints[k].offset for k in range(n)]
    return SimpleNamespace(cos=[lit(math.cos(c)) for c in shift], sin=[lit(math.sin(c)) for c in shift])


# A free joint's value where ik_nearest finds no solution at the current one: steps of doubling
# length from 1/64 rad (9 reach 8 rad, beyond any joint's range), then bisections to 1e-8 of that
FREE_FIRST_STEP = 1.0 / 64.0
FREE_STEPS = 9
FREE_BISECTIONS = 28


def _lock(program: Program, printer) -> SimpleNamespace | None:
    """For a solver with locked joints: what its wrapper needs (``ikgen.codegen.locked``): the
    target's lines, the locked joints (0-based), how many sit at the base end and at the tool end,
    the joints the steps solve (1-based) and the whole arm's far bound."""
    lk = program.lock
    if lk is None:
        return None
    from .locked import target_nodes

    many = len(lk.joints) > 1
    return SimpleNamespace(lines=_lines(target_nodes(lk), printer), joints=list(lk.joints), count=len(lk.joints),
                           head=lk.head, tail=lk.tail, unknowns=lk.chain.dof, first=lk.head + 1,
                           last=lk.head + lk.chain.dof, numbers=list(lk.numbers),
                           what=f"joint{'s' * many} {', '.join(map(str, lk.numbers))}",
                           far=printer.constant(tolerances.far(lk.robot)),
                           limited=all(lk.robot.joints[k].limits is not None for k in lk.joints),
                           # the free joint's search (ik_nearest): its first step, the doublings, the bisections
                           free=program.plan.free, first_step=printer.constant(FREE_FIRST_STEP), steps=FREE_STEPS,
                           bisections=FREE_BISECTIONS)


def _unused_math_dropped(text: str, upper: str) -> str:
    """The C maths macros that nothing below them calls, left out (clang's -Wunused-macros)."""
    for macro in C_MATH:
        name = f"{upper}_IK_{macro}"
        for fn in (C_MATH[macro], C_MATH[macro] + "f"):
            block = f"#ifndef {name}\n#define {name} {fn}\n#endif\n"
            if block in text and text.count(name) == 2:
                text = text.replace(block, "")
    return text
