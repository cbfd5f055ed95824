"""Smoke test of the peer benchmark (the speed, agreement and generation sections of benchmarks/run.py,
in benchmarks/compare.py): its ikgen-only parts on one robot with tiny counts. No timing is
asserted, only that every part runs and ikgen agrees with itself."""

import importlib.util
import json
import shutil
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.compiles  # the benchmark builds and times solvers

ROOT = Path(__file__).resolve().parents[1]


def _run_py():
    spec = importlib.util.spec_from_file_location("ikgen_bench_run", ROOT / "benchmarks" / "run.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None, reason="needs a C compiler")
def test_bench_ikgen_only(capsys, tmp_path):
    run = _run_py()
    rc = run.main(["speed", "agreement", "generation", "--robot", "ur5", "--no-peers", "--poses", "40", "--batch-poses", "300",
                       "--batch-chunk", "100", "--block", "10", "--c-passes", "1", "--c-block", "10",
                       "--work", str(tmp_path), "--json"])
    assert rc == 0
    out = json.loads(capsys.readouterr().out)
    speed = out["sections"]["speed"]["timing"]["ur5"]
    for key in ("ikgen-c-loop", "ikgen-c-loop-blocks", "ikgen-numba", "ikgen-c", "ikgen-numba-batch",
                "ikgen-c-batch"):
        assert speed[key]["median_us"] > 0, key
    assert speed["ikgen-c-loop"]["n"] == 40
    agree = out["sections"]["agreement"]["agreement"]["ur5"]
    assert set(agree) == {"ikgen-numba", "ikgen-c"}
    assert agree["ikgen-c"]["poses_differing"] == 0
    assert agree["ikgen-numba"]["recovered"] == 1.0
    assert agree["ikgen-numba"]["max_pos_err"] < 1e-9
    gen = out["sections"]["generation"]["generation"]["ur5"]
    assert gen["ikgen"]["generate_s"] > 0 and "toolbox" not in gen
    assert (tmp_path / "ur5" / "ikgen" / "ur5_ik.c").exists()
