"""The generated fk(): the robot's forward kinematics lowered into IR nodes.

Frame after frame, one 4x4 product per joint with the same exact-alpha DH matrices the solver
was derived from (``ikgen.robot.symbolic``), each product's non-trivial entries named: the
straight line stays short where a single expansion would grow with every joint. A solver refined
on the robot's exact kinematics has their fk instead: base · F_0 · J_1(q_1) · F_1 ··· F_n · tool
(``Robot.frames``), the same products with the exact model's fixed transforms.
"""

from __future__ import annotations

import sympy as sp

import numpy as np

from ..robot.symbolic import dh, exact_matrix, exact_trig, rotz
from .ir import POSE, Q, Assign, Program, Put


def fk_nodes(program: Program) -> list:
    """fk's body: read q, then each joint's cos, sin and the running product, then write the
    top three rows of the tool pose (the bottom row is [0 0 0 1], the layout's business)."""
    r = program.robot
    if program.plan.refined:
        return exact_fk_nodes(r)
    loads = [Assign(sp.Symbol(f"q{k}"), Q[k]) for k in range(r.dof)]
    body: list = []
    M = exact_matrix(r.base)
    for k, j in enumerate(r.joints):
        q = sp.Symbol(f"q{k}")
        d, a, al = program.rows[k]
        if j.prismatic:  # theta fixed, d + q slides
            c, s = exact_trig(j.offset)
            M = M * dh(c, s, sp.Float(d) + q if d else q, a, al)
        else:
            th = q + sp.Float(j.offset) if j.offset else q
            c, s = sp.Symbol(f"c{k + 1}"), sp.Symbol(f"s{k + 1}")
            body += [Assign(c, sp.cos(th)), Assign(s, sp.sin(th))]
            M = M * dh(c, s, d, a, al)
        if k == r.dof - 1:
            break
        M = _named(M, f"m{k + 1}", body)
    M = M * exact_matrix(r.tool)
    return loads + body + [Put(POSE[i, jj], sp.expand(M[i, jj])) for i in range(3) for jj in range(4)]


def exact_frames(robot) -> list[np.ndarray]:
    """The exact kinematics' fixed transforms with the base folded into F_0 and the tool into
    F_n: pose = F_0 · J_1(q_1) · F_1 ··· J_n(q_n) · F_n."""
    fr = robot.frames()
    fr[0] = robot.base @ fr[0]
    fr[-1] = fr[-1] @ robot.tool
    return fr


def _named(M: sp.Matrix, prefix: str, body: list, negated: bool = False) -> sp.Matrix:
    """M with its non-trivial entries (not a number or a name; with ``negated``, not a negated
    name either) assigned to names ``prefix_ij`` (the bottom row is numbers)."""
    out = sp.zeros(4, 4)
    for i in range(4):
        for jj in range(4):
            e = sp.expand(M[i, jj])
            if e.is_Number or e.is_Symbol or (negated and (-e).is_Symbol):
                out[i, jj] = e
            else:
                v = sp.Symbol(f"{prefix}_{i + 1}{jj + 1}")
                body.append(Assign(v, e))
                out[i, jj] = v
    return out


def exact_fk_nodes(r) -> list:
    """fk's body for robot ``r``'s exact kinematics (``exact_frames``)."""
    fr = exact_frames(r)
    loads = [Assign(sp.Symbol(f"q{k}"), Q[k]) for k in range(r.dof)]
    body: list = []
    M = exact_matrix(fr[0])
    for k, j in enumerate(r.joints):
        q = sp.Symbol(f"q{k}")
        if j.prismatic:
            J = sp.eye(4)
            J[2, 3] = q
        else:
            c, s = sp.Symbol(f"c{k + 1}"), sp.Symbol(f"s{k + 1}")
            body += [Assign(c, sp.cos(q)), Assign(s, sp.sin(q))]
            J = sp.eye(4)
            J[:3, :3] = rotz(c, s)
        M = M * J * exact_matrix(fr[k + 1])
        if k < r.dof - 1:
            M = _named(M, f"m{k + 1}", body)
    return loads + body + [Put(POSE[i, jj], sp.expand(M[i, jj])) for i in range(3) for jj in range(4)]
