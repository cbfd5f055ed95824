"""Robots whose exact kinematics differ from their DH table: a calibration, a rounded table or a
URDF's own origins and axes. The plan is made on the nominal structure; every answer must be
exact on the exact kinematics.

The oracle: the calibrated table's FK computed from the calibrated rows themselves (a plain DH
robot, ``Robot.fk``'s DH path), or the URDF's FK computed by the tests' own reader
(tests/test_urdf.py's ``ref_fk``), never the generated code.
"""

from __future__ import annotations

import json
import math
import shutil
import subprocess

import numpy as np
import pytest

import ikgen
from ikgen import Calibration, Joint, NoClosedForm, RobotError, Tolerance, classify, load
from ikgen.method.deviation import LIMIT, deviation
from ikgen.method.plan import Plan
from ikgen.robot import robotfile, urdf

from _oracle import closed_form_builtins, sigma_min
from _urdf import ur5_joints, write

# every solution within this of the target on the exact kinematics (m times max(1, size); rad)
RESIDUAL = 2e-12
SAME = 1e-9  # rad: the configuration is among the solutions
AWAY = 1e-2  # the exact Jacobian's smallest singular value over the size: away from singular ones


def calibrated(robot: ikgen.Robot, level: float, seed: int) -> ikgen.Robot:
    """robot with deltas uniform in ±level (rad on theta and alpha, m on d and a)."""
    rng = np.random.default_rng(seed)
    n = robot.dof
    return robot.replace(calibration=Calibration(n, **{f: rng.uniform(-level, level, n) for f in Calibration.FIELDS}))


def table_of(robot: ikgen.Robot) -> ikgen.Robot:
    """The calibrated rows as a plain DH robot: the oracle's FK."""
    c = robot.calibration
    rows = [Joint(j.d + c.delta_d[k], j.a + c.delta_a[k], j.alpha + c.delta_alpha[k], j.offset + c.delta_theta[k],
                  j.type, j.limits) for k, j in enumerate(robot.joints)]
    return robot.nominal.replace(joints=rows)


def wrapped_gap(robot: ikgen.Robot, sols: np.ndarray, q: np.ndarray) -> np.ndarray:
    """The largest joint distance of each solution from q (revolute joints wrapped)."""
    d = np.abs(sols - q)
    turning = np.array([not j.prismatic for j in robot.joints])
    d[:, turning] = np.abs((sols[:, turning] - q[turning] + math.pi) % (2 * math.pi) - math.pi)
    return d.max(axis=1)


def pose_error(a: np.ndarray, b: np.ndarray) -> tuple[float, float]:
    s = a[:3, :3] @ b[:3, :3].T
    rot = 0.5 * float(np.linalg.norm([s[2, 1] - s[1, 2], s[0, 2] - s[2, 0], s[1, 0] - s[0, 1]]))
    return float(np.linalg.norm(a[:3, 3] - b[:3, 3])), rot


def configurations(robot: ikgen.Robot, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo = [j.limits[0] if j.limits else -math.pi for j in robot.joints]
    hi = [j.limits[1] if j.limits else math.pi for j in robot.joints]
    return rng.uniform(lo, hi, (n, robot.dof))


# -- the model ---------------------------------------------------------------------------------
UR5_TEXT = """name = "my_ur5"
convention = "standard"
length_unit = "mm"
angle_unit = "deg"
[[joints]]
d = 89.159
a = 0
alpha = 90
[[joints]]
d = 0
a = -425
alpha = 0
[[joints]]
d = 0
a = -392.25
alpha = 0
[[joints]]
d = 109.15
a = 0
alpha = 90
[[joints]]
d = 94.65
a = 0
alpha = -90
[[joints]]
d = 82.3
a = 0
alpha = 0
[calibration]
delta_theta = [0.01, -0.02, 0, 0, 0.005, 0]
delta_a = [0, 0.4, -0.25, 0, 0, 0]
delta_alpha = [-0.006, 0.011, 0, 0.017, -0.011, 0]
"""


def test_a_calibration_in_the_robot_file(tmp_path):
    p = tmp_path / "my_ur5.toml"
    p.write_text(UR5_TEXT)
    r = load(p)
    ur5 = load("ur5")
    # the nominal table, in metres and radians
    assert [(j.d, j.a, j.alpha) for j in r.joints] == [(j.d, j.a, j.alpha) for j in ur5.joints]
    c = r.calibration
    assert c.delta_a == (0.0, 0.0004, -0.00025, 0.0, 0.0, 0.0)  # mm to metres
    assert c.delta_theta[1] == pytest.approx(math.radians(-0.02)) and c.delta_d == (0.0,) * 6  # left out: zeros
    q = configurations(r, 50, 1)
    assert np.abs(r.fk(q) - table_of(r).fk(q)).max() < 1e-15  # fk is the calibrated one
    assert np.abs(r.nominal.fk(q) - ur5.fk(q)).max() < 1e-15
    assert 1e-4 < np.abs(r.fk(q) - ur5.fk(q)).max() < 1e-2
    back = robotfile.from_dict(robotfile.parse(robotfile.to_toml(r).encode(), "x", "toml"), "x")
    assert back.calibration == c and back.joints == r.joints


@pytest.mark.parametrize("table, message", [
    ("delta_d = [1, 2]", "field 'delta_d': must be an array of 6 numbers, got 2 values"),
    ("delta_x = [0, 0, 0, 0, 0, 0]", "field 'delta_x': unknown field; did you mean 'delta_d'?"),
    ("delta_a = [0, 0, 0, 0, 0, \"x\"]", "delta_a"),
])
def test_a_bad_calibration_names_the_file_and_the_field(tmp_path, table, message):
    p = tmp_path / "bad.toml"
    p.write_text(UR5_TEXT.split("[calibration]")[0] + "[calibration]\n" + table + "\n")
    with pytest.raises(RobotError) as e:
        load(p)
    assert str(p) in str(e.value) and "[calibration]" in str(e.value) and message in str(e.value)


def test_calibration_and_exact_frames_are_checked():
    ur5 = load("ur5")
    with pytest.raises(RobotError, match="6 numbers"):
        Calibration(6, delta_a=[0.0] * 5)
    with pytest.raises(RobotError, match="unknown calibration field"):
        Calibration(6, delta_b=[0.0] * 6)
    with pytest.raises(RobotError, match="not both"):
        ur5.replace(calibration=Calibration(6, delta_a=[1e-4] * 6), exact=ur5.frames())
    with pytest.raises(RobotError, match="7 fixed transforms"):
        ur5.replace(exact=ur5.frames()[:-1])
    # a zero calibration is none; frames of the table itself give the table's FK
    assert ur5.replace(calibration=Calibration(6)).calibration is None
    q = configurations(ur5, 20, 2)
    assert np.abs(ur5.replace(exact=ur5.frames()).fk(q) - ur5.fk(q)).max() < 1e-15


# -- the classifier ----------------------------------------------------------------------------
def test_classify_reports_the_deviation_as_geometry():
    ur5 = load("ur5")
    assert classify(ur5).deviation is None  # exactly structured
    real = calibrated(ur5, 1e-3, 3)
    plan = classify(real)
    assert plan.refined and plan.steps == classify(ur5).steps  # planned on the nominal structure
    dev = plan.deviation
    q = ikgen.method.deviation.sample(real)
    a, b = real.fk(q), ur5.fk(q)
    assert dev.position == pytest.approx(np.linalg.norm(a[:, :3, 3] - b[:, :3, 3], axis=1).max())
    assert 1e-4 < dev.position < 1e-2 and 1e-4 < dev.rotation < 1e-2
    text = plan.describe().splitlines()[-1]
    assert text.startswith(f"the exact kinematics are within {dev.position:.2g} m and {dev.rotation:.2g} rad")
    assert "refined on them" in text
    d = json.loads(json.dumps(plan.to_dict()))
    assert d["exact_model"]["refined"] is True
    assert Plan.from_dict(d).deviation == dev


def test_a_rounded_table_is_planned_on_its_ideal_values():
    """pi/2 written as 1.5708 and a length of 3e-7 m: within the default tolerances, refined."""
    ur5 = load("ur5")
    rows = [Joint(j.d, j.a if k != 4 else 3e-7, 1.5708 * round(j.alpha / (math.pi / 2)), j.offset, j.type, j.limits)
            for k, j in enumerate(ur5.joints)]
    plan = classify(ur5.replace(joints=rows))
    assert plan.refined and plan.steps == classify(ur5).steps
    assert 1e-7 < plan.deviation.position < 1e-4
    with pytest.raises(NoClosedForm):
        classify(ur5.replace(joints=rows), Tolerance(angle=1e-6))


def test_exact_kinematics_too_far_from_the_table_are_refused():
    ur5 = load("ur5")
    # two consecutive axes 2 mm farther apart than the table says: beyond the length tolerance
    apart = ur5.replace(calibration=Calibration(6, delta_a=[0, 2e-3, 0, 0, 0, 0]))
    with pytest.raises(NoClosedForm) as e:
        classify(apart)
    assert "their distance by 0.002 m" in e.value.reason and "--length-tol" in e.value.reason
    assert classify(apart, Tolerance(length=3e-3)).refined
    # every pair of axes as the table says, but the wrist 0.2 m along axis 5: too far to refine
    far = ur5.replace(calibration=Calibration(6, delta_d=[0, 0, 0, 0, 0.2, 0]))
    dev = deviation(far)
    assert dev.axis_angle < 1e-12 and dev.axis_distance < 1e-12 and dev.too_far
    with pytest.raises(NoClosedForm) as e:
        classify(far)
    assert "exact kinematics are" in e.value.reason and f"{LIMIT:g} rad" in e.value.reason


# -- the generated solvers ---------------------------------------------------------------------
@pytest.mark.compiles
@pytest.mark.parametrize("level", [1e-6, 1e-3])
def test_calibrated_builtins_are_solved_exactly(level):
    """Every closed-form built-in with a random calibration: every solution exact on the calibrated
    table, every configuration recovered away from singular ones."""
    for k, name in enumerate(closed_form_builtins()):
        r = load(name)
        real = calibrated(r, level, 10 + k)
        oracle = table_of(real)
        solver = ikgen.compile(real, "c")
        q = configurations(r, 150, k)
        poses = oracle.fk(q)
        sols, counts = solver.ik_batch(poses)
        for i in range(len(q)):
            s = sols[i, :counts[i]]
            for x in s:
                pos, rot = pose_error(oracle.fk(x), poses[i])
                assert pos <= RESIDUAL * max(1.0, r.scale) and rot <= RESIDUAL, (name, level, i, pos, rot)
            found = len(s) and wrapped_gap(r, s, q[i]).min() < SAME
            assert found or sigma_min(oracle, q[i]) < AWAY, (name, level, q[i].tolist(), s.tolist())
            if len(s) > 1:  # each solution once
                assert min(wrapped_gap(r, np.delete(s, j, 0), s[j]).min() for j in range(len(s))) > SAME


@pytest.mark.compiles
def test_limited_nearest_and_fk_work_on_the_refined_solutions():
    r = calibrated(load("ur5"), 1e-3, 7)
    solver = ikgen.compile(r, "c")
    q = np.array([0.4, -1.1, 1.3, -0.7, 1.2, 0.3])
    pose = table_of(r).fk(q)
    assert np.abs(solver.fk(q) - pose).max() < 1e-15  # the generated fk is the exact one
    near = solver.ik_nearest(pose, q + 0.01)
    assert near is not None and np.abs(near - q).max() < SAME
    lim = solver.ik_limited(pose)
    assert len(lim) == len(solver.ik(pose)) and wrapped_gap(r, lim, q).min() < SAME
    far = np.eye(4)
    far[:3, 3] = (3.0, 0.0, 0.0)
    assert len(solver.ik(far)) == 0  # out of reach: nothing to refine


@pytest.mark.compiles
def test_numba_and_c_agree_on_a_calibrated_arm():
    r = calibrated(load("kingkong"), 1e-4, 8)
    c, nb = ikgen.compile(r, "c"), ikgen.compile(r, "numba")
    q = configurations(r, 200, 9)
    poses = table_of(r).fk(q)
    a, na = c.ik_batch(poses)
    b, nb_ = nb.ik_batch(poses)
    assert (na == nb_).all()
    for i in range(len(q)):
        # both stop at the first step within 1e-12 of the pose: the same solutions, to that
        for x in b[i, :nb_[i]]:
            assert wrapped_gap(r, a[i, :na[i]], x).min() < 1e-8


@pytest.mark.compiles
@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_a_refined_solver_compiles_under_strict_warnings(tmp_path, compiler):
    from test_solvers import STRICT_CLANG, STRICT_GCC

    cc = shutil.which(compiler)
    if cc is None:
        pytest.skip(f"{compiler} is not installed")
    for name in ("ur5", "stanford", "scara_ls6"):
        r = load(name)
        real = r.replace(calibration=Calibration(r.dof, delta_alpha=[1e-4] * r.dof, delta_a=[2e-4] * r.dof))
        ikgen.generate(real, "c", tmp_path / name)
        src = (tmp_path / name / f"{name}_ik.c")
        assert "_refine_" in src.read_text()
        flags = STRICT_GCC if compiler == "gcc" else STRICT_CLANG
        out = subprocess.run([cc, *flags, "-O2", "-c", str(src), "-o", str(tmp_path / f"{name}.o")],
                             capture_output=True, text=True)
        assert out.returncode == 0, out.stderr[-3000:]


# -- a URDF as it is ---------------------------------------------------------------------------
@pytest.mark.compiles
def test_a_perturbed_urdf_is_solved_on_the_urdf(tmp_path):
    """A UR5 URDF with every joint origin moved by up to 0.5 mm and turned by up to 5e-4 rad: planned
    on the nominal structure, exact on the URDF's own FK."""
    from test_urdf import ref_fk

    rng = np.random.default_rng(11)
    js = ur5_joints()
    for j in js:
        if j.type != "fixed":
            j.xyz = tuple(np.array(j.xyz) + rng.uniform(-5e-4, 5e-4, 3))
            j.rpy = tuple(np.array(j.rpy) + rng.uniform(-5e-4, 5e-4, 3))
    path = write(tmp_path, "ur5_real", js)
    robot = urdf.load(path, "base_link", "tool0")
    assert robot.has_exact
    plan = classify(robot)
    assert plan.refined and plan.max_solutions == 8
    solver = ikgen.compile(robot, "c")
    q = configurations(robot, 100, 12)
    for x in q:
        pose = ref_fk(js, "base_link", "tool0", x)
        assert np.abs(robot.fk(x) - pose).max() < 1e-14
        sols = solver.ik(pose)
        for s in sols:
            pos, rot = pose_error(ref_fk(js, "base_link", "tool0", s), pose)
            assert pos <= RESIDUAL * robot.scale and rot <= RESIDUAL
        assert (len(sols) and wrapped_gap(robot, sols, x).min() < SAME) or sigma_min(robot, x) < AWAY
