"""The code-generation backends: one entry per language, everything else reads this registry.

A backend is its sympy printer, its template folder (``templates/<templates>/``), the files it
writes, and the ``ikgen.compile`` runtime that builds and loads what it wrote. Adding one is an
entry here plus its templates folder and its printer class; the renderer, ``ikgen generate``'s
language list, ``ikgen.compile``'s loader selection and the CLI's choices all follow.

Importing this module loads neither sympy nor jinja2: printers and loaders are named as
``"module:attribute"`` strings and imported on first use.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Backend:
    """One language the generator writes and the runtime that loads it."""

    name: str  # the --lang value: "python", "c"
    printer: str  # "module:Class" of its sympy printer; constructed as Class(prefix)
    templates: str  # its folder under templates/
    files: tuple[tuple[str, str], ...]  # (template, output name pattern with {name})
    runtime: str  # the ikgen.compile backend that loads it
    loader: str  # "module:function" in ikgen.runtime: loader(program, directory) -> solver
    # "module:function" that escapes text from input files (names, descriptions) wherever this
    # language's templates print it: its comments and docstrings
    text: str = "ikgen.codegen.escape:c_comment"
    # it also writes solvers that compute in single precision (``--real float``)
    reals: bool = False

    def printer_class(self) -> type:
        """The printer class, imported now."""
        return _resolve(self.printer)

    def text_escaper(self) -> Any:
        """The escaper of input text for this language's comments, imported now."""
        return _resolve(self.text)

    def loader_function(self) -> Any:
        """The loader, imported now: ``loader(program, directory)`` builds and loads the solver
        from the files this backend rendered into ``directory``."""
        return _resolve(self.loader)


BACKENDS: dict[str, Backend] = {
    "python": Backend(
        name="python",
        printer="ikgen.codegen.printers:PyPrinter",
        templates="python",
        files=(("solver.py.j2", "{name}_ik.py"),),
        runtime="numba",
        loader="ikgen.runtime.compile:load_numba",
        text="ikgen.codegen.escape:py_docstring",
    ),
    "c": Backend(
        name="c",
        printer="ikgen.codegen.printers:CPrinter",
        templates="c",
        files=(("solver.h.j2", "{name}_ik.h"), ("solver.c.j2", "{name}_ik.c")),
        runtime="c",
        loader="ikgen.runtime.compile:load_c",
        text="ikgen.codegen.escape:c_comment",
        reals=True,
    ),
}

# The defaults the CLI and ikgen.compile have always had.
DEFAULT_LANGUAGE = "all"  # ikgen generate --lang
DEFAULT_RUNTIME = "c"  # ikgen ik / ikgen track --backend
DEFAULT_COMPILE_RUNTIME = "numba"  # ikgen.compile(robot, backend=...)

_RUNTIME_ORDER = ("numba", "c")  # the order the CLI has always listed them in


def require_real(lang: str, real: str) -> None:
    """ValueError unless the language ``lang`` writes solvers that compute in ``real``: every one
    in double precision, those with ``reals`` in float too."""
    if real != "double" and not BACKENDS[lang].reals:
        writes = ", ".join(n for n, b in BACKENDS.items() if b.reals)
        raise ValueError(f"the {lang} solver computes in double precision only; single precision is written "
                         f"in {writes} (--lang {writes})")


def languages() -> list[str]:
    """The --lang choices of ``ikgen generate``, without "all"."""
    return list(BACKENDS)


def runtimes() -> list[str]:
    """The ikgen.compile backends, also the --backend choices of ``ikgen ik``."""
    names = [b.runtime for b in BACKENDS.values()]
    return sorted(names, key=lambda n: (_RUNTIME_ORDER.index(n) if n in _RUNTIME_ORDER else len(_RUNTIME_ORDER),
                                        names.index(n)))


def backend(name: str) -> Backend:
    """The backend of a language name (python, c) or a runtime name (numba, c)."""
    if name in BACKENDS:
        return BACKENDS[name]
    for b in BACKENDS.values():
        if b.runtime == name:
            return b
    choices = sorted(set(languages()) | set(runtimes()), key=(languages() + runtimes()).index)
    raise ValueError(f"unknown backend {name!r}: choose from {', '.join(choices)}")


def _resolve(ref: str) -> Any:
    module, _, attr = ref.partition(":")
    return getattr(importlib.import_module(module), attr)
