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


@pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None, reason="needs a C compiler")
def test_bench_singular_ikgen_only(capsys):
    run = _run_py()
    rc = run.main(["singular", "--robot", "ur5", "--no-peers", "--n", "20", "--json"])
    assert rc == 0
    res = json.loads(capsys.readouterr().out)["sections"]["singular"]
    fams = res["singular"]["robots"]["ur5"]
    assert "wrist θ5 = 0" in fams and "shoulder" in fams and "elbow folded θ3 = π" in fams
    values = res["singular"]["singular_values"]["ur5"]
    assert values["wrist θ5 = 0"]["constant"] == [0.0]
    assert abs(abs(values["elbow folded θ3 = π"]["constant"][0]) - 3.141592653589793) < 1e-12
    for fam, by_dist in fams.items():
        assert list(by_dist) == ["0", "1e-12", "1e-09", "1e-07", "1e-05", "0.001"], fam
        for dist, cell in by_dist.items():
            assert set(cell) == {"ikgen-c", "ikgen-numba"}, (fam, dist)
            c, nb = cell["ikgen-c"], cell["ikgen-numba"]
            assert c["poses"] == 20
            assert {k: c[k] for k in ("miss", "orig", "wrong", "dup")} == \
                {k: nb[k] for k in ("miss", "orig", "wrong", "dup")}, (fam, dist)
    # far from the singular set every original configuration is found
    assert all(by_dist["0.001"]["ikgen-c"]["orig"] == 0 for by_dist in fams.values())
    assert len(res["rows"]) == 6 * len(fams)


def test_bench_anchors(capsys):
    """ikgen's C against ur_kin.cpp from one C++ loop: both solve the same poses, ikgen's solutions
    all pass the FK check. Without network (the sdist is downloaded once) or a C++ compiler the
    section says why and measures nothing."""
    run = _run_py()
    rc = run.main(["anchors", "--anchor-poses", "300", "--anchor-passes", "1", "--json"])
    assert rc == 0
    res = json.loads(capsys.readouterr().out)["sections"]["anchors"]
    if not res["rows"]:
        assert res["notes"][0].startswith("not measured: ")
        return
    a = res["anchors"]
    assert [r[0] for r in res["rows"]] == ["ikgen C (generated)", "ur_kin.cpp (Hawkins, hand-written)"]
    assert a["n"] == 300 and a["off"][0] == 0 and a["worst"][0][0] < 1e-12
    assert sum(a["counts"][0]) == sum(a["counts"][1]) > 0
