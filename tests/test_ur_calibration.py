"""Calibrations as UR arms report them: the ROS driver's kinematics YAML, and calibrated tables
whose parallel joints carry large d that cancel.

The oracle is the calibrated DH table itself (a plain DH robot of the calibrated rows, FK by
``Robot.fk``'s DH path), which the YAML segments are written from here by the documented mapping
(segment k = Transx(a_{k-1}) Rotx(alpha_{k-1}) Transz(d_k) Rotz(theta_k)), independently of the
reader.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import ikgen
from ikgen import Calibration, Joint, NoClosedForm, RobotError, load
from ikgen.robot.model import dh_matrix, xyz_rpy

from _cli import run
from _oracle import sigma_min
from test_exact import RESIDUAL, SAME, configurations, wrapped_gap

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "calibration" / "ur5e_calibration.yaml"
UR_FAMILY = ("ur3", "ur5", "ur10", "ur3e", "ur5e", "ur10e", "ur16e")
SEGMENTS = ("shoulder", "upper_arm", "forearm", "wrist_1", "wrist_2", "wrist_3")
AWAY = 1e-2


def rows_of(robot, cal: Calibration) -> list[tuple[float, float, float, float]]:
    """(theta offset, d, a, alpha) of the calibrated rows."""
    return [(j.offset + cal.delta_theta[k], j.d + cal.delta_d[k], j.a + cal.delta_a[k], j.alpha + cal.delta_alpha[k])
            for k, j in enumerate(robot.joints)]


def table(robot, rows) -> ikgen.Robot:
    return robot.replace(joints=[Joint(d, a, al, th, "revolute", j.limits) for (th, d, a, al), j in zip(rows, robot.joints)])


def yaml_text(rows, digest: str = "calib_test") -> str:
    out = ["kinematics:"]
    a0, al0 = 0.0, 0.0
    for name, (th, d, a, al) in zip(SEGMENTS, rows):
        (x, y, z), (r, p, w) = xyz_rpy(dh_matrix(0.0, 0.0, a0, al0) @ dh_matrix(th, d, 0.0, 0.0))
        out += [f"  {name}:"] + [f"    {k}: {v!r}" for k, v in zip(("x", "y", "z", "roll", "pitch", "yaw"), (x, y, z, r, p, w))]
        a0, al0 = a, al
    return "\n".join(out + [f"  hash: {digest}"]) + "\n"


def cancelling(robot, seed: int) -> Calibration:
    """The pattern UR controllers report: d on the parallel joints 2, 3, 4 of ±0.1 ... 0.3 m whose
    sum is within 1 mm of zero, angle deltas up to 1e-3 rad, length deltas up to 1 mm elsewhere."""
    rng = np.random.default_rng(seed)
    big = rng.uniform(0.1, 0.3, 2) * rng.choice([-1.0, 1.0], 2)
    d = np.r_[rng.uniform(-1e-3, 1e-3), big, -big.sum() + rng.uniform(-1e-3, 1e-3), rng.uniform(-1e-3, 1e-3, 2)]
    return Calibration(6, delta_d=d, delta_a=np.r_[rng.uniform(-1e-3, 1e-3, 5), 0], delta_theta=rng.uniform(-1e-3, 1e-3, 6),
                       delta_alpha=np.r_[rng.uniform(-1e-3, 1e-3, 5), 0])


def small(robot, seed: int) -> Calibration:
    """Deltas up to 1e-4 (rad, m). (The file has no place for the last row's a and alpha, 0 on
    every UR arm: the tool flange follows the wrist 3 joint.)"""
    rng = np.random.default_rng(seed)
    last = {"delta_a", "delta_alpha"}
    return Calibration(6, **{f: rng.uniform(-1e-4, 1e-4, 6) * ([1] * 5 + [f not in last]) for f in Calibration.FIELDS})


def test_the_example_file_is_the_calibrated_table():
    ur5e = load("ur5e")
    real = load("ur5e", calibration=EXAMPLE)
    assert real.joints == ur5e.joints and real.has_exact and "calib_example_ur5e" in real.description
    cal = Calibration(6, delta_theta=[1.1e-4, 4.8e-4, -8.7e-4, 3.9e-4, -2.2e-4, 3.1e-4],
                      delta_d=[1.3e-4, 0.2137412, -0.3308861, 0.1171449, 2.4e-4, -1.6e-4],
                      delta_a=[-9e-5, 2.7e-4, -3.1e-4, 1.2e-4, 5e-5, 0], delta_alpha=[2.1e-4, -7.4e-4, 4.3e-4, 1.6e-4, -3.2e-4, 0])
    q = configurations(ur5e, 100, 1)
    assert np.abs(real.fk(q) - table(ur5e, rows_of(ur5e, cal)).fk(q)).max() < 1e-14
    # the same arm as a [calibration]: the same exact kinematics
    assert np.abs(real.fk(q) - ur5e.replace(calibration=cal).fk(q)).max() < 1e-14
    plan = ikgen.classify(real)
    assert plan.refined and plan.steps == ikgen.classify(ur5e).steps
    dev = plan.deviation  # physically about a millimetre away, though d moved by 0.33 m
    assert dev.position < 2e-3 and dev.axis_angle < 1e-3 and dev.axis_distance < 1e-3


def test_a_nominal_file_is_the_table_itself(tmp_path):
    for name in ("ur5e", "ur10"):
        r = load(name)
        p = tmp_path / f"{name}.yaml"
        p.write_text(yaml_text([(j.offset, j.d, j.a, j.alpha) for j in r.joints]))
        plan = ikgen.classify(load(name, calibration=p))
        assert plan.deviation.position < 1e-13 and not plan.refined  # round-off: the closed form alone


@pytest.mark.compiles
@pytest.mark.parametrize("pattern", [cancelling, small])
def test_ur_calibrations_are_solved_exactly(tmp_path, pattern):
    """The UR family with random calibrations in each pattern, read from the YAML files: 2,000
    configurations each, every solution exact on the calibrated table, every configuration
    recovered away from singular ones."""
    for k, name in enumerate(UR_FAMILY):
        r = load(name)
        cal = pattern(r, 100 + k)
        oracle = table(r, rows_of(r, cal))
        p = tmp_path / f"{name}_{pattern.__name__}.yaml"
        p.write_text(yaml_text(rows_of(r, cal)))
        real = load(name, calibration=p)
        q = configurations(r, 2000, k)
        # the same arm as a [calibration] of deltas: the same exact kinematics, the same plan
        as_deltas = r.replace(calibration=cal)
        assert np.abs(as_deltas.fk(q[:50]) - real.fk(q[:50])).max() < 1e-14
        assert ikgen.classify(as_deltas).refined and ikgen.classify(real).steps == ikgen.classify(r).steps
        solver = ikgen.compile(real, "c")
        poses = oracle.fk(q)
        sols, counts = solver.ik_batch(poses)
        flat = np.concatenate([sols[i, :counts[i]] for i in range(len(q))])
        which = np.repeat(np.arange(len(q)), counts)
        t = oracle.fk(flat)
        pos = np.linalg.norm(t[:, :3, 3] - poses[which, :3, 3], axis=1)
        s = np.einsum("nik,njk->nij", t[:, :3, :3], poses[which, :3, :3])
        rot = np.linalg.norm(np.stack([s[:, 2, 1] - s[:, 1, 2], s[:, 0, 2] - s[:, 2, 0], s[:, 1, 0] - s[:, 0, 1]], 1), axis=1) / 2
        assert pos.max() <= RESIDUAL * r.scale and rot.max() <= RESIDUAL, (name, pos.max(), rot.max())
        for i in range(len(q)):
            found = counts[i] and wrapped_gap(r, sols[i, :counts[i]], q[i]).min() < SAME
            assert found or sigma_min(oracle, q[i]) < AWAY, (name, q[i].tolist())


def test_the_urdf_made_from_the_file_works_as_it_is(tmp_path):
    """ur_description's chain (base_link, base_link_inertia turned by pi, the six joints at the
    file's origins, flange and tool0), written as a URDF: its exact kinematics are the file's."""
    from _urdf import J, write

    text = EXAMPLE.read_text()
    from ikgen.robot import ur_calibration

    origins, _ = ur_calibration.read(EXAMPLE)
    names = ["shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3"]
    links = ["base_link_inertia", "shoulder_link", "upper_arm_link", "forearm_link", "wrist_1_link", "wrist_2_link",
             "wrist_3_link"]
    js = [J("base_link-base_link_inertia", "fixed", "base_link", "base_link_inertia", rpy=(0, 0, math.pi), axis=None)]
    for k, o in enumerate(origins):
        xyz, rpy = xyz_rpy(o)
        js.append(J(f"{names[k]}_joint", "revolute", links[k], links[k + 1], xyz=xyz, rpy=rpy))
    js += [J("wrist_3-flange", "fixed", "wrist_3_link", "flange", rpy=(0, -math.pi / 2, -math.pi / 2), axis=None),
           J("flange-tool0", "fixed", "flange", "tool0", rpy=(math.pi / 2, 0, math.pi / 2), axis=None)]
    assert "kinematics" in text
    path = write(tmp_path, "ur5e_calibrated", js)
    from_urdf = load(path, "base_link_inertia", "tool0")
    from_yaml = load("ur5e", calibration=EXAMPLE)
    q = configurations(from_yaml, 100, 3)
    assert np.abs(from_urdf.fk(q) - from_yaml.fk(q)).max() < 1e-14
    assert ikgen.classify(from_urdf).refined


@pytest.mark.parametrize("text, message", [
    ("kinematics: 3\n", "no 'kinematics' table"),
    ("kinematics:\n  shoulder: {x: 0, y: 0, z: 0.1, roll: 0, pitch: 0, yaw: 0}\n", "kinematics.upper_arm: missing"),
    ("kinematics:\n  elbow: {}\n", "kinematics.elbow: unknown segment"),
    ("a: [\n", "not valid YAML"),
])
def test_a_bad_calibration_file_names_the_file_and_the_field(tmp_path, text, message):
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(RobotError) as e:
        load("ur5e", calibration=p)
    assert str(p) in str(e.value) and message in str(e.value)


def test_a_bad_value_and_the_wrong_robot_are_refused(tmp_path):
    text = EXAMPLE.read_text().replace("z: 0.16263", "z: high", 1)
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(RobotError, match=r"kinematics\.shoulder\.z: must be a finite number, got 'high'"):
        load("ur5e", calibration=p)
    with pytest.raises(RobotError, match="six revolute joints"):
        load("scara_ls6", calibration=EXAMPLE)
    with pytest.raises(NoClosedForm, match="exact kinematics"):  # a UR5e's calibration is no UR10's
        ikgen.classify(load("ur10", calibration=EXAMPLE))


def test_the_cli_takes_a_calibration(capsys, tmp_path):
    code, out, err = run(capsys, "classify", "ur5e", "--calibration", str(EXAMPLE))
    assert code == 0 and "refined on them" in out
    code, out, err = run(capsys, "generate", "ur5e", "--calibration", str(EXAMPLE), "--lang", "c", "--out",
                         str(tmp_path))
    assert code == 0, err
    header = (tmp_path / "ur5e_ik.h").read_text()
    assert f"ikgen generate ur5e --calibration {EXAMPLE}" in header and "Gauss-Newton" in header


def test_a_hostile_calibration_file_gets_an_error_not_a_crash(tmp_path):
    """An alias bomb, a file too large, binary, deep nesting: each one RobotError naming the file."""
    bomb = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
        f"{c}: &{c} [*{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}, *{p}]\n" for p, c in zip("abcdefgh", "bcdefghi"))
    cases = {"bomb.yaml": bomb, "big.yaml": "kinematics:\n" + "# x\n" * 600000,
             "deep.yaml": "[" * 20000 + "]" * 20000, "binary.yaml": None}
    for name, text in cases.items():
        p = tmp_path / name
        if text is None:
            p.write_bytes(bytes(range(256)))
        else:
            p.write_text(text)
        with pytest.raises(RobotError) as e:
            load("ur5e", calibration=p)
        assert str(p) in str(e.value), name


@pytest.mark.parametrize("seed", range(3))
def test_random_text_gets_a_robot_error(tmp_path, seed):
    rng = np.random.default_rng(seed)
    pieces = ["kinematics:", "\n", "  ", "shoulder:", "x:", " 1e-5", " nan", " .inf", " [", "]", "{", "}", ":", "-",
              " 'q'", "wrist_3:", "hash: x", "&a", "*a", "!!python/object:os.system", "\t"]
    for i in range(200):
        text = "".join(rng.choice(pieces, rng.integers(1, 40)))
        p = tmp_path / f"r{i}.yaml"
        p.write_text(text)
        with pytest.raises(RobotError):
            load("ur5e", calibration=p)
