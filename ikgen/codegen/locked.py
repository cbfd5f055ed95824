"""The locked joints' part of a solver, lowered into IR nodes: the target of the chain the closed
form solves, H⁻¹ · pose · T⁻¹, from the pose and the locked joints' values (``ikgen.method.lock``).

H and T are built joint by joint from the same matrices as fk (``ikgen.codegen.fk``): the DH rows
with their alphas exact at multiples of 90° for a nominal robot, the exact model's fixed transforms
otherwise. Each product's entries are named, so that the straight line stays short.
"""

from __future__ import annotations

import sympy as sp

from ..method.lock import Locked
from ..robot.symbolic import dh, exact_matrix, exact_trig, num, rigid_inverse, rotz
from .fk import _named
from .ir import POSE, Assign, Put

LOCKED = sp.IndexedBase("locked")
TARGET = sp.IndexedBase("target", shape=(4, 4))


def _joint(lk: Locked, k: int, i: int, body: list) -> sp.Matrix:
    """Joint k's (0-based) transform for the locked value locked[i]: its DH row (J_k · F_k), or
    J_k alone on the exact model (whose F_k the caller multiplies in)."""
    j = lk.robot.joints[k]
    q = sp.Symbol(f"lq{k + 1}")
    body.append(Assign(q, LOCKED[i]))
    exact = lk.robot.has_exact
    if j.prismatic:
        if exact:
            m = sp.eye(4)
            m[2, 3] = q
            return m
        c, s = exact_trig(j.offset)
        return dh(c, s, q + num(j.d) if j.d else q, j.a, j.alpha)
    c, s = sp.Symbol(f"lc{k + 1}"), sp.Symbol(f"ls{k + 1}")
    th = q if exact or not j.offset else q + sp.Float(j.offset)
    body += [Assign(c, sp.cos(th)), Assign(s, sp.sin(th))]
    if exact:
        m = sp.eye(4)
        m[:3, :3] = rotz(c, s)
        return m
    return dh(c, s, j.d, j.a, j.alpha)


def _product(lk: Locked, joints: range, first: sp.Matrix, frames: list, prefix: str, body: list) -> sp.Matrix:
    """first · (joint transform · frame) over ``joints`` (each product's entries named)."""
    m = first
    for n, k in enumerate(joints):
        i = lk.joints.index(k)
        m = m * _joint(lk, k, i, body)
        if lk.robot.has_exact:
            m = m * exact_matrix(frames[n])
        m = _named(m, f"{prefix}{k + 1}", body, negated=True)
    return m


def target_nodes(lk: Locked) -> list:
    """The nodes that write the chain's target (the top three rows of a 4x4, row-major) from the
    pose and the locked values: head joints' H, tail joints' T, then H⁻¹ · pose · T⁻¹."""
    body: list = []
    r = lk.robot
    n = r.dof
    pose = sp.Matrix(4, 4, lambda i, j: POSE[i, j] if i < 3 else sp.Integer(int(j == 3)))
    if lk.head:
        fr = lk.head_frames()  # base · F_0, F_1 ... F_h
        first = exact_matrix(fr[0]) if r.has_exact else exact_matrix(r.base)
        h = _product(lk, range(lk.head), first, fr[1:], "h", body)
        pose = _named(rigid_inverse(h) * pose, "hp", body, negated=True)
    if lk.tail:
        fr = lk.tail_frames()  # F_{n-t+1} ... F_n · tool
        t = _product(lk, range(n - lk.tail, n), sp.eye(4), fr, "t", body)
        if not r.has_exact:
            t = t * exact_matrix(r.tool)
        pose = pose * rigid_inverse(t)
    return body + [Put(TARGET[i, j], sp.expand(pose[i, j])) for i in range(3) for j in range(4)]
