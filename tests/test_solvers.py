"""Correctness of the generated solvers, judged by forward kinematics (tests/_oracle.py).

- every built-in robot with a closed form, C and numba: seeded random configurations round-trip
  (every solution reproduces the pose, the source configuration is among them, no duplicates,
  no NaN, joints in [-pi, pi]); C and Python agree to 1e-12, same counts and order;
- random robots of each basic problem's structure, with random lengths, anti-parallel axes,
  theta offsets and base/tool transforms: the plan we meant, and the same round trip;
- poses out of reach (far, and a hair past the workspace boundary) give no solution; poses on
  the boundary (UR5 and Puma arm stretched, table7 stretched and folded, Bot1's θ3 at its
  extreme, the UR5's wrist point on its shoulder cylinder) are solved, each double root once;
- singular configurations (wrist theta5 = 0, shoulder) give valid solutions, never NaN;
- the command line and the generated files: `ikgen generate`, `ikgen ik`, the generated
  Python's imports, and the generated C built with -Werror -pedantic, with the address and
  undefined-behaviour sanitizers and -ftrapv, and under valgrind's memcheck (every closed-form
  built-in), running a round trip from a C driver.
"""

from __future__ import annotations

import ast
import ctypes
import dataclasses
import math
import re
import shutil
import subprocess
import sys
import textwrap

import numpy as np
import pytest

import ikgen
from ikgen import Joint, NoClosedForm, Robot, cli
from ikgen.model import dh_matrix
from ikgen.robotfile import builtin_names

from _oracle import (SAME, check_agree, check_solutions, closed_form_builtins, configs, pose_errors, poses_from,
                     random_rotations, solver, start_numba_warmup, stop_numba_warmup, wrap)
from grammar import FAMILIES, VARIANTS, family_robot, steps

P2, PI = math.pi / 2, math.pi

BUILTINS = closed_form_builtins()  # (the seven-joint ones, solved with a joint locked: tests/test_shoulder.py)
LOCKED = ["panda", "fr3", "iiwa7", "iiwa14"]
NO_CLOSED_FORM = [n for n in builtin_names() if n not in BUILTINS + LOCKED]


def numba_robots(item) -> list:
    """The robots whose numba solvers a selected test item will use (its numba marker's
    arguments, else its robot parameter)."""
    marker = item.get_closest_marker("numba")
    params = item.callspec.params if hasattr(item, "callspec") else {}
    if marker is None or params.get("backend") == "c":
        return []
    if marker.args:
        return [ikgen.load(r) if isinstance(r, str) else r for r in marker.args]
    if "family" in params:
        return [family_robot(params["family"], "mixed")]
    if "name" in params and params.get("variant") is None:
        return [ikgen.load(params["name"])]
    return []


@pytest.fixture(scope="module", autouse=True)
def _numba_in_the_background(request, tmp_path_factory):
    """The numba tests run last in this module (conftest.py); their solvers compile in a child
    process while the C tests run."""
    robots = [r for item in request.session.items if getattr(item, "module", None) is sys.modules[__name__]
              for r in numba_robots(item)]
    start_numba_warmup(robots, tmp_path_factory.mktemp("numba-warmup"))
    yield
    stop_numba_warmup()


def roundtrip(robot, backend, qs, label):
    s = solver(robot, backend)
    poses = robot.fk(qs)
    sols, counts = s.ik_batch(poses)
    assert sols.shape == (len(qs), s.max_solutions, robot.dof)
    # beyond each pose's count, NaN: never a configuration
    unused = np.arange(s.max_solutions)[None, :] >= counts[:, None]
    assert np.isnan(sols[unused]).all() and not np.isnan(sols[~unused]).any()
    check_solutions(robot, poses, sols, counts, qs, label=f"{label} ({backend})", max_solutions=s.max_solutions)
    return poses, (sols, counts)


# -- built-in robots -------------------------------------------------------------------------------
def test_the_builtins_with_and_without_a_closed_form():
    assert set(BUILTINS) >= {"ur5", "puma560", "puma560_paper", "kingkong", "bot1", "bot1_changed", "bot2", "table7"}
    assert set(NO_CLOSED_FORM) >= {"table9", "pieper_pc1", "pieper_pc2"}
    for name in NO_CLOSED_FORM:
        with pytest.raises(NoClosedForm):
            ikgen.compile(ikgen.load(name), backend="c")


@pytest.mark.parametrize("name", BUILTINS)
@pytest.mark.compiles
def test_builtin_roundtrip_c(name):
    robot = ikgen.load(name)
    roundtrip(robot, "c", configs(robot, 3000, 1), name)


@pytest.mark.numba
@pytest.mark.parametrize("name", BUILTINS)
def test_builtin_roundtrip_numba_and_agreement_with_c(name):
    robot = ikgen.load(name)
    qs = configs(robot, 600, 2)
    poses, py = roundtrip(robot, "numba", qs, name)
    # FK poses and arbitrary ones (mostly out of reach, or reached by other branches)
    rng = np.random.default_rng(3)
    other = poses_from(random_rotations(rng, 200), rng.uniform(-1, 1, (200, 3)) * robot.scale * 0.6)
    check_agree(solver(robot, "c").ik_batch(poses), py, name, robot)
    check_agree(solver(robot, "c").ik_batch(other), solver(robot, "numba").ik_batch(other), name, robot)


@pytest.mark.numba("ur5", "bot2", "table7")
@pytest.mark.parametrize("backend", ["c", "numba"])
def test_ik_single_pose_matches_the_batch(backend):
    for name in ("ur5", "bot2", "table7"):
        robot = ikgen.load(name)
        s = solver(robot, backend)
        poses = robot.fk(configs(robot, 20, 4))
        sols, counts = s.ik_batch(poses)
        for pose, sol, n in zip(poses, sols, counts):
            one = s.ik(pose)
            assert one.shape == (n, robot.dof)
            np.testing.assert_array_equal(one, sol[:n])
        np.testing.assert_allclose(s.fk(np.array([0.1] * robot.dof)), robot.fk(np.array([0.1] * robot.dof)),
                                   rtol=0, atol=1e-12)
        with pytest.raises(ValueError):
            s.ik(np.full((4, 4), np.nan))


# -- random robots, one family per basic problem's structure (tests/grammar.py) ---------------------
FAMILY_CASES = [(f, v) for f in FAMILIES for v in VARIANTS]


@pytest.mark.parametrize("family,variant", FAMILY_CASES)
def test_family_plan_is_the_intended_one(family, variant):
    robot = family_robot(family, variant)
    plan = ikgen.classify(robot)
    assert steps(plan) == FAMILIES[family].steps
    if variant == "mixed" and any(al == "A" for _, _, al in FAMILIES[family].rows):
        assert any(j.alpha == PI for j in robot.joints), "the mixed variant has an anti-parallel pair"


@pytest.mark.parametrize("family,variant", FAMILY_CASES)
@pytest.mark.compiles
def test_family_roundtrip_c(family, variant):
    robot = family_robot(family, variant)
    roundtrip(robot, "c", configs(robot, 2000, 5), robot.name)


# numba's JIT costs seconds per robot: the Python backend runs on one family per kind of step
# (3.2.1 + 3.4.2, 3.2.2 axial + planar, 3.4.6 with the FK check, 3.4.5, a low-DOF 3.3.2 + 3.4.3 +
# 3.4.1), the C backend on all of them; the emitted expressions are the same for both.
NUMBA_FAMILIES = ["ur", "bot1", "bot2", "p345", "dof4_332_343_341"]


@pytest.mark.numba
@pytest.mark.parametrize("family", NUMBA_FAMILIES)
def test_family_roundtrip_numba_and_agreement_with_c(family):
    robot = family_robot(family, "mixed")
    qs = configs(robot, 300, 6)
    poses, py = roundtrip(robot, "numba", qs, robot.name)
    check_agree(solver(robot, "c").ik_batch(poses), py, robot.name)


# -- arbitrary poses: never a wrong solution ------------------------------------------------------
ARBITRARY = [(n, None) for n in BUILTINS] + [(f, "mixed") for f in FAMILIES]


@pytest.mark.parametrize("name,variant", ARBITRARY, ids=[f"{n}-{v}" if v else n for n, v in ARBITRARY])
@pytest.mark.compiles
def test_arbitrary_poses_give_only_right_solutions(name, variant):
    """Random rotations and positions out to 1.5x the robot's size: mostly out of reach for the
    low-DOF robots, partly for the others. Whatever comes back must be right."""
    robot = ikgen.load(name) if variant is None else family_robot(name, variant)
    rng = np.random.default_rng(7)
    n = 1000
    centre = robot.base[:3, 3]
    pos = centre + rng.uniform(-1, 1, (n, 3)) * 1.5 * robot.scale
    poses = poses_from(random_rotations(rng, n), pos)
    sols, counts = solver(robot, "c").ik_batch(poses)
    check_solutions(robot, poses, sols, counts, label=robot.name)


# -- out of reach, and the edge of the workspace ---------------------------------------------------
def frames(robot, q):
    """base · A1 ··· Ak for k = 0..n (numpy, from ikgen.model.dh_matrix); q (dof,) or (N, dof)."""
    q = np.asarray(q, dtype=float)
    t = np.broadcast_to(robot.base, q.shape[:-1] + (4, 4))
    out = [t]
    for k, j in enumerate(robot.joints):
        t = t @ dh_matrix(q[..., k] + j.offset, j.d, j.a, j.alpha)
        out.append(t)
    return out


def in_frame1(robot, qs, k):
    """The origin of frame k in frame 1, for each configuration: (N, 3)."""
    f = frames(robot, qs)
    return np.einsum("nij,nj->ni", np.linalg.inv(f[1]), f[k][..., :, 3])[:, :3]


def solve_q2(robot, qs, k, grid=48, it=60):
    """For each configuration, change q2 so that the origin of frame k has x = 0 in frame 1
    (bracketed on a grid, then bisected; configurations with no sign change are dropped)."""
    qs = np.array(qs, dtype=float)
    g = np.linspace(-np.pi, np.pi, grid)
    trial = np.repeat(qs[:, None, :], grid, axis=1)
    trial[:, :, 1] = g
    v = in_frame1(robot, trial.reshape(-1, robot.dof), k)[:, 0].reshape(len(qs), grid)
    change = np.sign(v[:, :-1]) * np.sign(v[:, 1:]) < 0
    keep = change.any(1)
    first = change.argmax(1)[keep]
    qs = qs[keep]
    lo, hi = g[first], g[first + 1]
    flo = v[keep, first]
    for _ in range(it):
        mid = 0.5 * (lo + hi)
        qs[:, 1] = mid
        fm = in_frame1(robot, qs, k)[:, 0]
        same = np.sign(fm) == np.sign(flo)
        lo, flo, hi = np.where(same, mid, lo), np.where(same, fm, flo), np.where(same, hi, mid)
    qs[:, 1] = 0.5 * (lo + hi)
    return qs


def golden_max(f, lo, hi, it=200):
    r = (math.sqrt(5) - 1) / 2
    for _ in range(it):
        a, b = hi - r * (hi - lo), lo + r * (hi - lo)
        if f(a) < f(b):
            lo = a
        else:
            hi = b
    return 0.5 * (lo + hi)


def away_from_wrist_singularity(qs, k=4):
    """At a double root the pose fixes the angle only to about √ε (1e-8 rad); near θ5 = 0 the
    wrist turns that into 1e-8 / |sin θ5| in θ4 and θ6. Edge tests that expect the source
    configuration back to 1e-6 keep |sin θ5| >= 0.2."""
    qs = qs.copy()
    s = np.sign(qs[:, k]) + (qs[:, k] == 0)
    qs[:, k] = s * np.clip(np.abs(qs[:, k]), 0.2, np.pi - 0.2)
    return qs


def shifted(pose, v):
    p = pose.copy()
    p[:3, 3] += v
    return p


# A slide's reach is unbounded (the solver does not apply joint limits): far poses are out of
# reach only for all-revolute robots.
BOUNDED = [(n, v) for n, v in ARBITRARY if v or not any(j.prismatic for j in ikgen.load(n).joints)]


@pytest.mark.numba
@pytest.mark.parametrize("name,variant", BOUNDED, ids=[f"{n}-{v}" if v else n for n, v in BOUNDED])
def test_far_poses_have_no_solution(name, variant):
    robot = ikgen.load(name) if variant is None else family_robot(name, variant)
    rng = np.random.default_rng(8)
    d = rng.normal(size=(200, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    poses = poses_from(random_rotations(rng, 200), robot.base[:3, 3] + d * 10 * robot.scale)
    for backend in ("c", "numba") if variant is None else ("c",):
        sols, counts = solver(robot, backend).ik_batch(poses)
        assert not counts.any(), f"{name} ({backend}): a pose 10x the robot's size away has solutions"
        assert np.isnan(sols).all()  # no solution: no row reads as a configuration


@pytest.mark.numba
@pytest.mark.parametrize("name", ["puma560", "puma560_paper"])
def test_puma_elbow_straight(name):
    """The wrist centre's distance from the shoulder O1 (on axis 1, fixed) is all that decides the
    elbow, whichever shoulder branch: stretched it is a double root (one elbow solution per
    shoulder/wrist branch), and 1e-6 further (relative) every branch is out of reach. (Folded,
    the Puma's wrist centre is 0.5 mm from axis 2 as well, where θ2 is nearly free: that is a
    second singularity, not a clean edge; table7 tests an inner edge.)"""
    robot = ikgen.load(name)
    s = solver(robot, "c")

    def reach(q3):
        f = frames(robot, [0.3, 0.2, q3, 0, 0, 0])
        return np.linalg.norm(f[4][:3, 3] - f[1][:3, 3])

    g = np.linspace(-np.pi, np.pi, 721)
    q3_guess = g[np.argmax([reach(x) for x in g])]
    q3 = golden_max(reach, q3_guess - 0.01, q3_guess + 0.01)
    qs = away_from_wrist_singularity(configs(robot, 300, 9))
    qs[:, 2] = q3
    poses = robot.fk(qs)
    sols, counts = s.ik_batch(poses)
    check_solutions(robot, poses, sols, counts, qs, label=f"{name} elbow straight")
    assert counts.max() <= 4, "the elbow's double root opened two branches"
    # a hair past the boundary, out along the shoulder-wrist line: |u| grows by 1e-6 (relative)
    f = frames(robot, qs)
    pushed = poses.copy()
    pushed[:, :3, 3] += 1e-6 * (f[4][:, :3, 3] - f[1][:, :3, 3])
    for backend in ("c", "numba"):
        sols, counts = solver(robot, backend).ik_batch(pushed)
        assert not counts.any(), f"{name} ({backend}): a pose 1e-6 past the elbow's reach has solutions"
        assert np.isnan(sols).all()  # no solution: no row reads as a configuration


@pytest.mark.numba("ur5")
def test_ur5_wrist_point_on_the_shoulder_cylinder():
    """The UR5's wrist point O5 = p - d6·z6 is always at least |d2+d3+d4| = d4 from axis 1 (its
    component along axis 2 is that constant: basic problem 3.2.1). On that cylinder the two
    shoulder angles coincide (one root, clamped); 1e-6 (relative) inside it nothing is reachable;
    1e-6 outside there are again valid solutions."""
    robot = ikgen.load("ur5")
    d4 = robot.joints[3].d
    s = solver(robot, "c")
    # O5's x in frame 1 zero puts O5 at distance d4 from axis 1
    qs = solve_q2(robot, away_from_wrist_singularity(configs(robot, 250, 10)), 5)[:200]
    assert len(qs) == 200
    poses = robot.fk(qs)
    wrist = poses[:, :3, 3] - robot.joints[5].d * poses[:, :3, 2]
    rho = np.hypot(wrist[:, 0], wrist[:, 1])
    np.testing.assert_allclose(rho, d4, rtol=1e-12)
    sols, counts = s.ik_batch(poses)
    check_solutions(robot, poses, sols, counts, qs, label="ur5 on the shoulder cylinder")
    radial = np.zeros((len(qs), 3))
    radial[:, :2] = wrist[:, :2] / rho[:, None]
    inside = np.array([shifted(p, -1e-6 * d4 * r) for p, r in zip(poses, radial)])
    outside = np.array([shifted(p, 1e-6 * d4 * r) for p, r in zip(poses, radial)])
    for backend in ("c", "numba"):
        sols, counts = solver(robot, backend).ik_batch(inside)
        assert not counts.any(), f"ur5 ({backend}): a wrist point 1e-6 inside the shoulder cylinder has solutions"
        assert np.isnan(sols).all()  # no solution: no row reads as a configuration
    sols, counts = s.ik_batch(outside)
    check_solutions(robot, outside, sols, counts, label="ur5 just outside the shoulder cylinder")
    assert counts.min() >= 1


@pytest.mark.numba("ur5")
def test_ur5_arm_stretched():
    """q3 = 0 stretches the arm: the elbow is a double root for that shoulder/wrist branch, and
    the configuration comes back (once). Moving the pose 1e-6 (relative) further along the arm
    takes that branch out of reach: nothing near it may come back, and the rest stays right."""
    robot = ikgen.load("ur5")
    s = solver(robot, "c")
    qs = away_from_wrist_singularity(configs(robot, 300, 11))
    qs[:, 2] = 0.0
    poses = robot.fk(qs)
    sols, counts = s.ik_batch(poses)
    check_solutions(robot, poses, sols, counts, qs, label="ur5 stretched")
    pushed = []
    for q, pose in zip(qs, poses):
        f = frames(robot, q)
        pushed.append(shifted(pose, 1e-6 * (f[3][:3, 3] - f[1][:3, 3])))  # |a2 + a3| grows by 1e-6
    pushed = np.array(pushed)
    for backend in ("c", "numba"):
        sols, counts = solver(robot, backend).ik_batch(pushed)
        check_solutions(robot, pushed, sols, counts, label=f"ur5 stretched + 1e-6 ({backend})")
        near = np.where(np.arange(8)[None] < counts[:, None],
                        np.abs(wrap(sols - qs[:, None])).max(-1), np.inf).min(1)
        assert near.min() > 1e-3, "a solution came back for the branch 1e-6 out of reach"


@pytest.mark.numba("table7")
def test_table7_planar_reach_edges():
    """The planar 3-DOF arm (a = 0.1, -0.2, 0.3): with the tool angle known, the wrist point
    must lie in the annulus 0.1 <= r <= 0.3 around axis 1. On either circle one solution; 1e-6
    (relative) past either, none (the FK check of a low-DOF solver must not let one through)."""
    robot = ikgen.load("table7")
    a1, a2 = robot.joints[0].a, robot.joints[1].a
    for q2, r_edge, sign in ((np.pi, abs(a1) + abs(a2), 1), (0.0, abs(abs(a1) - abs(a2)), -1)):
        qs = configs(robot, 200, 12)
        qs[:, 1] = q2
        poses = robot.fk(qs)
        for backend in ("c", "numba"):
            sols, counts = solver(robot, backend).ik_batch(poses)
            check_solutions(robot, poses, sols, counts, qs, label=f"table7 q2 = {q2}")
            assert np.all(counts == 1)
        pushed = []
        for q, pose in zip(qs, poses):
            w = frames(robot, q)[2][:3, 3]  # the origin of frame 2: the end of link 2, on axis 3
            assert abs(np.hypot(w[0], w[1]) - r_edge) < 1e-12
            u = np.array([w[0], w[1], 0.0])
            pushed.append(shifted(pose, sign * 1e-6 * u))
        pushed = np.array(pushed)
        for backend in ("c", "numba"):
            sols, counts = solver(robot, backend).ik_batch(pushed)
            assert not counts.any(), f"table7 ({backend}): 1e-6 past the reach has solutions"


@pytest.mark.numba("bot1")
@pytest.mark.parametrize("q3", [P2, -P2])
def test_bot1_axial_edge_is_one_root(q3):
    """Bot1's θ3 comes from the translation along axis 1, A cos θ3 + B sin θ3 = C, whose extreme
    is θ3 = ±90° (the paper's own example, Table 11, sits there). Round-off there is of order
    √ε in the discriminant; it must not split the double root into two solutions 1e-8 apart, or
    move θ3 (the other joints amplify that error by up to 1e3 near their own singularities)."""
    robot = ikgen.load("bot1")
    qs = away_from_wrist_singularity(configs(robot, 500, 13))
    qs[:, 2] = q3
    for backend in ("c", "numba"):
        poses, (sols, counts) = roundtrip(robot, backend, qs, f"bot1 θ3 = {q3:+.4f}")
        assert counts.max() == 4
        valid = np.arange(8)[None] < counts[:, None]
        assert np.abs(sols[valid][:, 2] - q3).max() < 1e-12


# -- singular configurations ---------------------------------------------------------------------
WRIST_SINGULAR = ["ur5", "kingkong", "puma560", "puma560_paper", "bot1"]


@pytest.mark.numba
@pytest.mark.parametrize("name", WRIST_SINGULAR)
def test_wrist_singular_solutions_are_valid(name):
    """θ5 = 0: only θ4 + θ6 (Puma, Bot1) or θ2+θ3+θ4 and θ6 together (UR5) are determined. Every
    returned solution must still reproduce the pose, without NaN."""
    robot = ikgen.load(name)
    qs = configs(robot, 300, 14)
    qs[:, 4] = 0.0
    poses = robot.fk(qs)
    for backend in ("c", "numba"):
        sols, counts = solver(robot, backend).ik_batch(poses)
        check_solutions(robot, poses, sols, counts, label=f"{name} θ5 = 0 ({backend})")


@pytest.mark.parametrize("name", ["puma560", "puma560_paper", "bot1"])
@pytest.mark.compiles
def test_spherical_wrist_singular_keeps_theta4_and_gives_theta6_the_sum(name):
    """At θ5 = 0 the spherical wrist's Rotz(θ4) Rotx(α4) Rotz(θ5) Rotx(α5) is Rotz(θ4 + θ6) (here
    α4 = -α5): ik() keeps θ4 at its value at q = 0 (0) and gives θ6 the sum. The arm joints of
    the source configuration come back exactly."""
    robot = ikgen.load(name)
    qs = configs(robot, 300, 15)
    qs[:, 4] = 0.0
    poses = robot.fk(qs)
    sols, counts = solver(robot, "c").ik_batch(poses)
    assert counts.min() >= 1
    for q, sol, n in zip(qs, sols, counts):
        arm = np.abs(wrap(sol[:n, :3] - q[:3])).max(1) < SAME
        assert arm.any(), f"{name}: the arm of {q!r} is not among the solutions {sol[:n]!r}"
        x = sol[:n][arm][0]
        assert abs(x[4]) < 1e-9 and x[3] == 0.0
        assert abs(wrap(x[5] - (q[3] + q[5]))) < SAME


@pytest.mark.numba
@pytest.mark.parametrize("name", ["puma560", "ur5"])
@pytest.mark.parametrize("t5", [1e-14, 1e-12, 1e-10, 5e-10, 9e-10, 2e-9, 1e-8, 1e-6, 1e-4])
def test_wrist_near_singular(name, t5):
    """θ5 near 0 on either side of the solver's singularity threshold: every returned solution
    reproduces the pose; away from it (1e-6 and more) the source configuration comes back."""
    robot = ikgen.load(name)
    qs = configs(robot, 200, 16)
    qs[:, 4] = t5 * np.where(np.arange(200) % 2, 1.0, -1.0)
    poses = robot.fk(qs)
    for backend in ("c", "numba"):
        sols, counts = solver(robot, backend).ik_batch(poses)
        check_solutions(robot, poses, sols, counts, qs if t5 >= 1e-6 else None,
                        label=f"{name} θ5 = ±{t5:g} ({backend})")
        if name.startswith("puma"):
            assert counts.min() >= 1


# A minimal reproducer: the UR5 at q = (1.5, -0.4, 0.5, -2.2, 0, -1.3) (radians). At θ5 = 0 only
# θ2+θ3+θ4 and θ6 together are determined. The wrist point, hence the planar two-link target of
# θ2, θ3, moves with θ2+θ3+θ4 (through d5), and for its hint value (0) that target is out of the
# arm's reach although the pose is reachable: the solver takes the value nearest the hint that
# the arm can reach instead.
UR5_SINGULAR_LOST = [1.5, -0.4, 0.5, -2.2, 0.0, -1.3]


@pytest.mark.numba("ur5", "kingkong")
@pytest.mark.parametrize("name", ["ur5", "kingkong"])
def test_wrist_singular_ur5_like_always_has_a_solution(name):
    """θ5 = 0 exactly, on many seeded random configurations: every pose gets a solution, on both
    backends, and every solution reproduces the pose. The free θ2+θ3+θ4 is its hint (0 for ik)
    wherever the arm can reach the planar target from there; elsewhere it moved to the nearest
    value the arm reaches, the edge of the arm's reach (θ3 = 0 or π, a double root). (The other
    root of θ1 gives a regular wrist, θ5 ≠ 0.)"""
    robot = ikgen.load(name)
    qs = np.vstack([UR5_SINGULAR_LOST, configs(robot, 2000, 14), configs(robot, 2000, 18)])
    qs[:, 4] = 0.0
    poses = robot.fk(qs)
    for backend in ("c", "numba"):
        sols, counts = solver(robot, backend).ik_batch(poses)
        assert counts.min() >= 1, f"{name} ({backend}): {np.sum(counts == 0)} of {len(qs)} poses with θ5 = 0 got no solution"
        check_solutions(robot, poses, sols, counts, label=f"{name} θ5 = 0 ({backend})")
        valid = np.arange(sols.shape[1])[None] < counts[:, None]
        s = sols[valid]
        s = s[np.abs(s[:, 4]) < 1e-9]  # the singular wrists (the other θ1 gives a regular one)
        kept = np.abs(wrap(s[:, 1] + s[:, 2] + s[:, 3])) < 1e-9
        edge = np.abs(np.sin(s[:, 2])) < 1e-6
        assert np.all(kept | edge), f"{name} ({backend}): θ2+θ3+θ4 moved off its hint, yet not to the arm's reach"
        assert kept.mean() > 0.8 and (~kept).any()


@pytest.mark.numba("ur5")
def test_ur5_singular_reproducer_is_solved():
    """The reproducer above: θ2+θ3+θ4 = 0 puts the planar target out of reach, and the solver
    takes the nearest value that the arm reaches, with θ3 = 0 (stretched)."""
    robot = ikgen.load("ur5")
    pose = robot.fk(np.array(UR5_SINGULAR_LOST))
    for backend in ("c", "numba"):
        sol = np.atleast_2d(solver(robot, backend).ik(pose))
        assert len(sol) >= 1
        pe, oe = pose_errors(robot, sol, np.broadcast_to(pose, (len(sol), 4, 4)))
        assert pe.max() < 1e-9 and oe.max() < 1e-9
        assert np.all(np.abs(wrap(sol[:, 1] + sol[:, 2] + sol[:, 3])) > 0.1) and np.abs(sol[:, 2]).max() < 1e-6


@pytest.mark.numba("ur5", "kingkong")
@pytest.mark.parametrize("name", ["ur5", "kingkong"])
def test_wrist_singular_nearest_always_has_a_solution(name):
    """θ5 = 0 and a random current configuration (the hint of ik_nearest; the UR5's limits of
    ±2π and KingKong's continuous joints hide no solution): a solution every time, reproducing
    the pose."""
    robot = ikgen.load(name)
    qs = configs(robot, 200, 19)
    qs[:, 4] = 0.0
    current = configs(robot, 200, 20)
    for backend in ("c", "numba"):
        s = solver(robot, backend)
        for q, cur in zip(qs, current):
            pose = robot.fk(q)
            x = s.ik_nearest(pose, cur)
            assert x is not None, f"{name} ({backend}): no nearest solution for {q!r} from {cur!r}"
            pe, oe = pose_errors(robot, np.asarray(x)[None], pose[None])
            assert pe.max() < 1e-9 and oe.max() < 1e-9


def shoulder_robot(name: str) -> Robot:
    """puma560 with d3 = 0, UR5 with d4 = 0: the wrist point's offset from axis 1 (the D of
    basic problem 3.2.1) is zero, so the wrist point can sit on axis 1."""
    base = ikgen.load(name)
    k = 2 if name == "puma560" else 3
    joints = list(base.joints)
    joints[k] = Joint(0.0, joints[k].a, joints[k].alpha, joints[k].offset)
    return base.replace(name=f"{name}_d{k + 1}_zero", joints=joints)


def shoulder_configs(robot, qs):
    """qs with q2 changed so that the wrist point (frame 4's origin on the Puma, frame 5's on
    the UR5) is on axis 1: with D = 0 its x in frame 1 is its distance from axis 1."""
    wrist = 4 if robot.name.startswith("puma") else 5
    qs = solve_q2(robot, qs, wrist)
    assert np.abs(frames(robot, qs)[wrist][:, :2, 3]).max() < 1e-12, "the wrist point is on axis 1"
    return qs


@pytest.mark.parametrize("name", ["puma560", "ur5"])
@pytest.mark.compiles
def test_shoulder_singular_solutions_are_valid(name):
    """The wrist point on axis 1: θ1 is free (the 3.2.1 equation reads 0 = 0) and keeps its hint.
    Whatever comes back must reproduce the pose; the Puma (spherical wrist, position decoupled
    from the orientation) always gets a solution."""
    robot = shoulder_robot(name)
    qs = shoulder_configs(robot, configs(robot, 120, 17))[:100]
    poses = robot.fk(qs)
    sols, counts = solver(robot, "c").ik_batch(poses)
    check_solutions(robot, poses, sols, counts, label=f"{robot.name} shoulder singular")
    if name == "puma560":
        assert counts.min() >= 1


# A reproducer: the UR5 with d4 = 0 at q = (-0.4, q2, 0, -0.4, 0.7, 3.0), q2 (about -1.6725) putting
# the wrist point on axis 1. θ1 is then free; at its hint (0) the rotation step fixes θ2+θ3+θ4,
# which moves the planar target of θ2, θ3 (through d5) out of the arm's reach, so θ1 = hint left a
# reachable pose without a solution. θ1 is now taken where the planar step reaches (Newton steps
# on the planar target's |q|² from the hint, for each wrist branch): the reachable θ1 can be a band
# only 0.06 rad wide, 0.7 rad from the hint.
@pytest.mark.numba(shoulder_robot("ur5"))
@pytest.mark.parametrize("backend", ["c", "numba"])
def test_shoulder_singular_ur5_like_always_has_a_solution(backend):
    robot = shoulder_robot("ur5")
    qs = shoulder_configs(robot, np.vstack([[-0.4, 0.0, 0.0, -0.4, 0.7, 3.0], configs(robot, 400, 17)]))
    assert abs(qs[0, 1] + 1.6725) < 1e-4
    poses = robot.fk(qs)
    sols, counts = solver(robot, backend).ik_batch(poses)
    assert counts.min() >= 1, f"{np.sum(counts == 0)} of {len(qs)} reachable shoulder-singular poses got no solution"
    check_solutions(robot, poses, sols, counts, label=f"{robot.name} ({backend})", same=1e-9)
    # from the configuration itself as the hint, the nearest solution is that configuration's θ1
    s = solver(robot, backend)
    for q, pose in zip(qs[:40], poses[:40]):
        near = s.ik_nearest(pose, q)
        assert near is not None and abs(np.angle(np.exp(1j * (near[0] - q[0])))) < 1e-6


# -- the command line and the generated files ------------------------------------------------------
@pytest.mark.parametrize("lang,files", [("python", {"ur5_ik.py"}), ("c", {"ur5_ik.c", "ur5_ik.h"}),
                                        ("all", {"ur5_ik.py", "ur5_ik.c", "ur5_ik.h"})])
def test_cli_generate_writes_the_files(tmp_path, capsys, lang, files):
    out = tmp_path / lang
    code = cli.main(["generate", "ur5", "--lang", lang, "--out", str(out)])
    stdout, err = capsys.readouterr()
    assert code == 0 and err == ""
    assert {p.name for p in out.iterdir()} == files
    assert re.search(r"generated in \d+ ms", stdout)
    for f in files:
        assert f"wrote {out / f}" in stdout
        text = (out / f).read_text()
        assert "ikgen" in text[:400] and "DO NOT EDIT" in text[:600]
    assert ikgen.generate(ikgen.load("ur5"), lang).files == {f: (out / f).read_text() for f in files}


def _import_lines(source: str) -> set[str]:
    mods = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            mods |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom):
            mods.add((node.module or "").split(".")[0])
    return mods


@pytest.mark.numba(*BUILTINS, *[family_robot(f, "mixed") for f in NUMBA_FAMILIES])
def test_generated_python_imports_only_numpy_and_numba():
    """The generated module of every built-in and of the numba families (the file ikgen.compile
    loaded: the same text `ikgen generate` writes, see test_cli_generate_writes_the_files)."""
    robots = [ikgen.load(n) for n in BUILTINS] + [family_robot(f, "mixed") for f in NUMBA_FAMILIES]
    for robot in robots:
        text = open(solver(robot, "numba").module.__file__).read()
        assert _import_lines(text) <= {"math", "sys", "time", "numpy", "numba"}, robot.name  # (and the standard library)


@pytest.mark.compiles
def test_generated_python_runs_without_ikgen(tmp_path, capsys):
    """Written by `ikgen generate` and imported by path in a fresh interpreter, the generated
    module solves a pose and never imports ikgen (table7: the smallest JIT)."""
    robot = ikgen.load("table7")
    assert cli.main(["generate", "table7", "--lang", "python", "--out", str(tmp_path)]) == 0
    capsys.readouterr()
    q = [0.3, -1.0, 1.2]
    script = textwrap.dedent(f"""
        import sys
        sys.path.insert(0, {str(tmp_path)!r})
        import numpy as np
        import table7_ik
        pose = table7_ik.fk(np.array({q!r}))
        sols = table7_ik.ik(pose)
        assert 'ikgen' not in sys.modules, 'the generated module imported ikgen'
        print(len(sols), repr(float(np.abs(sols - np.array({q!r})).max(1).min())), repr(pose.tolist()))
    """)
    r = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, cwd=tmp_path,
                       env={"PATH": ""})
    assert r.returncode == 0, r.stderr
    n, dist, pose = r.stdout.split(maxsplit=2)
    assert int(n) == 2 and float(dist) < SAME
    np.testing.assert_allclose(np.array(ast.literal_eval(pose)), robot.fk(np.array(q)), rtol=0, atol=1e-12)


@pytest.mark.numba("ur5")
def test_cli_ik_prints_the_solutions(capsys):
    q = [0, -60, 120, -135, -45, -45]
    robot = ikgen.load("ur5")
    pose = robot.fk(np.radians(q))
    tables = []
    for backend in ("c", "numba"):
        code = cli.main(["ik", "ur5", "--q", *map(str, q), "--backend", backend])
        out, err = capsys.readouterr()
        assert code == 0 and err == ""
        m = re.search(r"^(\d+) solutions? \((\w+)\):$", out, re.M)
        assert m and m.group(2) == backend
        rows = [line.split() for line in out.splitlines() if re.match(r"^\s+\d+\s+-?\d", line)]
        assert len(rows) == int(m.group(1)) == 8
        sols = np.array([[float(x) for x in r[1:]] for r in rows])
        assert [f"{x:.4f}" for x in q] in [r[1:] for r in rows]
        pe, oe = pose_errors(robot, np.radians(sols), np.broadcast_to(pose, (len(sols), 4, 4)))
        assert pe.max() < 1e-5 and oe.max() < 1e-5  # printed to 4 decimals of a degree
        tables.append(rows)
    assert tables[0] == tables[1]


# -- the generated C, compiled and run ------------------------------------------------------------
CC = shutil.which("cc") or shutil.which("gcc")
STRICT = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic"]
SANITIZE = ["-std=c99", "-O1", "-g", "-Wall", "-Wextra", "-Werror", "-pedantic", "-fsanitize=address,undefined",
            "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-ftrapv"]
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler")


def _c_array(name: str, a) -> str:
    a = np.asarray(a, dtype=float).ravel()
    body = ",\n    ".join(", ".join(repr(float(x)) for x in a[i:i + 4]) for i in range(0, len(a), 4))
    return f"static const double {name}[{len(a)}] = {{\n    {body}\n}};\n"


def c_driver(robot: Robot, qs: np.ndarray) -> str:
    """A C program that solves FK(q) for each q (poses computed here by robot.fk) with the
    generated <name>_ik and checks every solution with its own DH forward kinematics (written
    below from the robot's table, independent of the generated code): position < 1e-9 x scale,
    orientation < 1e-9 rad, no NaN, revolute joints in [-pi, pi], no duplicates, q among the solutions;
    also a NaN pose (-1), a far pose (0, without slides), and the generated fk against its own. Exits 1 on
    the first failure, printing it."""
    n = robot.name
    N = n.upper()
    dh = [[j.d, j.a, j.alpha, j.offset] for j in robot.joints]
    return (
        f'#include <math.h>\n#include <stdio.h>\n#include "{n}_ik.h"\n\n'
        + _c_array("DH", dh) + _c_array("BASE", robot.base) + _c_array("TOOL", robot.tool)
        + f"static const int PRISM[{robot.dof}] = {{{', '.join(str(int(j.prismatic)) for j in robot.joints)}}};\n"
        + _c_array("Q", qs) + _c_array("POSE", robot.fk(qs))
        + textwrap.dedent(f"""
        #define DOF {N}_IK_DOF
        #define MAXS {N}_IK_MAX_SOLUTIONS
        #define NQ {len(qs)}
        #define BOUNDED {int(not any(j.prismatic for j in robot.joints))}  /* no slide: far poses are out of reach */
        static const double PI_ = 3.141592653589793;
        static const double SCALE = {robot.scale!r};

        static void mul(const double a[16], const double b[16], double c[16])
        {{
            int i, j, k;
            for (i = 0; i < 4; ++i)
                for (j = 0; j < 4; ++j) {{
                    double s = 0.0;
                    for (k = 0; k < 4; ++k) s += a[4 * i + k] * b[4 * k + j];
                    c[4 * i + j] = s;
                }}
        }}

        static void fk(const double q[DOF], double out[16])
        {{
            double t[16], a[16], tmp[16];
            int k, i;
            for (i = 0; i < 16; ++i) t[i] = BASE[i];
            for (k = 0; k < DOF; ++k) {{
                const double th = PRISM[k] ? DH[4 * k + 3] : q[k] + DH[4 * k + 3];
                const double d = PRISM[k] ? DH[4 * k] + q[k] : DH[4 * k], l = DH[4 * k + 1], al = DH[4 * k + 2];
                const double ct = cos(th), st = sin(th), ca = cos(al), sa = sin(al);
                const double m[16] = {{ct, -st * ca, st * sa, l * ct, st, ct * ca, -ct * sa, l * st,
                                      0.0, sa, ca, d, 0.0, 0.0, 0.0, 1.0}};
                for (i = 0; i < 16; ++i) a[i] = m[i];
                mul(t, a, tmp);
                for (i = 0; i < 16; ++i) t[i] = tmp[i];
            }}
            mul(t, TOOL, out);
        }}

        /* |a - b|: wrapped for a revolute joint, plain for a prismatic one */
        static double jdiff(int k, double a, double b)
        {{
            double x = a - b;
            if (PRISM[k]) return fabs(x);
            x = fmod(x + PI_, 2.0 * PI_);
            if (x < 0) x += 2.0 * PI_;
            return fabs(x - PI_);
        }}

        static int fail(int i, const char *what, double v)
        {{
            printf("FAIL pose %d: %s (%g)\\n", i, what, v);
            return 1;
        }}

        int main(void)
        {{
            static double sol[MAXS][DOF], again[MAXS][DOF];
            double f[16], pose[16], max_pos = 0.0, max_ori = 0.0;
            long total = 0;
            int i, j, k, l;
            for (i = 0; i < NQ; ++i) {{
                const double *p = POSE + 16 * i, *q = Q + DOF * i;
                double best = 1e300;
                int n = {n}_ik(p, sol), n2 = {n}_ik(p, again);
                if (n < 0 || n > MAXS) return fail(i, "count out of range", n);
                if (n2 != n) return fail(i, "a second call gives another count", n2);
                for (j = 0; j < n; ++j) {{
                    double dp = 0.0, tr, vx, vy, vz, ang, dq = 0.0;
                    for (k = 0; k < DOF; ++k) {{
                        if (sol[j][k] != sol[j][k]) return fail(i, "a joint is NaN", k);
                        if (!PRISM[k] && !(fabs(sol[j][k]) <= PI_)) return fail(i, "joint outside [-pi, pi]", sol[j][k]);
                        if (sol[j][k] != again[j][k]) return fail(i, "a second call gives other numbers", j);
                        if (jdiff(k, sol[j][k], q[k]) > dq) dq = jdiff(k, sol[j][k], q[k]);
                    }}
                    if (dq < best) best = dq;
                    fk(sol[j], f);
                    for (k = 0; k < 3; ++k) dp += (f[4 * k + 3] - p[4 * k + 3]) * (f[4 * k + 3] - p[4 * k + 3]);
                    dp = sqrt(dp) / SCALE;
                    /* R = Rf^T Rp: angle = atan2(|axial(R - R^T)|, trace(R) - 1) */
                    {{
                        double r[9];
                        int a, b, c;
                        for (a = 0; a < 3; ++a)
                            for (b = 0; b < 3; ++b) {{
                                r[3 * a + b] = 0.0;
                                for (c = 0; c < 3; ++c) r[3 * a + b] += f[4 * c + a] * p[4 * c + b];
                            }}
                        vx = r[7] - r[5];
                        vy = r[2] - r[6];
                        vz = r[3] - r[1];
                        tr = r[0] + r[4] + r[8];
                        ang = atan2(sqrt(vx * vx + vy * vy + vz * vz), tr - 1.0);
                    }}
                    if (dp > max_pos) max_pos = dp;
                    if (ang > max_ori) max_ori = ang;
                    if (!(dp < 1e-9)) return fail(i, "position error / scale", dp);
                    if (!(ang < 1e-9)) return fail(i, "orientation error [rad]", ang);
                    for (l = 0; l < j; ++l) {{
                        double dd = 0.0;
                        for (k = 0; k < DOF; ++k)
                            if (jdiff(k, sol[j][k], sol[l][k]) > dd) dd = jdiff(k, sol[j][k], sol[l][k]);
                        if (dd < 1e-6) return fail(i, "two solutions are the same configuration", dd);
                    }}
                }}
                if (!(best < 1e-6)) return fail(i, "the source configuration is not among the solutions", best);
                {n}_fk(q, f);
                for (k = 0; k < 12; ++k)
                    if (!(fabs(f[k] - p[k]) < 1e-12)) return fail(i, "the generated fk differs from the DH product", f[k] - p[k]);
                total += n;
            }}
            for (k = 0; k < 16; ++k) pose[k] = POSE[k];
            pose[3] = NAN;
            if ({n}_ik(pose, sol) != -1) return fail(0, "a NaN pose is not refused", 0);
            pose[3] = 1e3 * SCALE;
            pose[7] = 1e3 * SCALE;
            pose[11] = 1e3 * SCALE;
            if (BOUNDED && {n}_ik(pose, sol) != 0) return fail(0, "a far pose has solutions", 0);
            printf("ok %d poses %ld solutions max_pos %.3g max_ori %.3g\\n", NQ, total, max_pos, max_ori);
            return 0;
        }}
        """))


def build_and_run(robot: Robot, tmp_path, flags, nq=300):
    """Compile the generated C (the files ikgen.compile wrote: what `ikgen generate` writes) and
    the driver with flags, separately (the solver to an object file), link, run. Returns the
    solver's object file and the driver's output."""
    src = solver(robot, "c").path.parent
    tag = "san" if "-fsanitize=address,undefined" in flags else "strict"
    obj = tmp_path / f"{robot.name}_ik-{tag}.o"
    drv = tmp_path / f"driver-{tag}.c"
    drv.write_text(c_driver(robot, configs(robot, nq, 18)))
    exe = tmp_path / f"driver-{tag}"
    for cmd in ([CC, *flags, "-c", "-o", str(obj), str(src / f"{robot.name}_ik.c")],
                [CC, *flags, "-I", str(src), "-o", str(exe), str(drv), str(obj), "-lm"]):
        r = subprocess.run(cmd, capture_output=True, text=True)
        assert r.returncode == 0 and r.stderr == "", f"{robot.name}: {' '.join(cmd)}:\n{r.stderr}"
    env = {"PATH": "", "ASAN_OPTIONS": "detect_leaks=0", "UBSAN_OPTIONS": "print_stacktrace=1"}
    run = subprocess.run([str(exe)], capture_output=True, text=True, env=env, timeout=120)
    assert run.returncode == 0 and run.stdout.startswith("ok "), f"{robot.name}:\n{run.stdout}\n{run.stderr}"
    assert "runtime error" not in run.stderr, run.stderr
    return obj, run.stdout


C_ROBOTS = BUILTINS + ["ur-mixed", "bot2-mixed", "p345-mixed", "dof3_332_341-mixed"]


def _c_robot(key: str) -> Robot:
    if key.endswith("-mixed"):
        return family_robot(key[: -len("-mixed")], "mixed")
    return ikgen.load(key)


@needs_cc
@pytest.mark.parametrize("key", C_ROBOTS)
@pytest.mark.compiles
def test_generated_c_compiles_strictly_and_round_trips(tmp_path, key):
    robot = _c_robot(key)
    obj, _ = build_and_run(robot, tmp_path, STRICT)
    src = solver(robot, "c").path.parent
    # includes: only the C99 standard library's <math.h> (+ <stdbool.h>, <stddef.h>, <stdint.h>, <string.h>) and
    # its own header
    for fname in (f"{robot.name}_ik.c", f"{robot.name}_ik.h"):
        incs = set(re.findall(r'^\s*#\s*include\s+([<"][^>"]+[>"])', (src / fname).read_text(), re.M))
        allowed = {"<math.h>", "<stdbool.h>", "<stddef.h>", "<stdint.h>", "<string.h>", f'"{robot.name}_ik.h"'}
        assert incs <= allowed, f"{fname} includes {incs - allowed}"
    # no mutable globals, and every exported symbol carries the robot's prefix
    nm = shutil.which("nm")
    if nm:
        syms = [line.split() for line in subprocess.run([nm, str(obj)], capture_output=True, text=True).stdout.splitlines()]
        defined = [(t, name) for *_, t, name in (x for x in syms if len(x) == 3)]
        assert not [name for t, name in defined if t in "BbDdCGgSs"], f"mutable globals: {defined}"
        exported = [name for t, name in defined if t.isupper()]
        assert exported and all(name.startswith(f"{robot.name}_") for name in exported), exported


BATCH_DRIVER = """\
#include <stdio.h>
#include <string.h>
#include "{n}_ik.h"
{arrays}
#define N {count}
int main(void)
{{
    static double batch[N * {N}_IK_MAX_SOLUTIONS][{N}_IK_DOF], one[{N}_IK_MAX_SOLUTIONS][{N}_IK_DOF];
    static int counts[N];
    int i, j, k;
    {n}_ik_batch(N, POSE, batch, counts);
    for (i = 0; i < N; ++i) {{
        const int m = {n}_ik(POSE + 16 * i, one);
        if (m != counts[i]) {{ printf("pose %d: %d solutions, batch %d\\n", i, m, counts[i]); return 1; }}
        for (j = 0; j < m; ++j)
            for (k = 0; k < {N}_IK_DOF; ++k)
                if (one[j][k] != batch[{N}_IK_MAX_SOLUTIONS * i + j][k]) {{ printf("pose %d differs\\n", i); return 1; }}
    }}
    printf("ok %d\\n", N);
    return 0;
}}
"""


@needs_cc
@pytest.mark.compiles
@pytest.mark.parametrize("openmp", [False, True], ids=["serial", "openmp"])
def test_the_c_batch_matches_one_pose_at_a_time_with_and_without_openmp(tmp_path, openmp):
    """<name>_ik_batch shares the poses out over the cores when built with -fopenmp (and is a
    plain loop, warning-free under the strict flags, without): the same solutions, bit for bit."""
    robot = ikgen.load("ur5")
    flags = STRICT + (["-fopenmp"] if openmp else [])
    probe = tmp_path / "probe.c"
    probe.write_text("int main(void) { return 0; }\n")
    if openmp and subprocess.run([CC, *flags, "-o", str(tmp_path / "probe"), str(probe)],
                                 capture_output=True).returncode != 0:
        pytest.skip("the C compiler has no OpenMP")
    src = solver(robot, "c").path.parent
    qs = configs(robot, 2000, 23)
    drv = tmp_path / "batch.c"
    drv.write_text(BATCH_DRIVER.format(n=robot.name, N=robot.name.upper(), count=len(qs),
                                       arrays=_c_array("POSE", robot.fk(qs))))
    exe = tmp_path / "batch"
    r = subprocess.run([CC, *flags, "-I", str(src), "-o", str(exe), str(drv), str(src / f"{robot.name}_ik.c"), "-lm"],
                       capture_output=True, text=True)
    assert r.returncode == 0 and r.stderr == "", r.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True, env={"PATH": "", "OMP_NUM_THREADS": "2"},
                         timeout=120)
    assert run.returncode == 0 and run.stdout == f"ok {len(qs)}\n", run.stdout


NAN_DRIVER = """\
#include <stdio.h>
#include "{n}_ik.h"
int main(void)
{{
    double q[{N}_IK_DOF] = {{0}}, pose[16], sol[{N}_IK_MAX_SOLUTIONS][{N}_IK_DOF], out[{N}_IK_DOF];
    volatile double zero = 0.0;
    int k, bad = 0;
    for (k = 0; k < {N}_IK_DOF; ++k) q[k] = 0.1 * (k + 1);
    for (k = 0; k < 12; ++k) {{
        {n}_fk(q, pose);
        pose[k] = (k % 2) ? zero / zero : 1.0 / zero;  /* NaN, then infinity */
        if ({n}_ik(pose, sol) != {N}_IK_INVALID || {n}_ik_limited(pose, sol) != {N}_IK_INVALID
            || {n}_ik_nearest(pose, q, 0, out) != {N}_IK_INVALID)
            ++bad;
    }}
    {n}_fk(q, pose);
    q[0] = zero / zero;
    if ({n}_ik_nearest(pose, q, 0, out) != {N}_IK_INVALID) ++bad;
    printf("%d\\n", bad);
    return 0;
}}
"""


AGREE_DRIVER = """\
#include <math.h>
#include <stdio.h>
#include "{n}_ik.h"
#define N {count}
/* N seeded configurations (the same in every build), their poses by the generated fk, solved;
   every solution checked by the generated fk (position over the robot's size, rotation entries).
   Writes the counts; prints the solutions off the pose and the worst errors. */
int main(int argc, char **argv)
{{
    static double sol[{N}_IK_MAX_SOLUTIONS][{N}_IK_DOF];
    static int counts[N];
    double q[{N}_IK_DOF], pose[16], back[16], worst_p = 0.0, worst_r = 0.0;
    unsigned long long x = 88172645463325252ull;
    long i, bad = 0;
    int k, j, e;
    FILE *f;
    (void)argc;
    for (i = 0; i < N; ++i) {{
        for (k = 0; k < {N}_IK_DOF; ++k) {{
            x ^= x << 13; x ^= x >> 7; x ^= x << 17;
            q[k] = ((double)(x >> 11) / 9007199254740992.0 * 2.0 - 1.0) * {span};
        }}
        {n}_fk(q, pose);
        counts[i] = {n}_ik(pose, sol);
        for (j = 0; j < counts[i]; ++j) {{
            double dp = 0.0, dr = 0.0;
            {n}_fk(sol[j], back);
            for (e = 0; e < 3; ++e) dp += (back[4 * e + 3] - pose[4 * e + 3]) * (back[4 * e + 3] - pose[4 * e + 3]);
            for (e = 0; e < 12; ++e) if (e % 4 != 3) dr += (back[e] - pose[e]) * (back[e] - pose[e]);
            dp = sqrt(dp) / {scale!r};
            dr = sqrt(dr / 2.0);  /* the rotation angle, to first order */
            if (dp > worst_p) worst_p = dp;
            if (dr > worst_r) worst_r = dr;
            if (!(dp <= 1e-9 && dr <= 1e-9)) ++bad;
        }}
    }}
    f = fopen(argv[1], "wb");
    fwrite(counts, sizeof(int), N, f);
    fclose(f);
    printf("%ld %.3g %.3g\\n", bad, worst_p, worst_r);
    return 0;
}}
"""


def _agree_run(robot, tmp_path, flags, tag, count):
    """Build and run AGREE_DRIVER with flags: (counts, solutions off the pose, worst position error
    over the size, worst rotation error)."""
    src = solver(robot, "c").path.parent
    drv = tmp_path / f"agree_{tag}.c"
    span = 1.0 if any(j.prismatic for j in robot.joints) else 3.141592653589793
    drv.write_text(AGREE_DRIVER.format(n=robot.name, N=robot.name.upper(), count=count, span=span,
                                       scale=robot.scale))
    exe = tmp_path / f"agree_{tag}"
    r = subprocess.run([CC, "-std=c99", *flags, "-I", str(src), "-o", str(exe), str(drv), str(src / f"{robot.name}_ik.c"),
                        "-lm"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = tmp_path / f"agree_{tag}.bin"
    run = subprocess.run([str(exe), str(out)], capture_output=True, text=True, check=True, timeout=300)
    bad, wp, wr = run.stdout.split()
    return np.fromfile(out, dtype=np.intc), int(bad), float(wp), float(wr)


@needs_cc
@pytest.mark.compiles
def test_every_builtin_built_with_ofast_solves_like_o2(tmp_path):
    """-Ofast (fast-math: reassociation, no NaN) changes no solution count on 100,000 random
    poses of every built-in robot, every solution either build returns reproduces its pose
    (1e-9, by the generated fk), and NaN and infinite poses still give -1. (Solutions may move
    between the builds where the pose fixes a joint only loosely, near a singular
    configuration: both are exact for the pose.)"""
    for name in BUILTINS:
        robot = ikgen.load(name)
        counts, bad, wp, wr = _agree_run(robot, tmp_path, ["-O2"], "O2", 100000)
        assert bad == 0, f"{name} -O2: {bad} solutions off the pose (worst {wp:g} x size, {wr:g} rad)"
        counts2, bad2, wp2, wr2 = _agree_run(robot, tmp_path, ["-Ofast"], "Ofast", 100000)
        assert bad2 == 0, f"{name} -Ofast: {bad2} solutions off the pose (worst {wp2:g} x size, {wr2:g} rad)"
        assert np.array_equal(counts, counts2), f"{name}: solution counts differ under -Ofast"
        src = solver(robot, "c").path.parent
        drv = tmp_path / "nan.c"
        drv.write_text(NAN_DRIVER.format(n=robot.name, N=robot.name.upper()))
        exe = tmp_path / "nan"
        r = subprocess.run([CC, "-std=c99", "-Ofast", "-I", str(src), "-o", str(exe), str(drv),
                            str(src / f"{name}_ik.c"), "-lm"], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
        assert run.stdout == "0\n", f"{name}: {run.stdout}"


def test_the_c_header_names_its_version_robot_hash_and_invalid_result():
    gen = ikgen.generate(ikgen.load("ur5"), "all").files
    header, module = gen["ur5_ik.h"], gen["ur5_ik.py"]
    robot_hash = re.search(r"robot hash ([0-9a-f]{16})", module).group(1)
    assert f'#define UR5_IK_VERSION "{ikgen.__version__}"' in header
    assert f'#define UR5_IK_ROBOT_HASH "{robot_hash}"' in header
    assert "#define UR5_IK_INVALID (-1)" in header
    other = ikgen.generate(ikgen.load("ur5").replace(name="ur5"), "c").files["ur5_ik.h"]
    assert f'"{robot_hash}"' in other  # the same kinematics, the same hash
    moved = ikgen.load("ur5").replace(tool=ikgen.transform([0, 0, 0.1], [0, 0, 0]))
    assert f'"{robot_hash}"' not in ikgen.generate(moved, "c").files["ur5_ik.h"]


OUTCOME_DRIVER = r"""
#include <stdio.h>
#include "arm_ik.h"
int main(void)
{{
    const double inside[16] = {{{inside}}}, outside[16] = {{{outside}}}, far[16] = {{{far}}};
    double bad[16] = {{{inside}}}, q[ARM_IK_DOF], s[ARM_IK_MAX_SOLUTIONS][ARM_IK_DOF];
    bad[5] = 0.0 / 0.0;
    printf("%d %d %d %d\n", arm_ik_outcome(inside), arm_ik_outcome(outside), arm_ik_outcome(far),
           arm_ik_outcome(bad));
    printf("%d %d %d\n", arm_ik_limited(outside, s), arm_ik_nearest(outside, q, NULL, q), arm_ik(outside, s));
    return 0;
}}
"""


@needs_cc
@pytest.mark.compiles
def test_the_outcome_says_why_a_pose_has_no_solution(tmp_path):
    """_ik_outcome tells a pose out of reach from one whose solutions all leave the joint limits
    (both 0 from _ik_limited and _ik_nearest) and from an invalid one; the counts keep their meaning."""
    ur5 = ikgen.load("ur5")
    # the shoulder limited to [-10°, 10°]: the pose of θ1 = 90° has its two θ1 roots outside
    joints = [dataclasses.replace(ur5.joints[0], limits=(-0.17, 0.17)), *ur5.joints[1:]]
    robot = ur5.replace(name="arm", joints=joints)
    src = tmp_path / "gen"
    ikgen.generate(robot, "c", src)
    header = (src / "arm_ik.h").read_text()
    for line in ("#define ARM_IK_OK 0", "#define ARM_IK_OUT_OF_REACH 1", "#define ARM_IK_OUTSIDE_LIMITS 2"):
        assert line in header
    poses = {"inside": robot.fk([0.1, -1.0, 1.0, -1.0, 1.0, 0.3]), "outside": robot.fk([1.57, -1.0, 1.0, -1.0, 1.0, 0.3]),
             "far": ikgen.transform([1.5, 0.0, 0.3], [0, 0, 0])}
    drv = tmp_path / "outcome.c"
    drv.write_text(OUTCOME_DRIVER.format(**{k: ", ".join(repr(float(v)) for v in p.ravel()) for k, p in poses.items()}))
    exe = tmp_path / "outcome"
    r = subprocess.run([CC, "-std=c99", "-Wall", "-Wextra", "-I", str(src), "-o", str(exe), str(drv),
                        str(src / "arm_ik.c"), "-lm"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60).stdout.split("\n")
    assert out[0].split() == ["0", "2", "1", "-1"]  # OK, OUTSIDE_LIMITS, OUT_OF_REACH, INVALID
    limited, nearest, every = out[1].split()
    assert (limited, nearest) == ("0", "0") and int(every) > 0


@needs_cc
@pytest.mark.compiles
@pytest.mark.parametrize("name", ["ur5", "bot2"])
@pytest.mark.parametrize("flags", [["-O2", "-ffinite-math-only"]], ids=["finite-math-only"])
def test_nan_and_inf_poses_are_refused_under_fast_math(tmp_path, name, flags):
    """-ffast-math, -Ofast and -ffinite-math-only let the compiler assume no NaN or infinity, and
    fold isfinite() away; the generated C reads the bits instead, so a NaN or infinite entry in
    a pose or in q_current still gives -1 from every entry point. (-Ofast: every built-in, in
    test_every_builtin_built_with_ofast_solves_like_o2.)"""
    robot = ikgen.load(name)
    src = solver(robot, "c").path.parent
    drv = tmp_path / "nan.c"
    drv.write_text(NAN_DRIVER.format(n=robot.name, N=robot.name.upper()))
    exe = tmp_path / "nan"
    r = subprocess.run([CC, "-std=c99", *flags, "-I", str(src), "-o", str(exe), str(drv), str(src / f"{name}_ik.c"),
                        "-lm"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    run = subprocess.run([str(exe)], capture_output=True, text=True, timeout=60)
    assert run.returncode == 0 and run.stdout == "0\n", run.stdout


@pytest.mark.numba("ur5")
@pytest.mark.parametrize("backend", ["c", "numba"])
def test_a_parallel_batch_gives_the_serial_batch(backend):
    robot = ikgen.load("ur5")
    poses = robot.fk(configs(robot, 3000, 24))
    s = solver(robot, backend)
    serial, parallel = s.ik_batch(poses), s.ik_batch(poses, parallel=True)
    assert np.array_equal(serial[1], parallel[1]) and np.array_equal(serial[0], parallel[0], equal_nan=True)


def _sanitizers_work(tmp_path) -> bool:
    src = tmp_path / "probe.c"
    src.write_text("int main(void) { return 0; }\n")
    r = subprocess.run([CC, *SANITIZE, "-o", str(tmp_path / "probe"), str(src)], capture_output=True, text=True)
    if r.returncode != 0:
        return False
    return subprocess.run([str(tmp_path / "probe")], capture_output=True).returncode == 0


@needs_cc
@pytest.mark.parametrize("key", BUILTINS + ["p345-mixed"])
@pytest.mark.compiles
def test_generated_c_under_address_and_undefined_sanitizers(tmp_path, key):
    """Every closed-form built-in's C under -fsanitize=address,undefined -ftrapv: the driver's
    round trip with zero reports."""
    if not _sanitizers_work(tmp_path):
        pytest.skip("this compiler cannot build and run -fsanitize=address,undefined -ftrapv programs")
    _, out = build_and_run(_c_robot(key), tmp_path, SANITIZE, nq=120)
    assert out.startswith("ok 120 poses")


VALGRIND = shutil.which("valgrind")


@needs_cc
@pytest.mark.skipif(VALGRIND is None, reason="valgrind is not installed (Debian: apt-get install valgrind)")
@pytest.mark.parametrize("key", BUILTINS)
@pytest.mark.compiles
def test_generated_c_under_valgrind_memcheck(tmp_path, key):
    """The strict (-O2) build of every closed-form built-in's driver under valgrind's memcheck:
    no invalid access, no uninitialised value used, no leak."""
    robot = _c_robot(key)
    build_and_run(robot, tmp_path, [*STRICT, "-g"], nq=60)
    run = subprocess.run([VALGRIND, "--error-exitcode=1", "--leak-check=full", "--errors-for-leak-kinds=all",
                          "-q", str(tmp_path / "driver-strict")], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0 and run.stdout.startswith("ok "), f"{key}:\n{run.stdout}\n{run.stderr}"
    assert run.stderr == "", run.stderr


@needs_cc
@pytest.mark.compiles
def test_two_robots_link_into_one_program(tmp_path):
    """Every exported name is prefixed: the UR5's and the Puma's solvers link together."""
    srcs = []
    for name in ("ur5", "puma560"):
        ikgen.generate(ikgen.load(name), "c", tmp_path)
        srcs.append(str(tmp_path / f"{name}_ik.c"))
    (tmp_path / "main.c").write_text(textwrap.dedent("""
        #include "ur5_ik.h"
        #include "puma560_ik.h"
        int main(void)
        {
            double q[6] = {0.1, -0.5, 0.7, 0.2, 0.9, -0.3}, p[16];
            double a[UR5_IK_MAX_SOLUTIONS][UR5_IK_DOF], b[PUMA560_IK_MAX_SOLUTIONS][PUMA560_IK_DOF];
            ur5_fk(q, p);
            if (ur5_ik(p, a) < 1) return 1;
            puma560_fk(q, p);
            if (puma560_ik(p, b) != 8) return 2;
            return 0;
        }
    """))
    exe = tmp_path / "both"
    r = subprocess.run([CC, *STRICT, "-o", str(exe), str(tmp_path / "main.c"), *srcs, "-lm"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert subprocess.run([str(exe)]).returncode == 0


FREESTANDING_DECLARATIONS = "".join(f"double shim_{fn}(double x{', double y' if fn == 'copysign' else ''});\n"
                                    for fn in ("sqrt", "fabs", "sin", "cos", "floor", "ceil", "copysign"))
FREESTANDING_SHIM = r"""
#include <math.h>
double shim_sqrt(double x) { return sqrt(x); }
double shim_fabs(double x) { return fabs(x); }
double shim_sin(double x) { return sin(x); }
double shim_cos(double x) { return cos(x); }
double shim_floor(double x) { return floor(x); }
double shim_ceil(double x) { return ceil(x); }
double shim_copysign(double x, double y) { return copysign(x, y); }
"""


@needs_cc
@pytest.mark.compiles
@pytest.mark.parametrize("name", ["ur5", "puma560", "bot2", "stanford", "scara_ls6"])
def test_the_c_builds_freestanding_on_maths_of_its_own(tmp_path, name):
    """With <NAME>_IK_NO_MATH_H and its maths macros defined, the solver compiles without any C
    library header (-ffreestanding -nostdinc, the compiler's own stddef.h and stdint.h only), -Wall
    -Wextra -Werror, and its object calls nothing but the functions it was given; linked with
    them, it solves like the ordinary build."""
    from ikgen.codegen.printers import C_MATH

    robot = ikgen.load(name)
    src = tmp_path / "gen"
    ikgen.generate(robot, "c", src)
    N = name.upper()
    include = subprocess.run([CC, "-print-file-name=include"], capture_output=True, text=True).stdout.strip()
    (tmp_path / "shim.h").write_text(FREESTANDING_DECLARATIONS)  # the build's own maths header
    macros = [f"-D{N}_IK_NO_MATH_H", *(f"-D{N}_IK_{m}=shim_{fn}" for m, fn in C_MATH.items()),
              "-include", str(tmp_path / "shim.h")]
    obj = tmp_path / "solver.o"
    r = subprocess.run([CC, "-std=c99", "-O2", "-ffreestanding", "-nostdinc", "-isystem", include, "-Wall", "-Wextra",
                        "-Werror", *macros, "-c", str(src / f"{name}_ik.c"), "-o", str(obj)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    undefined = subprocess.run(["nm", "-u", str(obj)], capture_output=True, text=True, check=True).stdout.split()
    called = {w for w in undefined if w not in ("U",)}
    assert "shim_sqrt" in called and called <= {f"shim_{fn}" for fn in C_MATH.values()}, called
    shim = tmp_path / "shim.c"
    shim.write_text(FREESTANDING_SHIM)
    lib = tmp_path / "libsolver.so"
    subprocess.run([CC, "-shared", "-fPIC", "-O2", *macros, "-o", str(lib), str(src / f"{name}_ik.c"), str(shim), "-lm"],
                   check=True)
    c = ctypes.CDLL(str(lib))
    ordinary = solver(robot, "c")
    rng = np.random.default_rng(7)
    for q in rng.uniform(-2.5, 2.5, (200, robot.dof)):
        pose = np.ascontiguousarray(robot.fk(q))
        out = np.zeros((ordinary.max_solutions, robot.dof))
        n = getattr(c, f"{name}_ik")(pose.ctypes.data_as(ctypes.c_void_p), out.ctypes.data_as(ctypes.c_void_p))
        np.testing.assert_array_equal(out[:n], ordinary.ik(pose))


@needs_cc
@pytest.mark.compiles
def test_a_short_buffer_draws_a_warning_in_c_and_none_in_cpp(tmp_path):
    """The header declares each array parameter's least length ([static N] in C99): passing a
    solutions buffer of 4 rows where 8 are needed, or a 12-number pose, is a compiler warning; C++
    (which has no such syntax) compiles the same call."""
    src = solver(ikgen.load("ur5"), "c").path.parent
    drv = tmp_path / "short.c"
    drv.write_text('#include "ur5_ik.h"\nint short_call(void)\n{\n    double pose[12] = {0}, s[4][UR5_IK_DOF];\n'
                   '    return ur5_ik(pose, s);\n}\n')
    r = subprocess.run([CC, "-std=c99", "-O2", "-Wall", "-I", str(src), "-c", str(drv), "-o", str(tmp_path / "a.o")],
                       capture_output=True, text=True)
    assert r.returncode == 0 and "region of size 96" in r.stderr and "region of size 192" in r.stderr, r.stderr
    cxx = shutil.which("c++") or shutil.which("g++")
    if cxx:
        r = subprocess.run([cxx, "-x", "c++", "-O2", "-Wall", "-Werror", "-I", str(src), "-c", str(drv), "-o",
                            str(tmp_path / "b.o")], capture_output=True, text=True)
        assert r.returncode == 0, r.stderr


STRICT_GCC = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Wdouble-promotion", "-Wshadow",
              "-Wfloat-equal", "-Wcast-qual", "-Wstrict-prototypes", "-Wmissing-prototypes", "-Wundef", "-Werror"]
# clang's every warning but those about C99 itself (declarations after statements, in for) and
# about this very pedantry (padding, unsafe-buffer advice meant for C++)
STRICT_CLANG = ["-std=c99", "-Weverything", "-Wno-declaration-after-statement", "-Wno-padded",
                "-Wno-unsafe-buffer-usage", "-Wno-unknown-warning-option", "-Werror"]


@needs_cc
@pytest.mark.compiles
@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_every_builtin_compiles_under_strict_warnings(tmp_path, compiler):
    """Every built-in's C compiles with no warning under the flag sets firmware teams build with
    (-Werror): gcc's -Wall -Wextra -Wpedantic -Wconversion -Wdouble-promotion -Wshadow
    -Wfloat-equal -Wcast-qual -Wstrict-prototypes -Wmissing-prototypes -Wundef, and clang's
    -Weverything but its C99-declaration warnings (skipped where clang is not installed)."""
    cc = shutil.which(compiler)
    if cc is None:
        pytest.skip(f"{compiler} is not installed")
    flags = STRICT_GCC if compiler == "gcc" else STRICT_CLANG
    for name in closed_form_builtins():
        src = tmp_path / name
        ikgen.generate(ikgen.load(name), "c", src)
        # (and with the batch's lane program in, which a build for AVX2 with -fno-math-errno takes)
        for lanes in ("0", "1"):
            r = subprocess.run([cc, *flags, "-O2", f"-D{name.upper()}_IK_USE_LANES={lanes}", "-c",
                                str(src / f"{name}_ik.c"), "-o", str(tmp_path / f"{name}.o")],
                               capture_output=True, text=True)
            assert r.returncode == 0, f"{name} (lanes {lanes}): {r.stderr[-3000:]}"
