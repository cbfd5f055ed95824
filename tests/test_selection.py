"""Choosing a solution: ik_limited, ik_nearest and ikgen.follow on both backends.

Every case is a function of a solver that returns its numbers; the per-backend tests check the
numbers against the robot's own (numpy) forward kinematics and against brute force, and
``test_backends_agree`` runs every case on both backends and compares them to 1e-12.

Robots: ``puma560_paper`` (no limits) for the paper's path, ``ur5`` (±360° on every joint) for
the wrist singularity and the multi-turn joints, ``puma560`` (the Toolbox's limits: asymmetric
ranges for θ2 and θ3, a multi-turn θ6 of ±266°) for the limits.
"""

from __future__ import annotations

import ctypes
import math

import numpy as np
import pytest

import ikgen
from ikgen.model import dh_matrix

from _oracle import jacobian
from _oracle import solver as oracle_solver

pytestmark = pytest.mark.compiles  # every test here builds solvers

BACKENDS = ("numba", "c")
TWO_PI = 2.0 * math.pi
SLACK = 1e-12  # the generated limit test's slack: a solution this far past a limit still counts


def solver(name: str, backend: str):
    """The built-in robot's solver, compiled once per session (tests/_oracle.py)."""
    return oracle_solver(ikgen.load(name), backend)


def fk_error(robot, q, pose) -> float:
    return float(np.max(np.abs(robot.fk(q) - pose)))


def joint_rates(robot, qs, velocities):
    """q' = J(q)^-1 [p'; 0] at each sample: the joint velocity a translation at fixed
    orientation needs."""
    return np.array([np.linalg.solve(jacobian(robot, q), np.r_[v, 0.0, 0.0, 0.0]) for q, v in zip(qs, velocities)])


def assert_steps_within_rates(qs, rates, h, factor=1.25):
    """No joint moves in a step more than `factor` times h times the larger of its rates at the
    step's two ends (by the mean value theorem it moves h times its rate somewhere in between;
    the factor leaves room for the rate's change within one step)."""
    step = np.abs(np.diff(qs, axis=0))
    bound = factor * h * np.maximum(np.abs(rates[:-1]), np.abs(rates[1:])) + 1e-9
    bad = np.argwhere(step > bound)
    assert bad.size == 0, f"steps above the rate bound at (step, joint) {bad[:5].tolist()}: " \
                          f"{step[tuple(bad[0])]:.4g} > {bound[tuple(bad[0])]:.4g}"


def copies(q, lim):
    """Every copy q + 2πm inside lim (with the generated code's slack); without limits, every
    copy within three turns (enough for the current values these tests use)."""
    if lim is None:
        return [q + TWO_PI * m for m in range(-3, 4)]
    lo = math.ceil((lim[0] - SLACK - q) / TWO_PI)
    hi = math.floor((lim[1] + SLACK - q) / TWO_PI)
    return [q + TWO_PI * m for m in range(lo, hi + 1)]


def brute_nearest(robot, sols, q_cur, w):
    """The smallest weighted distance (Equation 40) over every in-limit copy of every solution."""
    best = math.inf
    for s in sols:
        d = 0.0
        for k, j in enumerate(robot.joints):
            cs = copies(s[k], j.limits)
            if not cs:
                break
            d += w[k] * min(abs(c - q_cur[k]) for c in cs)
        else:
            best = min(best, d)
    return best


def in_limits(robot, q) -> bool:
    return all(j.limits is None or j.limits[0] - SLACK <= v <= j.limits[1] + SLACK for j, v in zip(robot.joints, q))


def same_mod_2pi(a, b, tol=1e-9) -> bool:
    d = np.asarray(a) - np.asarray(b)
    return bool(np.all(np.abs(d - TWO_PI * np.round(d / TWO_PI)) < tol))


def raw_nearest(s, pose, q_cur, weights=None) -> tuple[int, np.ndarray]:
    """The generated C's int return value (1 / 0 / -1), called directly through ctypes."""
    dptr = ctypes.POINTER(ctypes.c_double)
    f = getattr(ctypes.CDLL(str(s.path)), f"{s.name}_ik_nearest")
    f.argtypes, f.restype = [dptr, dptr, dptr, dptr], ctypes.c_int
    p = np.ascontiguousarray(pose, dtype=float)
    q = np.ascontiguousarray(q_cur, dtype=float)
    w = None if weights is None else np.ascontiguousarray(weights, dtype=float)
    out = np.full(s.dof, np.nan)
    rc = f(p.ctypes.data_as(dptr), q.ctypes.data_as(dptr), None if w is None else w.ctypes.data_as(dptr),
           out.ctypes.data_as(dptr))
    return rc, out


# -- Section 5.3: the Puma560 spiral -------------------------------------------------------------
# The start: Table 17, row 5 (the solution the paper picks, "the fifth set"), on puma560_paper.
PUMA_Q0 = np.radians([25.5654, -0.0630, 3.0711, -25.5998, 87.2844, 1.3006])


def spiral(t):
    """Equation 46 and its derivative."""
    t = np.asarray(t, dtype=float)
    p = np.stack([0.3 * t, 0.2 * np.cos(2 * np.pi * t) - 0.2, 0.2 * np.sin(2 * np.pi * t)], -1)
    v = np.stack([0.3 + 0 * t, -0.4 * np.pi * np.sin(2 * np.pi * t), 0.4 * np.pi * np.cos(2 * np.pi * t)], -1)
    return p, v


def spiral_poses(t):
    """How the path is anchored (the paper does not say): Equation 46 is the tool point's offset
    from the start pose, in the world (base) frame, with the orientation held at the start's:
    pose(t) = (R0, p0 + (x(t), y(t), z(t))), (R0, p0) = FK(Table 17 row 5). The offsets are 0 at
    t = 0, so the path starts where the paper starts. Read in the tool frame instead
    (p0 + R0 (x, y, z)) the spiral leaves the Puma's reach from t = 0.58 on
    (test_spiral_in_the_tool_frame_is_out_of_reach), so the paper's experiment cannot have meant that."""
    t0 = ikgen.load("puma560_paper").fk(PUMA_Q0)
    poses = np.repeat(t0[None], len(t), axis=0)
    poses[:, :3, 3] += spiral(t)[0]
    return poses


T_COARSE = np.arange(101) / 100  # the paper's step 0.01
T_FINE = np.arange(1001) / 1000


def case_spiral(s):
    tr = ikgen.follow(s, spiral_poses(T_COARSE), PUMA_Q0)
    return {"q": tr.q, "jump": tr.jump, "reached": tr.reached, "flagged": np.array(tr.flagged, dtype=float)}


def case_spiral_fine(s):
    return {"q": ikgen.follow(s, spiral_poses(T_FINE), PUMA_Q0).q}


def puma_branch(robot, q):
    """The three branch signs of a Puma configuration: shoulder (the wrist centre in front of or
    behind the shoulder, seen in frame 1), elbow (up or down: the sign of d|w|²/dθ3, |w| the
    shoulder-to-wrist distance) and wrist (sign of sin θ5), with the size of each (0 at a
    singularity)."""
    def wrist_centre(qq):
        t = np.eye(4)
        for k in range(4):
            j = robot.joints[k]
            t = t @ dh_matrix(qq[k] + j.offset, j.d, j.a, j.alpha)
        return t[:3, 3]

    j1 = robot.joints[0]
    a1 = dh_matrix(q[0] + j1.offset, j1.d, j1.a, j1.alpha)
    w = wrist_centre(q)
    shoulder = (np.linalg.inv(a1) @ np.r_[w, 1.0])[0]
    e = 1e-6
    dq = np.zeros(6)
    dq[2] = e
    elbow = (np.sum((wrist_centre(q + dq) - a1[:3, 3]) ** 2) - np.sum((wrist_centre(q - dq) - a1[:3, 3]) ** 2)) / (2 * e)
    return np.array([shoulder, elbow, math.sin(q[4])])


@pytest.mark.parametrize("backend", BACKENDS)
def test_puma_spiral_fk_matches_the_path(backend):
    r = ikgen.load("puma560_paper")
    out = case_spiral(solver("puma560_paper", backend))
    poses = spiral_poses(T_COARSE)
    assert out["reached"].all() and out["flagged"].size == 0
    assert np.allclose(out["q"][0], PUMA_Q0, atol=1e-12, rtol=0)
    errs = [fk_error(r, q, p) for q, p in zip(out["q"], poses)]
    assert max(errs) < 1e-10, max(errs)


@pytest.mark.parametrize("backend", BACKENDS)
def test_puma_spiral_steps_are_as_smooth_as_the_path(backend):
    """The bound: each joint's step is what the Jacobian says the path needs (within 25%), and
    the path at a ten times finer step passes through the same configurations."""
    r = ikgen.load("puma560_paper")
    q = case_spiral(solver("puma560_paper", backend))["q"]
    rates = joint_rates(r, q, spiral(T_COARSE)[1])
    assert_steps_within_rates(q, rates, 0.01)
    # measured here: the largest step is 0.122 rad (θ3, the last step: the arm nears full stretch)
    assert np.abs(np.diff(q, axis=0)).max() < 0.15
    fine = case_spiral_fine(solver("puma560_paper", backend))["q"]
    assert np.abs(np.diff(fine, axis=0)).max() < 0.015
    assert np.allclose(fine[::10], q, atol=1e-9, rtol=0)


@pytest.mark.parametrize("backend", BACKENDS)
def test_puma_spiral_stays_on_one_branch(backend):
    r = ikgen.load("puma560_paper")
    q = case_spiral(solver("puma560_paper", backend))["q"]
    signs = np.array([puma_branch(r, qq) for qq in q])
    assert (np.sign(signs) == np.sign(signs[0])).all(), "a branch switch along the path"
    # and far from every singularity, so the signs mean something: the wrist angle stays within
    # 87°..137°; the elbow and shoulder measures stay well clear of 0
    assert (np.abs(signs) > [0.1, 0.01, 0.5]).all(), np.abs(signs).min(axis=0)


def test_spiral_in_the_tool_frame_is_out_of_reach():
    """Why the path is anchored in the world frame (see spiral_poses)."""
    r = ikgen.load("puma560_paper")
    s = solver("puma560_paper", "c")
    t0 = r.fk(PUMA_Q0)
    reach = [len(s.ik(np.block([[t0[:3, :3], (t0[:3, 3] + t0[:3, :3] @ p)[:, None]], [np.zeros((1, 3)), 1.0]])))
             for p in spiral(T_COARSE)[0]]
    assert reach[0] == 8 and 0 in reach


@pytest.mark.parametrize("backend", BACKENDS)
def test_follow_measures_the_first_step_from_the_start(backend):
    """Starting a radian away (in θ1) from every solution of the first pose, the robot must jump
    there at the first step: a jump, flagged, not a silent 0."""
    r = ikgen.load("puma560_paper")
    s = solver("puma560_paper", backend)
    start = PUMA_Q0 + np.array([1.0, 0, 0, 0, 0, 0])
    tr = ikgen.follow(s, r.fk(np.array([PUMA_Q0, PUMA_Q0])), start)
    assert np.allclose(tr.q[0], PUMA_Q0, atol=1e-12, rtol=0)
    assert tr.jump[0] == pytest.approx(1.0, abs=1e-9) and tr.flagged == (0,)
    tr = ikgen.follow(s, r.fk(np.array([PUMA_Q0, PUMA_Q0])), PUMA_Q0)
    assert tr.jump[0] < 1e-12 and tr.ok


# -- the UR5 through a wrist singularity ------------------------------------------------------------
UR5_QS = np.array([0.4, -1.3, 1.6, -1.2, 0.0, 0.7])  # θ5 = 0: the wrist is singular
UR5_DIR = np.array([0.1, -0.2, 0.05])  # m per unit t; moves θ1, so θ5 crosses 0
UR5_N = 50


def singular_line(h):
    """A straight line at fixed orientation through the singular pose FK(UR5_QS), which it
    reaches exactly at sample n (t = 0), from t = -0.5 to 0.5."""
    n = round(0.5 / h)
    t = np.arange(-n, n + 1) * h
    poses = np.repeat(ikgen.load("ur5").fk(UR5_QS)[None], len(t), axis=0)
    poses[:, :3, 3] += t[:, None] * UR5_DIR
    return t, poses, n


def case_singular_line(s, h=1 / UR5_N):
    t, poses, n = singular_line(h)
    start = s.ik_nearest(poses[0], UR5_QS)
    tr = ikgen.follow(s, poses, start)
    return {"q": tr.q, "jump": tr.jump, "flagged": np.array(tr.flagged, dtype=float)}


@pytest.mark.parametrize("backend", BACKENDS)
def test_ur5_line_through_a_wrist_singularity_is_continuous(backend):
    r = ikgen.load("ur5")
    s = solver("ur5", backend)
    t, poses, n = singular_line(1 / UR5_N)
    out = case_singular_line(s)
    q = out["q"]
    assert out["flagged"].size == 0
    assert max(fk_error(r, qq, p) for qq, p in zip(q, poses)) < 1e-10
    # the sample at t = 0 is singular, and θ5 really crosses 0 there (it does not turn back)
    assert abs(math.sin(q[n, 4])) < 1e-9
    assert q[n - 1, 4] * q[n + 1, 4] < 0
    assert (np.sign(q[:n, 4]) == np.sign(q[0, 4])).all() and (np.sign(q[n + 1:, 4]) == -np.sign(q[0, 4])).all()
    # continuity: every step within what the joint rates ask for (the Jacobian is singular at
    # t = 0, so the two steps next to it are bounded by their other end's rate) ...
    rates = joint_rates(r, np.delete(q, n, axis=0), np.repeat(UR5_DIR[None], len(t) - 1, axis=0))
    rates = np.insert(rates, n, np.maximum(np.abs(rates[n - 1]), np.abs(rates[n])), axis=0)
    assert_steps_within_rates(q, rates, 1 / UR5_N)
    # ... and a wrist flip would stay ~π at any step; here the steps shrink with the step size
    fine = case_singular_line(s, 1 / (10 * UR5_N))["q"]
    assert np.abs(np.diff(fine, axis=0)).max() < 0.15 * np.abs(np.diff(q, axis=0)).max()
    assert np.allclose(fine[::10], q, atol=1e-9, rtol=0)


@pytest.mark.parametrize("backend", BACKENDS)
def test_singular_pose_free_angle_keeps_its_current_value(backend):
    """At θ5 = 0 the UR5's wrist fixes only θ2 + θ3 + θ4 + θ6, so the free angle is the sum
    Φ = θ2 + θ3 + θ4 (θ2, θ3 then follow from the arm): ik_nearest keeps Φ at its current value
    and gives the rest to θ6; plain ik takes Φ = 0."""
    r = ikgen.load("ur5")
    s = solver("ur5", backend)
    pose = r.fk(UR5_QS)
    for cur4 in (-1.2, -0.9, 0.3):
        cur = UR5_QS.copy()
        cur[3] = cur4
        q = s.ik_nearest(pose, cur)
        assert q is not None and fk_error(r, q, pose) < 1e-12
        assert abs(q[0] - cur[0]) < 1e-9 and abs(math.sin(q[4])) < 1e-9
        assert abs(math.remainder(q[1] + q[2] + q[3] - cur[1:4].sum(), TWO_PI)) < 1e-9
        if cur4 == UR5_QS[3]:
            assert np.allclose(q, UR5_QS, atol=1e-9, rtol=0)
    sols = s.ik(pose)
    wrist = [sl for sl in sols if abs(math.sin(sl[4])) < 1e-9]
    assert wrist and all(abs(math.remainder(sl[1] + sl[2] + sl[3], TWO_PI)) < 1e-9 for sl in wrist)


# a singular UR5 configuration (θ5 = 0) whose free sum θ2 + θ3 + θ4 = -1.6 matters: with the sum
# at 0, plain ik()'s hint, the wrist point is out of the arm's reach
UR5_QS_FAR = np.array([0.4, -1.3, 0.3, -0.6, 0.0, 0.7])


def case_singular_far(s):
    pose = ikgen.load("ur5").fk(UR5_QS_FAR)
    return {"ik": s.ik(pose), "nearest": s.ik_nearest(pose, UR5_QS_FAR)}


@pytest.mark.parametrize("backend", BACKENDS)
def test_singular_branch_plain_ik_moves_the_free_sum_ik_nearest_keeps_it(backend):
    """Plain ik() takes the free sum nearest 0 that the arm can reach: the singular branch gives
    one solution, the arm stretched (θ3 = 0, the edge of its reach), beside the other shoulder's
    two. ik_nearest, keeping the current sum, finds the configuration the pose came from."""
    r = ikgen.load("ur5")
    out = case_singular_far(solver("ur5", backend))
    assert len(out["ik"]) == 3
    wrist = [sl for sl in out["ik"] if abs(sl[0] - UR5_QS_FAR[0]) < 1e-9]
    assert len(wrist) == 1 and abs(wrist[0][2]) < 1e-6 and abs(math.sin(wrist[0][4])) < 1e-9
    assert sum(abs(sl[0] - UR5_QS_FAR[0]) > 1.0 for sl in out["ik"]) == 2  # the other shoulder
    assert all(fk_error(r, sl, r.fk(UR5_QS_FAR)) < 1e-10 for sl in out["ik"])
    assert np.allclose(out["nearest"], UR5_QS_FAR, atol=1e-9, rtol=0)


def case_singular_pose(s):
    pose = ikgen.load("ur5").fk(UR5_QS)
    cur = UR5_QS.copy()
    cur[3] = 2.5
    return {"nearest": s.ik_nearest(pose, cur), "ik": s.ik(pose)}


# -- limits ----------------------------------------------------------------------------------------
def puma_samples(n=60, seed=5):
    """Configurations inside puma560's limits (θ6 over its whole ±266°), their poses, random
    current configurations inside the limits and random positive weights."""
    r = ikgen.load("puma560")
    rng = np.random.default_rng(seed)
    lo = np.array([j.limits[0] for j in r.joints])
    hi = np.array([j.limits[1] for j in r.joints])
    qs = rng.uniform(lo, hi, (n, 6))
    cur = rng.uniform(lo, hi, (n, 6))
    w = rng.uniform(0.1, 3.0, (n, 6))
    return qs, r.fk(qs), cur, w


def case_limits(s):
    qs, poses, cur, w = puma_samples()
    return {
        "limited": [s.ik_limited(p) for p in poses],
        "self": [s.ik_nearest(p, q) for p, q in zip(poses, qs)],
        "near": [s.ik_nearest(p, c) for p, c in zip(poses, cur)],
        "near_w": [s.ik_nearest(p, c, ww) for p, c, ww in zip(poses, cur, w)],
    }


@pytest.mark.parametrize("backend", BACKENDS)
def test_limited_solutions_are_inside_the_limits(backend):
    r = ikgen.load("puma560")
    s = solver("puma560", backend)
    qs, poses, _, _ = puma_samples()
    out = case_limits(s)
    for q, pose, lim in zip(qs, poses, out["limited"]):
        sols = s.ik(pose)
        # exactly the solutions with an in-range copy, each at one, each reproducing the pose
        want = sum(all(copies(v, j.limits) for v, j in zip(sl, r.joints)) for sl in sols)
        assert len(lim) == want >= 1
        assert all(in_limits(r, sl) and fk_error(r, sl, pose) < 1e-10 for sl in lim)
        assert any(same_mod_2pi(sl, q) for sl in lim), "the configuration the pose came from is missing"


@pytest.mark.parametrize("backend", BACKENDS)
def test_nearest_is_equation_40_over_every_in_limit_copy(backend):
    """Brute force over every in-limit copy (q + 2πm) of every solution, with and without weights."""
    r = ikgen.load("puma560")
    s = solver("puma560", backend)
    qs, poses, cur, w = puma_samples()
    out = case_limits(s)
    for i, pose in enumerate(poses):
        sols = s.ik(pose)
        # from the configuration itself: that configuration, even with θ6 beyond ±180°
        assert np.allclose(out["self"][i], qs[i], atol=1e-9, rtol=0)
        for got, ww in ((out["near"][i], np.ones(6)), (out["near_w"][i], w[i])):
            assert got is not None and in_limits(r, got) and fk_error(r, got, pose) < 1e-10
            d = float(np.sum(ww * np.abs(got - cur[i])))
            assert abs(d - brute_nearest(r, sols, cur[i], ww)) < 1e-9


# a pose of puma560 whose eight solutions all break a limit (θ5 of every arm configuration
# beyond ±100°, or θ1, θ2, θ3 out of their ranges)
PUMA_OUT = np.radians([-60.0, 105.0, -70.0, -15.0, -130.0, -35.0])


def case_out_of_limits(s):
    pose = ikgen.load("puma560").fk(PUMA_OUT)
    return {"ik": s.ik(pose), "limited": s.ik_limited(pose), "nearest": s.ik_nearest(pose, np.zeros(6))}


@pytest.mark.parametrize("backend", BACKENDS)
def test_pose_with_every_solution_outside_the_limits(backend):
    r = ikgen.load("puma560")
    s = solver("puma560", backend)
    out = case_out_of_limits(s)
    assert len(out["ik"]) == 8
    assert not any(all(copies(v, j.limits) for v, j in zip(sl, r.joints)) for sl in out["ik"])
    assert all(fk_error(r, sl, r.fk(PUMA_OUT)) < 1e-10 for sl in out["ik"])
    assert len(out["limited"]) == 0
    assert out["nearest"] is None


def test_c_nearest_return_values():
    r = ikgen.load("puma560")
    s = solver("puma560", "c")
    rc, q = raw_nearest(s, r.fk(PUMA_OUT), np.zeros(6))
    assert rc == 0
    rc, q = raw_nearest(s, r.fk(np.zeros(6)), np.zeros(6))
    assert rc == 1 and np.allclose(q, 0, atol=1e-12)
    assert raw_nearest(s, r.fk(np.zeros(6)), np.r_[np.nan, np.zeros(5)])[0] == -1
    assert raw_nearest(s, r.fk(np.zeros(6)), np.zeros(6), np.r_[np.inf, np.ones(5)])[0] == -1
    bad = r.fk(np.zeros(6))
    bad[0, 3] = np.nan
    assert raw_nearest(s, bad, np.zeros(6))[0] == -1


# -- multi-turn joints, weights, ties ------------------------------------------------------------------
UR5_Q = np.array([math.radians(-10.0), -1.0, 1.2, -0.5, 0.8, 0.3])


def case_multi_turn(s):
    pose = ikgen.load("ur5").fk(UR5_Q)
    out = {}
    for deg in (350.0, 355.0, -350.0, 10.0):
        cur = UR5_Q.copy()
        cur[0] = math.radians(deg)
        out[f"cur{deg:g}"] = s.ik_nearest(pose, cur)
    q6 = UR5_Q.copy()
    q6[5] = math.radians(-300.0)  # θ6 wound almost a turn back; its principal value is 60°
    out["wound"] = s.ik_nearest(ikgen.load("ur5").fk(q6), q6)
    return out


@pytest.mark.parametrize("backend", BACKENDS)
def test_multi_turn_joint_takes_the_copy_nearest_the_current_value(backend):
    out = case_multi_turn(solver("ur5", backend))
    deg = lambda q: math.degrees(q[0])  # noqa: E731
    assert abs(deg(out["cur350"]) - 350.0) < 1e-9  # not -10°
    assert np.allclose(out["cur350"][1:], UR5_Q[1:], atol=1e-9, rtol=0)
    assert abs(deg(out["cur-350"]) - (-10.0)) < 1e-9  # -370° would be outside ±360°
    assert abs(deg(out["cur355"]) - 350.0) < 1e-9
    assert abs(deg(out["cur10"]) - (-10.0)) < 1e-9
    assert abs(math.degrees(out["wound"][5]) - (-300.0)) < 1e-9


def case_unlimited_short_way(s):
    r = ikgen.load("puma560_paper")
    q = PUMA_Q0.copy()
    q[0] = -3.0
    cur = q.copy()
    cur[0] = 3.0
    return {"q": s.ik_nearest(r.fk(q), cur)}


@pytest.mark.parametrize("backend", BACKENDS)
def test_joint_without_limits_moves_the_short_way_round(backend):
    q = case_unlimited_short_way(solver("puma560_paper", backend))["q"]
    assert abs(q[0] - (TWO_PI - 3.0)) < 1e-9  # 3.2832, past π: 0.28 rad from 3.0, not 6 rad back


def case_weights(s):
    """puma560_paper's wrist pair A = (θ1, θ2, θ3, θ4, θ5, θ6), B = (θ1, θ2, θ3, θ4 + π, -θ5, θ6 + π)
    (the spherical wrist leaves θ1..θ3 alone), from current = A with θ4 and θ6 each turned half a
    turn (and a hair): A is 2π away, B only 2|θ5| = 3.05. Weighting θ5 by 10 makes B 30.5 away,
    so A wins; so it does when θ4 and θ6 weigh nothing."""
    pose = ikgen.load("puma560_paper").fk(PUMA_Q0)
    cur = PUMA_Q0 + np.array([0, 0, 0, math.pi + 1e-3, 0, math.pi - 1e-3])
    return {str(w): s.ik_nearest(pose, cur, None if w is None else np.array(w, dtype=float))
            for w in (None, [1, 1, 1, 1, 10, 1], [1, 1, 1, 0, 1, 0])}


@pytest.mark.parametrize("backend", BACKENDS)
def test_weights_change_the_choice(backend):
    out = case_weights(solver("puma560_paper", backend))
    flip = PUMA_Q0 + np.array([0, 0, 0, math.pi, 0, math.pi])
    flip[4] = -PUMA_Q0[4]
    assert same_mod_2pi(out["None"], flip)  # B
    assert same_mod_2pi(out["[1, 1, 1, 1, 10, 1]"], PUMA_Q0)  # A
    assert same_mod_2pi(out["[1, 1, 1, 0, 1, 0]"], PUMA_Q0)  # A


# a UR5 configuration whose θ1 solves to exactly 0.0 (and puma560_paper's, below): the half-turn
# ties need a current value exactly π from a solution
UR5_Q_ZERO = np.array([0.0, -1.0, 1.2, -0.5, 0.8, 0.0])
PUMA_Q_ZERO = np.r_[0.0, PUMA_Q0[1:]]


def case_ties(s):
    rp = ikgen.load("puma560_paper")
    sp_ = solver("puma560_paper", s.backend)
    pose = rp.fk(PUMA_Q0)
    out = {"limited": sp_.ik_limited(pose),
           # only θ1..θ3 count: each wrist pair shares them bit for bit, so each pair ties
           "w123": sp_.ik_nearest(pose, PUMA_Q0 + 0.01, np.array([1.0, 1, 1, 0, 0, 0])),
           # nothing counts: all eight tie
           "w0": sp_.ik_nearest(pose, PUMA_Q0, np.zeros(6))}
    # exact half-turn ties between two copies of one joint
    pose0 = ikgen.load("ur5").fk(UR5_Q_ZERO)
    out["ur5_principal"] = s.ik(pose0)
    for c in (math.pi, -math.pi, 3 * math.pi):
        cur = UR5_Q_ZERO.copy()
        cur[0] = c
        out[f"ur5_half{c:.4f}"] = s.ik_nearest(pose0, cur)
    posep = rp.fk(PUMA_Q_ZERO)
    out["paper_principal"] = sp_.ik(posep)
    cur = PUMA_Q_ZERO.copy()
    cur[0] = math.pi
    out["paper_half"] = sp_.ik_nearest(posep, cur)
    return out


@pytest.mark.parametrize("backend", BACKENDS)
def test_ties_are_broken_deterministically(backend):
    out = case_ties(solver("ur5", backend))
    lim = out["limited"]
    # ties between solutions go to the first one found, in the order ik() lists them
    pair = [i for i, sl in enumerate(lim) if same_mod_2pi(sl[:3], out["w123"][:3], tol=1e-12)]
    assert len(pair) == 2 and np.array_equal(lim[pair[0]][:3], lim[pair[1]][:3])  # a real tie
    assert same_mod_2pi(out["w123"], lim[pair[0]], tol=1e-12)
    assert same_mod_2pi(out["w0"], lim[0], tol=1e-12)
    # a copy exactly half a turn either way: the one nearer the middle of the range (0 for ±360°)
    assert out["ur5_principal"][0][0] == 0.0  # the precondition: θ1 solves to exactly 0.0
    assert out[f"ur5_half{math.pi:.4f}"][0] == 0.0  # not 2π
    assert out[f"ur5_half{-math.pi:.4f}"][0] == 0.0  # not -2π
    assert out[f"ur5_half{3 * math.pi:.4f}"][0] == TWO_PI  # 2π or 4π; 4π is out of range
    # without limits the middle is 0
    assert any(sl[0] == 0.0 for sl in out["paper_principal"])
    assert out["paper_half"][0] == 0.0  # not 2π


# -- Python and C ------------------------------------------------------------------------------------
CASES = {
    "spiral": (case_spiral, "puma560_paper"),
    "spiral_fine": (case_spiral_fine, "puma560_paper"),
    "singular_line": (case_singular_line, "ur5"),
    "singular_pose": (case_singular_pose, "ur5"),
    "singular_far": (case_singular_far, "ur5"),
    "limits": (case_limits, "puma560"),
    "out_of_limits": (case_out_of_limits, "puma560"),
    "multi_turn": (case_multi_turn, "ur5"),
    "unlimited_short_way": (case_unlimited_short_way, "puma560_paper"),
    "weights": (case_weights, "puma560_paper"),
    "ties": (case_ties, "ur5"),
}


def _flat(x):
    """Nested results as (path, array-or-None) pairs."""
    if isinstance(x, dict):
        return [(f"{k}.{p}", v) for k in x for p, v in _flat(x[k])]
    if isinstance(x, list):
        return [(f"[{i}]{p}", v) for i, e in enumerate(x) for p, v in _flat(e)]
    return [("", None if x is None else np.asarray(x, dtype=float))]


@pytest.mark.parametrize("case", sorted(CASES))
def test_backends_agree(case):
    fn, robot = CASES[case]
    a = _flat(fn(solver(robot, "numba")))
    b = _flat(fn(solver(robot, "c")))
    assert [p for p, _ in a] == [p for p, _ in b]
    for (path, x), (_, y) in zip(a, b):
        assert (x is None) == (y is None), f"{case}{path}: one backend found a solution, the other none"
        if x is not None:
            assert x.shape == y.shape, f"{case}{path}: {x.shape} vs {y.shape}"
            assert np.allclose(x, y, atol=1e-12, rtol=0), f"{case}{path}: differ by {np.abs(x - y).max():.3g}"
