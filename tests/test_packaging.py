"""The package's metadata and the README's promises: what .ci/run and a fresh clone rely on."""

import re
import shlex
import tomllib
from pathlib import Path

import pytest

from ikgen import cli, load

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text(encoding="utf-8")
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def quick_start_commands():
    section = README.split("## Quick start", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```[a-z]*\n(.*?)```", section, flags=re.S)
    return [b.strip() for b in blocks]


def test_every_subpackage_is_listed_in_pyproject():
    # setuptools installs only the packages listed; a new ikgen/<pkg>/ must be added there.
    found = {".".join(p.parent.relative_to(ROOT).parts) for p in (ROOT / "ikgen").rglob("__init__.py")}
    missing = found - set(PYPROJECT["tool"]["setuptools"]["packages"])
    assert not missing, f"add {sorted(missing)} to [tool.setuptools] packages in pyproject.toml"
    assert PYPROJECT["tool"]["setuptools"]["package-dir"]["ikgen.templates"] == "templates"


def test_console_script_and_dependencies():
    project = PYPROJECT["project"]
    assert project["scripts"] == {"ikgen": "ikgen.cli:main"}
    assert project["requires-python"] == ">=3.11"
    names = {re.split(r"[<>=!~ ]", d)[0] for d in project["dependencies"]}
    assert names == {"numpy", "sympy", "jinja2", "numba", "pyyaml"}


def test_quick_start_has_exactly_two_one_line_commands():
    commands = quick_start_commands()
    assert len(commands) == 2 and all("\n" not in c for c in commands)
    assert commands[0].startswith("pip install . && ikgen ")
    assert commands[1] == 'pip install ".[test]" && python -m pytest -q'


def test_ci_runs_the_readme_test_command_verbatim():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert ci.startswith("#!/usr/bin/env bash\n") and "set -euo pipefail" in ci
    assert quick_start_commands()[1] in ci.splitlines()
    assert (ROOT / ".ci" / "run").stat().st_mode & 0o111


@pytest.mark.compiles
def test_quick_start_ikgen_commands_run(capsys, tmp_path, monkeypatch):
    # The install-free part of the first command; .ci/run runs the whole line in a fresh venv.
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("IKGEN_CACHE", str(tmp_path / "cache"))
    parts = [shlex.split(p) for p in quick_start_commands()[0].split("&&")]
    ikgen_parts = [p[1:] for p in parts if p[0] == "ikgen"]
    assert len(ikgen_parts) == len(parts) - 1
    for argv in ikgen_parts:
        assert cli.main(argv) == 0
    out = capsys.readouterr().out
    assert "z1ᵃ ⊥ z2 ∥ z3 ∥ z4ᵃ ⊥ z5ᵃ ⊥ z6" in out
    assert (tmp_path / "solvers" / "kingkong_ik.c").is_file() and (tmp_path / "solvers" / "kingkong_ik.py").is_file()
    # Table 19's row 4 is the start configuration itself
    assert "8 solutions" in out and "-60.0000   120.0000  -135.0000   -45.0000  -45.0000" in out


def test_robot_file_example_loads(tmp_path):
    # the first robot file of the manual's Robot files page (the README links to it)
    robots_page = (ROOT / "docs" / "robots.md").read_text(encoding="utf-8")
    example = re.search(r"```toml\n(.*?)```", robots_page, flags=re.S).group(1)
    path = tmp_path / "example.toml"
    path.write_text(example, encoding="utf-8")
    robot = load(path)
    assert robot.name == "ur5" and robot.dof == 1 and robot.tool[2, 3] == 0.1


def test_templates_and_generated_folders_exist():
    assert (ROOT / "templates" / "README.md").is_file()
    assert (ROOT / "generated" / "README.md").is_file()
    globs = PYPROJECT["tool"]["setuptools"]["package-data"]
    assert "robots/*.toml" in globs["ikgen.robot"] and "**/*.j2" in globs["ikgen.templates"]



def test_the_package_is_marked_typed():
    """ikgen/py.typed (PEP 561) installs with the package, so type checkers read its hints."""
    assert (ROOT / "ikgen" / "py.typed").is_file()
    assert "py.typed" in PYPROJECT["tool"]["setuptools"]["package-data"]["ikgen"]
