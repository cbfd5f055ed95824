"""Property tests over random robots from the classifier's grammar (tests/grammar.py: α in
{0, ±90°, 180°}, the last α any angle, lengths zero or random, 1 to 6 joints, random offsets),
with forward kinematics as the oracle (tests/_oracle.py).

CI runs a fixed, derandomised set; IKGEN_LONG_TESTS=1 runs many more examples.
"""

import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ikgen
from ikgen import NoClosedForm, Robot

from _oracle import SAME, check_solutions, jacobian, joint_diff, pose_errors
from grammar import dh_tables

pytestmark = pytest.mark.compiles  # every test here builds solvers

LONG = bool(os.environ.get("IKGEN_LONG_TESTS"))
ROBOTS = dh_tables(max_joints=6)


def _sigma_min(robot: Robot, q) -> float:
    """The smallest singular value of the Jacobian, its linear part relative to the robot's size."""
    J = jacobian(robot, q)
    J[:3] /= robot.scale
    return float(np.linalg.svd(J, compute_uv=False)[-1])


@settings(max_examples=400 if LONG else 40, deadline=None, derandomize=not LONG,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(robot=ROBOTS, seed=st.integers(0, 2**31 - 1))
def test_random_robot_is_solved_exactly_or_refused(robot, seed):
    try:
        plan = ikgen.classify(robot)
    except NoClosedForm as e:
        assert isinstance(e.reason, str) and len(e.reason) > 20
        return
    solver = ikgen.compile(robot, "c")
    assert solver.max_solutions == plan.max_solutions
    rng = np.random.default_rng(seed)
    qs = rng.uniform(-np.pi, np.pi, (25, robot.dof))
    poses = robot.fk(qs)
    sols, counts = solver.ik_batch(poses)
    # every solution finite, in [-pi, pi], distinct, reproducing the pose; at most max_solutions
    check_solutions(robot, poses, sols, counts, label=plan.describe(), max_solutions=plan.max_solutions)
    # away from singular configurations the original is found
    regular = np.array([_sigma_min(robot, q) > 1e-6 for q in qs])
    valid = np.arange(sols.shape[1])[None, :] < counts[:, None]
    nearest = np.where(valid, joint_diff(robot, sols, qs[:, None, :]).max(-1), np.inf).min(1)
    lost = np.nonzero(regular & (nearest > SAME))[0]
    assert not len(lost), (plan.describe(), qs[lost[0]], sols[lost[0], :counts[lost[0]]])


@settings(max_examples=300 if LONG else 30, deadline=None, derandomize=not LONG)
@given(robot=ROBOTS, pose=st.lists(st.floats(-3, 3), min_size=6, max_size=6))
def test_random_pose_gives_valid_solutions_or_none(robot, pose):
    """Poses that need not be reachable: whatever comes back must reach them."""
    try:
        ikgen.classify(robot)
    except NoClosedForm:
        return
    solver = ikgen.compile(robot, "c")
    T = ikgen.transform(np.array(pose[:3]) * robot.scale / 2, pose[3:])
    sols = solver.ik(T)
    pe, oe = pose_errors(robot, sols, np.broadcast_to(T, (len(sols), 4, 4)))
    assert np.all(np.isfinite(sols)) and np.all(pe < 1e-8) and np.all(oe < 1e-8), (sols, pe, oe)
