"""Prismatic joints: robot files, FK, classification (P.1, P.2, P.3), and generated
solvers that round-trip on thousands of configurations within the limits, in C and in Python."""

import math

import numpy as np
import pytest

import ikgen
from ikgen import Joint, NoClosedForm, Robot, RobotError
from ikgen.robotfile import from_dict, to_dict

SLIDING = ["scara_ls6", "stanford", "gantry3", "gantry6"]


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("IKGEN_CACHE", str(tmp_path_factory.getbasetemp() / "ikgen-cache"))


def _a_dh(theta, d, a, alpha):
    ct, st, ca, sa = math.cos(theta), math.sin(theta), math.cos(alpha), math.sin(alpha)
    return np.array([[ct, -st * ca, st * sa, a * ct], [st, ct * ca, -ct * sa, a * st], [0, sa, ca, d], [0, 0, 0, 1]])


def _fk(robot, q):
    """Equation 1 written out again: a slide is d + q at its fixed theta."""
    t = robot.base
    for j, qk in zip(robot.joints, q):
        theta, d = (j.offset, j.d + qk) if j.prismatic else (qk + j.offset, j.d)
        t = t @ _a_dh(theta, d, j.a, j.alpha)
    return t @ robot.tool


def _configs(robot, n, seed=0):
    rng = np.random.default_rng(seed)
    qs = rng.uniform(-np.pi, np.pi, (n, robot.dof))
    for k, j in enumerate(robot.joints):
        if j.limits:
            lo, hi = j.limits
            qs[:, k] = rng.uniform(max(lo, -np.pi), min(hi, np.pi), n) if not j.prismatic else rng.uniform(lo, hi, n)
    return qs


def _same(robot, s, q):
    d = np.asarray(s) - q
    rev = [not j.prismatic for j in robot.joints]
    d[rev] = (d[rev] + np.pi) % (2 * np.pi) - np.pi
    return np.abs(d).max()


# -- files and FK ---------------------------------------------------------------------------------
def test_prismatic_row_in_a_file(tmp_path):
    base = {"name": "p", "convention": "standard", "length_unit": "mm", "angle_unit": "deg",
            "joints": [{"d": 100, "a": 20, "alpha": 90, "offset": 30},
                       {"type": "prismatic", "d": 50, "a": 0, "alpha": 0, "theta": 90, "limits": [0, 300]}]}
    r = from_dict(base, "p.json")
    j = r.joints[1]
    assert j.prismatic and j.offset == pytest.approx(math.pi / 2) and j.d == pytest.approx(0.05)
    assert j.limits == pytest.approx((0.0, 0.3))  # lengths, in metres
    assert from_dict(to_dict(r), "again") == r


@pytest.mark.parametrize("row,field", [({"offset": 10}, "offset"), ({"theta": 10, "type": "revolute"}, "theta")])
def test_offset_and_theta_belong_to_their_joint_types(row, field):
    j = {"type": "prismatic", "d": 0, "a": 0, "alpha": 0}
    j.update(row)
    with pytest.raises(RobotError) as e:
        from_dict({"name": "p", "convention": "standard", "length_unit": "m", "angle_unit": "deg", "joints": [j]},
                  "bad.toml")
    assert "bad.toml" in str(e.value) and "joint 1" in str(e.value) and f"'{field}'" in str(e.value)


@pytest.mark.parametrize("name", SLIDING)
def test_fk_of_prismatic_robots_is_equation_1(name):
    r = ikgen.load(name)
    qs = _configs(r, 50)
    batch = r.fk(qs)
    for q, t in zip(qs, batch):
        assert np.abs(t - _fk(r, q)).max() < 1e-14
        assert np.abs(r.fk(q) - t).max() < 1e-15


# -- classification --------------------------------------------------------------------------------
def test_plans_explain_each_slide():
    steps = {n: [(s.problem, s.joints) for s in ikgen.classify(ikgen.load(n)).steps] for n in SLIDING}
    assert steps["scara_ls6"] == [("3.3.2", (4,)), ("3.4.2", (1, 2, 4)), ("P.3", (3,))] or \
        steps["scara_ls6"][1:] == [("3.4.2", (1, 2, 4)), ("P.3", (3,))]
    assert steps["stanford"] == [("3.2.1", (1,)), ("P.2", (2, 3)), ("3.3.1", (5,))] or \
        [p for p, _ in steps["stanford"]] == ["3.2.1", "P.2", "3.3.1"]
    assert steps["gantry3"] == [("P.1", (1, 2, 3))]
    assert [p for p, _ in steps["gantry6"]] == ["P.1", "3.3.1"]
    plans = {n: ikgen.classify(ikgen.load(n)) for n in SLIDING}
    assert {n: p.max_solutions for n, p in plans.items()} == {"scara_ls6": 2, "stanford": 8, "gantry3": 1,
                                                                "gantry6": 2}
    # the plan says which unknowns are lengths
    assert "d3 by P.3" in plans["scara_ls6"].describe() and "θ2, d3 by P.2" in plans["stanford"].describe()
    assert "z3ᵃᴾ" in plans["scara_ls6"].relations


def test_uncovered_slides_get_a_reason():
    two = Robot("two", [Joint(0.3, 0.2, 0), Joint(0, 0, 0, type="prismatic"), Joint(0, 0, 0, type="prismatic"),
                        Joint(0.1, 0.3, 0)])
    with pytest.raises(NoClosedForm) as e:
        ikgen.classify(two)
    assert "prismatic" in e.value.reason
    four = Robot("four", [Joint(0, 0, math.pi / 2, type="prismatic")] * 4)
    with pytest.raises(NoClosedForm) as e:
        ikgen.classify(four)
    assert "redundant" in e.value.reason


# -- generated solvers ------------------------------------------------------------------------------
# numba compiles each robot's module for seconds: the C backend carries the big counts, and the
# Python solvers are compared with it configuration by configuration below
@pytest.mark.parametrize("name,backend", [(n, "c") for n in SLIDING] + [("stanford", "numba")])
def test_round_trip_within_limits(name, backend):
    r = ikgen.load(name)
    solver = ikgen.compile(r, backend)
    qs = _configs(r, 3000 if backend == "c" else 500, seed=hash(name) % 1000)
    sols, counts = solver.ik_batch(r.fk(qs))
    for q, S, n in zip(qs, sols, counts):
        T = r.fk(q)
        S = S[:n]
        assert np.all(np.isfinite(S))
        for s in S:
            err = np.abs(r.fk(s) - T)
            assert err[:3, 3].max() < 1e-9 * r.scale and err[:3, :3].max() < 1e-9
        assert n and min(_same(r, s, q) for s in S) < 1e-6
        for i in range(n):
            for k in range(i):
                assert _same(r, S[i], S[k]) > 1e-9
    if name == "scara_ls6":
        assert np.all(counts == 2)  # elbow left and right for every full pose


@pytest.mark.parametrize("name", ["scara_ls6", "gantry6"])
@pytest.mark.compiles
def test_c_and_python_agree(name):
    r = ikgen.load(name)
    c, py = ikgen.compile(r, "c"), ikgen.compile(r, "numba")
    qs = _configs(r, 300, seed=5)
    T = r.fk(qs)
    s1, n1 = c.ik_batch(T)
    s2, n2 = py.ik_batch(T)
    assert np.array_equal(n1, n2) and np.abs(s1 - s2).max() < 1e-12
    for i in range(20):
        a, b = c.ik_nearest(T[i], qs[i]), py.ik_nearest(T[i], qs[i])
        assert np.abs(a - b).max() < 1e-12 and _same(r, a, qs[i]) < 1e-6


@pytest.mark.parametrize("backend", ["c", "numba"])
def test_a_slide_is_never_wrapped(backend):
    # a 5 m quill: values beyond pi must come back as they are, in ik, ik_limited and ik_nearest
    r = ikgen.load("scara_ls6")
    j3 = r.joints[2]
    long = r.replace(joints=(r.joints[0], r.joints[1], Joint(j3.d, j3.a, j3.alpha, j3.offset, "prismatic", (0.0, 5.0)),
                             r.joints[3]), name="scara_long")
    s = ikgen.compile(long, backend)
    q = np.array([0.3, 0.8, 4.2, -0.4])
    T = long.fk(q)
    assert any(abs(x[2] - 4.2) < 1e-9 for x in s.ik(T))
    assert all(abs(x[2] - 4.2) < 1e-9 for x in s.ik_limited(T))
    near = s.ik_nearest(T, q + np.array([0.01, 0.01, 0.01, 0.01]))
    assert near is not None and abs(near[2] - 4.2) < 1e-9
    out = long.fk(np.array([0.3, 0.8, 5.5, -0.4]))  # beyond the stroke: ik finds it, the limits drop it
    assert len(s.ik(out)) and len(s.ik_limited(out)) == 0 and s.ik_nearest(out, q) is None


@pytest.mark.compiles
def test_generated_c_of_prismatic_robots_compiles_strictly(tmp_path):
    import shutil
    import subprocess

    cc = shutil.which("cc") or shutil.which("gcc")
    if not cc:
        pytest.skip("no C compiler")
    for name in SLIDING:
        g = ikgen.generate(ikgen.load(name), "c", tmp_path)
        src = next(p for p in g.paths if p.suffix == ".c")
        r = subprocess.run([cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-c", str(src),
                            "-o", str(tmp_path / f"{name}.o")], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
