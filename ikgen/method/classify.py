"""The paper's judgment (its Sections 2.3-4 and Figure 2): from the DH structure alone, decide
whether the inverse kinematics has a closed form, and by which sequence of basic problems.

The classifier reads only which adjacent axes are parallel or perpendicular and which lengths
vanish (``ikgen.method.structure``). It never forms an equation: the lowering step derives those from
the forward kinematics of each reduced robot, and checks the classifier's claims as it does.

This module is the decision loop only. The basic problems, each with its rule (when it
applies, and the reason in words when its conditions fail), its step data and its lowering,
are in ``ikgen.method.problems``; the loop asks them through the registry ``PROBLEMS``, in its
order, and names none. Decision flow, for the robot reduced to its unsolved joints j..n (i of
them):

* P = number of alpha = 0 (or pi) among the first i-1 rows; i - P is the number of sub-chains
  (maximal runs of parallel axes).
* i - P > 3: the rotation has more than three unknowns. Take a type-1 step on the translation
  of the wrist point O_{n-1} (the last link decoupled, Section 2.3): the first type-1 problem
  that applies (3.2.1 for one joint, 3.2.2 for two or three; P.1 and P.2 for slides, P.1 also
  before the count); then reduce the robot by the solved leading joints (Equation 20) and repeat.
* i - P <= 3: a type-2 step solves the (signed) sum of every sub-chain from the rotation
  (3.3.1 for three sub-chains, 3.3.2 for two or one); sub-chains that still hold unknown joints
  are finished by type-3 steps (3.4.1 - 3.4.6), chosen by the remaining lengths [s1, s2, s3]
  from the registry's table (``problems.type3_table``); a slide inside a sub-chain last (P.3).

Numbering in the paper is garbled in places (its 3.2.1 heading says z1 ∥ z2 where its formula
needs z1 ⊥ z2; Equations 25 and 26 are swapped); the conditions the problems test are the ones
the forward kinematics demands, each explained where it is tested.
"""

from __future__ import annotations

import math
import os
from dataclasses import replace
from typing import Sequence

from ..errors import NoClosedForm
from ..robot.model import Robot
from .deviation import LIMIT, deviation
from .plan import PLAN_FORMAT, Plan, Step, StepData  # noqa: F401  (re-exported: ikgen.classify.Plan, ...)
from .problems import of_type, type3_keys_text, type3_table
from .problems.base import j1
from .rank import _jacobian_rank, degenerate  # noqa: F401  (_jacobian_rank: ikgen.classify's)
from .structure import OTHER, RowShape, Tolerance, axis_relations, default_tolerance, shapes, snapped_rows


def sub_chains(sh: list[RowShape], start: int) -> list[list[int]]:
    """Group joints start..n-1 (0-based) into maximal runs of parallel axes."""
    chains: list[list[int]] = [[start]]
    for k in range(start, len(sh) - 1):
        if sh[k].parallel:
            chains[-1].append(k + 1)
        else:
            chains.append([k + 1])
    return chains


class Classifier:
    """The classifier's state, which the basic problems' rules read and extend.

    ``sh`` are the rows' shapes (``structure.shapes``), ``steps`` the plan so far, ``chains``
    the sub-chains of the robot reduced to its unsolved joints (set by the loop before it asks
    the problems). Rules raise ``fail(reason, unsolved joints)``.
    """

    def __init__(self, robot: Robot, tol: Tolerance) -> None:
        self.robot = robot
        self.tol = tol
        self.sh = shapes(robot, tol)
        self.n = robot.dof
        self.steps: list[Step] = []
        self.chains: list[list[int]] = []
        self.slides = {k for k, j in enumerate(robot.joints) if j.prismatic}  # 0-based sliding joints

    def fail(self, reason: str, unsolved: range | list[int]) -> NoClosedForm:
        """The refusal at this point of the plan: ``unsolved`` are 0-based joints."""
        return NoClosedForm(reason, step=len(self.steps), joints=j1(unsolved))

    def prismatic(self, k: int) -> bool:
        return k in self.slides

    def turning(self, chain: list[int]) -> list[int]:
        """The joints of ``chain`` that turn (a sub-chain's sum is of its turning joints)."""
        return [k for k in chain if k not in self.slides] if self.slides else list(chain)

    # -- entry -------------------------------------------------------------------------------
    def run(self) -> Plan:
        n, sh = self.n, self.sh
        if n > 6:
            raise self.fail(
                f"the robot has {n} joints: it is redundant (a pose fixes only 6 quantities, so "
                f"there is a continuum of solutions); the method covers 1 to 6 joints",
                range(n),
            )
        # The last row's alpha is a fixed rotation: never restricted.
        skew = [k for k in range(n - 1) if sh[k].relation == OTHER]
        if skew:
            what = "; ".join(self._skew_alpha(k) for k in skew)
            pairs = ", ".join(f"{k + 1} and {k + 2}" for k in skew)
            raise self.fail(
                f"{what}, more than the angle tolerance ({self.tol.angle:g} rad) from 0, ±90° or 180°: "
                f"axes {pairs} are neither parallel nor perpendicular, which none of the basic problems covers",
                range(n),
            )
        translation = of_type(1)
        start = 0
        while start < n:
            self.chains = sub_chains(sh, start)
            # type 1 while the rotation has more than three unknowns (and first, leading slides)
            problem = next((p for p in translation if p.applies(self, start)), None)
            if problem is not None:
                start = problem.classify(self, start)
                continue
            if len(self.chains) > 3:
                raise self._no_translation(start)
            self.rotation_and_subchains(start)
            break
        self.check_rank()
        slides = sorted(k + 1 for k in self.slides)
        if slides:
            self.steps = [replace(st, data=replace(st.data, prismatic=tuple(j for j in st.joints if j in slides)))
                          for st in self.steps]
        dev = deviation(self.robot, self.tol)
        if dev is not None and (dev.axis_angle > self.tol.angle * (1 + 1e-9)
                                or dev.axis_distance > self.tol.length * (1 + 1e-9)):
            raise self.fail(
                f"the robot's exact kinematics change the angle between two consecutive joint axes by "
                f"{dev.axis_angle:.3g} rad and their distance by {dev.axis_distance:.3g} m from the nominal "
                f"structure's, more than the tolerances ({self.tol.angle:g} rad, {self.tol.length:g} m; "
                f"--angle-tol, --length-tol)",
                range(n),
            )
        if dev is not None and dev.too_far:
            raise self.fail(
                f"the robot's exact kinematics are {dev.position:.3g} m and {dev.rotation:.3g} rad from the nominal "
                f"structure the plan is made on (over {dev.samples} random configurations), more than "
                f"{LIMIT:g} rad or {LIMIT:g} of its size ({dev.size:.3g} m): too far for the closed-form solutions "
                f"to be refined on them",
                range(n),
            )
        return Plan(self.robot.name, n, tuple(self.steps), axis_relations(self.robot, self.tol), self.tol, dev)

    def _skew_alpha(self, k: int) -> str:
        """"alpha2 (joint 2) = 90.0000573° is 1e-06 rad from 90°": enough digits that the value
        never reads as the ideal one it misses."""
        alpha = self.robot.joints[k].alpha
        wrapped = math.remainder(alpha, 2 * math.pi)
        ideal = min((0.0, math.pi / 2, -math.pi / 2, math.pi, -math.pi), key=lambda v: abs(wrapped - v))
        return (f"alpha{k + 1} (joint {k + 1}) = {math.degrees(alpha):.12g}° is {abs(wrapped - ideal):.3g} rad "
                f"from {abs(math.degrees(ideal)) if abs(ideal) == math.pi else math.degrees(ideal):g}°")

    def _no_translation(self, s: int) -> NoClosedForm:
        """The rotation still has more than three unknowns and no type-1 problem applies."""
        sh = self.sh
        if sh[s].parallel and sh[s + 1].parallel:
            return self.fail(
                f"axes {s + 1}, {s + 2} and {s + 3} are parallel while the rotation still has more than "
                f"three unknowns: the translation then gives only two equations for the three joints "
                f"(the paper's counter-example to Pieper's criterion)",
                range(s, self.n),
            )
        return self.fail("no basic problem of the translation type applies", range(s, self.n))

    def check_rank(self) -> None:
        """Refuse a robot degenerate at generic configurations (``rank.degenerate``)."""
        reason = degenerate(self.robot, snapped_rows(self.robot, self.tol, self.sh))
        if reason:
            raise self.fail(reason, range(self.n))

    # -- type 2, then type 3 ---------------------------------------------------------------------
    def rotation_and_subchains(self, s: int) -> None:
        """At most three sub-chains: a type-2 step for their sums, type-3 steps for the joints
        inside them, chosen by the remaining unknowns [s1, s2, s3] (the registry's table)."""
        chains = self.chains
        subchain = of_type(3)
        for p in subchain:  # conditions on the sub-chains themselves (the slides inside them, P.3)
            p.check_chains(self, chains)
        rotation = next((p for p in of_type(2) if p.applies(self, s)), None)
        if rotation is None:
            raise self.fail("no basic problem of the rotation type applies", range(s, self.n))
        rotation.classify(self, s)
        rem = [len(self.turning(c)) - 1 for c in chains] + [0] * (3 - len(chains))
        chains = chains + [[] for _ in range(3 - len(chains))]
        self.subchains(rem, chains)
        for p in subchain:  # steps after the table's (P.3: a slide, once the rest is known)
            p.finish(self, chains)

    def subchains(self, rem: list[int], chains: list[list[int]]) -> None:
        """Finish the sub-chains with unknown joints: basic problems 3.4.1-3.4.6.

        ``rem[k]`` is how many joints of sub-chain k are still unknown (its sum is known, so a
        chain of length L has L-1). Each sub-problem projects the position onto the axis of one
        sub-chain, where that chain's unknown terms vanish, leaving Equation 16 in a single
        joint of another chain; the last chain standing is planar: 3.4.1 or 3.4.2.
        """
        full = list(chains)
        table = type3_table()
        while any(rem):
            if rem[0] == 0:  # first sub-chain fully known: reduce the robot by it (Equation 20)
                rem = rem[1:] + [0]
                chains = chains[1:] + [[]]
                continue
            entry = table.get(tuple(rem))
            if entry is None:
                unknown = [k for c, r in zip(chains, rem) for k in c[:r]]
                raise self.fail(
                    f"after the rotation step the sub-chains still hold {list(rem)} unknown joints; no basic "
                    f"problem of the sub-chain type solves that (only {type3_keys_text()} are)",
                    unknown,
                )
            entry.problem.classify(self, entry, chains, full)
            rem[entry.solve] = 0


def classify(robot: "Robot | str | os.PathLike[str]", tol: Tolerance | None = None,
             lock: "Sequence[int] | None" = None) -> Plan:
    """Decide whether ``robot`` (a Robot, a built-in robot's name or a robot file or URDF path, as
    ``ikgen.load`` takes) has a closed-form inverse, and by which basic problems.

    The chain as given first; when it has no plan, the same chain read from tool to base
    (``ikgen.method.reverse``: the inverse of the pose, the joints in reverse order), whose plan
    then has ``reversed`` set. Raises ``NoClosedForm`` (with ``.reason`` and ``.step``) when
    neither has one. ``tol``: default ``structure.default_tolerance(robot)``.

    ``lock``: joints (1-based) whose values the solver takes at run time (``ikgen.method.lock``);
    the plan solves the rest of the chain and has ``locked`` set. A robot with seven joints and
    no ``lock`` is classified with one joint locked, the first of ``lock_order`` that has a plan.
    """
    if not isinstance(robot, Robot):
        from ..robot.robotfile import load

        robot = load(robot)
    tol = tol or default_tolerance(robot)
    if lock is not None:
        return _classify_locked(robot, tol, lock)
    if robot.dof == 7:
        from .lock import MiddleJoint, lock_order

        order = lock_order(robot)
        reasons = []
        for j in order:
            try:
                return replace(_classify_locked(robot, tol, [j]), free=True)
            except NoClosedForm as e:
                reasons.append(f"joint {j}: {e.reason}")
        middle = [j for j in range(1, 8) if j not in order]
        raise NoClosedForm(f"the robot has 7 joints, and no joint tried as the locked one leaves a chain with a "
                           f"closed form ({'; '.join(reasons)}; joints {middle[0]}-{middle[-1]}: in the middle of "
                           f"the chain: {MiddleJoint.WHY})", 0, tuple(range(1, 8)))
    return _classify_chain(robot, tol)


def _classify_locked(robot: Robot, tol: Tolerance, joints: "Sequence[int]") -> Plan:
    """The plan of ``robot`` with ``joints`` locked: the rest of the chain's."""
    from .lock import lock

    locked = lock(robot, joints)
    try:
        plan = _classify_chain(locked.chain, tol)
    except NoClosedForm as e:
        which = ", ".join(map(str, locked.numbers))
        raise NoClosedForm(f"with joint{'s' * (len(locked.joints) > 1)} {which} locked: {e.reason}", e.step,
                           tuple(j + locked.head for j in e.joints)) from None
    return replace(plan, robot=robot.name, locked=locked.numbers, head=locked.head)


def _classify_chain(robot: Robot, tol: Tolerance) -> Plan:
    """The chain as given, else read from tool to base (``classify``)."""
    try:
        return Classifier(robot, tol).run()
    except NoClosedForm as direct:
        if robot.dof > 6 or robot.dof < 2 or any(j.prismatic for j in robot.joints):
            raise
        from .reverse import reversed_robot

        try:
            rev = reversed_robot(robot, tol.angle)
            plan = Classifier(rev, tol).run()
        except NoClosedForm as back:
            raise NoClosedForm(f"{direct.reason} (and read from tool to base, where joint k is joint "
                               f"{robot.dof + 1} - k: {back.reason})", direct.step, direct.joints) from None
        return replace(plan, robot=robot.name, reversed=True)
