"""Robustness of the generated solvers: what ik does with input that is not a pose, and
with valid poses chosen to be hostile.

- not a pose: NaN/inf, a rotation part off orthonormal beyond 1e-6 (max |R^T R - I|) or a
  reflection, a bottom row off [0 0 0 1] beyond 1e-9, a wrong shape, a non-real dtype, a ragged
  list: ValueError naming the problem, from ik, ik_limited, ik_nearest and ik_batch, both backends;
  just inside the tolerances the pose is solved;
- hostile valid poses on every built-in with a closed form: configurations with every joint at
  0, ±pi/2 or pi (theta5 = 0, arms stretched or folded, wrist centres on axis 1, and their
  combinations) and with a few joints there, the rest random; poses a hair (1e-9 and 1e-7,
  relative) inside and outside the solver's own reach boundary along random rays, found by
  bisection; a UR5 scaled by 1e-3 and by 1e3. Always: solutions that reproduce the pose (the
  oracle of tests/_oracle.py, relative to the robot's size) or none, never NaN.

The exact singular cases of test_solvers.py (the UR5's and the Puma's wrist, shoulder and elbow,
table7's annulus, Bot1's axial edge) are not repeated here.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import ikgen
from ikgen import Joint
from ikgen.codegen.lower import DUP_NOISE

from _oracle import (SAME, check_solutions, closed_form_builtins, configs, joint_diff, poses_from, random_rotations,
                     solver)

pytestmark = pytest.mark.compiles  # every test here builds solvers

BUILTINS = closed_form_builtins()

UR5_Q = np.array([0.1, -0.5, 0.7, 0.2, 0.9, -0.3])


def _calls(s, dof):
    return {
        "ik": s.ik,
        "ik_limited": s.ik_limited,
        "ik_nearest": lambda p: s.ik_nearest(p, np.zeros(dof)),
        "ik_batch": lambda p: s.ik_batch(np.asarray(p)[None] if np.ndim(p) == 2 else p),
    }


def _not_a_pose(pose):
    """(case, input, words the ValueError must hold)."""
    off = pose.copy()
    off[0, 0] += 2e-6  # R^T R - I: about 2e-6 on the diagonal
    skew = pose.copy()
    skew[:3, 0] += 1e-3 * skew[:3, 1]
    nan = pose.copy()
    nan[1, 3] = np.nan
    inf = pose.copy()
    inf[2, 2] = -np.inf
    nan_bottom = pose.copy()
    nan_bottom[3, 0] = np.nan
    bottom = pose.copy()
    bottom[3, 2] = 2e-9
    scale = pose.copy()
    scale[3, 3] = 1.0 + 2e-9
    mirror = pose.copy()
    mirror[:3, 2] *= -1.0
    return [
        ("NaN", nan, ["NaN or infinite"]),
        ("inf", inf, ["NaN or infinite"]),
        ("NaN in the bottom row", nan_bottom, ["NaN or infinite"]),
        ("R^T R - I 2e-6", off, ["not orthonormal", "1e-06"]),
        ("columns not perpendicular", skew, ["not orthonormal"]),
        ("zero rotation", poses_from(np.zeros((3, 3)), pose[:3, 3]), ["not orthonormal"]),
        ("reflection", mirror, ["reflection", "det R = -1"]),
        ("bottom row 2e-9 off", bottom, ["bottom row", "[0 0 0 1]"]),
        ("homogeneous scale", scale, ["bottom row"]),
        ("3x4", pose[:3], ["shape", "(3, 4)"]),
        ("flat 16", pose.ravel(), ["shape", "(16,)"]),
        ("complex", pose.astype(complex), ["real numbers", "complex128"]),
        ("bool", np.eye(4, dtype=bool), ["real numbers", "bool"]),
        ("strings", pose.astype(str), ["real numbers"]),
        ("objects", np.array(pose.tolist(), dtype=object), ["real numbers", "object"]),
        ("ragged", [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0]], ["ragged"]),
    ]


@pytest.mark.numba("ur5")
@pytest.mark.parametrize("backend", ["c", "numba"])
def test_not_a_pose_is_a_value_error_naming_the_problem(backend):
    robot = ikgen.load("ur5")
    s = solver(robot, backend)
    pose = robot.fk(UR5_Q)
    for case, x, words in _not_a_pose(pose):
        for fname, f in _calls(s, robot.dof).items():
            if fname == "ik_batch" and case in ("3x4", "flat 16", "ragged"):
                continue  # the batch shape is tested below
            with pytest.raises(ValueError) as info:
                f(x)
            msg = str(info.value)
            assert msg.startswith("ur5: ") and all(w in msg for w in words), f"{backend} {fname} {case}: {msg}"
            if fname == "ik_batch" and "real numbers" not in msg:
                assert "(pose 0)" in msg, msg
    # a batch names the first bad pose
    batch = np.stack([pose, pose, _not_a_pose(pose)[3][1], pose])
    with pytest.raises(ValueError, match=r"not orthonormal.*\(pose 2\)"):
        s.ik_batch(batch)
    with pytest.raises(ValueError, match=r"shape"):
        s.ik_batch(pose)


@pytest.mark.numba("ur5")
@pytest.mark.parametrize("backend", ["c", "numba"])
def test_a_pose_within_the_tolerances_is_solved(backend):
    """Round-off-sized departures are accepted (5e-7 in R^T R, 5e-10 in the bottom row), and
    lists, integer arrays and non-contiguous arrays are poses too."""
    robot = ikgen.load("ur5")
    s = solver(robot, backend)
    pose = robot.fk(UR5_Q)
    ref = s.ik(pose)
    assert len(ref) == 8
    near = pose.copy()
    near[0, 0] += 2.5e-7
    near[3, :3] = 5e-10
    near[3, 3] = 1.0 - 5e-10
    for x in (near, pose.tolist(), np.asfortranarray(pose), np.stack([pose, pose])[:, :, :][0]):
        for fname, f in _calls(s, robot.dof).items():
            f(x)  # no error
        assert len(s.ik(x)) == 8
    np.testing.assert_allclose(s.ik(pose.tolist()), ref)
    ident = np.eye(4, dtype=np.int64)
    ident[0, 3] = 0
    s.ik(ident)  # an integer identity is a pose (out of reach or not)
    sols, counts = s.ik_batch(np.zeros((0, 4, 4)))
    assert sols.shape == (0, s.max_solutions, robot.dof) and counts.shape == (0,)


def test_c_ik_refuses_only_non_finite_input():
    """The C _ik returns -1 for NaN/inf and does not check orthonormality (its header says so):
    the Python object does (above)."""
    robot = ikgen.load("ur5")
    s = solver(robot, "c")
    header = (s.path.parent / "ur5_ik.h").read_text()
    assert "-1 when the pose holds a NaN or an infinity" in header
    assert "not checked further" in header and "1e-6" in header
    out = np.empty((s.max_solutions, robot.dof))
    from ikgen.runtime.compile import _ptr
    pose = robot.fk(UR5_Q)
    bad = pose.copy()
    bad[0, 3] = np.inf
    assert s._ik(_ptr(np.ascontiguousarray(bad)), _ptr(out)) == -1
    skew = pose.copy()
    skew[3] = [5.0, 5.0, 5.0, 5.0]  # never read
    assert s._ik(_ptr(np.ascontiguousarray(skew)), _ptr(out)) == 8


# -- hostile valid poses ---------------------------------------------------------------------------
SPECIAL = np.array([0.0, np.pi / 2, -np.pi / 2, np.pi])


def special_configs(robot, n_random, seed):
    """Every joint at 0, ±pi/2 or pi (all 4^dof combinations, at most 4096; else a sample), and
    n_random configurations with one to three joints there and the rest random. Prismatic joints
    take their limits' ends and middle instead."""
    rng = np.random.default_rng(seed)
    vals = []
    for j in robot.joints:
        if j.prismatic:
            lo, hi = j.limits if j.limits else (-0.5, 0.5)
            vals.append(np.array([lo, 0.5 * (lo + hi), hi, 0.0 if lo <= 0 <= hi else lo]))
        else:
            vals.append(SPECIAL)
    if 4 ** robot.dof <= 4096:
        grid = np.array(list(itertools.product(*vals)))
    else:
        grid = np.array([[v[i] for v, i in zip(vals, row)] for row in rng.integers(0, 4, (4096, robot.dof))])
    mixed = configs(robot, n_random, seed)
    for q in mixed:
        for k in rng.choice(robot.dof, size=rng.integers(1, 4), replace=False):
            q[k] = vals[k][rng.integers(0, 4)]
    return np.vstack([grid, mixed])


@pytest.mark.parametrize("name", BUILTINS)
def test_special_joint_values_give_valid_solutions_or_none(name):
    robot = ikgen.load(name)
    qs = special_configs(robot, 500, 81)
    poses = robot.fk(qs)
    sols, counts = solver(robot, "c").ik_batch(poses)
    # the source configuration may be lost where a free angle takes its hint (test_solvers.py's
    # xfails), and a double root may come back twice (below); whatever comes back must be right
    check_solutions(robot, poses, sols, counts, label=f"{name} at 0, ±pi/2, pi", same=1e-9)
    assert (counts > 0).mean() > 0.5, f"{name}: most special configurations got no solution"


# Found by the test above: at an exact double root (the UR arms folded, theta3 = pi) round-off
# left the discriminant of the law of cosines just above a fixed double-root threshold, and the
# configuration came back twice, some joints 1e-7 apart. The planar step now merges its two roots
# by how far apart their configurations are (solve2's spread): merged, the one configuration is
# within SAME of both; kept, they differ by more.
DOUBLE_ROOT_TWICE = [("ur10", [0.0, 0.0, np.pi, np.pi, 0.0, 0.0]), ("ur3", [0.0, np.pi, np.pi, 0.0, 0.0, 0.0]),
                     ("ur10e", [-np.pi / 2, np.pi, np.pi, 0.0, 0.0, 0.0])]


@pytest.mark.parametrize("name,q", DOUBLE_ROOT_TWICE, ids=[n for n, _ in DOUBLE_ROOT_TWICE])
def test_a_double_root_comes_back_once(name, q):
    robot = ikgen.load(name)
    qs = np.array([q])
    poses = robot.fk(qs)
    sols, counts = solver(robot, "c").ik_batch(poses)
    # theta5 = 0 here: the wrist's free sum takes its hint, the configuration itself may be lost
    check_solutions(robot, poses, sols, counts, label=f"{name} double root")
    assert counts[0] >= 1


# The elbow's two links (lengths l1, l2), theta3 where the arm is stretched (folded at that + pi),
# and whether the wrist (3.3.1) is solved after the elbow. The UR arms and KingKong: a2, a3
# (planar two-link, 3.4.2, after the wrist); the Puma560: a2 and the forearm (a3, d4) (law of
# cosines of 3.2.2, before the wrist).
ELBOW = {
    "ur10": lambda j: (abs(j[1].a), abs(j[2].a), 0.0, False),
    "ur3": lambda j: (abs(j[1].a), abs(j[2].a), 0.0, False),
    "ur10e": lambda j: (abs(j[1].a), abs(j[2].a), 0.0, False),
    "ur5": lambda j: (abs(j[1].a), abs(j[2].a), 0.0, False),
    "kingkong": lambda j: (abs(j[1].a), abs(j[2].a), 0.0, False),
    "puma560": lambda j: (abs(j[1].a), np.hypot(j[2].a, j[3].d), np.arctan2(j[2].a, j[3].d) - np.pi / 2, True),
}


def elbow_tolerance(robot, l1, l2, folded):
    """How far the configuration a pose came from can be from every solution when the elbow is
    at or near its double root, through round-off alone. The pose is known to about
    DUP_NOISE/2 x scale (round-off of the FK that made it and of the solver's reduction): that
    moves rho - C of the law of cosines (rho the distance the two links span) by as much,
    rho^2 - C^2 by DUP_NOISE x scale x rho, and near the double root (rho = |l1 -+ l2|) the two
    roots theta0 +- beta by sin beta = sqrt(DUP_NOISE x scale / rho). Between the two roots'
    configurations every joint moves by at most 2 beta (1 + l1/l2) (the second link turns by
    l1/l2 times as much); the solver merges them halfway when they are that close (solve2), so the
    source is within beta (1 + l1/l2) of a solution, which at the fold of a UR10 (rho = 0.04 m
    of 1.68 m) is 4.5e-6 rad: more than SAME. Far from the double root it is SAME. A wrist solved
    after the elbow turns an error e of theta2 + theta3 into up to e / |sin theta5| in theta4 and
    theta6 (the test divides those joints' differences by that)."""
    rho = abs(l1 - l2) if folded else l1 + l2
    lever = 1.0 + max(l1 / l2, l2 / l1)
    return max(SAME, lever * np.sqrt(DUP_NOISE * robot.scale / rho))


@pytest.mark.parametrize("name", list(ELBOW))
def test_the_elbow_at_its_double_root_comes_back_once(name):
    """The elbow folded and stretched, and 1e-12, 1e-9, 1e-7, 1e-5 rad from there on either side,
    the other joints random (the wrist kept off its singularity): no two solutions are the same
    configuration (within SAME), every one reproduces the pose, and the configuration the pose
    came from is among them (within elbow_tolerance: an elbow at its double root is determined
    by the pose only to about the square root of round-off)."""
    robot = ikgen.load(name)
    l1, l2, stretched, wrist_after = ELBOW[name](robot.joints)
    s = solver(robot, "c")
    rng = np.random.default_rng(87)
    for folded in (False, True):
        tol = elbow_tolerance(robot, l1, l2, folded)
        for dl in (0.0, 1e-12, 1e-9, 1e-7, 1e-5):
            for sign in (1.0, -1.0):
                label = f"{name} elbow {'folded' if folded else 'stretched'} {sign * dl:+g}"
                qs = configs(robot, 200, int(rng.integers(1 << 30)))
                qs[:, 2] = stretched + np.pi * folded + sign * dl
                qs[:, 4] = np.sign(qs[:, 4]) * rng.uniform(0.05, np.pi - 0.05, len(qs))
                qs = (qs + np.pi) % (2 * np.pi) - np.pi
                poses = robot.fk(qs)
                sols, counts = s.ik_batch(poses)
                check_solutions(robot, poses, sols, counts, label=label)
                m = sols.shape[1]
                valid = np.arange(m)[None, :] < counts[:, None]
                d = joint_diff(robot, sols, qs[:, None, :])
                if wrist_after:
                    d[:, :, 3:] *= np.abs(np.sin(qs[:, None, 4:5]))
                dist = np.where(valid, d.max(-1), np.inf).min(1)
                worst = int(np.argmax(dist))
                assert dist[worst] <= tol, (
                    f"{label}: the source {qs[worst]!r} is {dist[worst]:.3g} rad from the nearest of "
                    f"{counts[worst]} solutions (allowed {tol:.3g})")


# The Puma560's elbow is 3.2.2's law of cosines: folded (rho = 4.8e-4 m of 1.7 m) round-off splits
# the double root by up to 1e-5 rad, so it merges its two roots by their spread and round-off as the
# planar two-link does (its second link, the forearm, has a fixed length), and the configuration
# comes back once.
def test_the_puma560_folded_comes_back_once():
    robot = ikgen.load("puma560")
    l1, l2, stretched, _ = ELBOW["puma560"](robot.joints)
    qs = np.vstack([configs(robot, 200, seed) for seed in (3, 4)])
    qs[:, 2] = stretched + np.pi + np.repeat([0.0, 1e-12], 200)
    qs[:, 4] = np.sign(qs[:, 4]) * np.random.default_rng(1).uniform(0.05, np.pi - 0.05, len(qs))
    qs = (qs + np.pi) % (2 * np.pi) - np.pi
    poses = robot.fk(qs)
    sols, counts = solver(robot, "c").ik_batch(poses)
    check_solutions(robot, poses, sols, counts, label="puma560 folded")


def reach_boundary(robot, s, rng, n=64, it=60):
    """n poses on the solver's own reach boundary: along a random ray from the base, with a random
    orientation, the largest distance r with solutions (bisection to 2^-60 relative). Returns
    (poses at r, r, the unit directions, rotations)."""
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    rot = random_rotations(rng, n)
    origin = robot.base[:3, 3]

    def solvable(r):
        return s.ik_batch(poses_from(rot, origin + d * r[:, None]))[1] > 0

    lo = np.zeros(n)
    hi = np.full(n, 4.0 * robot.scale)
    assert not solvable(hi).any()
    # a start with solutions on each ray: the origin is not always reachable, so search along it
    for r in np.linspace(0.0, 2.0 * robot.scale, 41):
        none = ~solvable(lo)
        lo[none] = r
    ok = solvable(lo)
    lo, hi, d, rot = lo[ok], hi[ok], d[ok], rot[ok]

    def solvable_kept(r):
        return s.ik_batch(poses_from(rot, origin + d * r[:, None]))[1] > 0

    for _ in range(it):
        mid = 0.5 * (lo + hi)
        yes = solvable_kept(mid)
        lo = np.where(yes, mid, lo)
        hi = np.where(yes, hi, mid)
    return lo, d, rot


# all-revolute 6-joint robots (a slide's reach is unbounded; table7's reach is a plane)
BOUNDED = [n for n in BUILTINS if ikgen.load(n).dof == 6 and not any(j.prismatic for j in ikgen.load(n).joints)]


@pytest.mark.parametrize("name", BOUNDED)
def test_a_hair_inside_and_outside_the_reach_boundary(name):
    """Along random rays the solver's reach ends at some r (found by bisection on the solver
    itself: where the discriminants it clamps cross 0). At r (1 ± 1e-9) and r (1 ± 1e-7)
    every solution is right and finite; 1e-7 outside the last reachable distance of a ray
    nothing comes back on that ray unless the inside does too."""
    robot = ikgen.load(name)
    s = solver(robot, "c")
    r, d, rot = reach_boundary(robot, s, np.random.default_rng(82))
    assert len(r) >= 16, f"{name}: only {len(r)} rays reach anything"
    for eps in (-1e-7, -1e-9, 0.0, 1e-9, 1e-7):
        poses = poses_from(rot, robot.base[:3, 3] + d * (r * (1 + eps))[:, None])
        sols, counts = s.ik_batch(poses)
        check_solutions(robot, poses, sols, counts, label=f"{name} reach boundary x (1 {eps:+g})")
        if eps == 0.0:
            assert counts.min() >= 1  # the bisection's lower end is solvable by construction


def scaled(robot, k):
    joints = [Joint(j.d * k, j.a * k, j.alpha, j.offset, j.type, j.limits) for j in robot.joints]
    return robot.replace(name=f"{robot.name}_x{k:g}".replace("-", "m").replace(".", "_").replace("+", ""),
                         joints=joints)


@pytest.mark.numba(scaled(ikgen.load("ur5"), 1e-3), scaled(ikgen.load("ur5"), 1e3))
@pytest.mark.parametrize("k", [1e-3, 1e3])
@pytest.mark.parametrize("backend", ["c", "numba"])
def test_tiny_and_huge_ur5(k, backend):
    """A UR5 of 0.1 mm links (1e-3) and one of 400 m links (1e3): round trips relative to the
    size, special joint values, the reach boundary, far poses: right solutions or none."""
    robot = scaled(ikgen.load("ur5"), k)
    s = solver(robot, backend)
    qs = configs(robot, 400, 83)
    poses = robot.fk(qs)
    sols, counts = s.ik_batch(poses)
    check_solutions(robot, poses, sols, counts, qs, label=f"ur5 x {k:g} ({backend})")
    qs = special_configs(robot, 300, 84)[::4]
    poses = robot.fk(qs)
    sols, counts = s.ik_batch(poses)
    check_solutions(robot, poses, sols, counts, label=f"ur5 x {k:g} special ({backend})", same=1e-9)
    r, d, rot = reach_boundary(robot, s, np.random.default_rng(85), n=32)
    for eps in (-1e-9, 0.0, 1e-9):
        poses = poses_from(rot, d * (r * (1 + eps))[:, None])
        sols, counts = s.ik_batch(poses)
        check_solutions(robot, poses, sols, counts, label=f"ur5 x {k:g} boundary ({backend})")
    far = poses_from(random_rotations(np.random.default_rng(86), 50), np.full((50, 3), 10.0 * robot.scale))
    assert not s.ik_batch(far)[1].any()


@pytest.mark.parametrize("backend", ["c", "numba"])
def test_many_poses_given_to_ik_point_to_ik_batch(backend):
    s = solver(ikgen.load("ur5"), backend)
    with pytest.raises(ValueError, match=r"got \(2, 4, 4\) \(N poses at once: ik_batch\)"):
        s.ik(np.stack([np.eye(4)] * 2))


@pytest.mark.numba("puma560")
@pytest.mark.parametrize("backend", ["c", "numba"])
def test_joint_values_in_degrees_are_refused_with_the_hint(backend):
    """fk and ik_nearest take radians: a revolute joint more than a turn outside its limits (90
    for the Puma's joint 2, limited to [-45°, 225°]) is refused, naming the joint, its limits and the likely unit mix-up; a
    value within a turn of them (a multi-turn copy) is not."""
    solver = ikgen.compile("puma560", backend)
    degrees = np.array([5.0, 90.0, -45.0, 0.0, 30.0, 0.0])
    with pytest.raises(ValueError, match=r"puma560: q\[1\] = 90 rad is more than a turn outside joint 2's limits "
                                         r"\[-0.7854, 3.927\] rad: joint values are in radians \(degrees given\?\)"):
        solver.fk(degrees)
    pose = solver.fk(np.radians(degrees))
    with pytest.raises(ValueError, match=r"q_current\[1\] = 90 rad is more than a turn outside"):
        solver.ik_nearest(pose, degrees)
    assert solver.fk(np.radians(degrees) + np.array([2 * np.pi, 0, 0, 0, 0, 0])).shape == (4, 4)
