"""Locked joints (ikgen.method.lock): a joint at an end of the chain becomes a run-time input.

The oracle is the forward kinematics of the whole robot: for random configurations q, the pose
FK(q) solved with the locked joints at q's values gives solutions that all reproduce the pose, each
holding the locked values, and q is among them. Robots: random seven-joint arms made of a
six-joint family the method solves and one more joint at either end, a calibrated arm (its exact
kinematics refined), and a UR5 with joints locked at both ends.
"""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

import ikgen
from ikgen.errors import NoClosedForm, RobotError
from ikgen.method.classify import classify
from ikgen.method.lock import MiddleJoint, lock

from _cli import run
from _oracle import check_solutions, configs

RNG_SEED = 20261224
# a calibration of the size a real UR5's has (within the classifier's tolerances)
CALIBRATION = ikgen.Calibration(6, delta_theta=[3e-4, -2e-4, 5e-4, 1e-4, -3e-4, 2e-4],
                                delta_a=[0, 4e-4, -3e-4, 0, 0, 0], delta_d=[2e-4, 0, 0, -3e-4, 4e-4, 1e-4])


def _ur_like(rng) -> list[ikgen.Joint]:
    """A six-joint arm of the UR family, random lengths: three parallel axes, a wrist of two."""
    d1, a2, a3, d4, d5, d6 = rng.uniform(0.05, 0.5, 6) * rng.choice([-1, 1], 6)
    rows = [(d1, 0, 90), (0, a2, 0), (0, a3, 0), (d4, 0, 90), (d5, 0, -90), (d6, 0, 0)]
    return [ikgen.Joint(d=d, a=a, alpha=math.radians(al)) for d, a, al in rows]


def _spherical_wrist(rng) -> list[ikgen.Joint]:
    """A six-joint arm with a spherical wrist (the Puma family), random lengths."""
    d2, a2, a3, d4, d6 = rng.uniform(0.05, 0.5, 5)
    rows = [(0.3, 0, -90), (d2, a2, 0), (0, a3, 90), (d4, 0, -90), (0, 0, 90), (d6, 0, 0)]
    return [ikgen.Joint(d=d, a=a, alpha=math.radians(al)) for d, a, al in rows]


def _extra(rng) -> ikgen.Joint:
    d, a = rng.uniform(0.05, 0.4, 2)
    return ikgen.Joint(d=d, a=a, alpha=math.radians(rng.choice([0, 90, -90])), offset=rng.uniform(-1, 1))


def seven_joint_arms():
    """(robot, the joint to lock): four random arms, the extra joint first or last."""
    rng = np.random.default_rng(RNG_SEED)
    out = []
    for k, family in enumerate([_ur_like, _spherical_wrist, _ur_like, _spherical_wrist]):
        six = family(rng)
        extra = _extra(rng)
        first = k % 2 == 0
        joints = [extra, *six] if first else [*six, extra]
        out.append((ikgen.Robot(f"arm7_{k}", joints), 1 if first else 7))
    return out


def _round_trip(robot, solver, joints, n=400, seed=1):
    """n random configurations' poses solved with the locked joints at their values."""
    qs = configs(robot, n, seed)
    poses = robot.fk(qs)
    idx = [j - 1 for j in joints]
    sols, counts = solver.ik_batch(poses, qs[:, idx])
    check_solutions(robot, poses, sols, counts, qs, label=robot.name, max_solutions=solver.max_solutions)
    valid = np.arange(sols.shape[1])[None, :] < counts[:, None]
    assert np.array_equal(sols[valid][:, idx], np.repeat(qs[:, idx], counts, axis=0))  # the values as given
    for i in range(0, n, 40):  # one pose at a time: the same as the batch
        one = solver.ik(poses[i], qs[i, idx])
        assert np.array_equal(one, sols[i, :counts[i]])
    return sols, counts


# -- the lock itself ---------------------------------------------------------------------------
def test_a_lock_at_either_end_leaves_the_rest_of_the_chain():
    ur5 = ikgen.load("ur5")
    tail = lock(ur5, [6])
    assert (tail.head, tail.tail, tail.chain.dof, tail.numbers) == (0, 1, 5, (6,))
    both = lock(ur5, [6, 1, 5])
    assert (both.head, both.tail, both.chain.dof, both.joints) == (1, 2, 3, (0, 4, 5))
    # the chain's pose times the locked joints' transforms is the robot's
    q = configs(ur5, 1, 3)[0]
    from ikgen.robot.model import dh_matrix

    def a(k):
        j = ur5.joints[k]
        return dh_matrix(q[k] + j.offset, j.d, j.a, j.alpha)

    h = ur5.base @ a(0)
    t = a(4) @ a(5) @ ur5.tool
    assert np.allclose(h @ both.chain.fk(q[1:4]) @ t, ur5.fk(q), atol=1e-14)


def test_a_calibrated_arm_keeps_its_exact_kinematics_when_locked():
    ur5 = ikgen.load("ur5")
    cal = CALIBRATION
    r = ur5.replace(calibration=cal)
    lk = lock(r, [1, 6])
    q = configs(r, 1, 4)[0]
    fr = r.frames()
    from ikgen.robot.model import joint_motion

    h = r.base @ fr[0] @ joint_motion(False, q[0]) @ fr[1]
    t = joint_motion(False, q[5]) @ fr[6] @ r.tool
    assert np.allclose(h @ lk.chain.fk(q[1:5]) @ t, r.fk(q), atol=1e-14)


@pytest.mark.parametrize("joints, message", [
    ([3], "joint 3 is in the middle of the chain"),
    ([1, 3], "joint 3 is in the middle"),
    ([0], "cannot lock joint 0: the robot has joints 1 to 6"),
    ([7], "cannot lock joint 7"),
    ([2, 2], "joint 2 is locked twice"),
    ([1, 2, 3, 4, 5, 6], "locking every joint leaves nothing to solve"),
    ([], "no joint to lock"),
    ([1.5], "a locked joint is a joint number"),
])
def test_a_joint_that_cannot_be_locked_is_refused_with_the_reason(joints, message):
    with pytest.raises((NoClosedForm, RobotError), match=message):
        classify(ikgen.load("ur5"), lock=joints)


def test_a_middle_joint_is_refused_as_outside_the_method():
    with pytest.raises(MiddleJoint) as e:
        classify(ikgen.load("ur5"), lock=[4])
    assert e.value.exit_code == 3 and e.value.joints == (4,)
    # the reason measures it: how the neighbours' axes move as joint 4 turns
    assert "axes 3 and 5: 90° and 0.3923 m apart with joint 4 at 0" in e.value.reason
    with pytest.raises(MiddleJoint, match=r"axes 2 and 4: 180° and 0.42 m apart with joint 3 at 0, 90° and 0.42 m"):
        classify(ikgen.load("iiwa14"), lock=[3])


def test_a_seven_joint_arm_gets_its_last_joint_locked_else_its_first():
    for robot, joint in seven_joint_arms():
        plan = classify(robot)
        assert plan.locked == (joint,), (robot.name, plan.describe())
        assert f"joint {joint} locked" in plan.describe()
        assert ikgen.Plan.from_dict(plan.to_dict()) == plan


def test_a_general_seven_joint_arm_is_refused_with_a_reason_for_each_joint_tried():
    rng = np.random.default_rng(5)
    joints = [ikgen.Joint(d=d, a=a, alpha=al) for d, a, al in zip(rng.uniform(0.1, 0.4, 7), rng.uniform(0.1, 0.4, 7),
                                                                   rng.uniform(0.3, 1.2, 7))]
    with pytest.raises(NoClosedForm) as e:
        classify(ikgen.Robot("skew7", joints))
    assert "no joint tried as the locked one" in e.value.reason
    assert "joint 7: with joint 7 locked:" in e.value.reason and "joint 1: with joint 1 locked:" in e.value.reason
    assert "joints 2-6: in the middle of the chain" in e.value.reason


# -- the solvers -------------------------------------------------------------------------------
@pytest.mark.compiles
@pytest.mark.parametrize("k", range(4))
def test_random_seven_joint_arms_round_trip_with_a_joint_locked(k):
    robot, joint = seven_joint_arms()[k]
    solver = ikgen.compile(robot, "c")
    assert solver.locked == (joint,) and solver.dof == 7
    _round_trip(robot, solver, [joint])


@pytest.mark.compiles
def test_a_ur5_locked_at_both_ends_round_trips_and_keeps_the_limits():
    ur5 = ikgen.load("ur5")
    solver = ikgen.compile(ur5, "c", lock=[1, 6])
    assert solver.locked == (1, 6) and "joints 1, 6 locked" in repr(solver)
    _round_trip(ur5, solver, [1, 6])
    q = configs(ur5, 1, 9)[0]
    pose = ur5.fk(q)
    near = solver.ik_nearest(pose, q)  # the locked joints stay at q's values
    assert near is not None and np.allclose(near, q, atol=1e-9)
    assert len(solver.ik_limited(pose, q[[0, 5]])) >= 1


@pytest.mark.compiles
def test_a_calibrated_arm_with_a_joint_locked_is_refined_on_its_exact_kinematics():
    ur5 = ikgen.load("ur5")
    cal = CALIBRATION
    r = ur5.replace(calibration=cal)
    solver = ikgen.compile(r, "c", lock=[6])
    assert solver.plan.refined
    _round_trip(r, solver, [6], n=300)


@pytest.mark.compiles
def test_an_arm_with_exact_frames_keeps_them_when_locked_at_both_ends():
    """Exact kinematics given as frames (a URDF's joint origins), each turned and moved a little off
    the table: the locked joints' transforms are the exact ones, the rest is refined on its own."""
    from ikgen.robot.model import transform

    ur5 = ikgen.load("ur5")
    rng = np.random.default_rng(12)
    frames = [f @ transform(rng.uniform(-3e-4, 3e-4, 3), rng.uniform(-3e-4, 3e-4, 3)) for f in ur5.frames()]
    r = ur5.replace(exact=frames)
    lk = lock(r, [1, 6])
    q = configs(r, 1, 5)[0]
    from ikgen.robot.model import joint_motion

    h = r.base @ frames[0] @ joint_motion(False, q[0]) @ frames[1]
    t = joint_motion(False, q[5]) @ frames[6] @ r.tool
    assert np.allclose(h @ lk.chain.fk(q[1:5]) @ t, r.fk(q), atol=1e-14)
    solver = ikgen.compile(r, "c", lock=[1, 6])
    assert solver.plan.refined
    _round_trip(r, solver, [1, 6], n=300)


@pytest.mark.compiles
def test_locked_values_are_checked():
    solver = ikgen.compile(ikgen.load("ur5"), "c", lock=[6])
    pose = ikgen.load("ur5").fk(np.zeros(6))
    with pytest.raises(ValueError, match="the solver locks joint 6: pass its value"):
        solver.ik(pose)
    with pytest.raises(ValueError, match=r"locked must have shape \(1,\)"):
        solver.ik(pose, [0.1, 0.2])
    with pytest.raises(ValueError, match="NaN or infinite"):
        solver.ik(pose, [np.nan])
    with pytest.raises(ValueError, match="degrees given"):
        solver.ik_limited(pose, 90.0)
    with pytest.raises(ValueError, match=r"locked must have shape \(3, 1\) or \(1,\)"):
        solver.ik_batch(np.stack([pose] * 3), np.zeros((2, 1)))
    assert solver.ik_batch(np.stack([pose] * 3), 0.0)[1].tolist() == solver.ik_batch(np.stack([pose] * 3),
                                                                                     np.zeros(3))[1].tolist()
    plain = ikgen.compile("ur5", "c")
    with pytest.raises(ValueError, match="locks no joint"):
        plain.ik(pose, [0.0])


@pytest.mark.numba("ur5")
def test_the_numba_solver_takes_locked_values_as_the_c_one():
    ur5 = ikgen.load("ur5")
    nb = ikgen.compile(ur5, "numba", lock=[6])
    c = ikgen.compile(ur5, "c", lock=[6])
    assert nb.locked == c.locked == (6,)
    qs = configs(ur5, 60, 11)
    poses = ur5.fk(qs)
    for q, pose in zip(qs, poses):
        a, b = nb.ik(pose, q[5:]), c.ik(pose, q[5:])
        assert a.shape == b.shape and np.allclose(a, b, atol=1e-9)
    with pytest.raises(ValueError, match="the solver locks joint 6"):
        nb.ik(poses[0])


# -- the C API and the command line ----------------------------------------------------------
@pytest.mark.compiles
def test_the_generated_c_takes_locked_values_and_builds_strictly(tmp_path):
    robot, joint = seven_joint_arms()[0]
    ikgen.generate(robot, "c", tmp_path)
    h = (tmp_path / f"{robot.name}_ik.h").read_text()
    assert f"#define ARM7_0_IK_LOCKED 1" in h
    assert "int arm7_0_ik(const double pose[ARM7_0_IK_STATIC 16], const double locked[ARM7_0_IK_STATIC ARM7_0_IK_LOCKED]," in h
    q = configs(robot, 1, 2)[0]
    pose = robot.fk(q)
    main = tmp_path / "main.c"
    main.write_text(f"""#include <math.h>
#include <stdio.h>
#include "{robot.name}_ik.h"
int main(void)
{{
    const double pose[16] = {{ {", ".join(repr(float(x)) for x in pose.ravel())} }};
    const double locked[1] = {{ {float(q[joint - 1])!r} }};
    const double q[7] = {{ {", ".join(repr(float(x)) for x in q)} }};
    double sol[ARM7_0_IK_MAX_SOLUTIONS][ARM7_0_IK_DOF];
    int i, k, found = 0;
    const int n = arm7_0_ik(pose, locked, sol);
    for (i = 0; i < n; ++i) {{
        double d = 0.0;
        for (k = 0; k < ARM7_0_IK_DOF; ++k) d = fmax(d, fabs(remainder(sol[i][k] - q[k], 6.283185307179586)));
        found |= d < 1e-9;
    }}
    printf("%d %d %d\\n", n, found, arm7_0_ik_outcome(pose, locked));
    return 0;
}}
""")
    exe = tmp_path / "main"
    flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wshadow", "-Wconversion"]
    subprocess.run(["cc", *flags, "-o", str(exe), str(main), str(tmp_path / f"{robot.name}_ik.c"), "-lm"],
                   check=True, capture_output=True, text=True)
    n, found, outcome = map(int, subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split())
    assert n >= 1 and found == 1 and outcome == 0


def test_classify_lists_each_joint_of_a_seven_joint_arm(capsys, tmp_path):
    robot, joint = seven_joint_arms()[1]
    path = tmp_path / "arm.json"
    import json

    from ikgen.robot.robotfile import to_dict

    path.write_text(json.dumps(to_dict(robot)))
    rc, out, _ = run(capsys, "classify", str(path))
    assert rc == 0
    assert f"joint {joint}: a closed form" in out and "(chosen)" in out and "joints 2-6: in the middle of the chain" in out
    rc, out, _ = run(capsys, "classify", str(path), "--json")
    d = json.loads(out)
    assert d["locked"] == [joint] and [e["joint"] for e in d["lockable"]] == list(range(1, 8))
    rc, out, err = run(capsys, "classify", "ur5", "--lock", "3")
    assert rc == 3 and "joint 3 is in the middle of the chain" in out


@pytest.mark.compiles
def test_generate_and_ik_take_lock(capsys, tmp_path):
    rc, out, _ = run(capsys, "generate", "ur5", "--lock", "6", "--lang", "c", "--out", str(tmp_path))
    assert rc == 0 and "joint 6 locked" in out
    assert "ikgen generate ur5 --lock 6 --lang c" in (tmp_path / "ur5_ik.c").read_text()
    rc, out, _ = run(capsys, "ik", "ur5", "--lock", "6", "--q", "10", "20", "30", "40", "50", "60")
    assert rc == 0 and "60.0000" in out.splitlines()[-1]
    rc, out, err = run(capsys, "ik", "ur5", "--lock", "6", "--pose", *"1 0 0 0.3 0 1 0 0.1 0 0 1 0.4".split())
    assert rc == 2 and "joint 6 is locked: give its value with --locked" in err
    rc, out, err = run(capsys, "ik", "ur5", "--lock", "6", "--q", "10", "20", "30", "40", "50", "60", "--locked", "1", "2")
    assert rc == 2 and "--locked needs 1 finite value" in err
