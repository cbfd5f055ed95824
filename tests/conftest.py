"""Test-wide setup: generated solvers are built in a throw-away cache, never in ~/.cache/ikgen;
the ``compiles`` tier; numba tests last in their module.

Tiers: a test that runs a C compiler or numba's JIT (it builds a generated solver, or C source
the generator wrote), or regenerates every built-in's solver (tests/test_golden.py), is marked
``compiles``; the rest are the fast unit tier:

    python -m pytest -q -m "not compiles"   # the fast tier
    python -m pytest -q                     # everything

Marked automatically: every test marked ``numba`` and every test with a ``backend`` parameter.
Marked by hand: ``pytestmark = pytest.mark.compiles`` in a module that compiles throughout,
``@pytest.mark.compiles`` on a single test. When the selection excludes ``compiles``, a test
that starts a C compiler (cc, gcc, clang, make) or imports numba fails, naming what it ran: the
fast tier stays fast, and a missing mark shows the first time the fast tier runs.
"""

import os
import subprocess
import sys

import pytest

COMPILERS = {"cc", "c99", "gcc", "clang", "tcc", "make"}


@pytest.fixture(scope="session", autouse=True)
def ikgen_cache(tmp_path_factory):
    """IKGEN_CACHE points at a fresh temporary directory for the whole session."""
    old = os.environ.get("IKGEN_CACHE")
    path = tmp_path_factory.mktemp("ikgen-cache")
    os.environ["IKGEN_CACHE"] = str(path)
    yield path
    if old is None:
        os.environ.pop("IKGEN_CACHE", None)
    else:
        os.environ["IKGEN_CACHE"] = old


def pytest_configure(config):
    config.addinivalue_line(
        "markers", "numba(*robots): the test runs numba solvers (of these robots, or of its parameter's robot)")
    config.addinivalue_line(
        "markers", "compiles: the test runs a C compiler or numba's JIT (a generated solver), or regenerates "
                   "solvers in bulk; -m 'not compiles' runs the fast tier without them")


def _compiles(item) -> bool:
    params = item.callspec.params if hasattr(item, "callspec") else {}
    return (item.get_closest_marker("compiles") is not None or item.get_closest_marker("numba") is not None
            or "backend" in params)


def pytest_collection_modifyitems(items):
    """Mark the tests that compile (see the module docstring). Within each test module, tests marked
    numba run after the others: a module may compile their solvers in a background process
    meanwhile (tests/_oracle.py, start_numba_warmup)."""
    for item in items:
        if _compiles(item) and item.get_closest_marker("compiles") is None:
            item.add_marker(pytest.mark.compiles)
    first: dict = {}
    for i, item in enumerate(items):
        first.setdefault(getattr(item, "module", None), i)
    items[:] = sorted(items, key=lambda it: (first[getattr(it, "module", None)], it.get_closest_marker("numba") is not None))


def _fast_tier(config) -> bool:
    return "not compiles" in " ".join((config.getoption("markexpr", "") or "").split())


class CompilesUnmarked(BaseException):
    """Raised in the fast tier where a test starts a C compiler or imports numba. Not an
    Exception: neither the test's own ``except Exception`` nor hypothesis (which would shrink,
    compiling again and again) catches it."""


class _NoNumba:
    """A meta path finder that refuses to import numba, recording the attempt."""

    def __init__(self, ran):
        self.ran = ran

    def find_spec(self, name, path=None, target=None):
        if name == "numba" or name.startswith("numba."):
            self.ran.append("numba")
            raise CompilesUnmarked("numba imported in the fast tier")
        return None


@pytest.hookimpl(wrapper=True)
def pytest_runtest_call(item):
    """In the fast tier, a test that compiles fails at once: it needs the compiles mark."""
    if not _fast_tier(item.config) or item.get_closest_marker("compiles") is not None:
        return (yield)
    ran = []
    init = subprocess.Popen.__init__

    def watched(self, args, *a, **kw):
        argv = [args] if isinstance(args, (str, bytes, os.PathLike)) else list(args)
        exe = os.path.basename(os.fsdecode(argv[0])) if argv else ""
        if exe in COMPILERS or exe.startswith(("gcc-", "clang-")):
            ran.append(exe)
            raise CompilesUnmarked(f"{exe} started in the fast tier")
        return init(self, args, *a, **kw)

    finder = None if "numba" in sys.modules else _NoNumba(ran)
    subprocess.Popen.__init__ = watched
    if finder:
        sys.meta_path.insert(0, finder)
    try:
        result = yield
    except BaseException:
        if not ran:
            raise
        result = None
    finally:
        subprocess.Popen.__init__ = init
        if finder:
            sys.meta_path.remove(finder)
    if ran:
        pytest.fail(f"{item.nodeid} ran {', '.join(sorted(set(ran)))} without the compiles mark: mark it "
                    "@pytest.mark.compiles (or give the module pytestmark = pytest.mark.compiles)", pytrace=False)
    return result


def pytest_terminal_summary(terminalreporter):
    """One line with the round-trip figures of the solver tests, when they ran."""
    oracle = sys.modules.get("_oracle")
    if oracle is None or not oracle.FIGURES["poses"]:
        return
    f = oracle.FIGURES
    terminalreporter.write_line(
        f"ikgen round trips: {f['poses']} poses, {f['solutions']} solutions checked by FK; max position "
        f"error {f['pos']:.2g} x scale, max orientation error {f['ori']:.2g} rad; C vs Python on "
        f"{f['agree_poses']} poses: max difference {f['agree']:.2g} rad")
