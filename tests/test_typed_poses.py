"""Poses people type: ``ikgen.nearest_pose``, ``ikgen ik --pose`` with a rotation printed to a few
decimals, ``ikgen fk`` output pasted back, and no traceback for any number typed on the command
line (hypothesis, run in-process).

The hypothesis tests never compile a solver: ``ik`` and ``track`` run on table9, which has no
closed form, so a command whose input passes every check ends at the classifier with exit 3.
"""

from __future__ import annotations

import contextlib
import io
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ikgen
from ikgen import cli, load
from ikgen.runtime.poses import as_pose, nearest_pose, rotation_error
from ikgen.runtime.tolerances import ORTHO_TOL, ROW_TOL, TYPED_POSE_TOL

from _urdf import ur5_joints, urdf_text
from test_fk import PAPER_POSES

NOTE = "ikgen: note: the pose's rotation is "
KINGKONG_Q = [0, -60, 120, -135, -45, -45]


def run(*argv) -> tuple[int, str, str]:
    """``ikgen ARGV...`` in this process: (exit status, stdout, stderr). A warning would be a line on
    a user's stderr: it fails the test."""
    out, err = io.StringIO(), io.StringIO()
    with warnings.catch_warnings(record=True) as caught, contextlib.redirect_stdout(out), \
            contextlib.redirect_stderr(err):
        warnings.simplefilter("always")
        code = cli.main([str(a) for a in argv])
    assert not caught, [str(w.message) for w in caught]
    return code, out.getvalue(), err.getvalue()


def assert_clean(code: int, err: str, codes=(0, 2, 3)) -> None:
    """An exit status the command line documents, no traceback, at most one line on stderr (an
    ``ikgen: error:`` line when the command failed)."""
    assert code in codes, (code, err)
    assert "Traceback" not in err
    assert err.count("\n") <= 1 and (err == "" or err.endswith("\n")), err
    if code != 0:  # (classify prints why there is no closed form on stdout, exit 3)
        assert err == "" or err.startswith("ikgen: error: "), err


def solutions(out: str) -> np.ndarray:
    """The solution rows ``ikgen ik`` printed, degrees."""
    lines = out.splitlines()
    start = next((i + 1 for i, line in enumerate(lines) if line.split()[:1] == ["No."]), len(lines))
    return np.array([[float(v) for v in line.split()[1:]] for line in lines[start:]])


def _rotation(a: float, b: float, c: float) -> np.ndarray:
    """Rz(a) Ry(b) Rx(c)."""
    ca, sa, cb, sb, cc, sc = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(c), np.sin(c)
    rz = np.array([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1]])
    ry = np.array([[cb, 0, sb], [0, 1, 0], [-sb, 0, cb]])
    rx = np.array([[1, 0, 0], [0, cc, -sc], [0, sc, cc]])
    return rz @ ry @ rx


def _rounded(pose: np.ndarray, decimals: int) -> np.ndarray:
    p = np.round(pose, decimals)
    p[3] = [0, 0, 0, 1]
    return p


# -- nearest_pose ---------------------------------------------------------------------------------
def test_nearest_pose_is_exported():
    assert ikgen.nearest_pose is nearest_pose and "nearest_pose" in ikgen.__all__


def test_a_rigid_pose_comes_back_unchanged():
    pose = load("ur5").fk(np.array([0.1, -0.5, 0.7, 0.2, 0.9, -0.3]))
    out = nearest_pose(pose.tolist())
    assert np.array_equal(out, pose) and out is not pose
    near = pose.copy()
    near[3, :3] = 0.5 * ROW_TOL
    assert np.array_equal(nearest_pose(near)[3], [0, 0, 0, 1])


@pytest.mark.parametrize("decimals", [2, 3, 4, 6])
def test_a_rounded_pose_becomes_the_nearest_rigid_transform(decimals):
    rng = np.random.default_rng(decimals)
    robot = load("ur5")
    for q in rng.uniform(-np.pi, np.pi, (20, 6)):
        exact = robot.fk(q)
        printed = _rounded(exact, decimals)
        if rotation_error(printed) > TYPED_POSE_TOL:
            assert decimals <= 3  # rounding to 3 decimals may move R^T R by 1.7e-3: an error naming it
            with pytest.raises(ValueError, match=r"orthonormal \(max \|R\^T R - I\|\), beyond the tolerance 0.001"):
                nearest_pose(printed)
            continue
        p = nearest_pose(printed)
        if rotation_error(printed) <= ORTHO_TOL:  # rigid already, for the solvers: kept as it is
            assert np.array_equal(p, printed)
            continue
        r = p[:3, :3]
        assert np.abs(r.T @ r - np.eye(3)).max() < 1e-14 and np.linalg.det(r) > 0
        assert np.array_equal(p[:3, 3], printed[:3, 3]) and np.array_equal(p[3], [0, 0, 0, 1])
        assert np.abs(p - printed).max() <= rotation_error(printed)  # no farther than the rounding
        assert np.abs(p - exact).max() < 2 * 10.0 ** -decimals
        as_pose(p, "ur5")  # the solvers' own check accepts it


def test_the_4_decimal_worst_case_is_inside_the_tolerance():
    rng = np.random.default_rng(0)
    robot = load("kingkong")
    worst = max(rotation_error(_rounded(robot.fk(q), 4)) for q in rng.uniform(-np.pi, np.pi, (2000, 6)))
    assert worst < 2 * np.sqrt(3) * 5e-5 < TYPED_POSE_TOL / 5


@pytest.mark.parametrize("case, change, words", [
    ("skewed", lambda p: p.__setitem__((0, 0), p[0, 0] + 0.01), ["from orthonormal", "beyond the tolerance 0.001"]),
    ("zero rotation", lambda p: p.__setitem__((slice(0, 3), slice(0, 3)), 0.0), ["1 from orthonormal"]),
    ("huge", lambda p: p.__setitem__((0, 0), 1e200), ["inf from orthonormal"]),
    ("reflection", lambda p: p.__setitem__((slice(0, 3), 2), -p[:3, 2]), ["reflection", "det R = -1"]),
    ("bottom row", lambda p: p.__setitem__((3, 2), 1e-6), ["bottom row", "[0 0 0 1]", "within 1e-09"]),
    ("scale", lambda p: p.__setitem__((3, 3), 2.0), ["bottom row"]),
    ("NaN", lambda p: p.__setitem__((1, 3), np.nan), ["NaN or infinite"]),
    ("inf", lambda p: p.__setitem__((2, 2), -np.inf), ["NaN or infinite"]),
])
def test_nearest_pose_refuses_what_no_rounding_explains(case, change, words):
    p = load("ur5").fk(np.array([0.1, -0.5, 0.7, 0.2, 0.9, -0.3]))
    change(p)
    with pytest.raises(ValueError) as info:
        nearest_pose(p)
    assert all(w in str(info.value) for w in words), str(info.value)


def test_nearest_pose_arguments():
    with pytest.raises(ValueError, match=r"shape \(4, 4\), got \(3, 4\)"):
        nearest_pose(np.eye(4)[:3])
    with pytest.raises(ValueError, match="real numbers"):
        nearest_pose(np.eye(4).astype(str))
    with pytest.raises(ValueError, match="ragged"):
        nearest_pose([[1, 0], [0]])
    for tol in (-1.0, np.nan, np.inf, "0.1", True):
        with pytest.raises(ValueError, match="tol must be"):
            nearest_pose(np.eye(4), tol)
    off = np.eye(4)
    off[0, 0] = 1.05
    assert np.array_equal(nearest_pose(off, tol=0.2), np.eye(4))
    with pytest.raises(ValueError, match="beyond the tolerance 0.1"):
        nearest_pose(off, tol=0.1)
    assert np.array_equal(nearest_pose(np.eye(4, dtype=int), tol=0), np.eye(4))


# -- ikgen ik --pose: the checks, before any solver is built ----------------------------------------
EQ48 = [v for row in PAPER_POSES["eq48_kingkong"][2][:3] for v in row]


@pytest.mark.parametrize("values, words", [
    (EQ48[:11], ["--pose needs 16 (or 12)", "got 11"]),
    (EQ48 + [0, 0, 0], ["got 15"]),
    (EQ48 + [0, 0, 0, 2], ["--pose: the bottom row of the pose must be [0 0 0 1]", "[0 0 0 2]"]),
    (EQ48 + [0, 0.001, 0, 1], ["bottom row"]),
    (EQ48[:2] + [0.2] + EQ48[3:], ["--pose: the rotation part of the pose is 0.0", "from orthonormal",
                                   "beyond the tolerance 0.001"]),
    ([1, 0, 0, 0, 0, 1, 0, 0, 0, 0, -1, 0], ["reflection (det R = -1)"]),
    ([0] * 12, ["1 from orthonormal"]),
    (EQ48[:5] + ["nan"] + EQ48[6:], ["NaN or infinite"]),
    (EQ48[:5] + ["-inf"] + EQ48[6:], ["NaN or infinite"]),
])
def test_ik_refuses_a_pose_in_one_line(values, words):
    code, out, err = run("ik", "kingkong", "--pose", *values)
    assert code == 2 and out == ""
    assert_clean(code, err)
    assert all(w in err for w in words), err


def test_a_bottom_row_within_round_off_is_a_pose():
    code, out, err = run("ik", "table9", "--pose", *EQ48, 0, 0, 5e-10, 1)
    assert code == 3 and "no basic problem" in err  # past the pose check, to the classifier
    code, out, err = run("ik", "table9", "--pose", *EQ48, "-0", "0", "0", "1.0")
    assert code == 3 and NOTE not in err  # a failing command prints its error only


# -- ikgen ik --pose: the paper's printed poses, solved -----------------------------------------------
# Bot1's Equations 42 and 43 sit on the edge of the workspace: theta3 = 90° is a double root there
# (4 solutions, not 8). Rounded to 4 decimals the pose lies a few micrometres outside, where no
# configuration reaches it: solved, with the note, and no solution.
ON_THE_EDGE = {"eq42_bot1", "eq43_bot1_changed"}


@pytest.mark.compiles
@pytest.mark.parametrize("case", sorted(PAPER_POSES))
def test_the_papers_printed_pose_solves(case):
    name, q_deg, printed, _ = PAPER_POSES[case]
    values = [v for row in printed for v in row]
    code, out, err = run("ik", name, "--pose", *values)
    assert_clean(code, err, codes=(0,))
    err_r = rotation_error(np.array(printed, dtype=float))
    if err_r > ORTHO_TOL:  # every one but Equation 45, whose rotation is printed exactly
        assert err.startswith(NOTE) and f"{err_r:.2g} from orthonormal" in err and "nearest rotation" in err
    else:
        assert err == ""
    sols = solutions(out)
    if case in ON_THE_EDGE:
        assert len(sols) == 0 and "0 solutions" in out
        assert len(solutions(run("ik", name, "--q", *q_deg)[1])) == 4
        inside = np.array(printed, dtype=float)
        inside[2, 3] -= 2e-5
        assert len(solutions(run("ik", name, "--pose", *inside.ravel())[1])) == 8
        return
    assert len(sols) >= 1
    # the configuration the paper printed the pose of is among them, to the printing's precision
    wrapped = (sols - np.asarray(q_deg) + 180) % 360 - 180
    assert np.abs(wrapped).max(axis=1).min() < 0.05, out


# -- ikgen fk output pasted into ikgen ik --pose ----------------------------------------------------
@pytest.mark.compiles
@pytest.mark.parametrize("robot, q", [("kingkong", KINGKONG_Q), ("ur5", [10, -60, 90, -120, -90, 30]),
                                      ("puma560", [20, -30, 40, 50, 60, 70])])
@pytest.mark.parametrize("digits", [None, 4])
def test_fk_output_pasted_into_ik_solves_back(robot, q, digits):
    code, printed, err = run("fk", robot, "--q", *q, *([] if digits is None else ["--digits", digits]))
    assert code == 0 and err == ""
    code, out, err = run("ik", robot, "--pose", *printed.split())
    assert_clean(code, err, codes=(0,))
    typed = np.array(printed.split(), dtype=float).reshape(4, 4)
    assert (NOTE in err) == (rotation_error(typed) > ORTHO_TOL)
    if digits is None:
        assert err == ""
    elif robot == "kingkong":
        assert NOTE in err  # Equation 48 as the paper prints it: 5.5e-05 from orthonormal
    wrapped = np.abs((solutions(out) - np.asarray(q) + 180) % 360 - 180).max(axis=1)
    if digits is None:  # the same pose bit for bit: the configuration as ik prints it, to 4 decimals
        assert wrapped.min() <= 1e-4, out
    else:
        assert wrapped.min() < 0.02, out


def test_fk_prints_full_precision_and_rounds_with_digits():
    q = np.radians(KINGKONG_Q)
    code, out, err = run("fk", "kingkong", "--q", *KINGKONG_Q)
    assert code == 0 and err == ""
    assert np.array_equal(np.array(out.split(), dtype=float).reshape(4, 4), load("kingkong").fk(q))
    for n in (0, 2, 4, 9, 17):
        code, out, err = run("fk", "kingkong", "--q", *KINGKONG_Q, "--digits", n)
        assert code == 0 and err == ""
        assert all(len(v.partition(".")[2]) == n for v in out.split())
        np.testing.assert_allclose(np.array(out.split(), dtype=float).reshape(4, 4), load("kingkong").fk(q),
                                   atol=0.5 * 10.0 ** -n + 1e-16)
    for n in (-1, 18, 10**9):
        code, out, err = run("fk", "kingkong", "--q", *KINGKONG_Q, "--digits", n)
        assert code == 2 and out == "" and "--digits must be a whole number from 0 to 17" in err
    code, out, err = run("fk", "kingkong", "--q", *KINGKONG_Q, "--digits", "4.5")
    assert code == 2 and "invalid int value" in err


def test_negative_numbers_in_any_notation_are_values():
    code, out, err = run("fk", "ur5", "--q", "-1e-5", "-.5", "-1E+1", "-0", "-2_0", "0")
    assert code == 0 and err == ""
    code, out, err = run("fk", "ur5", "--q", "-inf", "0", "0", "0", "0", "0")
    assert code == 2 and "finite" in err


def test_joint_values_whose_pose_overflows_are_an_error(tmp_path):
    path = tmp_path / "slides.toml"
    path.write_text('name = "slides"\nconvention = "standard"\nlength_unit = "m"\nangle_unit = "deg"\n'
                    + '[[joints]]\ntype = "prismatic"\nd = 0\na = 0\nalpha = 0\n' * 2, encoding="utf-8")
    code, out, err = run("fk", path, "--q", "1e308", "-1e308")
    assert code == 0 and err == "" and out.split()[11] == "0"
    for command in ("fk", "ik"):  # ik: before any solver is built
        code, out, err = run(command, path, "--q", "1.7e308", "1.7e308")
        assert_clean(code, err)
        assert code == 2 and "the pose of the --q values is not finite" in err


# -- no traceback for any number typed -------------------------------------------------------------
FLOATS = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-10, 10),
    st.sampled_from([0.0, -0.0, 1.0, -1.0, 0.5, 1e308, -1e308, 5e-324, 1e-300, 1e300, 1e-9, 1e9]),
)
ODD = st.sampled_from(["1e", "0x10", "--", "-", "", " ", "nan", "-nan", "inf", "-inf", "+inf", "1e999", "-1e999",
                       "1_000", "0.5.", "abc", "1,2", "−1", "1e-5", "-1e-5", "-.5", "--q", "--rad", "٣"])
TOKEN = st.one_of(FLOATS.map(repr), st.integers(-10**30, 10**30).map(str), ODD)
SETTINGS = settings(max_examples=200, derandomize=True, deadline=None, database=None,
                    suppress_health_check=[HealthCheck.too_slow])


@st.composite
def typed_poses(draw) -> list[str]:
    """What a --pose may be given: a rotation printed to some decimals or disturbed by some amount
    (valid or not), with 12 or 16 numbers, or anything at all."""
    kind = draw(st.sampled_from(["printed", "disturbed", "arbitrary"]))
    if kind == "arbitrary":
        return draw(st.lists(TOKEN, min_size=0, max_size=20))
    angles = draw(st.tuples(*[st.floats(-4, 4)] * 3))
    pose = np.eye(4)
    pose[:3, :3] = _rotation(*angles)
    pose[:3, 3] = draw(st.tuples(*[FLOATS.filter(np.isfinite)] * 3))
    if kind == "printed":
        pose[:3, :3] = np.round(pose[:3, :3], draw(st.integers(0, 17)))
    else:
        scale = 10.0 ** draw(st.integers(-12, 1))
        pose[:3, :3] += scale * np.array(draw(st.lists(st.floats(-1, 1), min_size=9, max_size=9))).reshape(3, 3)
    if draw(st.booleans()):
        pose[:3, 2] *= -1  # a reflection
    values = [repr(float(v)) for v in pose.ravel()]
    return values[:draw(st.sampled_from([12, 16, 16, 15, 13]))]


@SETTINGS
@given(typed_poses())
def test_ik_pose_never_a_traceback(values):
    code, out, err = run("ik", "table9", "--pose", *values)
    assert_clean(code, err)
    assert code != 0  # table9 has no closed form: the checks pass (3) or refuse the pose (2)
    try:
        v = np.array([float(x) for x in values])
        expect = len(v) in (12, 16)
        if expect:
            nearest_pose(np.vstack([v.reshape(-1, 4), [0, 0, 0, 1]])[:4])
    except ValueError:
        expect = False
    # argparse takes some tokens ('--q', '-', a lone '--') for flags: no exact oracle for those
    if all(x and not x.startswith("--") and x != "-" for x in values):
        assert (code == 3) == expect, (values, err)


@SETTINGS
@given(st.sampled_from(["ur5", "stanford", "gantry3", "scara_ls6", "table7"]), st.lists(TOKEN, max_size=9),
       st.booleans(), st.one_of(st.none(), st.integers(-3, 25), ODD))
def test_fk_never_a_traceback(robot, q, rad, digits):
    argv = ["fk", robot, "--q", *q, *(["--rad"] if rad else []), *([] if digits is None else ["--digits", digits])]
    code, out, err = run(*argv)
    assert_clean(code, err, codes=(0, 2))
    if code == 0:
        assert len(out.splitlines()) == 4 and "nan" not in out and "inf" not in out


@SETTINGS
@given(st.lists(TOKEN, max_size=6), st.booleans())
def test_ik_q_never_a_traceback(q, rad):
    code, out, err = run("ik", "table9", "--q", *q, *(["--rad"] if rad else []))
    assert_clean(code, err, codes=(2, 3))


@SETTINGS
@given(TOKEN, TOKEN)
def test_classify_tolerances_never_a_traceback(angle_tol, length_tol):
    code, out, err = run("classify", "ur5", "--angle-tol", angle_tol, "--length-tol", length_tol)
    assert_clean(code, err)


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("typed")
    (d / "line.toml").write_text('type = "line"\nend = [0.1, 0, -0.05]\n', encoding="utf-8")
    (d / "ur5.urdf").write_text(urdf_text("ur5", ur5_joints()), encoding="utf-8")
    return d


@SETTINGS
@given(st.fixed_dictionaries({f: st.one_of(TOKEN, FLOATS.filter(lambda x: x > 0).map(repr))
                              for f in ("--vmax", "--amax", "--jmax", "--n", "--dt", "--max-jump")}),
       st.one_of(st.lists(TOKEN, max_size=5), st.lists(st.floats(-200, 200).map(repr), min_size=4, max_size=4)),
       st.booleans(), st.sampled_from(["s15", "s7"]))
def test_track_numbers_never_a_traceback(files, flags, start_q, rad, law):
    argv = ["track", "table9", "--path", files / "line.toml", "--out", files / "out.csv", "--law", law,
            "--start-q", *start_q, *(["--rad"] if rad else [])]
    for flag, value in flags.items():
        argv += [flag, value]
    code, out, err = run(*argv)
    assert_clean(code, err, codes=(2, 3))
    assert not (files / "out.csv").exists()


@settings(max_examples=40, derandomize=True, deadline=None, database=None)
@given(TOKEN)
def test_dh_parallel_tol_never_a_traceback(files, tol):
    code, out, err = run("dh", files / "ur5.urdf", "--base", "base_link", "--tip", "tool0", "--parallel-tol", tol)
    assert_clean(code, err, codes=(0, 2))


@pytest.mark.compiles
@pytest.mark.parametrize("backend", ["c", "numba"])
@pytest.mark.parametrize("name", ["ur5", "stanford", "gantry3", "bot2", "puma560"])
def test_absurdly_far_poses_have_no_solution_and_no_nan(name, backend):
    """Finite poses far beyond any reach (up to the largest double) are out of reach: no
    solution, never a NaN or a wrong one, from every entry point."""
    robot = ikgen.load(name)
    solver = ikgen.compile(robot, backend)
    far = ikgen.runtime.tolerances.far(robot)
    for x in (far * 1.001, 1e20, 1e154, 1e300, 1.7e308, -1.7e308):
        for axis in range(3):
            pose = np.eye(4)
            pose[axis, 3] = x
            assert len(solver.ik(pose)) == 0, (x, axis)
            assert len(solver.ik_limited(pose)) == 0
            sols, counts = solver.ik_batch(pose[None])
            assert counts.tolist() == [0]
    if not any(j.prismatic for j in robot.joints):  # twice the reach: computed, and out of reach
        pose = np.eye(4)
        pose[0, 3] = far * 0.999
        assert len(solver.ik(pose)) == 0


@pytest.mark.compiles
def test_a_robot_of_no_length_compiles_and_solves_its_own_poses():
    """A single joint turning at the origin has reach 0: its solver still has a finite
    out-of-reach bound, solves the rotations it can make and nothing else."""
    robot = ikgen.Robot("spin", [ikgen.Joint(d=0.0, a=0.0, alpha=0.0)])
    assert ikgen.runtime.tolerances.far(robot) == 2.0
    solver = ikgen.compile(robot, "c")
    for q in np.random.default_rng(7).uniform(-np.pi, np.pi, 20):
        sols = solver.ik(robot.fk(np.array([q])))
        assert len(sols) == 1 and abs(np.angle(np.exp(1j * (sols[0, 0] - q)))) < 1e-12
    assert len(solver.ik(ikgen.transform([0.1, 0.0, 0.0], [0.0, 0.0, 0.0]))) == 0
