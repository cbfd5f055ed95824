"""Basic problem S.1 (ikgen.method.problems.shoulder): a shoulder of two meeting axes, an elbow and a
fixed wrist point, the arms 3.2.1 refuses; and the same chains read from tool to base (a spherical
shoulder, a wrist of two meeting axes), and the seven-joint built-ins that need it with a joint
locked (Panda, iiwa 7 and iiwa 14).

The oracle is the forward kinematics: every solution reproduces the pose, and the configuration
the pose came from is among the solutions. Near a configuration where the wrist point is almost
on the shoulder's second axis, the direction about that axis amplifies the first angle's
round-off (measured: 1.6e-6 rad at a Panda pose whose wrist point is 0.3 mm off the axis, the
Jacobian's smallest singular value 4e-3 of the size): there, and only there, the configuration may
be found within 1e-5 rad instead of 1e-6, and at most one pose in a thousand.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import ikgen
from ikgen.method.classify import classify
from ikgen.method.reverse import reversed_robot

from _oracle import check_solutions, configs, joint_diff, sigma_min

NEAR_SINGULAR = 1e-2  # σ_min over the size below which the configuration may be found within LOOSE
LOOSE = 1e-5


def s1_arm(rng, name: str) -> ikgen.Robot:
    """A random six-joint arm of S.1's family: z1 ⊥ z2 meeting in a point, an elbow of any
    lengths perpendicular to joint 2, a spherical wrist (a4 = 0, then a5 = d5 = 0)."""
    d1, d2, a2, d3, a3, d4, d6 = rng.uniform(0.1, 0.5, 7) * rng.choice([-1, 1], 7)
    sign = lambda: float(rng.choice([-90, 90]))  # noqa: E731
    rows = [(d1, 0, sign()), (d2, a2, sign()), (d3, a3, float(rng.choice([-90, 0, 90]))), (d4, 0, sign()),
            (0, 0, sign()), (d6, 0, 0)]
    return ikgen.Robot(name, [ikgen.Joint(d=d, a=a, alpha=math.radians(al), offset=rng.uniform(-1, 1))
                              for d, a, al in rows])


def round_trip(robot, solver, n, seed, lock=()):
    """n random configurations' poses: every solution reproduces its pose; the configuration is
    among them (within LOOSE near a singular configuration, at most n / 1000 + 1 times)."""
    qs = configs(robot, n, seed)
    poses = robot.fk(qs)
    idx = [j - 1 for j in lock]
    sols, counts = solver.ik_batch(poses, qs[:, idx]) if lock else solver.ik_batch(poses)
    check_solutions(robot, poses, sols, counts, label=robot.name, max_solutions=solver.max_solutions)
    valid = np.arange(sols.shape[1])[None, :] < counts[:, None]
    dist = np.where(valid, joint_diff(robot, sols, qs[:, None, :]).max(-1), np.inf).min(1)
    loose = np.nonzero(dist > 1e-6)[0]
    for i in loose:
        s = float(sigma_min(robot, qs[i]))
        assert dist[i] <= LOOSE and s <= NEAR_SINGULAR, (
            f"{robot.name}: q = {qs[i]!r} is {dist[i]:.3g} rad from its nearest solution, σ_min {s:.3g}")
    assert len(loose) <= n // 1000 + 1, f"{robot.name}: {len(loose)} of {n} poses found only within {LOOSE}"
    return counts


def test_the_family_gets_s1_in_either_direction():
    rng = np.random.default_rng(8)
    for k in range(30):
        r = s1_arm(rng, f"s1_{k}")
        plan = classify(r)
        assert [st.problem for st in plan.steps][:3] == ["S.1"] * 3 and not plan.reversed, plan.describe()
        back = classify(reversed_robot(r))
        assert back.reversed and [st.problem for st in back.steps][:3] == ["S.1"] * 3, back.describe()
        assert plan.max_solutions == back.max_solutions == 8


def test_arms_that_3_2_1_solves_keep_their_plans():
    for name in ("puma560", "ur5", "kingkong", "stanford", "bot2"):
        assert "S.1" not in [st.problem for st in classify(ikgen.load(name)).steps]


@pytest.mark.compiles
@pytest.mark.parametrize("k", range(3))
def test_random_arms_of_the_family_round_trip(k):
    robot = s1_arm(np.random.default_rng(100 + k), f"s1_{k}")
    round_trip(robot, ikgen.compile(robot, "c"), 1500, k)


@pytest.mark.compiles
@pytest.mark.parametrize("k", range(2))
def test_random_spherical_shoulders_round_trip(k):
    """The family read from tool to base: the shoulder's three axes meet, the wrist's last two."""
    robot = reversed_robot(s1_arm(np.random.default_rng(200 + k), f"sph_{k}")).nominal.replace(name=f"sph_{k}")
    solver = ikgen.compile(robot, "c")
    assert solver.plan.reversed
    round_trip(robot, solver, 1500, k)


@pytest.mark.compiles
@pytest.mark.parametrize("name, joint", [("panda", 7), ("fr3", 7), ("iiwa7", 7), ("iiwa14", 7)])
def test_the_seven_joint_builtins_round_trip_with_their_joint_locked(name, joint):
    robot = ikgen.load(name)
    solver = ikgen.compile(robot, "c")
    assert solver.locked == (joint,)
    counts = round_trip(robot, solver, 2000, 3, lock=(joint,))
    assert counts.max() == 8


@pytest.mark.compiles
def test_the_iiwa_locked_at_its_first_joint_round_trips():
    robot = ikgen.load("iiwa14")
    solver = ikgen.compile(robot, "c", lock=[1])
    assert not solver.plan.reversed
    round_trip(robot, solver, 1000, 4, lock=(1,))


def _inside(robot, n, seed):
    """n seeded configurations inside the joint limits (2 % of each range off either end)."""
    lo = np.array([j.limits[0] for j in robot.joints])
    hi = np.array([j.limits[1] for j in robot.joints])
    return lo + (hi - lo) * np.random.default_rng(seed).uniform(0.02, 0.98, (n, robot.dof)), lo, hi


def check_free_search(robot, solver, n=20):
    """Poses whose current free joint (q7 moved 1 rad) has no solution inside the limits: ik_nearest
    moves it, to a configuration inside the limits that reproduces the pose, no farther from the
    current value than the configuration the pose came from; where the current value has one, it
    stays."""
    qs, lo, hi = _inside(robot, 3000, 3)
    moved = kept = 0
    for q in qs:
        pose = robot.fk(q)
        qc = q.copy()
        qc[6] = np.clip(q[6] + 1.0, lo[6], hi[6])
        out = solver.ik_nearest(pose, qc)
        assert out is not None  # q itself is one
        assert np.abs(robot.fk(out) - pose).max() < 1e-9 and np.all(out >= lo - 1e-9) and np.all(out <= hi + 1e-9)
        if len(solver.ik_limited(pose, qc[6])):
            assert out[6] == qc[6]
            kept += 1
        else:
            assert abs(out[6] - qc[6]) <= abs(q[6] - qc[6]) + 1e-6
            moved += 1
        if moved >= n and kept >= n:
            return
    raise AssertionError(f"{robot.name}: only {moved} poses moved the free joint and {kept} kept it")


@pytest.mark.compiles
def test_ik_nearest_moves_a_free_joint_only_where_it_must():
    robot = ikgen.load("panda")
    solver = ikgen.compile(robot, "c")
    assert solver.plan.free and "ik_nearest chooses it" in solver.plan.describe()
    check_free_search(robot, solver)
    # an explicit lock holds the joint: no solution inside the limits there is None
    held = ikgen.compile(robot, "c", lock=[7])
    assert not held.plan.free
    qs, lo, hi = _inside(robot, 300, 4)
    for q in qs:
        qc = q.copy()
        qc[6] = np.clip(q[6] + 1.0, lo[6], hi[6])
        out = held.ik_nearest(robot.fk(q), qc)
        assert (out is None) == (len(held.ik_limited(robot.fk(q), qc[6])) == 0)
        assert out is None or out[6] == qc[6]


@pytest.mark.compiles
def test_ik_sampled_solves_the_free_joint_across_its_limits():
    robot = ikgen.load("panda")
    solver = ikgen.compile(robot, "c")
    lo, hi = robot.joints[6].limits
    grid = lo + (hi - lo) * np.arange(25) / 24
    for q in _inside(robot, 20, 5)[0]:
        pose = robot.fk(q)
        sols = solver.ik_sampled(pose, 25)
        expected = np.concatenate([solver.ik(pose, v) for v in grid])
        assert sols.shape == expected.shape and np.allclose(sols, expected, rtol=0, atol=1e-12)
        assert np.abs(sols[:, 6, None] - grid).min(axis=1).max(initial=0) < 1e-15
        assert np.abs(robot.fk(sols) - pose).max(initial=0) < 1e-9
    assert solver.ik_sampled(pose, 0).shape == (0, 7)
    with pytest.raises(AttributeError, match="one locked joint"):
        ikgen.compile("ur5", "c").ik_sampled(pose, 3)


@pytest.mark.numba("iiwa14")
def test_the_numba_solver_of_a_locked_seven_joint_arm_round_trips():
    robot = ikgen.load("iiwa14")
    solver = ikgen.compile(robot, "numba")
    round_trip(robot, solver, 500, 5, lock=(7,))
    check_free_search(robot, solver, n=5)
    c = ikgen.compile(robot, "c")
    pose = robot.fk(configs(robot, 1, 6)[0])
    assert np.allclose(solver.ik_sampled(pose, 9), c.ik_sampled(pose, 9), atol=1e-9)


@pytest.mark.compiles
def test_track_moves_a_seven_joint_arms_free_joint_continuously(capsys, tmp_path):
    """A line the Panda follows with joint 7 held for a while, then moved where the rest of the arm
    would leave its limits: no unreachable sample, no jump, joint 7 continuous."""
    from _cli import run

    path = tmp_path / "line.toml"
    path.write_text('type = "line"\nend = [0.0, 0.45, -0.1]\n')
    out = tmp_path / "line.csv"
    rc, _, err = run(capsys, "track", "panda", "--path", path, "--law", "s7", "--vmax", "0.2", "--amax", "0.5",
                     "--jmax", "5", "--start-q", *"0 -30 0 -120 0 90 45".split(), "--out", out)
    d = np.genfromtxt(out, delimiter=",", names=True, dtype=None, encoding=None)
    status = set(d["status"].tolist())
    assert status <= {"ok", "over-speed"}, (status, err)  # (the search's moves can be fast: flagged)
    q7 = d["q7"]
    assert q7[0] == pytest.approx(math.radians(45)) and q7.max() > q7[0] + 0.05
    assert np.abs(np.diff(q7)).max() < 0.05
    # locked by hand, joint 7 stays at 45° and the end of the line is out of the rest's reach
    rc, _, err = run(capsys, "track", "panda", "--lock", "7", "--path", path, "--law", "s7", "--vmax", "0.2", "--amax",
                     "0.5", "--jmax", "5", "--start-q", *"0 -30 0 -120 0 90 45".split(), "--out", out)
    d = np.genfromtxt(out, delimiter=",", names=True, dtype=None, encoding=None)
    assert rc == 4 and "unreachable" in set(d["status"].tolist()) and np.all(d["q7"] == d["q7"][0])
