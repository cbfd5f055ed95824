"""generated/ holds the solvers of every built-in robot with a closed form; regenerating them
must give the same bytes (run `python tools/golden.py` after changing the generator)."""

import subprocess
import sys
from pathlib import Path

import pytest

from ikgen import generate, load

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tools"))
import golden  # noqa: E402  (the repository's tool, not part of the package)

# Regenerating every built-in's solver (sympy) takes seconds: these tests go with the compiling ones.
pytestmark = pytest.mark.compiles


def test_generated_dir_is_fresh():
    diffs = golden.stale()
    assert not diffs, "generated/ is stale; run `python tools/golden.py`:\n" + "\n".join(diffs)[:20000]


@pytest.mark.parametrize("name", ["bot2", "stanford"])  # stanford: a prismatic joint (P.2)
def test_generation_is_deterministic_across_hash_seeds(tmp_path, name):
    # sympy's cse and printing must not depend on set or dict order
    outs = []
    for seed in ("0", "12345"):
        d = tmp_path / seed
        r = subprocess.run([sys.executable, "-c", f"import ikgen; ikgen.generate(ikgen.load({name!r}), 'all', {str(d)!r})"],
                           env={"PYTHONHASHSEED": seed, "PATH": ""}, capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        outs.append({p.name: p.read_bytes() for p in d.iterdir()})
    assert outs[0] == outs[1]


def test_every_closed_form_builtin_is_checked_in():
    names = {rel.split("/")[0] for rel in golden.expected()}
    assert {"ur5", "puma560", "kingkong", "bot1", "bot2", "table7"} <= names
    assert "table9" not in names and "pieper_pc1" not in names


def test_generate_twice_same_bytes():
    r = load("ur5")
    assert generate(r, "all").files == generate(r, "all").files
