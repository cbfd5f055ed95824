"""The generated fk(): the robot's forward kinematics lowered into IR nodes.

Frame after frame, one 4x4 product per joint with the same exact-alpha DH matrices the solver
was derived from (``ikgen.robot.symbolic``), each product's non-trivial entries named: the
straight line stays short where a single expansion would grow with every joint.
"""

from __future__ import annotations

import sympy as sp

from ..robot.symbolic import dh, exact_matrix, exact_trig
from .ir import POSE, Q, Assign, Program, Put


def fk_nodes(program: Program) -> list:
    """fk's body: read q, then each joint's cos, sin and the running product, then write the
    top three rows of the tool pose (the bottom row is [0 0 0 1], the layout's business)."""
    r = program.robot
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
        nxt = sp.zeros(4, 4)
        for i in range(4):
            for jj in range(4):
                e = sp.expand(M[i, jj])
                if e.is_Number or e.is_Symbol:
                    nxt[i, jj] = e
                else:
                    v = sp.Symbol(f"m{k + 1}_{i + 1}{jj + 1}")
                    body.append(Assign(v, e))
                    nxt[i, jj] = v
        M = nxt
    M = M * exact_matrix(r.tool)
    return loads + body + [Put(POSE[i, jj], sp.expand(M[i, jj])) for i in range(3) for jj in range(4)]
