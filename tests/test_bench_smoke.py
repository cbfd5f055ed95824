"""Smoke test of the peer benchmark (the speed, agreement and generation sections of benchmarks/run.py,
in benchmarks/compare.py): its ikgen-only parts on one robot with tiny counts. No timing is
asserted, only that every part runs and ikgen agrees with itself."""

import importlib.util
import json
import shutil
import sys
from pathlib import Path

import pytest

from _oracle import closed_form_builtins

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
    """ikgen's C against the anchors from one C++ loop (ur_kin.cpp, the tight hand-written UR5
    solver, OPW, IKFast's KR6): every solver solves the same poses; ikgen's solutions all pass the
    FK check, and its ik_batch, OPW, IKFast and the tight solver find the same solutions as ikgen. Without
    network (the sdist is downloaded once) or a C++ compiler the section says why and measures
    nothing."""
    run = _run_py()
    rc = run.main(["anchors", "--anchor-poses", "300", "--anchor-passes", "1", "--anchor-flags", "O2", "--json"])
    assert rc == 0
    res = json.loads(capsys.readouterr().out)["sections"]["anchors"]
    if not res["rows"]:
        assert res["notes"][0].startswith("not measured: ")
        return
    groups = res["anchors"]["O2"]
    assert list(groups) == ["ur5", "kr6", "irb140", "puma", "ur10e", "kingkong"]
    for g, r in groups.items():
        ik, *others = r["solvers"]
        assert ik["name"] == f"ikgen_{g}" and r["n"] == 300
        assert ik["off"] == 0 and ik["worst"][0] < 1e-12 and ik["solutions"] > 0, g
        for s in others:
            assert s["solutions"] > 0, (g, s["name"])
            if s["name"] != "ur_kin":  # (ur_kin's solutions are 1e-5 off near singular poses)
                assert (s["only_theirs"], s["only_ikgen"]) == (0, 0), (g, s["name"])
    assert [s["name"] for s in groups["ur5"]["solvers"]] == [
        "ikgen_ur5", "ikgen_ur5_batch", "ur_kin", "ur_tight_ikgen_atan2", "ur_tight_libm"]
    # ikgen's batch: the same solutions as its _ik (the table's "differ" column, 0/0 above)
    assert all(r["solvers"][1]["name"] == f"ikgen_{g}_batch" for g, r in groups.items())

@pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None, reason="needs a C compiler")
def test_the_hand_written_anchors_find_ikgens_solutions(tmp_path):
    """The anchors of our own (OPW on the KR6, IRB 140 and Puma 560, the tight UR5 solver), built
    alone: on 500 random configurations each, the same solutions as ikgen's, every one within
    1e-6 rad of one of ikgen's and back, and the configuration the pose came from among them."""
    import ctypes

    import numpy as np

    import ikgen

    sys.path.insert(0, str(ROOT / "benchmarks"))
    import anchors

    cc = shutil.which("cc") or shutil.which("gcc")
    lib = tmp_path / "libanchors.so"
    import subprocess

    subprocess.run([cc, "-O2", "-std=c99", "-shared", "-fPIC", "-o", str(lib), str(ROOT / "benchmarks/anchors/opw.c"),
                    str(ROOT / "benchmarks/anchors/ur_tight.c"), "-lm"], check=True)
    c = ctypes.CDLL(str(lib))
    rng = np.random.default_rng(5)
    for name, robot in anchors.robots().items():
        if name not in ("ur5", *anchors.OPW):
            continue  # (an arm no anchor of ours takes)
        solver = ikgen.compile(robot, backend="c")
        if name == "ur5":
            def theirs(pose, out):
                return c.ur_tight_ik(pose.ctypes.data_as(ctypes.c_void_p), out.ctypes.data_as(ctypes.c_void_p))
        else:
            params = (ctypes.c_double * 7)(*anchors.OPW[name])

            def theirs(pose, out, params=params):
                return c.opw_ik(params, pose.ctypes.data_as(ctypes.c_void_p), out.ctypes.data_as(ctypes.c_void_p))
        for q in rng.uniform(-np.pi, np.pi, (500, 6)):
            pose = np.ascontiguousarray(robot.fk(q))
            out = np.zeros((16, 6))
            k = theirs(pose, out)
            mine = solver.ik(pose)
            wrapped = (out[:k] + np.pi) % (2 * np.pi) - np.pi
            assert not anchors._disagree(wrapped, k, mine, len(mine)), (name, q)
            assert not anchors._disagree(mine, len(mine), wrapped, k), (name, q)
            assert not anchors._disagree(q[None], 1, wrapped, k), (name, q)


def test_the_c_cross_compiles_for_cortex_m():
    """Every closed-form built-in's solver builds freestanding for a Cortex-M7 (double FPU) and a
    Cortex-M4F (single FPU: doubles in software) with -Wall -Wextra -Werror, with the zig toolchain
    from PyPI; skipped where it is not installed."""
    import tempfile

    sys.path.insert(0, str(ROOT / "benchmarks"))
    import firmware

    try:
        firmware.zig_cc()
    except firmware.NoToolchain as e:
        pytest.skip(str(e))
    names = closed_form_builtins()
    with tempfile.TemporaryDirectory() as tmp:
        for name in names:
            # (single precision on a few: tests/test_single_precision.py compiles every one strictly)
            for target in [t for t, (_, real) in firmware.TARGETS.items() if real == "double" or name in FEW]:
                r = firmware.cross_compile(name, target, Path(tmp))
                assert 1000 < r["text"] < 40000, (name, target, r)
                assert 0 < r["stack"][f"{name}_ik"] < 2048, (name, target, r)



FEW = ("ur5", "bot2", "scara_ls6", "gantry3")


def test_the_precision_benchmark_measures_single_against_double(tmp_path, monkeypatch, capsys):
    """benchmarks/precision.py on two robots and 300 poses: a row each, every figure in range."""
    monkeypatch.setenv("IKGEN_CACHE", str(tmp_path))
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import precision

    out = tmp_path / "p.json"
    assert precision.main(["--poses", "300", "--robots", "ur5", "scara_ls6", "--json", str(out)]) == 0
    rows = json.loads(out.read_text())
    assert [r["robot"] for r in rows] == ["ur5", "scara_ls6"]
    for r in rows:
        assert r["poses"] == 300 and r["solutions"] > 0 and r["poses_without"] == 0
        assert 0 < r["tool_error"] <= 1e-5 and r["rotation_error"] <= 1e-5
    assert "ur5" in capsys.readouterr().out


def test_the_instructions_of_every_call_are_counted():
    """benchmarks/firmware.py's per-call instruction count (callgrind, a dump after every _ik call):
    one count per pose, the same for a straight-line solver on every pose; skipped without valgrind."""
    import tempfile

    import numpy as np

    if shutil.which("valgrind") is None or (shutil.which("cc") is None and shutil.which("gcc") is None):
        pytest.skip("needs valgrind and a C compiler")
    sys.path.insert(0, str(ROOT / "benchmarks"))
    import firmware

    import ikgen

    robot = ikgen.load("gantry3")
    poses = robot.fk(np.random.default_rng(0).uniform(-0.5, 0.5, (20, robot.dof)))
    with tempfile.TemporaryDirectory() as tmp:
        counts = firmware.instructions_per_call("gantry3", poses, Path(tmp))
    assert len(counts) == 20 and min(counts) > 50 and max(counts) - min(counts) < 20


@pytest.mark.numba("iiwa14")
def test_the_locked_joint_benchmark_measures_ikgen(capsys):
    """benchmarks/locked.py, ikgen only (EAIK is a benchmark extra): a seven-joint arm with joint 7
    locked recovers every configuration, the numba and C solvers agree, every figure is there."""
    spec = importlib.util.spec_from_file_location("ikgen_bench_locked", ROOT / "benchmarks" / "locked.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    assert mod.main(["--robot", "iiwa14", "--poses", "200", "--calls", "50", "--c-passes", "1", "--no-eaik",
                     "--json"]) == 0
    (r,) = json.loads(capsys.readouterr().out)["robots"]
    assert r["locked_joint"] == 7 and r["ikgen"]["recovered"] == 200 and r["ikgen"]["wrong_solutions"] == 0
    assert r["ikgen"]["max_pos_err_m"] < 1e-12 and r["numba_vs_c"]["counts_equal"] and r["c_loop"]["counts_equal"]
    assert r["c_loop"]["median_ns"] > 0 and r["python"]["ikgen-numba"]["median_us"] > 0


@pytest.mark.compiles
def test_the_locked_joint_benchmark_probes_singular_configurations(capsys):
    """benchmarks/locked.py --singular, ikgen only: the rows are the near-singular configurations
    where a configuration is missed (at the iiwa's straight elbow, every one), none wrong."""
    spec = importlib.util.spec_from_file_location("ikgen_bench_locked_s", ROOT / "benchmarks" / "locked.py")
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    assert mod.main(["--singular", "--robot", "iiwa14", "--singular-poses", "12", "--no-eaik", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["singular"]["rows"]
    by = {r[1]: r for r in rows}
    assert by["q4 = 0° + 0"][3] == 0 and all(r[5] == 0 for r in rows)  # (none recovered there; none wrong)
