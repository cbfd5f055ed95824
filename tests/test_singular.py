"""Poses at and near singular configurations: every reachable pose gets an FK-exact solution,
none wrong, none twice, on both backends.

The free angles of a singular pose are chosen so that the later steps stay solvable, and near the
singular set an angle that the pose fixes only loosely (to round-off over the distance) is turned
into a later step's reach when that is all that keeps the step from it. benchmarks/run.py
singular measures the same families at 2,000 configurations each; these are the regression
checks, on fewer.
"""

from __future__ import annotations

import numpy as np
import pytest

import ikgen
from _oracle import check_solutions, configs, solver

BACKENDS = ("c", "numba")

# Poses that other solvers solve and ikgen once did not: two coincidences close together, where a
# merged double root (or an angle fixed only to round-off) put the next step just out of reach.
REPRODUCERS = {
    # the elbow stretched 1e-9 rad away, and the two roots of θ1 nearly merged
    "kingkong": (-0.73656824242, 1.709109739841, -1e-9, 3.018492449241, -2.117014453924, 2.339330966499),
    # θ3 1e-9 rad from the wrist centre's highest point along axis 1, where θ3's two roots merge
    "bot1": (3.054335553524, 0.588002604548, 1.570796325795, -1.893218298274, -1.348550693417, 1.140399019255),
    # θ1's two roots 1e-5 rad apart, and θ5 folded 1e-5 rad away
    "bot2": (1.759823013621, -1e-5, -0.015519684821, -1.370260288455, 3.14158265359, 2.313925344542),
}


@pytest.mark.numba(*REPRODUCERS)
@pytest.mark.parametrize("name", list(REPRODUCERS))
def test_the_reproducers_get_exact_solutions(name):
    robot = ikgen.load(name)
    q = np.array([REPRODUCERS[name]])
    poses = robot.fk(q)
    for backend in BACKENDS:
        sols, counts = solver(robot, backend).ik_batch(poses)
        assert counts[0] >= 1, f"{name} ({backend}): no solution for a reachable pose"
        check_solutions(robot, poses, sols, counts, label=f"{name} reproducer ({backend})", same=1e-9)


def _moved(qs, joints, values, distance, rng):
    """qs with each of ``joints`` at its singular value moved by ``distance`` in a random direction."""
    qs = qs.copy()
    for j, v in zip(joints, values):
        qs[:, j] = v + distance * rng.choice([-1.0, 1.0], len(qs))
    return (qs + np.pi) % (2 * np.pi) - np.pi


DISTANCES = (0.0, 1e-12, 1e-9, 1e-7, 1e-5)


@pytest.mark.numba("bot2")
@pytest.mark.parametrize("joints,values", [((2,), (0.0,)), ((2,), (np.pi,)), ((2, 4), (0.0, 0.0))],
                         ids=["z1 parallel z4", "z1 anti-parallel z4", "and theta5 stretched"])
def test_bot2_at_its_gimbal_always_has_a_solution(joints, values):
    """Bot2 at θ3 = 0 or π: axes 1, 2, 4, 5 and 6 are parallel, so θ1 + θ2 and θ1 are both free; the
    solver takes the values nearest the hint for which the planar θ4, θ5 step reaches (both in
    closed form: θ1 + θ2 within the band that leaves some θ1 reaching, then θ1 within its own).
    Exactly there, and 1e-12 … 1e-5 rad away, ik and ik_limited find every pose (Bot2 has no
    limits) and every solution is exact."""
    robot = ikgen.load("bot2")
    rng = np.random.default_rng(31)
    for distance in DISTANCES:
        qs = _moved(configs(robot, 300, int(rng.integers(1 << 30))), joints, values, distance, rng)
        poses = robot.fk(qs)
        for backend in BACKENDS:
            s = solver(robot, backend)
            label = f"bot2 θ{joints} at {values} + {distance:g} ({backend})"
            sols, counts = s.ik_batch(poses)
            assert counts.min() >= 1, f"{label}: {np.sum(counts == 0)} of {len(qs)} poses got no solution"
            check_solutions(robot, poses, sols, counts, label=label, same=1e-9)
            if distance == 0.0 and backend == "c":
                assert all(len(np.atleast_2d(s.ik_limited(p))) >= 1 for p in poses[:50]), f"{label}: ik_limited"


@pytest.mark.numba("ur5", "kingkong")
@pytest.mark.parametrize("name", ["ur5", "kingkong"])
@pytest.mark.parametrize("elbow", [0.0, np.pi], ids=["stretched", "folded"])
def test_the_wrist_near_singular_with_the_elbow_at_its_reach_always_has_a_solution(name, elbow):
    """θ5 and θ3 both near their singular values (the wrist near θ5 = 0, the elbow stretched or
    folded): the rotation fixes θ2+θ3+θ4 only to round-off / sin θ5, which put the planar step just
    out of reach for about an eighth of the poses at 1e-9 rad; the solver turns it into the reach
    where the pose allows. Every pose gets a solution, exact, none twice."""
    robot = ikgen.load(name)
    rng = np.random.default_rng(32)
    for distance in DISTANCES:
        qs = _moved(configs(robot, 300, int(rng.integers(1 << 30))), (2, 4), (elbow, 0.0), distance, rng)
        poses = robot.fk(qs)
        for backend in BACKENDS:
            label = f"{name} θ3 = {elbow:g}, θ5 = 0, + {distance:g} ({backend})"
            sols, counts = solver(robot, backend).ik_batch(poses)
            assert counts.min() >= 1, f"{label}: {np.sum(counts == 0)} of {len(qs)} poses got no solution"
            check_solutions(robot, poses, sols, counts, label=label, same=1e-9)


def youbot() -> ikgen.Robot:
    """The KUKA youBot arm (five joints): d1 0.147, a1 0.033, a2 0.155, a3 0.135, d5 0.2175,
    α1 = α4 = 90°."""
    from ikgen import Joint, Robot

    half = np.pi / 2
    return Robot("youbot", [Joint(0.147, 0.033, half), Joint(0.0, 0.155, 0.0), Joint(0.0, 0.135, 0.0),
                            Joint(0.0, 0.0, half), Joint(0.2175, 0.0, 0.0)])


# q from which θ2 + θ3 + θ4 = 2π to 4e-13 rad: every pose there once got no solution
YOUBOT_LOST = (1.44627358242, 2.925613890295, 3.057489622599, 0.300081794286, 2.771504913922)


@pytest.mark.numba(youbot())
@pytest.mark.parametrize("total", [0.0, np.pi], ids=["sum 0", "sum pi"])
def test_a_five_joint_arm_with_its_wrist_axes_parallel_always_has_a_solution(total):
    """The youBot at θ2+θ3+θ4 = 0 or π (axes 1 and 5 parallel; not a singular configuration of
    the arm, whose Jacobian's smallest singular value is 0.04 there): the rotation leaves θ1 free,
    and the position fixes it (the target must lie in the arm's plane: two roots, one per wrist
    branch); near it, the rotation fixes θ1 only to round-off / sin(θ2+θ3+θ4), and θ1 is turned
    onto the arm's plane. Every pose gets a solution, exact, and its own configuration back but
    at 1e-12 rad, where the pose is solved as singular (sin(θ2+θ3+θ4) below 1e-10), which moves
    the elbow by up to about 1e-8 rad near its reach."""
    robot = youbot()
    rng = np.random.default_rng(33)
    for distance in DISTANCES + (1e-3,):
        qs = configs(robot, 300, int(rng.integers(1 << 30)))
        qs[:, 3] = total - qs[:, 1] - qs[:, 2] + distance * rng.choice([-1.0, 1.0], len(qs))
        qs = (qs + np.pi) % (2 * np.pi) - np.pi
        if distance == 0.0 and total == 0.0:
            qs[0] = YOUBOT_LOST
        poses = robot.fk(qs)
        for backend in BACKENDS:
            label = f"youbot θ2+θ3+θ4 = {total:g} + {distance:g} ({backend})"
            sols, counts = solver(robot, backend).ik_batch(poses)
            assert counts.min() >= 1, f"{label}: {np.sum(counts == 0)} of {len(qs)} poses got no solution"
            check_solutions(robot, poses, sols, counts, None if distance == 1e-12 else qs, label=label, same=1e-9)


def _bench_singular():
    """benchmarks/singular.py, whose closed-form and bisection finders put configurations exactly
    on a family's singular set."""
    import importlib.util
    import sys
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent / "benchmarks"
    sys.path.insert(0, str(root))
    spec = importlib.util.spec_from_file_location("ikgen_bench_singular", root / "singular.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.numba("ur5", "kingkong")
@pytest.mark.parametrize("name", ["ur5", "kingkong"])
@pytest.mark.parametrize("family", ["shoulder + elbow stretched", "shoulder + elbow folded"])
def test_the_shoulder_with_the_elbow_at_its_reach_always_has_a_solution(name, family):
    """θ2 bringing the point θ1 is solved from nearest axis 1 (θ1's two roots merge) and the elbow
    at the edge of its reach: θ1 is then fixed only to about round-off over the slope of its
    equation, and a root off by that put the planar step just out of reach (at the merged root
    for an eighth of the poses; 1e-7 rad away, where the two roots are apart but still loosely
    fixed, for 4 %). The solver tries the merged root, then either side of it by what round-off
    could hide, and turns a loosely fixed θ1 into the planar step's reach (with θ5, θ6 and
    θ2+θ3+θ4 following). Exactly there and up to 1e-5 rad away, every pose gets an exact
    solution, none twice."""
    S = _bench_singular()
    robot = ikgen.load(name)
    conds = S.UR_FAMILIES[family]
    q_sing, joints = S.family_configs(robot, conds, 400, np.random.default_rng(34))
    rng = np.random.default_rng(35)
    for distance in (0.0, 1e-12, 1e-9, 1e-7, 1e-5):
        qs = q_sing.copy()
        qs[:, joints] += distance * rng.choice([-1.0, 1.0], (len(qs), len(joints)))
        poses = robot.fk(qs)
        for backend in BACKENDS:
            label = f"{name} {family} + {distance:g} ({backend})"
            sols, counts = solver(robot, backend).ik_batch(poses)
            assert counts.min() >= 1, f"{label}: {np.sum(counts == 0)} of {len(qs)} poses got no solution"
            check_solutions(robot, poses, sols, counts, label=label, same=1e-9)


@pytest.mark.compiles
@pytest.mark.parametrize("family", list(_bench_singular().grammar_robots()))
def test_random_robots_where_det_j_vanishes_always_have_a_solution(family):
    """One random robot of each six-joint family of the grammar (anti-parallel axes, offsets,
    base and tool), at configurations where det J = 0 (any joint turned onto it) and 1e-12 and
    1e-9 rad from there: every pose gets an exact solution, none twice. (C only here: both
    backends print the same program, and their agreement is tested elsewhere.)"""
    S = _bench_singular()
    robot = S.grammar_robots()[family]
    q_sing, k = S.det_configs(robot, 150, np.random.default_rng(51))
    rng = np.random.default_rng(52)
    for distance in (0.0, 1e-12, 1e-9):
        qs = q_sing.copy()
        qs[np.arange(len(qs)), k] += distance * rng.choice([-1.0, 1.0], len(qs))
        poses = robot.fk(qs)
        sols, counts = solver(robot, "c").ik_batch(poses)
        label = f"{robot.name} det J = 0 + {distance:g}"
        assert counts.min() >= 1, f"{label}: {np.sum(counts == 0)} of {len(qs)} poses got no solution"
        check_solutions(robot, poses, sols, counts, label=label, same=1e-9)
