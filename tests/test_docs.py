"""Every command and Python snippet of the documentation runs as written.

The pages: README.md, docs/*.md and CONTRIBUTING.md. A snippet is a fenced block whose language
is ``sh``, ``bash``, ``console`` or ``python``:

* ``sh`` / ``bash``: run by ``bash -euo pipefail``;
* ``console``: each ``$ `` line is a command, run the same way; the lines after it, up to the
  next command, are its expected output (stdout), compared line by line (trailing blanks
  ignored); a line ``...`` stands for any number of lines;
* ``python``: written to a file outside the working directory and run by this Python.

Each page runs in its own working directory: a copy of the repository's files without the
package (``examples/``, ``benchmarks/``, ``generated/``, ``tools/``, ``tests/``, ...), as in a
clone where ikgen is installed, plus ``ur5.urdf``, a UR5 in ur_description's style written by
tests/_urdf.py (the URDF page's snippets need a URDF and the repository has none).
A page's snippets run in order in that directory, so a later snippet may use what an earlier one
wrote (``solvers/``, a compiled program). Generated solvers are cached for the whole session
(IKGEN_CACHE, tests/conftest.py): a robot's numba solver is compiled once for every snippet that
uses it through ``ikgen.compile`` or ``ikgen ik --backend numba``.

Markers, on the line right before a block (an HTML comment, invisible on the rendered page):

* ``<!-- not run: REASON -->``: the block is not run (reported as skipped with the reason);
* ``<!-- requires: MODULE -->``: skipped when MODULE cannot be imported (an optional extra);
* ``<!-- file: NAME -->``: the block (any language, e.g. ``c`` or ``toml``) is written to NAME in
  the page's working directory before the snippets after it run.

``pip install ...`` steps are not re-run: a command line ``pip install ... && rest`` runs
``rest``, and a line that is only a ``pip install`` is left out. This test runs where ikgen and
its test dependencies are installed already; .ci/run runs the Quick start's install lines in
fresh virtual environments. A snippet that runs pytest is not run either (it would run the test
suite inside itself); it is reported as skipped.

Snippets that build a solver (a C compiler, numba, ``make``) are marked ``compiles``, and those
that run numba also ``numba``; the others are quick.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = ["README.md", *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").glob("*.md")), "CONTRIBUTING.md"]
RUN_LANGS = {"sh", "bash", "console", "python"}
TIMEOUT = 300  # seconds per snippet
# Not copied into a page's working directory: the package itself (it is installed: a copy would
# shadow it for ``python -m``), and what is not part of a clone.
SKIP_COPY = {".git", ".venv", "ikgen", "build", "dist", "__pycache__", ".pytest_cache", ".ruff_cache"}

FENCE = re.compile(r"^```([A-Za-z0-9_+-]*)[ \t]*$")
MARKER = re.compile(r"^<!--\s*(not run|requires|file)\s*:\s*(.*?)\s*-->$")
COMPILES = re.compile(r"\bikgen (ik|track)\b|\bcompile\(|\bfollow\(|\btrack\(|(^|[;&|\s])(cc|make)\s|"
                      r"benchmarks/|^import \w+_ik\b", re.M)
RUNS_PYTEST = re.compile(r"\bpytest\b")
NESTED = "IKGEN_DOCS_SNIPPET"  # set in the snippets' environment: a nested test run skips these tests
NUMBA = re.compile(r"[\"']numba[\"']|--backend numba|^import \w+_ik\b|benchmarks/run\.py", re.M)


@dataclass
class Block:
    page: str
    line: int  # 1-based line of the opening fence
    lang: str
    text: str
    marker: tuple[str, str] | None  # ("not run" | "requires" | "file", argument)

    @property
    def id(self) -> str:
        return f"{self.page}:{self.line}"


def blocks(page: str) -> list[Block]:
    path = ROOT / page
    if not path.is_file():
        return []
    lines = path.read_text(encoding="utf-8").splitlines()
    out, i = [], 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        start, lang = i, m.group(1).lower()
        j = i + 1
        while j < len(lines) and lines[j].strip() != "```":
            j += 1
        prev = next((lines[k].strip() for k in range(start - 1, -1, -1) if lines[k].strip()), "")
        mk = MARKER.match(prev)
        out.append(Block(page, start + 1, lang, "\n".join(lines[start + 1:j]) + "\n",
                         (mk.group(1), mk.group(2)) if mk else None))
        i = j + 1
    return out


ALL = [b for page in PAGES for b in blocks(page)]
FILES = [b for b in ALL if b.marker and b.marker[0] == "file"]
SNIPPETS = [b for b in ALL if b.lang in RUN_LANGS and not (b.marker and b.marker[0] == "file")]


def _params():
    out = []
    for b in SNIPPETS:
        marks = []
        if COMPILES.search(b.text) or NUMBA.search(b.text):
            marks.append(pytest.mark.compiles)
        if NUMBA.search(b.text):
            marks.append(pytest.mark.numba)
        out.append(pytest.param(b, id=b.id, marks=marks))
    return out


# -- the working directories -------------------------------------------------------------------
def _copy_repository(dest: Path) -> None:
    for entry in ROOT.iterdir():
        if entry.name in SKIP_COPY or entry.name.endswith(".egg-info") or entry.suffix == ".whl":
            continue
        if entry.is_dir():
            shutil.copytree(entry, dest / entry.name, ignore=shutil.ignore_patterns("__pycache__", "build"))
        else:
            shutil.copy2(entry, dest / entry.name)


def _write_urdf(dest: Path) -> None:
    from _urdf import ur5_joints, urdf_text

    (dest / "ur5.urdf").write_text(urdf_text("ur5", ur5_joints()), encoding="utf-8")


@pytest.fixture(scope="module")
def workdirs(tmp_path_factory):
    """page -> its working directory, made on first use."""
    made: dict[str, Path] = {}

    def get(page: str) -> Path:
        if page not in made:
            d = tmp_path_factory.mktemp("docs-" + re.sub(r"\W", "-", page))
            _copy_repository(d)
            _write_urdf(d)
            made[page] = d
        return made[page]

    return get


def _env() -> dict:
    env = dict(os.environ)
    bindir = str(Path(sys.executable).parent)  # the environment's ikgen, python and pip
    env["PATH"] = bindir + os.pathsep + env.get("PATH", "")
    env.pop("PYTHONPATH", None)
    env[NESTED] = "1"
    return env


def _write_files_before(block: Block, cwd: Path) -> None:
    """The file-marked blocks of the page that come before this snippet."""
    for f in FILES:
        if f.page == block.page and f.line < block.line:
            (cwd / f.marker[1]).write_text(f.text, encoding="utf-8")


# -- running -----------------------------------------------------------------------------------
def _without_pip(script: str) -> str:
    out = []
    for line in script.splitlines():
        while re.match(r"\s*pip install\b[^&]*&&\s*", line):
            line = re.sub(r"^\s*pip install\b[^&]*&&\s*", "", line)
        if re.match(r"\s*pip install\b", line):
            continue
        out.append(line)
    return "\n".join(out) + "\n"


def _run(argv, cwd: Path, what: str, stdin: str | None = None) -> subprocess.CompletedProcess:
    try:
        r = subprocess.run(argv, cwd=cwd, env=_env(), input=stdin, capture_output=True, text=True,
                           timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        pytest.fail(f"{what}: still running after {TIMEOUT} s")
    if r.returncode != 0:
        pytest.fail(f"{what}: exit status {r.returncode}\n--- stdout\n{r.stdout[-3000:]}\n--- stderr\n"
                    f"{r.stderr[-3000:]}", pytrace=False)
    return r


def _bash(script: str, cwd: Path, what: str) -> subprocess.CompletedProcess:
    return _run(["bash", "-euo", "pipefail", "-s"], cwd, what, stdin=script)


def _console(block: Block) -> list[tuple[str, list[str]]]:
    """[(command, expected output lines)]; a command may continue over lines ending in a backslash."""
    items: list[tuple[str, list[str]]] = []
    lines = block.text.splitlines()
    i = 0
    while i < len(lines):
        line = lines[i]
        if line.startswith("$ "):
            cmd = line[2:]
            while cmd.endswith("\\") and i + 1 < len(lines):
                i += 1
                cmd = cmd[:-1] + " " + lines[i].strip()
            items.append((cmd, []))
        elif items:
            items[-1][1].append(line.rstrip())
        elif line.strip():
            raise AssertionError(f"{block.id}: a console block starts with a '$ ' command, got {line!r}")
        i += 1
    return items


def _matches(expected: list[str], got: list[str]) -> bool:
    """Line by line; '...' matches any run of lines (including none)."""
    while expected and not expected[-1]:
        expected = expected[:-1]
    if not expected:
        return not got
    if expected[0] == "...":
        return any(_matches(expected[1:], got[k:]) for k in range(len(got) + 1))
    return bool(got) and got[0] == expected[0] and _matches(expected[1:], got[1:])


@pytest.mark.parametrize("block", _params())
def test_snippet_runs(block: Block, workdirs, tmp_path):
    if os.environ.get(NESTED):
        pytest.skip("a snippet of the documentation runs the tests: not again inside it")
    if block.marker and block.marker[0] == "not run":
        pytest.skip(f"not run: {block.marker[1]}")
    if RUNS_PYTEST.search(block.text):
        pytest.skip("runs the test suite (not inside the test suite)")
    if block.marker and block.marker[0] == "requires" and importlib.util.find_spec(block.marker[1]) is None:
        pytest.skip(f"needs {block.marker[1]}, which is not installed")
    cwd = workdirs(block.page)
    _write_files_before(block, cwd)
    what = f"{block.id} ({block.lang})"
    if block.lang == "python":
        script = tmp_path / "snippet.py"
        script.write_text(block.text, encoding="utf-8")
        _run([sys.executable, str(script)], cwd, what)
    elif block.lang == "console":
        for cmd, expected in _console(block):
            r = _bash(_without_pip(cmd), cwd, f"{what}: $ {cmd}")
            got = [ln.rstrip() for ln in r.stdout.splitlines()]
            while got and not got[-1]:
                got.pop()
            assert _matches(expected, got), (f"{what}: $ {cmd}\n--- the page shows\n" + "\n".join(expected)
                                             + "\n--- it prints\n" + "\n".join(got))
    else:
        _bash(_without_pip(block.text), cwd, what)


# -- the rules above, checked on the pages themselves ---------------------------------------------
def test_every_page_has_runnable_snippets_and_few_are_skipped():
    pages = {b.page for b in SNIPPETS}
    assert "README.md" in pages and len(pages) >= 6, sorted(pages)
    skipped = [b.id for b in SNIPPETS if b.marker and b.marker[0] == "not run"]
    assert len(skipped) <= max(3, len(SNIPPETS) // 10), f"too many snippets not run: {skipped}"
    for b in ALL:
        if b.marker and b.marker[0] == "file":
            assert re.fullmatch(r"[\w.-]+", b.marker[1]), f"{b.id}: file marker needs a plain file name"


def test_no_unclosed_fences_or_unknown_markers():
    for page in PAGES:
        path = ROOT / page
        if not path.is_file():
            continue
        text = path.read_text(encoding="utf-8")
        fences = [ln for ln in text.splitlines() if ln.startswith("```")]
        assert len(fences) % 2 == 0, f"{page}: an unclosed ``` fence"
        for m in re.finditer(r"<!--\s*([a-z ]+?)\s*:", text):
            assert m.group(1) in {"not run", "requires", "file"}, f"{page}: unknown marker {m.group(0)!r}"


def test_relative_links_resolve():
    """Links between the pages, and to files of the repository, point at something."""
    for page in PAGES:
        path = ROOT / page
        if not path.is_file():
            continue
        for target in re.findall(r"\]\(([^)\s]+)\)", path.read_text(encoding="utf-8")):
            if re.match(r"[a-z]+:", target) or target.startswith("#"):
                continue
            file = target.split("#", 1)[0]
            if file == "CONTRIBUTING.md" or file.endswith("/CONTRIBUTING.md"):
                continue  # written separately; it may not exist yet
            assert (path.parent / file).exists(), f"{page}: link to {target} does not resolve"
