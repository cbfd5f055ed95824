"""Robot files are downloaded and passed around: nothing in one may become code. Robots whose
name and description are drawn from hostile alphabets generate C that compiles under -Werror and
defines exactly the documented symbols, and Python that imports with no side effect and holds
only the expected top-level definitions; the text shows each hostile string escaped."""

import ast
import dataclasses
import functools
import os
import shutil
import subprocess
import sys

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ikgen
from ikgen import cli
from ikgen.codegen.escape import c_comment, py_docstring
from ikgen.codegen.generate import build_program, write_files
from ikgen.codegen.render import render

HOSTILE = ['*/', '/*', '"""', "'''", '"', "'", "\\", "\n", "\r\n", "\t", "\x00", "??/", "\\\n", "\u202e",
           "\u2066", "\u200b", "{{ name }}", "{% if 1 %}", "{0}", "%s", "#", "//", "import os; os.system('echo PWNED')",
           "x */ int pwned = 1; /* ", "\"\"\" ; import os ; \"\"\"", "é θ", "\x1b"]
TEXT = st.lists(st.one_of(st.sampled_from(HOSTILE), st.text(min_size=1, max_size=3)), min_size=1, max_size=6).map("".join)
NAME = st.lists(st.one_of(st.sampled_from(HOSTILE), st.sampled_from(["ur", "5", "_Bool", "__x", "int", "class",
                                                                     "../etc", "/abs", "A"])),
                min_size=1, max_size=4).map("".join)

UR5_ROWS = [(0.089159, 0.0, 90), (0.0, -0.425, 0), (0.0, -0.39225, 0), (0.10915, 0.0, 90), (0.09465, 0.0, -90),
            (0.0823, 0.0, 0)]
C_SYMBOLS = {"ik", "ik_limited", "ik_nearest", "ik_outcome", "ik_batch", "fk"}
PY_TOP = {"ik", "ik_limited", "ik_nearest", "ik_batch", "fk", "warmup"}


def _robot(name: str, description: str) -> ikgen.Robot:
    data = {"name": name, "description": description, "convention": "standard", "length_unit": "m",
            "angle_unit": "deg", "joints": [{"d": d, "a": a, "alpha": al} for d, a, al in UR5_ROWS]}
    return ikgen.robotfile.from_dict(data, "hostile.toml")


@functools.cache
def _ur5_program():
    return build_program(_robot("ur5", ""))


def _usable(name: str) -> bool:
    try:
        ikgen.normalize_name(name)
    except ikgen.RobotError:
        return False
    return True


def _check_python(text: str, robot: ikgen.Robot, tmp_path) -> None:
    tree = ast.parse(text)
    top = set()
    for node in tree.body:
        if isinstance(node, ast.Expr):  # only the module docstring
            assert node is tree.body[0] and isinstance(node.value, ast.Constant)
        elif isinstance(node, (ast.Import, ast.ImportFrom)):
            mods = {a.name for a in node.names} if isinstance(node, ast.Import) else {node.module}
            assert mods <= {"math", "sys", "time", "numpy", "numba"}, mods
        elif isinstance(node, (ast.FunctionDef, ast.Assign, ast.AnnAssign)):
            top |= {node.name} if isinstance(node, ast.FunctionDef) else {
                t.id for t in (node.targets if isinstance(node, ast.Assign) else [node.target])}
        else:
            raise AssertionError(f"unexpected top-level statement {ast.dump(node)[:200]}")
    assert PY_TOP <= top
    assert f"Robot {robot.name} ({robot.description})," in ast.get_docstring(tree, clean=False)
    assert py_docstring(robot.description) in text


def _check_c(files: dict, robot: ikgen.Robot, tmp_path) -> None:
    c, h = files[f"{robot.name}_ik.c"], files[f"{robot.name}_ik.h"]
    shown = f"Robot {robot.name} ({c_comment(robot.description)}),"
    assert shown in c and shown in h
    for name, text in files.items():
        (tmp_path / name).write_text(text, encoding="utf-8")
    obj = tmp_path / "solver.o"
    r = subprocess.run(["cc", "-std=c99", "-trigraphs", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c",
                        str(tmp_path / f"{robot.name}_ik.c"), "-o", str(obj)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr[:3000]
    if shutil.which("nm"):
        out = subprocess.run(["nm", "-g", "--defined-only", str(obj)], capture_output=True, text=True).stdout
        syms = {line.split()[-1] for line in out.splitlines() if line.strip()}
        assert syms == {f"{robot.name}_{s}" for s in C_SYMBOLS}, syms


@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler (cc)")
@given(NAME, TEXT)
@settings(max_examples=40, derandomize=True, deadline=None, suppress_health_check=list(HealthCheck))
@pytest.mark.compiles
def test_hostile_names_and_descriptions_stay_data(tmp_path_factory, name, description):
    if not _usable(name):
        return
    robot = _robot(name, description)
    assert robot.name.isidentifier() and not robot.name.startswith("_")
    # names and descriptions do not change the maths: lower once, render each robot's text
    program = dataclasses.replace(_ur5_program(), robot=robot)
    files = {**render(program, "python"), **render(program, "c")}
    tmp = tmp_path_factory.mktemp("hostile")
    _check_python(files[f"{robot.name}_ik.py"], robot, tmp)
    _check_c({k: v for k, v in files.items() if k.endswith((".c", ".h"))}, robot, tmp)


def test_the_evil_robot_imports_without_running_anything(tmp_path):
    """The robot file of the report, generated through the CLI: importing its solver prints
    nothing and writes nothing, and the C declares no `pwned`."""
    evil = tmp_path / "evil.toml"
    rows = "".join(f"[[joints]]\nd = {d}\na = {a}\nalpha = {al}\n" for d, a, al in UR5_ROWS)
    evil.write_text('name = "evil"\n'
                    'description = "x */ int pwned = 1; /* \\n\\"\\"\\" ; import os; os.system(\'echo PWNED\') ; \\"\\"\\""\n'
                    'convention = "standard"\nlength_unit = "m"\nangle_unit = "deg"\n' + rows, encoding="utf-8")
    out = tmp_path / "out"
    assert cli.main(["generate", str(evil), "--out", str(out)]) == 0
    assert "pwned = 1;" not in (out / "evil_ik.c").read_text().split("*/", 1)[1]
    before = set(os.listdir(out))
    r = subprocess.run([sys.executable, "-c", "import evil_ik"], cwd=out, capture_output=True, text=True,
                       env={**os.environ, "NUMBA_DISABLE_JIT": "1", "PYTHONDONTWRITEBYTECODE": "1"})
    assert r.returncode == 0, r.stderr[-2000:]
    assert r.stdout == "" and "PWNED" not in r.stderr
    assert set(os.listdir(out)) == before


@pytest.mark.parametrize("bad", ["../x.c", "/etc/x.c", "a/b.c", "x\0.c", "..", ".", "", "a\\b.c"])
def test_generation_writes_only_bare_file_names(tmp_path, bad):
    with pytest.raises(ValueError, match="bare file name"):
        write_files(tmp_path / "out", {"ok.c": "int x;\n", bad: "boom\n"})
    assert not (tmp_path / "out").exists() or list((tmp_path / "out").iterdir()) == []
    assert sorted(p.name for p in tmp_path.iterdir()) in ([], ["out"])


def test_an_interrupted_write_leaves_the_old_solver(tmp_path, monkeypatch):
    """Each file is written beside its name and renamed over it: a failure part-way leaves
    the previous file whole and no temporary behind."""
    out = tmp_path / "out"
    write_files(out, {"r_ik.c": "old\n"})

    def fail(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="disk full"):
        write_files(out, {"r_ik.c": "new\n" * 1000})
    assert (out / "r_ik.c").read_text() == "old\n"
    assert [p.name for p in out.iterdir()] == ["r_ik.c"]
    monkeypatch.undo()
    assert write_files(out, {"r_ik.c": "new\n"}) == [out / "r_ik.c"]
    assert (out / "r_ik.c").read_text() == "new\n" and [p.name for p in out.iterdir()] == ["r_ik.c"]


XML_TEXT = st.lists(st.one_of(st.sampled_from([h for h in HOSTILE if h not in ("\x00", "\x1b")]),
                              st.text(st.characters(min_codepoint=0x20, max_codepoint=0x2fff, exclude_categories=("Cs",)),
                                      min_size=1, max_size=3)),
                    min_size=1, max_size=4).map("".join)


def _urdf(robot_name: str, links: list[str], joints: list[str]) -> str:
    """The UR5 table as a URDF: joint k sits at DH frame k-1 and turns about its z."""
    from xml.sax.saxutils import quoteattr

    out = [f"<robot name={quoteattr(robot_name)}>"] + [f"  <link name={quoteattr(n)}/>" for n in links]
    origins = [(0.0, 0.0, 0.0)] + UR5_ROWS
    for k, name in enumerate(joints):
        d, a, al = origins[k]
        kind = "revolute" if k < 6 else "fixed"
        out.append(f"  <joint name={quoteattr(name)} type=\"{kind}\"><parent link={quoteattr(links[k])}/>"
                   f"<child link={quoteattr(links[k + 1])}/><origin xyz=\"{a} 0 {d}\" rpy=\"{al * 3.141592653589793 / 180} 0 0\"/>"
                   + ("<axis xyz=\"0 0 1\"/><limit lower=\"-3\" upper=\"3\" effort=\"1\" velocity=\"1\"/>" if kind != "fixed" else "")
                   + "</joint>")
    return "\n".join(out + ["</robot>"]) + "\n"


@pytest.mark.compiles
@pytest.mark.skipif(shutil.which("cc") is None, reason="no C compiler (cc)")
@given(XML_TEXT, st.lists(XML_TEXT, min_size=8, max_size=8, unique=True), st.lists(XML_TEXT, min_size=7, max_size=7, unique=True))
@settings(max_examples=15, derandomize=True, deadline=None, suppress_health_check=list(HealthCheck))
def test_hostile_urdf_names_stay_data(tmp_path_factory, robot_name, links, joints):
    tmp = tmp_path_factory.mktemp("urdf")
    path = tmp / "hostile.urdf"
    path.write_text(_urdf(robot_name, links, joints), encoding="utf-8")
    try:
        robot = ikgen.load(str(path), base_link=links[0], tip_link=links[7])
    except ikgen.RobotError as e:  # a name the reader refuses: one line naming it
        assert "\n" not in str(e)
        return
    assert all(n in robot.description for n in joints[:6])
    program = dataclasses.replace(_ur5_program(), robot=robot)
    files = {**render(program, "python"), **render(program, "c")}
    _check_python(files[f"{robot.name}_ik.py"], robot, tmp)
    _check_c({k: v for k, v in files.items() if k.endswith((".c", ".h"))}, robot, tmp)


def test_errors_about_hostile_files_stay_one_inert_line(tmp_path, capsys):
    """A file name or field that holds line breaks or terminal escapes is named in the error
    escaped: one line, no escape sequence reaches the terminal."""
    bad = tmp_path / "arm\x1b[2J\u202e.toml"
    bad.write_text('name = "x"\nconvention = "standard"\nlength_unit = "m"\nangle_unit = "deg"\n'
                   'description = 3\n[[joints]]\nd = 0\na = 1\nalpha = 0\n', encoding="utf-8")
    assert cli.main(["show", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "\x1b" not in err and "\u202e" not in err
    assert "\\x1b[2J\\u202e.toml" in err and "description" in err
