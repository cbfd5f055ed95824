"""The C batch in SIMD lanes: ``<name>_ik_batch`` built so that its lane program runs (in vector
lanes where this machine has AVX2, and run one lane after another elsewhere) gives every pose the
same solutions, in the same order, as ``<name>_ik`` called on it alone: random poses, poses on
and near the singular configurations that the full solver takes, poses out of reach, NaN and
infinite ones, and batches that are no multiple of the lanes."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest
import sympy as sp

import ikgen
from ikgen.codegen.ir import Assign, Bail, Branch, Reject, Store
from ikgen.codegen.lanes import Candidate, Flag, Rare, lanes
from ikgen.runtime.compile import vector_flags

from _oracle import closed_form_builtins, configs

CC = shutil.which("cc") or shutil.which("gcc")

DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "{name}_ik.h"

/* poses.bin: n poses; writes out.bin: the counts and solutions of _ik, pose by pose, then _ik_batch's */
int main(int argc, char **argv)
{{
    const size_t n = (size_t)atol(argv[1]);
    double *poses = malloc(sizeof(double) * 16 * n);
    double (*a)[{NAME}_IK_DOF] = calloc(n * {NAME}_IK_MAX_SOLUTIONS, sizeof *a);
    double (*b)[{NAME}_IK_DOF] = calloc(n * {NAME}_IK_MAX_SOLUTIONS, sizeof *b);
    int *na = malloc(sizeof(int) * n);
    int *nb = malloc(sizeof(int) * n);
    size_t i;
    FILE *f = fopen("poses.bin", "rb");
    if (fread(poses, sizeof(double), 16 * n, f) != 16 * n) return 1;
    fclose(f);
    for (i = 0; i < n; ++i) na[i] = {name}_ik(poses + 16 * i, a + {NAME}_IK_MAX_SOLUTIONS * i);
    {name}_ik_batch(n, poses, b, nb);
    f = fopen("out.bin", "wb");
    fwrite(na, sizeof(int), n, f);
    fwrite(a, sizeof(double), n * {NAME}_IK_MAX_SOLUTIONS * {NAME}_IK_DOF, f);
    fwrite(nb, sizeof(int), n, f);
    fwrite(b, sizeof(double), n * {NAME}_IK_MAX_SOLUTIONS * {NAME}_IK_DOF, f);
    fclose(f);
    return 0;
}}
"""


def poses_for(robot, seed: int) -> np.ndarray:
    """Random poses, poses at and near the singular configurations (joints at 0, ±π/2, π and a
    hair from them), out of reach, NaN and infinite: 2003 in all, shuffled."""
    rng = np.random.default_rng(seed)
    qs = configs(robot, 1500, seed)
    special = configs(robot, 400, seed + 1)
    for row in special:
        k = rng.integers(robot.dof, size=2)
        row[k] = rng.choice([0.0, np.pi / 2, -np.pi / 2, np.pi, 1e-12, 1e-9, 1e-7, 1e-4], size=2)
    poses = np.concatenate([robot.fk(qs), robot.fk(special)])
    far = robot.fk(configs(robot, 100, seed + 2))
    far[:, :3, 3] *= 1.0 + rng.uniform(0.01, 3.0, (100, 1))
    bad = np.repeat(np.eye(4)[None], 3, axis=0)
    bad[0, 0, 3], bad[1, 1, 1], bad[2, 2, 3] = np.nan, np.inf, -np.inf
    poses = np.concatenate([poses, far, bad])
    return poses[rng.permutation(len(poses))]


def run(tmp_path, name: str, poses: np.ndarray, flags: list[str]):
    src = tmp_path / name
    ikgen.generate(ikgen.load(name), "c", src)
    (src / "main.c").write_text(DRIVER.format(name=name, NAME=name.upper()))
    exe = src / "main"
    r = subprocess.run([CC, "-std=c99", *flags, "-I", str(src), str(src / "main.c"), str(src / f"{name}_ik.c"),
                        "-lm", "-o", str(exe)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    poses.astype(np.float64).tofile(src / "poses.bin")
    subprocess.run([str(exe), str(len(poses))], cwd=src, check=True)
    robot = ikgen.load(name)
    m, dof, n = ikgen.classify(robot).max_solutions, robot.dof, len(poses)
    raw = np.fromfile(src / "out.bin", dtype=np.uint8)
    counts_a = raw[: 4 * n].view(np.int32)
    off = 4 * n + 8 * n * m * dof
    sols_a = raw[4 * n: off].view(np.float64).reshape(n, m, dof)
    counts_b = raw[off: off + 4 * n].view(np.int32)
    sols_b = raw[off + 4 * n:].view(np.float64).reshape(n, m, dof)
    return counts_a, sols_a, counts_b, sols_b


def lane_builds() -> list[tuple[str, list[str]]]:
    """The lane program run one lane after another (any machine), and in vector lanes where this
    machine has AVX2."""
    out = [("lanes, scalar", ["-O2", "-D{NAME}_IK_USE_LANES=1"])]
    if vector_flags():
        out.append(("lanes, AVX2", ["-O3", "-fno-math-errno", *vector_flags()]))
    return out


@pytest.mark.compiles
@pytest.mark.skipif(CC is None, reason="no C compiler")
@pytest.mark.parametrize("build", lane_builds(), ids=[b[0] for b in lane_builds()])
def test_batch_in_lanes_is_ik_pose_by_pose(tmp_path, build):
    _, flags = build
    for k, name in enumerate(closed_form_builtins()):
        robot = ikgen.load(name)
        poses = poses_for(robot, 10 + k)
        fl = [f.format(NAME=name.upper()) for f in flags]
        na, a, nb, b = run(tmp_path, name, poses.reshape(len(poses), 16), fl)
        assert (na == nb).all(), f"{name}: counts differ on {np.flatnonzero(na != nb)[:10]}"
        for i in np.flatnonzero(na > 0):
            d = np.abs(a[i, : na[i]] - b[i, : na[i]]).max()
            assert d <= 1e-12, f"{name}: pose {i}: the batch's solutions differ from _ik's by {d}"
        bad = ~np.isfinite(poses.reshape(len(poses), 16)).all(axis=1)
        assert (nb[bad] == -1).all(), f"{name}: a NaN or infinite pose in the batch is not refused"
        assert (na[~bad] >= 0).all() and na[~bad].sum() > 0


def _run_lanes(ln, env: dict) -> tuple[list[bool], bool]:
    """The lane program evaluated in Python: each candidate's flag, and whether a rare flag holds."""
    values = dict(env)
    keep, rare = [], False
    for nd in ln.nodes:
        if isinstance(nd, (Assign, Flag)):
            values[nd.var] = (nd.expr if isinstance(nd, Assign) else nd.cond).xreplace(values)
        elif isinstance(nd, Candidate):
            keep.append(bool(sp.sympify(nd.keep).xreplace(values)))
        elif isinstance(nd, Rare):
            rare |= bool(nd.cond.xreplace(values))
    return keep, rare


def test_lane_program_unrolls_every_sign_in_loop_order():
    """Two nested loops over a sign give four candidates in the order the loops store them
    (+ +, + -, - +, - -), each in its own scope with the scalar program's expressions; a
    rejection on the way clears the flags of the candidates after it, and a bail is a rare flag
    only where the way gets to it."""
    x, s1, s2, v = sp.symbols("x sg1 sg2 v")
    nodes = [Assign(v, x + 1), Branch(s1), Reject(s1 * x > 0), Bail(x > 5), Branch(s2), Store([s1 * v, s2 * v])]
    ln = lanes(nodes)
    assert ln.candidates == 4
    assert [nd.values for nd in ln.nodes if isinstance(nd, Candidate)] == [[s1 * v, s2 * v]] * 4
    assert [nd.index for nd in ln.nodes if isinstance(nd, Candidate)] == [0, 1, 2, 3]
    # sg1 = +1 is rejected at x = 2 (x > 0), sg1 = -1 kept
    assert _run_lanes(ln, {x: sp.Float(2.0)}) == ([False, False, True, True], False)
    # at x = 6 the kept sg1 = -1 way gets to the bail; at -6, sg1 = +1 is kept and none bails
    assert _run_lanes(ln, {x: sp.Float(6.0)}) == ([False, False, True, True], True)
    assert _run_lanes(ln, {x: sp.Float(-6.0)}) == ([True, True, False, False], False)


def test_lane_program_refuses_counted_loops():
    k, t = sp.symbols("k t")
    assert lanes([Branch(sp.Symbol("sg1"), trips=t, index="k1", sign_of=1 - 2 * k), Store([t])]) is None
