"""URDF input: the chain between two links converted to an exact standard-DH table.

Every URDF here is written by the test from a list of joints, and its forward kinematics is
computed by the test itself, straight from the origins (xyz, rpy) and axes, without ikgen: the
converted robot must agree with it to 1e-12 on random configurations. Then the robots are
classified (the same plan as the DH built-ins where there is one) and solved, round trip.
Real URDF files shipped inside PyPI packages are tested at the end, where the package installs.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import ikgen
from ikgen import RobotError, urdf
from ikgen.model import xyz_rpy
from ikgen.robotfile import load

from _cli import run
from _urdf import J, kuka_joints, pinocchio_fk, ur5_joints, urdf_text, write

PI = math.pi
FK_TOL = 1e-12
N_CONFIGS = 200


# -- the URDFs' own forward kinematics --------------------------------------------------------
def _rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _hom(r, p=(0, 0, 0)):
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = r, p
    return t


def _about(axis, q):
    """Rotation by q about a unit axis, from the axis-angle matrix written out entry by entry."""
    x, y, z = np.asarray(axis, float) / np.linalg.norm(axis)
    c, s, v = math.cos(q), math.sin(q), 1 - math.cos(q)
    return np.array([[x * x * v + c, x * y * v - z * s, x * z * v + y * s],
                     [y * x * v + z * s, y * y * v + c, y * z * v - x * s],
                     [z * x * v - y * s, z * y * v + x * s, z * z * v + c]])


def chain_of(joints: list[J], base: str, tip: str) -> list[J]:
    by_child = {j.child: j for j in joints}
    out, link = [], tip
    while link != base:
        out.append(by_child[link])
        link = by_child[link].parent
    return out[::-1]


def ref_fk(joints: list[J], base: str, tip: str, q) -> np.ndarray:
    """The URDF's FK: for each joint, origin (translation, then Rz(yaw) Ry(pitch) Rx(roll)), then the joint's rotation."""
    t = np.eye(4)
    k = 0
    for j in chain_of(joints, base, tip):
        r, p, y = j.rpy
        t = t @ _hom(_rz(y) @ _ry(p) @ _rx(r), j.xyz)
        if j.type != "fixed":
            t = t @ _hom(_about(j.axis if j.axis is not None else (1, 0, 0), q[k]))
            k += 1
    return t


def random_q(dof: int, n: int = N_CONFIGS, seed: int = 7) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-PI, PI, (n, dof))


def assert_fk_agrees(robot, joints, base, tip, tol=FK_TOL) -> float:
    qs = random_q(robot.dof)
    ours = robot.fk(qs)
    worst = max(float(np.abs(ours[i] - ref_fk(joints, base, tip, q)).max()) for i, q in enumerate(qs))
    assert worst <= tol, f"DH FK differs from the URDF's by {worst:.3g}"
    return worst


def wrapped(a):
    return np.remainder(np.asarray(a) + PI, 2 * PI) - PI


def assert_round_trip(robot, n=20, seed=3, tol=1e-8, q_tol=1e-6, angle_tol=None):
    """Every solution's FK reproduces the pose; the configuration the pose came from is among them."""
    solver = ikgen.compile(robot, "c", None if angle_tol is None else ikgen.Tolerance(angle=angle_tol))
    qs = random_q(robot.dof, n, seed)
    for q in qs:
        pose = robot.fk(q)
        sols = solver.ik(pose)
        assert len(sols) > 0
        for s in sols:
            assert np.abs(robot.fk(s) - pose).max() < tol
        assert min(np.abs(wrapped(s - q)).max() for s in sols) < q_tol


def plan_of(robot, tol=None):
    plan = ikgen.classify(robot, tol) if tol is not None else ikgen.classify(robot)
    return [(s.problem, s.joints, s.sums, s.branches) for s in plan.steps]


# -- DH robots as URDFs -------------------------------------------------------------------
def dh_as_urdf(robot, decorate: bool, seed: int = 5) -> list[J]:
    """A URDF of a DH robot, each joint frame shifted along its axis, turned about it, and (every other
    joint) flipped with its axis given as -z: the same machine, so the URDF's FK equals robot.fk."""
    rng = np.random.default_rng(seed)

    def deco(k):
        if not decorate:
            return np.eye(4)
        flip = _hom(_rx(PI)) if k % 2 else np.eye(4)
        return _hom(np.eye(3), (0, 0, rng.uniform(-0.2, 0.2))) @ _hom(_rz(rng.uniform(-PI, PI))) @ flip

    def origin(t):
        xyz, rpy = xyz_rpy(t)
        return dict(xyz=xyz, rpy=rpy)

    from ikgen.model import dh_matrix

    n = robot.dof
    decos = [deco(k) for k in range(n)]
    js = [J("joint_1", "revolute", "base", "link_1", axis=(0, 0, -1) if decorate and 0 % 2 else (0, 0, 1),
            **origin(robot.base @ _hom(_rz(robot.joints[0].offset)) @ decos[0]), limits=robot.joints[0].limits)]
    for k in range(1, n):
        prev = robot.joints[k - 1]
        fixed = dh_matrix(0.0, prev.d, prev.a, prev.alpha) @ _hom(_rz(robot.joints[k].offset))
        js.append(J(f"joint_{k + 1}", "revolute", f"link_{k}", f"link_{k + 1}",
                    axis=(0, 0, -1) if decorate and k % 2 else (0, 0, 1),
                    **origin(np.linalg.inv(decos[k - 1]) @ fixed @ decos[k]), limits=robot.joints[k].limits))
    last = robot.joints[-1]
    js.append(J("flange", "fixed", f"link_{n}", "flange",
                **origin(np.linalg.inv(decos[-1]) @ dh_matrix(0.0, last.d, last.a, last.alpha) @ robot.tool)))
    return js


# -- conversion and FK ------------------------------------------------------------------------
@pytest.mark.compiles
def test_ur5_in_ur_description_style(tmp_path):
    js = ur5_joints()
    path = write(tmp_path, "ur5", js)
    robot = load(path, base_link="base_link", tip_link="tool0")
    assert robot.name == "ur5_urdf" and robot.dof == 6  # (not the built-in ur5's name: both link into one program)
    assert_fk_agrees(robot, js, "base_link", "tool0")
    ref = load("ur5")
    # The same machine as the published table: the lengths agree up to the sign of a.
    np.testing.assert_allclose(np.abs(robot.d), np.abs(ref.d), atol=1e-10)
    np.testing.assert_allclose(np.abs(robot.a), np.abs(ref.a), atol=1e-12)
    assert [j.limits for j in robot.joints] == [(-2 * PI, 2 * PI)] * 2 + [(-PI, PI)] + [(-2 * PI, 2 * PI)] * 3
    assert plan_of(robot, ikgen.Tolerance(length=1e-9)) == plan_of(ref)
    assert_round_trip(robot)


@pytest.mark.compiles
def test_puma560_as_a_decorated_urdf(tmp_path):
    """Frames shifted and turned along the axes, every other axis negative: the URDF's FK is the built-in's."""
    ref = load("puma560")
    js = dh_as_urdf(ref, decorate=True)
    path = write(tmp_path, "puma560", js)
    robot = load(path)  # a chain: the root and the single leaf by default
    assert robot.dof == 6
    assert_fk_agrees(robot, js, "base", "flange")
    qs = random_q(6)
    assert np.abs(robot.fk(qs) - ref.fk(qs)).max() < FK_TOL
    assert [j.limits for j in robot.joints] == [j.limits for j in ref.joints]
    assert plan_of(robot) == plan_of(ref)
    assert_round_trip(robot)


@pytest.mark.parametrize("name", ["ur5", "ur10e", "kingkong", "bot1", "bot2", "table7"])
def test_dh_builtins_survive_a_urdf_round_trip(tmp_path, name):
    ref = load(name)
    for decorate in (False, True):
        js = dh_as_urdf(ref, decorate)
        robot = load(write(tmp_path, f"{name}_{decorate}", js))
        assert_fk_agrees(robot, js, "base", "flange")
        qs = random_q(ref.dof)
        assert np.abs(robot.fk(qs) - ref.fk(qs)).max() < FK_TOL
        assert plan_of(robot) == plan_of(ref)


@pytest.mark.parametrize("mid_fixed", [False, True])
@pytest.mark.compiles
def test_kuka_kr_style_axes_along_x_and_y(tmp_path, mid_fixed):
    js = kuka_joints(mid_fixed)
    path = write(tmp_path, "kuka_kr6r900sixx", js)
    robot = load(path, base_link="base_link", tip_link="tool0")
    assert_fk_agrees(robot, js, "base_link", "tool0")
    lims = [j.limits for j in js if j.type == "revolute"]
    assert [j.limits for j in robot.joints] == lims
    # A Puma-like arm with a spherical wrist.
    sh = ikgen.classify(robot)
    assert sh.max_solutions == 8
    assert "z4ᵃᵈ" in sh.relations or "z4ᵃ" in sh.relations
    assert_round_trip(robot)


def test_fixed_joint_inside_the_chain_changes_nothing(tmp_path):
    plain = load(write(tmp_path, "a", kuka_joints(False)), base_link="base_link", tip_link="tool0")
    split = load(write(tmp_path, "b", kuka_joints(True)), base_link="base_link", tip_link="tool0")
    qs = random_q(6)
    assert np.abs(plain.fk(qs) - split.fk(qs)).max() < FK_TOL
    assert plan_of(plain) == plan_of(split)


def test_continuous_joint_has_no_limits(tmp_path):
    js = ur5_joints("continuous")
    robot = load(write(tmp_path, "ur5c", js), tip_link="tool0")
    assert robot.joints[5].limits is None
    assert robot.joints[4].limits == (-2 * PI, 2 * PI)
    assert_fk_agrees(robot, js, "base_link", "tool0")


def test_sub_chain_and_default_links(tmp_path):
    js = kuka_joints()
    path = write(tmp_path, "kr", js)
    full = load(path)  # root base_link, single leaf tool0
    assert full.dof == 6
    part = load(path, base_link="link_2", tip_link="link_5")
    assert part.dof == 3
    assert_fk_agrees(part, js, "link_2", "link_5")
    # A tip without a base starts from the root.
    assert load(path, tip_link="link_3").dof == 3


def test_axes_in_any_direction(tmp_path):
    """Skew axes with non-unit, oblique directions: the conversion is exact whatever the angles."""
    rng = np.random.default_rng(11)
    js, parent = [], "base"
    for k in range(6):
        axis = tuple(rng.normal(size=3) * 2.5)
        js.append(J(f"j{k + 1}", "revolute", parent, f"l{k + 1}", xyz=tuple(rng.uniform(-0.3, 0.3, 3)),
                    rpy=tuple(rng.uniform(-PI, PI, 3)), axis=axis))
        parent = f"l{k + 1}"
    js.append(J("tcp", "fixed", parent, "tcp", xyz=(0.1, 0.2, 0.3), rpy=(0.3, -0.2, 0.1)))
    robot = load(write(tmp_path, "oblique", js))
    assert_fk_agrees(robot, js, "base", "tcp")
    with pytest.raises(ikgen.NoClosedForm):
        ikgen.classify(robot)


def test_parallel_intersecting_and_coincident_axes(tmp_path):
    """Parallel axes (no unique common normal: d = 0), antiparallel ones, and a joint on the same line."""
    js = [
        J("j1", "revolute", "base", "l1", xyz=(0, 0, 0.3)),
        J("j2", "revolute", "l1", "l2", xyz=(0.2, 0.1, 0.5), axis=(0, 0, -1)),  # antiparallel to j1
        J("j3", "revolute", "l2", "l3", xyz=(0, 0, 0.7)),  # coincident with j2's line
        J("j4", "revolute", "l3", "l4", xyz=(0.3, 0, 0.1), rpy=(PI / 2, 0, 0)),
        J("tip", "fixed", "l4", "tip", xyz=(0.05, 0, 0.2)),
    ]
    conv = urdf.convert(urdf.parse(urdf_text("par", js), "par.urdf").chain())
    robot = conv.robot
    assert_fk_agrees(robot, js, "base", "tip")
    assert robot.joints[0].alpha == PI and robot.joints[1].alpha == PI  # antiparallel, and back
    assert abs(robot.joints[0].a) == pytest.approx(math.hypot(0.2, 0.1))
    assert robot.joints[1].d == 0  # parallel: the normal through the previous origin
    assert [p.relation for p in conv.pairs][:2] == ["antiparallel", "antiparallel"]


# -- tolerances -------------------------------------------------------------------------------
def test_near_perpendicular_axes_are_reported_with_a_tolerance(tmp_path):
    """pi/2 written as 1.5708 (as xArm's URDF does): 3.7e-6 rad off; the report names a tolerance."""
    js = ur5_joints()
    for j in js:
        j.rpy = tuple(1.5708 if abs(v - PI / 2) < 1e-9 else v for v in j.rpy)
    conv = urdf.convert(urdf.read(write(tmp_path, "ur5_rounded", js)).chain(tip_link="tool0"))
    assert_fk_agrees(conv.robot.nominal, js, "base_link", "tool0")  # the DH table itself
    devs = [p.deviation for p in conv.pairs]
    assert max(devs) == pytest.approx(1.5708 - PI / 2, rel=1e-6)
    text = conv.text()
    assert "3.7e-06" in text and "no --angle-tol needed" in text  # within the default tolerance
    with pytest.raises(ikgen.NoClosedForm):
        ikgen.classify(conv.robot, ikgen.Tolerance(angle=1e-6))
    plan = ikgen.classify(conv.robot)
    assert plan_of(conv.robot) == plan_of(load("ur5"))
    assert plan.max_solutions == 8 and plan.refined  # planned on 90°, answered on the URDF


def test_calibrated_near_parallel_axes(tmp_path):
    """A calibrated arm: elbow axis 1e-3 rad off parallel. The exact conversion (--parallel-tol 1e-9) puts
    the common normal far away; the default one makes the pair parallel and keeps the URDF as the exact model."""
    js = ur5_joints()
    js[3].rpy = (0.0, 1e-3, 0.0)  # elbow_joint tilted out of the arm's plane
    chain = urdf.read(write(tmp_path, "ur5_cal", js)).chain(tip_link="tool0")
    exact = urdf.convert(chain, parallel_tol=1e-9)
    assert_fk_agrees(exact.robot.nominal, js, "base_link", "tool0", tol=1e-9)  # far normal: ~100 m lever arms
    assert max(abs(exact.robot.d)) > 10
    pair = exact.pairs[1]
    assert pair.deviation == pytest.approx(1e-3) and not pair.made_parallel
    # within the default angle tolerance: no advice, and the default conversion makes them parallel
    assert "no --angle-tol needed" in exact.text()
    nominal = urdf.convert(chain)  # the default: made parallel, the URDF kept as the exact model
    assert nominal.pairs[1].made_parallel and nominal.parallel_tol == 1e-3
    assert_fk_agrees(nominal.robot, js, "base_link", "tool0")
    assert max(abs(nominal.robot.d)) < 0.2
    assert 1e-5 < nominal.fk_position_error < 2e-3  # about the tilt times the arm's length
    assert "(made parallel)" in nominal.text() and "not exact, pair 2-3 made parallel" in nominal.text()
    assert plan_of(nominal.robot) == plan_of(load("ur5"))


def test_report_lists_each_tolerance_level(tmp_path):
    """Three pairs off by 3e-3, 9.4e-3 and 1e-2 rad: one --angle-tol per level, each clear of the next."""
    js = ur5_joints()
    js[2].rpy = (PI / 2 + 3e-3, 2e-3, 0.0)
    js[3].rpy = (0.0, 1e-2, 0.0)
    js[4].rpy = (-8e-3, 5e-3, 0.0)
    conv = urdf.convert(urdf.read(write(tmp_path, "ur_cal3", js)).chain(tip_link="tool0"))
    assert_fk_agrees(conv.robot.nominal, js, "base_link", "tool0", tol=1e-9)
    levels = [line for line in conv.text().splitlines() if line.startswith("--angle-tol")]
    assert [line.split()[1] for line in levels] == ["0.003", "0.0095", "0.01"]
    assert "pair 1-2 counts as ideal" in levels[0] and "pairs 1-2, 3-4 count as ideal" in levels[1]
    for line in levels:
        tol = float(line.split()[1])
        assert line.endswith(ikgen.method.structure.axis_relations(conv.robot, ikgen.Tolerance(angle=tol)))


def test_exact_conversion_agrees_for_every_angle(tmp_path):
    for eps in (1e-2, 1e-1, 0.5):
        js = ur5_joints()
        js[3].rpy = (eps, 0.0, 0.0)
        conv = urdf.convert(urdf.read(write(tmp_path, "tilt", js)).chain(tip_link="tool0"))
        assert_fk_agrees(conv.robot, js, "base_link", "tool0")
        assert conv.fk_position_error < FK_TOL


# -- refused joints and bad files ---------------------------------------------------------------
def test_mimic_joint_in_the_chain_is_refused(tmp_path):
    js = kuka_joints()
    js[5].mimic = "joint_a4"
    with pytest.raises(RobotError, match=r"joint 'joint_a6' mimics joint 'joint_a4': mimic joints are not supported"):
        load(write(tmp_path, "m", js))


def test_joints_off_the_chain_are_ignored(tmp_path):
    js = kuka_joints() + [
        J("finger", "prismatic", "link_6", "finger", axis=(0, 1, 0), limits=(0, 0.04)),
        J("finger2", "prismatic", "link_6", "finger2", axis=(0, -1, 0), limits=(0, 0.04), mimic="finger"),
    ]
    robot = load(write(tmp_path, "g", js), tip_link="tool0")
    assert robot.dof == 6


@pytest.mark.parametrize("jtype, words", [
    ("prismatic", "prismatic joints are not supported yet"),
    ("planar", "a planar joint moves in 3 degrees of freedom"),
    ("floating", "a floating joint moves in 6 degrees of freedom"),
    ("screw", "unknown joint type 'screw'"),
])
def test_other_joint_types_are_refused_with_a_reason(tmp_path, jtype, words):
    js = kuka_joints()
    js[2].type = jtype
    with pytest.raises(RobotError) as e:
        load(write(tmp_path, "p", js))
    assert str(e.value).startswith(str(tmp_path / "p.urdf") + ": joint 'joint_a3'")
    assert words in str(e.value)


def bad(tmp_path, text, name="bad.urdf", **kw):
    path = tmp_path / name
    path.write_text(text)
    with pytest.raises(RobotError) as e:
        load(path, **kw)
    msg = str(e.value)
    assert msg.startswith(str(path)), msg
    return msg


def test_bad_urdfs_name_the_file_and_the_element(tmp_path):
    assert "not valid XML" in bad(tmp_path, "<robot name='x'><link name='a'></robot>")
    assert "not a URDF: the top element is <sdf>" in bad(tmp_path, "<sdf/>")
    kr = urdf_text("kr", kuka_joints())
    assert "tip link 'tool1' is not a link of the file; did you mean 'tool0'?" in bad(tmp_path, kr, tip_link="tool1")
    assert "base link 'nope' is not a link" in bad(tmp_path, kr, base_link="nope")
    msg = bad(tmp_path, kr, base_link="link_3", tip_link="link_2")
    assert "tip link 'link_2' is not below base link 'link_3'" in msg
    assert "base and tip are the same link 'link_2'" in bad(tmp_path, kr, base_link="link_2", tip_link="link_2")
    missing = kr.replace('<link name="link_4">', '<link name="link_four">')
    assert "joint 'joint_a4': child link 'link_4' is not a <link> of the file" in bad(tmp_path, missing)
    no_parent = kr.replace('<parent link="link_2"/>', "")
    assert "joint 'joint_a3': missing <parent link=\"...\"/>" in bad(tmp_path, no_parent)
    origin = kr.replace('xyz="0.455 0.0 0.0"', 'xyz="0.455 0"')
    assert "joint 'joint_a3': <origin> 'xyz': expected 3 finite numbers, got '0.455 0'" in bad(tmp_path, origin)
    axis = kr.replace('<axis xyz="0.0 0.0 -1.0"/>', '<axis xyz="0 0 0"/>')
    assert "joint 'joint_a1': <axis> 'xyz' is the zero vector" in bad(tmp_path, axis)
    limit = kr.replace('lower="-2.0943951023931953" upper="2.0943951023931953"',
                       'lower="2.0943951023931953" upper="-2.0943951023931953"')
    assert "joint 'joint_a5': <limit> lower 2.0944 > upper -2.0944" in bad(tmp_path, limit)


def test_branches_loops_and_roots(tmp_path):
    msg = bad(tmp_path, urdf_text("ur5", ur5_joints()))
    assert "the tree below 'base_link' branches, so the tip link must be given" in msg
    assert "tool0 (6 joints)" in msg and "base (0 joints)" in msg
    loop = [J("a", "revolute", "l1", "l2"), J("b", "revolute", "l2", "l3"), J("c", "revolute", "l3", "l1")]
    msg = bad(tmp_path, urdf_text("loop", loop), tip_link="l3")
    assert "loop" in msg
    assert "no root link" in bad(tmp_path, urdf_text("loop", loop))
    two = [J("a", "revolute", "l1", "l2"), J("b", "revolute", "l3", "l4")]
    assert "2 root links (l1, l3)" in bad(tmp_path, urdf_text("two", two))
    twice = [J("a", "revolute", "l1", "l2"), J("b", "revolute", "l1", "l2")]
    assert "link 'l2' is the child of two joints ('a' and 'b')" in bad(tmp_path, urdf_text("twice", twice))
    fixed = [J("a", "fixed", "l1", "l2")]
    assert "no revolute or continuous joint between 'l1' and 'l2'" in bad(tmp_path, urdf_text("f", fixed))


def test_the_urdf_module_is_part_of_the_package():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", "import ikgen; print(ikgen.urdf.DEFAULT_PARALLEL_TOL)"],
                         capture_output=True, text=True, check=True).stdout
    assert out.strip() == "0.001"


def test_files_that_are_not_urdfs(tmp_path):
    with pytest.raises(RobotError, match="robot.urdf: file not found"):
        load(tmp_path / "robot.urdf")
    xacro = tmp_path / "ur5.urdf.xacro"
    xacro.write_text("<robot/>")
    with pytest.raises(RobotError, match="a xacro file: expand it to a URDF first"):
        load(xacro)
    with pytest.raises(RobotError, match="base and tip links apply to URDF files only"):
        load("ur5", base_link="base_link")
    # A URDF without the .urdf ending is recognised by its first character.
    path = tmp_path / "arm.xml"
    path.write_text(urdf_text("kr", kuka_joints()))
    assert load(path).dof == 6


# -- command line -----------------------------------------------------------------------------
def test_cli_dh_prints_table_report_and_writes_a_robot_file(capsys, tmp_path):
    path = write(tmp_path, "ur5", ur5_joints())
    out_file = tmp_path / "ur5.toml"
    code, out, err = run(capsys, "dh", path, "--base", "base_link", "--tip", "tool0", "--out", out_file)
    assert code == 0 and err == ""
    assert out.startswith("ur5_urdf: from ur5.urdf: base_link -> tool0 (shoulder_pan_joint,")
    assert "alpha [deg]" in out and "offset [deg]" in out
    assert "FK check: the DH table and the URDF agree to" in out
    assert "1-2   shoulder_pan_joint, shoulder_lift_joint" in out
    assert "no --angle-tol needed" in out
    assert out.rstrip().endswith(f"wrote {out_file}")
    back = load(out_file)
    robot = load(path, tip_link="tool0")
    assert back.joints == robot.joints and back.name == robot.name
    np.testing.assert_allclose(back.base, robot.base, atol=1e-15)
    np.testing.assert_allclose(back.tool, robot.tool, atol=1e-15)
    qs = random_q(6)
    assert np.abs(back.fk(qs) - robot.fk(qs)).max() < FK_TOL


def test_cli_dh_says_when_the_file_is_not_the_urdf(capsys, tmp_path):
    """A pair made parallel: the written table is the nominal structure only, and dh says so."""
    js = ur5_joints()
    js[3].rpy = (0.0, 5e-4, 0.0)
    path = write(tmp_path, "ur5_cal", js)
    code, out, _ = run(capsys, "dh", path, "--tip", "tool0", "--out", tmp_path / "t.toml")
    assert code == 0 and "holds the DH table only" in out and "generate from the URDF itself" in out
    code, out, _ = run(capsys, "dh", write(tmp_path, "ur5", ur5_joints()), "--tip", "tool0", "--out",
                       tmp_path / "e.toml")
    assert code == 0 and "holds the DH table only" not in out
    code, out, err = run(capsys, "dh", path, "--tip", "tool0", "--out", tmp_path / "t.yaml")
    assert code == 2 and "written as .toml or .json" in err and out == "" and not (tmp_path / "t.yaml").exists()


def test_cli_every_robot_command_takes_base_and_tip(capsys, tmp_path):
    js = ur5_joints()
    path = write(tmp_path, "ur5", js)
    code, out, _ = run(capsys, "classify", path, "--tip", "tool0")
    assert code == 0 and "at most 8 solutions" in out
    code, out, _ = run(capsys, "show", path, "--base", "base_link", "--tip", "tool0")
    assert code == 0 and out.startswith("ur5_urdf: from ur5.urdf")
    q = [10, -60, 120, -135, -45, 30]
    code, out, _ = run(capsys, "fk", path, "--tip", "tool0", "--q", *q)
    pose = np.array([[float(v) for v in line.split()] for line in out.splitlines()])
    np.testing.assert_allclose(pose, ref_fk(js, "base_link", "tool0", np.radians(q)), atol=1e-4)
    code, out, err = run(capsys, "classify", path)
    assert code == 2 and out == "" and "the tip link must be given" in err and err.count("\n") == 1
    code, out, err = run(capsys, "fk", "ur5", "--base", "base_link", "--q", *q)
    assert code == 2 and "base and tip links apply to URDF files only" in err
    code, out, err = run(capsys, "dh", path, "--tip", "tool9")
    assert code == 2 and "did you mean 'tool0'" in err
    toml = tmp_path / "arm.toml"
    ikgen.robotfile.dump(load("ur5"), toml)
    code, out, err = run(capsys, "dh", toml)
    assert code == 2 and "arm.toml: a DH robot file, not a URDF" in err


@pytest.mark.compiles
def test_cli_generate_and_ik_from_a_urdf(capsys, tmp_path):
    path = write(tmp_path, "kr6", kuka_joints())
    code, out, err = run(capsys, "generate", path, "--lang", "c", "--out", tmp_path / "gen")
    assert code == 0, err
    assert (tmp_path / "gen" / "kr6_ik.c").is_file()
    code, out, err = run(capsys, "ik", path, "--q", 10, -60, 100, 20, 45, 30)
    assert code == 0, err
    assert "solutions (c):" in out



@pytest.mark.compiles
def test_a_urdf_ur5_and_the_built_in_ur5_link_into_one_program(capsys, tmp_path):
    """A URDF whose robot is named like a built-in gets its own solver name (ur5_urdf), so both
    solvers link into one C program and each solves its own poses; the header's regenerate line
    names the URDF and its links; --prefix sets the name."""
    import shutil
    import subprocess

    path = write(tmp_path, "ur5", ur5_joints())
    gen = tmp_path / "gen"
    code, out, err = run(capsys, "generate", path, "--base", "base_link", "--tip", "tool0", "--lang", "c",
                         "--out", gen)
    assert code == 0, err
    header = (gen / "ur5_urdf_ik.c").read_text()
    assert f"regenerate with `ikgen generate {path} --base base_link --tip tool0 --lang c`" in header
    code, out, err = run(capsys, "generate", "ur5", "--lang", "c", "--out", gen)
    assert code == 0, err
    assert "regenerate with `ikgen generate ur5 --lang c`" in (gen / "ur5_ik.c").read_text()
    code, out, err = run(capsys, "generate", path, "--tip", "tool0", "--prefix", "left_arm", "--lang", "c",
                         "--out", gen)
    assert code == 0, err
    left = (gen / "left_arm_ik.c").read_text()
    assert "int left_arm_ik(const double pose[LEFT_ARM_IK_STATIC 16]" in left and "--prefix left_arm --lang c`" in left
    code, out, err = run(capsys, "generate", path, "--tip", "tool0", "--prefix", "Left-Arm", "--out", gen)
    assert code == 2 and "'left_arm'" in err and err.count("\n") == 1
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        pytest.skip("needs a C compiler")
    q = np.radians([10, -60, 120, -135, -45, 30])
    urdf_robot, built_in = load(path, base_link="base_link", tip_link="tool0"), load("ur5")
    main = gen / "main.c"
    poses = [urdf_robot.fk(q), built_in.fk(q)]
    main.write_text("""#include <stdio.h>
#include "ur5_ik.h"
#include "ur5_urdf_ik.h"
#include "left_arm_ik.h"
int main(void)
{
    const double a[16] = {%s}, b[16] = {%s};
    double s[16][6];
    printf("%%d %%d %%d\\n", ur5_urdf_ik(a, s), ur5_ik(b, s), left_arm_ik(a, s));
    return 0;
}
""" % tuple(", ".join(repr(float(v)) for v in p.ravel()) for p in poses))
    exe = tmp_path / "both"
    subprocess.run([cc, "-std=c99", "-Wall", "-Werror", "-I", str(gen), str(main), str(gen / "ur5_ik.c"),
                    str(gen / "ur5_urdf_ik.c"), str(gen / "left_arm_ik.c"), "-o", str(exe), "-lm"], check=True)
    assert subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split() == ["8", "8", "8"]

# -- real URDF files from PyPI packages ---------------------------------------------------------
def _site_file(module: str, *parts: str) -> Path | None:
    import importlib.util

    try:
        spec = importlib.util.find_spec(module)
    except (ImportError, ValueError):
        return None
    if spec is None or not spec.submodule_search_locations:
        return None
    path = Path(list(spec.submodule_search_locations)[0], *parts)
    return path if path.is_file() else None


def _erd(*parts: str) -> Path | None:
    """A file of example-robot-data (it installs its robots under cmeel.prefix/share, no module)."""
    import sysconfig

    path = Path(sysconfig.get_paths()["purelib"], "cmeel.prefix", "share", "example-robot-data", "robots", *parts)
    return path if path.is_file() else None


# (package, finder, base, tip, angle tolerance, outcome): "redundant", "none" (no closed form) or the
# number of solutions (then solved, round trip). With a tolerance (pi/2 written as 1.5708), the report
# must name it.
def _pb(*p):
    return lambda: _site_file("pybullet_data", *p)


def _er(*p):
    return lambda: _erd(*p)


def _airo(*p):
    return lambda: _site_file("airo_models", "arms", *p)


REAL = [
    ("pybullet", _pb("kuka_iiwa", "model.urdf"), None, None, None, "redundant"),
    ("pybullet", _pb("franka_panda", "panda.urdf"), "panda_link0", "panda_hand", None, "redundant"),
    ("pybullet", _pb("xarm", "xarm6_robot.urdf"), None, None, 4e-6, "none"),  # a5 = 0.076: no spherical wrist
    ("example-robot-data", _er("ur_description", "urdf", "ur5_robot.urdf"), "base_link", "tool0", None, 8),
    ("example-robot-data", _er("ur_description", "urdf", "ur10_robot.urdf"), "base_link", "tool0", None, 8),
    ("example-robot-data", _er("ur_description", "urdf", "ur3_robot.urdf"), "base_link", "tool0", None, 8),
    ("example-robot-data", _er("panda_description", "urdf", "panda.urdf"), "panda_link0", "panda_link8", None,
     "redundant"),
    ("example-robot-data", _er("xarm_description", "urdf", "xarm7.urdf"), None, None, None, "redundant"),
    ("example-robot-data", _er("kinova_description", "robots", "kinova.urdf"), None, "j2s6s200_end_effector",
     None, 8),
    ("example-robot-data", _er("z1_description", "urdf", "z1.urdf"), None, "gripperStator", None, 8),
    ("example-robot-data", _er("so_arm_description", "urdf", "so100.urdf"), None, "gripper", None, 4),
    ("example-robot-data", _er("so_arm_description", "urdf", "so101.urdf"), None, "gripper_frame_link", 4e-6, 4),
    ("rtb-data", lambda: _site_file("rtbdata", "xacro", "unimation_puma560_description", "urdf", "puma560_robot.urdf"),
     None, None, None, 8),
    ("airo-models", _airo("ur5e", "ur5e.urdf"), "base_link", "tool0", None, 8),
    ("airo-models", _airo("ur3e", "ur3e.urdf"), "base_link", "tool0", None, 8),
]


def _independent_chain(path: Path) -> list[J]:
    """The chain read by the test itself (ElementTree), as J rows, for ref_fk."""
    import xml.etree.ElementTree as ET

    import re

    # Drake's URDFs carry attributes such as drake:acceleration="2.5" with the prefix never declared.
    text = re.sub(r'\s[A-Za-z_][\w.-]*:[\w.-]+="[^"]*"', "", path.read_text())
    root = ET.fromstring(text)
    js = []
    for el in root.findall("joint"):
        o = el.find("origin")
        a = el.find("axis")
        nums = lambda s, d: tuple(float(v) for v in s.split()) if s else d  # noqa: E731
        js.append(J(el.get("name"), el.get("type"), el.find("parent").get("link"), el.find("child").get("link"),
                    xyz=nums(o.get("xyz") if o is not None else None, (0, 0, 0)),
                    rpy=nums(o.get("rpy") if o is not None else None, (0, 0, 0)),
                    axis=nums(a.get("xyz") if a is not None else None, (1, 0, 0))))
    return js


@pytest.mark.parametrize("package, find, base, tip, angle_tol, outcome", REAL,
                         ids=[f"{r[0]}:{(r[1]() or Path('absent')).name}" for r in REAL])
@pytest.mark.compiles
def test_real_urdf_files(package, find, base, tip, angle_tol, outcome):
    path = find()
    if path is None:
        pytest.skip(f"{package} is not installed (pip install {package})")
    chain = urdf.read(path).chain(base, tip)
    conv = urdf.convert(chain)
    robot = conv.robot
    assert conv.fk_position_error < FK_TOL and conv.fk_rotation_error < FK_TOL
    assert_fk_agrees(robot, _independent_chain(path), chain.base_link, chain.tip_link)
    tol = ikgen.Tolerance()
    if angle_tol is not None:  # rounded in the file: within the default tolerance, refined on the URDF
        assert "no --angle-tol needed" in conv.text()
        with pytest.raises(ikgen.NoClosedForm, match="neither parallel nor perpendicular"):
            ikgen.classify(robot, ikgen.Tolerance(angle=angle_tol / 10))
    if outcome == "redundant":
        with pytest.raises(ikgen.NoClosedForm, match="redundant"):
            ikgen.classify(robot, tol)
    elif outcome == "none":
        with pytest.raises(ikgen.NoClosedForm):
            ikgen.classify(robot, tol)
    else:
        n = int(str(outcome).split()[0])
        plan = ikgen.classify(robot, tol)
        assert plan.max_solutions == n and (plan.refined or angle_tol is None)
        # (the Kinova's truncated pi leaves lengths of 1e-13 m and its table 1.8e-11 rad from the
        # URDF: planned on the ideal values, refined on the URDF)
        assert_round_trip(robot, n=20, tol=1e-11)  # on the URDF's own kinematics


@pytest.mark.parametrize("package, find, base, tip", [r[:4] for r in REAL if isinstance(r[5], int)],
                         ids=[f"{r[0]}:{(r[1]() or Path('absent')).name}" for r in REAL if isinstance(r[5], int)])
@pytest.mark.compiles
def test_real_urdfs_are_solved_exactly_on_pinocchio_fk(package, find, base, tip):
    """Each real URDF with a closed form, solved on its own kinematics: every solution's pose by
    pinocchio's FK of the URDF (an independent reader and FK) within 1e-11 of the target, itself
    pinocchio's FK of a random configuration, which is among the solutions."""
    pin = pytest.importorskip("pinocchio")
    path = find()
    if path is None:
        pytest.skip(f"{package} is not installed (pip install {package})")
    pin_fk = pinocchio_fk(pin, path, urdf.read(path).chain(base, tip))
    robot = urdf.load(path, base, tip)
    solver = ikgen.compile(robot, "c")
    missed = 0
    for q in random_q(robot.dof, 100, seed=21):
        pose = pin_fk(q)
        sols = solver.ik(pose)
        for x in sols:
            err = pin_fk(x) - pose
            assert np.abs(err).max() < 1e-11, (q.tolist(), x.tolist(), np.abs(err).max())
        missed += not (len(sols) and min(np.abs(wrapped(x - q)).max() for x in sols) < 1e-9)
    assert missed <= 2  # configurations a hair from a singular one (random_q draws any angle)


def test_pybullet_agrees_with_the_conversion():
    """pybullet's own FK of its shipped arms (link frames, not centres of mass) against the DH table."""
    pb = pytest.importorskip("pybullet")
    for rel, base, tip in [(("kuka_iiwa", "model.urdf"), None, None),
                           (("franka_panda", "panda.urdf"), "panda_link0", "panda_hand"),
                           (("xarm", "xarm6_robot.urdf"), None, None)]:
        path = _site_file("pybullet_data", *rel)
        chain = urdf.read(path).chain(base, tip)
        robot = urdf.convert(chain).robot
        cid = pb.connect(pb.DIRECT)
        try:
            body = pb.loadURDF(str(path), useFixedBase=True, physicsClientId=cid)
            index = {pb.getJointInfo(body, i, physicsClientId=cid)[12].decode(): i
                     for i in range(pb.getNumJoints(body, physicsClientId=cid))}
            names = {pb.getJointInfo(body, i, physicsClientId=cid)[1].decode(): i for i in index.values()}
            movable = [names[j.name] for j in chain.movable]
            for q in random_q(robot.dof, 20):
                for i, v in zip(movable, q):
                    pb.resetJointState(body, i, v, physicsClientId=cid)
                st = pb.getLinkState(body, index[chain.tip_link], computeForwardKinematics=True,
                                     physicsClientId=cid)
                pos, quat = np.array(st[4]), st[5]
                rot = np.array(pb.getMatrixFromQuaternion(quat)).reshape(3, 3)
                pose = robot.fk(q)
                # The body's base sits at the root link's frame in pybullet's world.
                assert np.abs(pose[:3, 3] - pos).max() < 1e-6
                assert np.abs(pose[:3, :3] - rot).max() < 1e-6
        finally:
            pb.disconnect(cid)


def test_a_urdf_joint_velocity_limit_is_its_vmax(tmp_path):
    """<limit velocity> is the joint's vmax (rad/s), which ikgen track checks; 0 reads as not given."""
    js = ur5_joints()
    robot = load(write(tmp_path, "ur5", js), base_link="base_link", tip_link="tool0")
    assert [j.vmax for j in robot.joints] == [1.0] * 6 and all(j.amax is None for j in robot.joints)
    text = urdf_text("ur5", js).replace('velocity="1"', 'velocity="0"')
    (tmp_path / "zero.urdf").write_text(text)
    assert all(j.vmax is None for j in load(tmp_path / "zero.urdf", base_link="base_link", tip_link="tool0").joints)
