"""The single-precision C solvers (``ikgen generate --real float``, ``ikgen.compile(..., real="float")``):
every built-in compiles under the strict warning sets with no double in sight (-Wdouble-promotion,
-Wconversion), its solutions reproduce random poses within the forward-kinematics check's 1e-5
of the robot's size, no pose loses all its solutions, and a configuration is missing from its
pose's solutions only near a singular one; NaN and infinite poses give -1 under -Ofast too; the
CLI and the Python API say what single precision is for and refuse it where it does not apply."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

import ikgen
from ikgen import cli
from ikgen.codegen.precision import FLOAT_TOLERANCES
from ikgen.method.reverse import reversed_robot

from _oracle import closed_form_builtins, configs, joint_diff, sigma_min
from test_solvers import STRICT_CLANG, STRICT_GCC

CC = shutil.which("cc") or shutil.which("gcc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler")

# a configuration may be missing from its pose's single-precision solutions only this near a
# singular one (the Jacobian's smallest singular value over the size; benchmarks/precision.py:
# the lost ones of 100,000 random poses per built-in are all below 5e-4)
NEAR_SINGULAR = 1e-3


@needs_cc
@pytest.mark.compiles
@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_every_builtin_in_single_precision_compiles_under_strict_warnings(tmp_path, compiler):
    """-Wdouble-promotion and -Wconversion under -Werror: not one double operation or literal
    is left in a single-precision solver (one would be a software call on a Cortex-M4F)."""
    cc = shutil.which(compiler)
    if cc is None:
        pytest.skip(f"{compiler} is not installed")
    flags = STRICT_GCC if compiler == "gcc" else STRICT_CLANG + ["-Wdouble-promotion"]
    # (clang on a few kinds of solver: the double-precision test builds every one with both)
    names = closed_form_builtins() if compiler == "gcc" else ["ur5", "bot1_changed", "stanford", "scara_ls6",
                                                              "gantry3"]
    for name in names:
        src = tmp_path / name
        ikgen.generate(ikgen.load(name), "c", src, real="float")
        text = (src / f"{name}_ik.c").read_text()
        assert "double" not in text.replace("double root", "").replace("double-root", ""), name
        r = subprocess.run([cc, *flags, "-O2", "-c", str(src / f"{name}_ik.c"), "-o", str(tmp_path / f"{name}.o")],
                           capture_output=True, text=True)
        assert r.returncode == 0, f"{name}: {r.stderr[-3000:]}"


def check_random_poses(robot: ikgen.Robot, n: int = 1500, tol: float = FLOAT_TOLERANCES.verify) -> np.ndarray:
    """Solve n random configurations' poses with the single-precision solver: every solution
    within ``tol`` (position over the size, rotation entries), each configuration among its
    pose's solutions unless it is NEAR_SINGULAR; returns the solution counts."""
    solver = ikgen.compile(robot, backend="c", real="float")
    assert solver.real == "float"
    q = configs(robot, n, seed=7)
    poses = robot.fk(q)
    sols, counts = solver.ik_batch(poses)
    assert sols.dtype == np.float64
    missing = []
    for i in range(len(q)):
        s = sols[i, :counts[i]]
        if len(s):
            f = robot.fk(s)
            dp = np.abs(f[:, :3, 3] - poses[i, :3, 3]).max() / robot.scale
            dr = np.abs(f[:, :3, :3] - poses[i, :3, :3]).max()
            assert dp <= 1.01 * tol and dr <= 1.01 * tol, f"{robot.name} pose {i}: {dp:.2g} x size, {dr:.2g}"
        if not len(s) or joint_diff(robot, s, q[i]).max(axis=1).min() > 1e-2:
            missing.append(q[i])
    if missing:
        near = sigma_min(robot, np.array(missing))
        assert near.max() <= NEAR_SINGULAR, f"{robot.name}: a configuration {near.max():.2g} from singular is missing"
    return counts


@needs_cc
@pytest.mark.compiles
def test_every_builtin_in_single_precision_solves_random_poses(tmp_path, monkeypatch):
    monkeypatch.setenv("IKGEN_CACHE", str(tmp_path))
    for name in closed_form_builtins():
        counts = check_random_poses(ikgen.load(name))
        assert counts.min() >= 1, f"{name}: {int((counts == 0).sum())} poses lost every solution"


@needs_cc
@pytest.mark.compiles
def test_single_precision_reversed_and_refined_solvers(tmp_path, monkeypatch):
    """A spherical shoulder (solved from tool to base) and a calibrated UR5 (refined on its exact
    kinematics, in float, to 5e-6): the same checks. The calibrated arm can lose every solution
    of a pose within NEAR_SINGULAR of a singular configuration (1 of 3,000 poses, 9e-5 from one,
    where the double-precision solver finds 2), which check_random_poses allows."""
    monkeypatch.setenv("IKGEN_CACHE", str(tmp_path))
    shoulder = reversed_robot(ikgen.load("puma560"), parallel_tol=1e-12).nominal.replace(name="puma_shoulder")
    assert ikgen.classify(shoulder).reversed
    assert check_random_poses(shoulder).min() >= 1
    rng = np.random.default_rng(4)
    calibrated = ikgen.load("ur5").replace(name="ur5_cal", calibration=ikgen.Calibration(
        6, **{f: rng.uniform(-1e-4, 1e-4, 6) for f in ikgen.Calibration.FIELDS}))
    assert ikgen.classify(calibrated).refined
    counts = check_random_poses(calibrated, tol=FLOAT_TOLERANCES.refine_accuracy)
    assert (counts == 0).sum() <= 3


DRIVER = r"""
#include <math.h>
#include <stdio.h>
#include "{name}_ik.h"

int main(void)
{{
    float pose[16];
    float sol[{NAME}_IK_MAX_SOLUTIONS][{NAME}_IK_DOF];
    float q[{NAME}_IK_DOF] = {{0}};
    float out[{NAME}_IK_DOF];
    int k;
    volatile float zero = 0.0f;
    {name}_fk(q, pose);
    pose[3] = zero / zero;
    printf("%d %d\n", {name}_ik(pose, sol), {name}_ik_nearest(pose, q, NULL, out));
    pose[3] = 1.0f / zero;
    printf("%d %d\n", {name}_ik(pose, sol), {name}_ik_limited(pose, sol));
    {name}_fk(q, pose);
    q[0] = zero / zero;
    printf("%d\n", {name}_ik_nearest(pose, q, NULL, out));
    for (k = 0; k < {NAME}_IK_DOF; ++k) q[k] = 0.0f;
    printf("%d\n", {name}_ik(pose, sol) > 0);
    return 0;
}}
"""


@needs_cc
@pytest.mark.compiles
@pytest.mark.parametrize("name", ["ur5", "bot2", "stanford"])
def test_single_precision_refuses_nan_and_inf_under_ofast(tmp_path, name):
    """The finite check reads a float's 8 exponent bits: -Ofast's no-NaN assumption cannot fold it."""
    src = tmp_path / "src"
    ikgen.generate(ikgen.load(name), "c", src, real="float")
    drv = tmp_path / "drv.c"
    drv.write_text(DRIVER.format(name=name, NAME=name.upper()))
    exe = tmp_path / "drv"
    r = subprocess.run([CC, "-std=c99", "-Ofast", "-I", str(src), "-o", str(exe), str(drv), str(src / f"{name}_ik.c"),
                        "-lm"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["-1", "-1", "-1", "-1", "-1", "1"]


def test_generate_real_float_writes_the_c_alone(tmp_path, capsys):
    assert cli.main(["generate", "ur5", "--real", "float", "--out", str(tmp_path)]) == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ur5_ik.c", "ur5_ik.h"]
    h = (tmp_path / "ur5_ik.h").read_text()
    assert "int ur5_ik(const float pose[UR5_IK_STATIC 16]" in h and "single precision" in h
    assert "`ikgen generate ur5 --real float --lang c`" in h
    # numbers in its comments read as numbers, without the literals' f suffix
    assert "coordinate of its position exceeds 2.39 m," in h and "max |R^T R - I| > 1e-6," in h


def test_real_float_is_refused_where_it_does_not_apply(tmp_path, capsys):
    assert cli.main(["generate", "ur5", "--real", "float", "--lang", "python", "--out", str(tmp_path)]) == 2
    assert "--real float: the python solver computes in double precision only" in capsys.readouterr().err
    with pytest.raises(ValueError, match="real='float' needs backend='c'"):
        ikgen.compile("ur5", backend="numba", real="float")
    with pytest.raises(ValueError, match="unknown real type 'half': choose double or float"):
        ikgen.generate("ur5", "c", real="half")
