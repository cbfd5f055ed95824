"""Chains solved read from tool to base: robots whose first three axes meet in a point (a
spherical shoulder), the mirror images of the spherical-wrist arms the method solves directly.

The family: every 6R family of the grammar (tests/grammar.py) read backwards as a plain DH
table, with random offsets, base and tool (``family_robot(..., "mixed")``). The oracle is the
reversed robot's own FK (``Robot.fk`` of its DH table).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import ikgen
from ikgen import NoClosedForm, classify
from ikgen.method.plan import Plan
from ikgen.method.reverse import reversed_robot

from grammar import FAMILIES, family_robot

SIX = [name for name, f in FAMILIES.items() if len(f.rows) == 6]


def backwards(robot: ikgen.Robot, name: str) -> ikgen.Robot:
    """``robot`` read from tool to base, as a plain DH robot (the exact conversion's table)."""
    return reversed_robot(robot, parallel_tol=1e-12).nominal.replace(name=name)


def wrapped(d):
    return (np.asarray(d) + math.pi) % (2 * math.pi) - math.pi


def test_reversing_inverts_the_pose_and_maps_the_joints():
    for name in SIX:
        r = family_robot(name, "mixed")
        rev = reversed_robot(r)
        q = np.random.default_rng(1).uniform(-math.pi, math.pi, (50, 6))
        assert np.abs(np.linalg.inv(r.fk(q)) - rev.fk(-q[:, ::-1])).max() < 1e-13, name
        assert np.abs(np.linalg.inv(r.fk(q)) - rev.nominal.fk(-q[:, ::-1])).max() < 1e-12, name
        # read twice, the chain as given
        back = reversed_robot(rev.nominal)
        assert np.abs(back.fk(q) - r.fk(q)).max() < 1e-12, name


def test_a_spherical_shoulder_is_classified_backwards():
    puma = ikgen.load("puma560")
    shoulder = backwards(puma, "puma_shoulder")
    plan = classify(shoulder)
    assert plan.reversed and plan.max_solutions == 8 and plan.robot == "puma_shoulder"
    assert plan.describe().startswith("read from tool to base (the chain as given has no plan)")
    d = plan.to_dict()
    assert d["reversed"] is True and Plan.from_dict(d).reversed
    assert not classify(puma).reversed  # the chain as given first


def test_neither_direction_names_both_reasons():
    # a 6R chain with every pair of axes skew at 45 degrees: no plan either way
    rows = [ikgen.Joint(0.1, 0.2, math.pi / 4) for _ in range(6)]
    with pytest.raises(NoClosedForm) as e:
        classify(ikgen.Robot("skew", rows))
    assert "read from tool to base" in e.value.reason


@pytest.mark.compiles
@pytest.mark.parametrize("backend", ["c", "numba"])
def test_reversed_families_round_trip(backend):
    """Each 6R family read backwards: every solution's FK is the pose, the configuration is
    among the solutions, ik_nearest returns it from nearby, and ik_limited keeps it."""
    names = SIX if backend == "c" else ["puma", "ur"]
    for name in names:
        robot = backwards(family_robot(name, "mixed"), f"{name}_back")
        plan = classify(robot)
        solver = ikgen.compile(robot, backend)
        q = np.random.default_rng(3).uniform(-math.pi, math.pi, (300 if backend == "c" else 60, 6))
        poses = robot.fk(q)
        sols, counts = solver.ik_batch(poses)
        missed = 0
        for i in range(len(q)):
            s = sols[i, :counts[i]]
            if len(s):
                err = np.abs(robot.fk(s) - poses[i]).max()
                assert err < 1e-9 * robot.scale, (name, plan.reversed, err)
            missed += not (len(s) and np.abs(wrapped(s - q[i])).max(axis=1).min() < 1e-6)
        assert missed <= 3, (name, missed)  # configurations a hair from a singular one
        near = solver.ik_nearest(poses[0], q[0] + 0.02)
        assert near is not None and np.abs(wrapped(near - q[0])).max() < 1e-6
        assert len(solver.ik_limited(poses[0])) == counts[0]  # no limits: every solution


@pytest.mark.compiles
def test_a_calibrated_spherical_shoulder_is_refined_backwards():
    shoulder = backwards(ikgen.load("puma560"), "puma_shoulder")
    rng = np.random.default_rng(4)
    real = shoulder.replace(calibration=ikgen.Calibration(6, **{f: rng.uniform(-1e-4, 1e-4, 6)
                                                               for f in ikgen.Calibration.FIELDS}))
    plan = classify(real)
    assert plan.reversed and plan.refined
    solver = ikgen.compile(real, "c")
    lo = np.array([j.limits[0] for j in real.joints])
    hi = np.array([j.limits[1] for j in real.joints])
    q = rng.uniform(lo, hi, (200, 6))
    poses = real.fk(q)
    sols, counts = solver.ik_batch(poses)
    found = 0
    for i in range(len(q)):
        s = sols[i, :counts[i]]
        for x in s:
            assert np.abs(real.fk(x) - poses[i]).max() < 5e-12
        found += bool(len(s)) and np.abs(wrapped(s - q[i])).max(axis=1).min() < 1e-9
    assert found >= 196


@pytest.mark.compiles
def test_a_reversed_solver_compiles_under_strict_warnings(tmp_path):
    import shutil
    import subprocess

    from test_solvers import STRICT_GCC

    cc = shutil.which("gcc")
    if cc is None:
        pytest.skip("gcc is not installed")
    robot = backwards(ikgen.load("puma560"), "shoulder")
    ikgen.generate(robot, "c", tmp_path)
    src = tmp_path / "shoulder_ik.c"
    assert "read from tool to base" in src.read_text()
    out = subprocess.run([cc, *STRICT_GCC, "-O2", "-c", str(src), "-o", str(tmp_path / "s.o")],
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stderr[-3000:]
