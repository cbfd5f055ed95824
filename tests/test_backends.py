"""The backend registry (ikgen/codegen/backends.py) and what rests on it: every backend's printer,
templates, files and loader exist and load; the language and runtime lists the CLI offers; a
backend registered here, with its own templates folder and printer and nothing else, renders and
loads; a node kind is one IR class plus one macro per language; the runtime tolerances reach the
generated code from one module; the generated fk is IR that reproduces the robot's FK."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
import textwrap
from dataclasses import dataclass
from typing import ClassVar

import jinja2
import numpy as np
import pytest
import sympy as sp

import ikgen
from ikgen.codegen import backends, ir, precision, render as render_mod
from ikgen.codegen.backends import BACKENDS, Backend, backend, languages, runtimes
from ikgen.codegen.fk import fk_nodes
from ikgen.codegen.generate import build_program
from ikgen.runtime import poses, tolerances


def _node_kinds() -> set[str]:
    return {cls.kind for cls in vars(ir).values()
            if isinstance(cls, type) and issubclass(cls, ir.Node) and cls is not ir.Node}


def test_languages_and_runtimes_are_the_cli_choices():
    assert languages() == ["python", "c"]
    assert runtimes() == ["numba", "c"]
    assert backends.DEFAULT_LANGUAGE == "all" and backends.DEFAULT_RUNTIME == "c"
    assert backends.DEFAULT_COMPILE_RUNTIME == "numba"


def test_backend_by_language_or_runtime_name():
    assert backend("python") is BACKENDS["python"]
    assert backend("numba") is BACKENDS["python"]
    assert backend("c") is BACKENDS["c"]
    with pytest.raises(ValueError, match=r"unknown backend 'fortran': choose from python, c, numba"):
        backend("fortran")


@pytest.mark.parametrize("name", list(BACKENDS))
def test_every_backend_printer_templates_files_and_loader_exist_and_load(name):
    b = BACKENDS[name]
    assert b.name == name
    printer = b.printer_class()("ur5_")
    x = sp.Symbol("x")
    assert printer.doprint(x * x) == "x*x"
    assert printer.constant(1e-6) == "1e-6"
    folder = render_mod.templates_dir() / b.templates
    assert folder.is_dir()
    for tpl, pattern in b.files:
        assert (folder / tpl).is_file(), tpl
        assert "{name}" in pattern
    assert callable(b.loader_function())
    assert b.loader.startswith("ikgen.runtime.")
    # every node kind (and the closing record) has its macro in the language's node macros
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(render_mod.templates_dir())))
    macros = env.get_template(f"{b.templates}/_nodes.j2").module
    for kind in _node_kinds() | {"end"}:
        assert callable(getattr(macros, kind, None)), f"{name}: no macro for {kind}"


def test_runtime_names_are_distinct():
    assert len(set(runtimes())) == len(BACKENDS)


def test_the_registry_loads_neither_sympy_nor_jinja2():
    code = "import sys, ikgen, ikgen.codegen.backends as b; b.languages(); print('sympy' in sys.modules, 'jinja2' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "False"]


# -- a backend that is only a registry entry, a templates folder and a printer ----------------------

FAKE_PRINTER = '''
from sympy.printing.str import StrPrinter


class FakePrinter(StrPrinter):
    def __init__(self, prefix):
        super().__init__()
        self.prefix = prefix

    def constant(self, x):
        return repr(x)


def load(program, directory):
    return ("loaded", program.robot.name, sorted(p.name for p in directory.iterdir()))
'''

FAKE_SOLVER = '''{% import "fake/_nodes.j2" as nodes %}
robot {{ name }}, {{ dof }} joints, at most {{ max_solutions }} solutions, rotation within {{ tol.ortho }}
solve:
{% for l in lines %}{{ nodes[l.kind](l) }}{% endfor %}
fk:
{% for l in fk_lines %}{{ nodes[l.kind](l) }}{% endfor %}
'''

FAKE_NODES = '''{% macro ind(d) %}{{ "  " * d }}{% endmacro %}
{% macro assign(l) %}
{{ ind(l.depth) }}let {{ l.var }} = {{ l.expr }}
{% endmacro %}
{% macro select(l) %}
{{ ind(l.depth) }}let {{ l.var }} = {{ l.cond }} ? {{ l.then }} : {{ l.other }}
{% endmacro %}
{% macro reject(l) %}
{{ ind(l.depth) }}reject {{ l.cond }}
{% endmacro %}
{% macro branch(l) %}
{{ ind(l.depth) }}branch {{ l.n }} over {{ l.sign }}
{% endmacro %}
{% macro comment(l) %}
{{ ind(l.depth) }}-- {{ l.text }}
{% endmacro %}
{% macro store(l) %}
{{ ind(l.depth) }}solution {{ l.values | join(", ") }}
{% endmacro %}
{% macro put(l) %}
{{ ind(l.depth) }}{{ l.target }} := {{ l.expr }}
{% endmacro %}
{% macro guard(l) %}
{{ ind(l.depth) }}when {{ l.cond }} may set {{ l.outputs | join(", ") }} (else {{ l.defaults | join(", ") }})
{% endmacro %}
{% macro endguard(l) %}
{{ ind(l.depth) }}end when
{% endmacro %}
{% macro update(l) %}
{{ ind(l.depth) }}{{ l.var }} := {{ l.expr }}
{% endmacro %}
{% macro trace(l) %}
{{ ind(l.depth) }}trace {{ l.expr }}
{% endmacro %}
{% macro end(l) %}
end at depth {{ l.depth }}
{% endmacro %}
'''


@pytest.fixture
def fake_backend(tmp_path, monkeypatch):
    """A backend "fake" (runtime "fakert"): its printer and loader in a module of its own, its
    templates in a folder of their own; registered in BACKENDS and nowhere else. (A cache of its
    own: the session's holds the other backends' files of the same robot.)"""
    monkeypatch.setenv("IKGEN_CACHE", str(tmp_path / "cache"))
    (tmp_path / "fakeprinter.py").write_text(FAKE_PRINTER)
    folder = tmp_path / "templates" / "fake"
    folder.mkdir(parents=True)
    (folder / "solver.txt.j2").write_text(FAKE_SOLVER)
    (folder / "_nodes.j2").write_text(FAKE_NODES)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setattr(render_mod, "templates_dir", lambda: tmp_path / "templates")
    b = Backend(name="fake", printer="fakeprinter:FakePrinter", templates="fake",
                files=(("solver.txt.j2", "{name}_ik.txt"),), runtime="fakert", loader="fakeprinter:load")
    monkeypatch.setitem(BACKENDS, "fake", b)
    return b


def test_a_registered_backend_renders_and_loads_with_no_other_file_touched(fake_backend):
    assert languages() == ["python", "c", "fake"] and runtimes() == ["numba", "c", "fakert"]
    assert backend("fakert") is fake_backend
    robot = ikgen.load("ur5")
    g = ikgen.generate(robot, "fake")
    assert list(g.files) == ["ur5_ik.txt"]
    text = g.files["ur5_ik.txt"]
    assert text.startswith("robot ur5, 6 joints, at most 8 solutions, rotation within 1e-06\nsolve:\n")
    assert "let r11 = pose[0, 0]\n" in text  # the pose entries are loaded by IR nodes too
    assert "branch 1 over sg1\n" in text and "  branch 2 over sg2\n" in text
    assert "solution " in text and "end at depth 3\n" in text
    fk = text.split("fk:\n")[1]
    assert fk.startswith("let q0 = q[0]\n") and "pose[2, 3] := " in fk and fk.endswith("end at depth 0\n")
    assert ikgen.compile(robot, "fakert") == ("loaded", "ur5", ["ur5_ik.txt"])


def test_a_new_node_kind_is_its_class_and_one_macro(fake_backend):
    @dataclass
    class Trace(ir.Node):
        kind: ClassVar[str] = "trace"
        expr: sp.Expr

    program = build_program(ikgen.load("ur5"))
    program.nodes.insert(0, Trace(sp.Symbol("r11") + 1))
    assert ir._node_exprs(program.nodes[0]) == [sp.Symbol("r11") + 1]
    text = render_mod.render(program, "fake")["ur5_ik.txt"]
    assert "\ntrace r11 + 1\n" in text


def test_unknown_language_and_runtime_name_the_choices():
    program = build_program(ikgen.load("ur5"))
    with pytest.raises(ValueError, match=r"unknown language 'fake': choose from python, c$"):
        render_mod.render(program, "fake")
    with pytest.raises(ValueError, match=r"choose from python, c or all"):
        ikgen.generate(ikgen.load("ur5"), "fake")
    with pytest.raises(ValueError, match=r"unknown backend 'python': choose numba or c$"):
        ikgen.compile(ikgen.load("ur5"), "python")


# -- tolerances: defined once, rendered into every language -------------------------------------------

def test_the_templates_take_the_tolerances_from_one_module(monkeypatch):
    program = build_program(ikgen.load("ur5"))
    before = render_mod.render(program, "c")["ur5_ik.c"]
    # (the slack is one of the tolerances that follow from the floating-point type)
    monkeypatch.setattr(precision, "DOUBLE_TOLERANCES", dataclasses.replace(precision.DOUBLE_TOLERANCES,
                                                                            limit_slack=3e-12))
    monkeypatch.setattr(tolerances, "ORTHO_TOL", 2e-6)
    monkeypatch.setattr(tolerances, "ROW_TOL", 4e-9)
    py = render_mod.render(program, "python")["ur5_ik.py"]
    c = render_mod.render(program, "c")
    assert "_LIMIT_SLACK = 3e-12\n" in py and "_ORTHO_TOL = 2e-6\n" in py and "_ROW_TOL = 4e-9\n" in py
    assert "max |R^T R - I| > 2e-6" in py and "by more than 4e-9" in py
    # the six uses of the slack change with it (other 1e-12 in the code are the solver's own)
    assert c["ur5_ik.c"].count("3e-12") == 6 and before.count("1e-12") - c["ur5_ik.c"].count("1e-12") == 6
    assert "max |R^T R - I| > 2e-6" in c["ur5_ik.h"] and "by more than 4e-9" in c["ur5_ik.h"]


def test_the_wrappers_pose_check():
    pose = ikgen.load("ur5").fk(np.array([0.1, -0.5, 0.7, 0.2, 0.9, -0.3]))
    assert poses.as_pose(pose.tolist(), "ur5").flags.c_contiguous
    mirror = pose.copy()
    mirror[:3, 2] *= -1.0
    with pytest.raises(ValueError, match=r"^ur5: the rotation part of the pose is a reflection \(det R = -1\), "
                                         r"not a rotation$"):
        poses.as_pose(mirror, "ur5")
    off = pose.copy()
    off[3, 1] = 2 * tolerances.ROW_TOL
    with pytest.raises(ValueError, match=r"bottom row .* \(within 1e-09\), got .* \(pose 1\)$"):
        poses.as_poses(np.stack([pose, off]), "ur5")
    with pytest.raises(ValueError, match=r"^ur5: poses hold NaN or infinite entries \(pose 0\)$"):
        poses.as_poses(np.full((1, 4, 4), np.nan), "ur5")
    with pytest.raises(ValueError, match=r"^ur5: q must be 6 finite numbers, got shape \(5,\)$"):
        poses.as_q(np.zeros(5), 6, "ur5", "q")


# -- the generated fk is IR ---------------------------------------------------------------------------

def _run(nodes: list, q: np.ndarray) -> np.ndarray:
    """The pose the fk nodes write for q, evaluated by sympy."""
    env: dict = {ir.Q[k]: sp.Float(v) for k, v in enumerate(q)}
    pose = np.eye(4)
    for nd in nodes:
        if isinstance(nd, ir.Assign):
            env[nd.var] = nd.expr.xreplace(env).evalf()
        else:
            assert isinstance(nd, ir.Put)
            i, j = (int(x) for x in nd.target.indices)
            pose[i, j] = float(nd.expr.xreplace(env).evalf())
    return pose


@pytest.mark.parametrize("name", ["ur5", "stanford", "gantry3", "puma560"])
def test_fk_nodes_reproduce_the_robot_fk(name):
    robot = ikgen.load(name)
    program = build_program(robot)
    nodes = fk_nodes(program)
    assert {type(nd) for nd in nodes} <= {ir.Assign, ir.Put}
    rng = np.random.default_rng(3)
    for _ in range(3):
        q = rng.uniform(-2.0, 2.0, robot.dof)
        np.testing.assert_allclose(_run(nodes, q), robot.fk(q), atol=1e-12 * max(1.0, robot.scale))


def test_fk_is_printed_by_the_node_macros():
    files = ikgen.generate(ikgen.load("ur5"), "all").files
    assert "    q0 = q[0]\n" in files["ur5_ik.py"] and "    pose[2, 3] = " in files["ur5_ik.py"]
    assert "    const double q0 = q[0];\n" in files["ur5_ik.c"] and "    pose[11] = " in files["ur5_ik.c"]
    assert "    pose[11] = " in files["ur5_ik.c"].split("void ur5_fk(")[1]


# -- the solver object: what help() and repr() say ---------------------------------------------------

@pytest.mark.compiles
@pytest.mark.parametrize("backend", ["numba", "c"])
def test_a_compiled_solver_documents_itself(backend):
    import pydoc

    from ikgen.runtime.compile import Solver

    solver = ikgen.compile("ur5", backend)
    assert isinstance(solver, Solver) and solver.real == "double"
    assert repr(solver) == f"<{type(solver).__name__} ur5: 6 joints, up to 8 solutions ({backend})>"
    text = pydoc.render_doc(solver, renderer=pydoc.plaintext)
    for method in ("ik(", "ik_limited(", "ik_nearest(", "ik_batch(", "fk("):
        assert f"|  {method}" in text, method
    assert "Every solution for a 4x4 tool pose" in text and "class {}(Solver)".format(type(solver).__name__) in text
    assert "Attributes: ``name``" in pydoc.render_doc(Solver, renderer=pydoc.plaintext)
    assert ikgen.compile.__annotations__["return"] in ("Solver", Solver)


@pytest.mark.compiles
def test_a_module_loaded_without_registering_it_leaves_no_cache_that_breaks_imports(tmp_path):
    """numba caches under the module's name: a load through importlib's module_from_spec alone
    (no sys.modules entry) once wrote a cache that every later import failed on ("No module named
    '<dynamic>'"). Now such a load compiles uncached, and a plain import after it works, warms up
    every function and caches them."""
    ikgen.generate("gantry3", "python", tmp_path)
    unregistered = textwrap.dedent(f"""
        import importlib.util
        spec = importlib.util.spec_from_file_location("anything", {str(tmp_path / "gantry3_ik.py")!r})
        m = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(m)
        print(len(m.ik(m.fk([0.1, 0.2, 0.3]))))
    """)
    plain = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(tmp_path)!r})
        import gantry3_ik
        seconds = gantry3_ik.warmup()
        assert isinstance(seconds, float) and seconds > 0
        print(len(gantry3_ik.ik(gantry3_ik.fk([0.1, 0.2, 0.3]))))
    """)
    for code in (unregistered, plain, unregistered, plain):
        r = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=600)
        assert r.returncode == 0 and r.stdout.split() == ["1"], r.stderr[-2000:]
    cached = {p.name.split("-")[0] for p in (tmp_path / "__pycache__").glob("*.nbi")}
    assert {"gantry3_ik._ik", "gantry3_ik._limited", "gantry3_ik._nearest", "gantry3_ik._solve_batch"} <= cached
