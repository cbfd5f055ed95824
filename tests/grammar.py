"""Random robots: the grammar of DH tables the classifier accepts, and the near misses it must
refuse with a reason. The property tests (tests/test_classify.py, tests/test_property.py), the
solver tests (tests/test_solvers.py) and the classify benchmark (benchmarks/run.py) draw from it.

A structure is a pattern, one ``(d, a, alpha)`` code per row:

* a length: ``"0"`` zero, ``"L"`` nonzero (either sign), ``"*"`` zero or nonzero;
* alpha: ``"P"`` ±90° (perpendicular axes), ``"A"`` 0° or 180° (parallel or anti-parallel),
  ``"S"`` any of 0°, ±90°, 180° (written also as -180°, 270°, 360° where the generator says so),
  ``"F"`` any angle (the last row's alpha never matters), or a number: that many degrees.

FAMILIES holds each basic problem's structure and the paper's robots' structures, with the plan
``classify`` gives every robot of the family: its steps as (problem, type, joints, sums,
branches), as ``steps(plan)`` writes them.

Two sources of randomness read the same patterns (``_robot``):

* hypothesis strategies, for the property tests: ``dh_tables()`` (any table of structural
  alphas), ``family_members(name)``, ``near_misses()``;
* seeded numpy generators, for tests that need the same robots in every run and for the
  benchmarks: ``family_robot(name, variant)``, ``random_table(rng, n)``.

hypothesis is imported only by the strategies: the benchmarks need numpy alone.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ikgen import Joint, Robot, transform

ALPHAS = (0.0, math.pi / 2, -math.pi / 2, math.pi)  # the structural values of alpha
# the same four values written other ways: -180°, 270° (= -90°), 360° (= 0°)
ALPHA_SPELLINGS = ALPHAS + (-math.pi, 3 * math.pi / 2, 2 * math.pi)

HYPOTHESIS_LENGTHS = (0.02, 1.0)  # |length| of a nonzero row in the property tests [m]
FAMILY_LENGTHS = (0.05, 0.5)  # |length| in family_robot [m]
BENCH_LENGTHS = (0.02, 1.0)  # |length| in random_table [m]


class Family(NamedTuple):
    rows: tuple  # the pattern: (d, a, alpha) codes per row
    steps: tuple  # the plan: (problem, type, joints, sums, branches) per step
    seed: int  # family_robot's seed, the family's own: adding a family changes no other's robots


def _pattern(text: str) -> tuple:
    """``"L0P LLA"`` -> (("L", "0", "P"), ("L", "L", "A")): three codes a row."""
    return tuple(tuple(row) for row in text.split())


def _steps(*steps) -> tuple:
    """(problem, joints, sums, branches) per step -> the full step tuples; the type is the
    problem's section: 3.2.x translation (1), 3.3.x rotation (2), 3.4.x sub-chains (3)."""
    return tuple((p, int(p[2]) - 1, j, s, b) for p, j, s, b in steps)


UR_STEPS = _steps(("3.2.1", (1,), (), 2), ("3.3.1", (5, 6), ((2, 3, 4),), 2), ("3.4.2", (2, 3, 4), (), 2))
PUMA_STEPS = _steps(("3.2.1", (1,), (), 2), ("3.2.2", (2, 3), (), 2), ("3.3.1", (4, 5, 6), (), 2))
BOT1_STEPS = _steps(("3.2.2", (3,), (), 2), ("3.2.2", (1, 2), (), 2), ("3.3.1", (4, 5, 6), (), 2))
BOT2_STEPS = _steps(("3.3.1", (3,), ((1, 2), (4, 5, 6)), 2), ("3.4.6", (1, 2), (), 2), ("3.4.2", (4, 5, 6), (), 2))


def _family(pattern: str, steps: tuple, seed: int) -> Family:
    return Family(_pattern(pattern), steps, seed)


FAMILIES = {
    # -- one family per basic problem's structure: every length nonzero unless the structure
    # needs it zero
    # UR-like: z1 ⊥ z2 ∥ z3 ∥ z4 ⊥ z5ᵃ ⊥ z6; a4 may be nonzero (it lies in the arm's plane)
    "ur": _family("L0P LLA LLA LLP L0P LLF", UR_STEPS, 15),
    # the same with a shoulder offset a1 and a4 = 0
    "ur_a1": _family("LLP LLA LLA L0P L0P LLF", UR_STEPS, 16),
    # Puma-like: z1 ⊥ z2 ∥ z3 ⊥ z4ᵃ ⊥ z5ᵃᵈ ⊥ z6 (a spherical wrist)
    "puma": _family("LLP LLA LLP L0P 00P LLF", PUMA_STEPS, 14),
    # Bot1-like: z1 ∥ z2 ⊥ z3 ∥ z4ᵃ ⊥ z5ᵃᵈ ⊥ z6, θ3 from the translation along axis 1 (via a3)
    "bot1": _family("LLA LLP LLA L0P 00P LLF", BOT1_STEPS, 0),
    # the same with z3 ⊥ z4: θ3 moves the wrist point through d4, not a3
    "bot1_d4": _family("LLA LLP L0P L0P 00P LLF", BOT1_STEPS, 1),
    # Bot2-like: z1 ∥ z2 ⊥ z3 ⊥ z4 ∥ z5 ∥ z6
    "bot2": _family("LLA LLP LLP LLA LLA LLF", BOT2_STEPS, 2),
    # sub-chains of 3, 2, 1 joints: 3.4.3
    "p343": _family("LLA LLA LLP LLA LLP LLF", _steps(
        ("3.3.1", (6,), ((1, 2, 3), (4, 5)), 2), ("3.4.3", (4, 5), (), 2), ("3.4.2", (1, 2, 3), (), 2)), 11),
    # 2, 3, 1: 3.4.4
    "p344": _family("LLA LLP LLA LLA LLP LLF", _steps(
        ("3.3.1", (6,), ((1, 2), (3, 4, 5)), 2), ("3.4.4", (1, 2), (), 2), ("3.4.2", (3, 4, 5), (), 2)), 12),
    # 3, 1, 2: 3.4.5
    "p345": _family("LLA LLA LLP LLP LLA LLF", _steps(
        ("3.3.1", (4,), ((1, 2, 3), (5, 6)), 2), ("3.4.5", (5, 6), (), 2), ("3.4.2", (1, 2, 3), (), 2)), 13),
    # fewer than six joints: the pose over-determines the angles (the solver checks by FK)
    "dof5_343_341": _family("LLA LLP LLA LLP LLF", _steps(
        ("3.3.1", (5,), ((1, 2), (3, 4)), 2), ("3.4.3", (3, 4), (), 2), ("3.4.1", (1, 2), (), 1)), 9),
    "dof5_345_341": _family("LLA LLP LLP LLA LLF", _steps(
        ("3.3.1", (3,), ((1, 2), (4, 5)), 2), ("3.4.5", (4, 5), (), 2), ("3.4.1", (1, 2), (), 1)), 10),
    "dof5_332_343_342": _family("LLA LLA LLP LLA LLF", _steps(
        ("3.3.2", (), ((1, 2, 3), (4, 5)), 1), ("3.4.3", (4, 5), (), 2), ("3.4.2", (1, 2, 3), (), 2)), 8),
    "dof4_332_343_341": _family("LLA LLP LLA LLF", _steps(
        ("3.3.2", (), ((1, 2), (3, 4)), 1), ("3.4.3", (3, 4), (), 2), ("3.4.1", (1, 2), (), 1)), 7),
    "dof3_332_341": _family("LLA LLP LLF", _steps(("3.3.2", (3,), ((1, 2),), 1), ("3.4.1", (1, 2), (), 1)), 5),
    "dof3_332_342": _family("LLA LLA LLF", _steps(("3.3.2", (), ((1, 2, 3),), 1), ("3.4.2", (1, 2, 3), (), 2)), 6),
    "dof2_332_341": _family("LLA LLF", _steps(("3.3.2", (), ((1, 2),), 1), ("3.4.1", (1, 2), (), 1)), 4),
    "dof1_332": _family("LLF", _steps(("3.3.2", (1,), (), 1)), 3),
    # -- the paper's robots: the built-in's zeros, every other length zero or not
    "ur5_like": _family("*0P *LA *LA *0P *0P **F", UR_STEPS, 17),
    "puma560_like": _family("*0P *LA **P L0P 00P **F", PUMA_STEPS, 18),
    "bot1_like": _family("*LA **P *LA *0P 00P **F", BOT1_STEPS, 19),
    "bot2_like": _family("*LA **P **P *LA *LA **F", BOT2_STEPS, 20),
}
# the built-in each paper family is drawn after
PAPER_FAMILIES = {"ur5_like": "ur5", "puma560_like": "puma560", "bot1_like": "bot1", "bot2_like": "bot2"}
assert len({f.seed for f in FAMILIES.values()}) == len(FAMILIES), "two families share a seed"


def steps(plan) -> tuple:
    """A plan's steps as FAMILIES writes them: (problem, type, joints, sums, branches)."""
    return tuple((s.problem, s.type, s.joints, s.sums, s.branches) for s in plan.steps)


# -- one reading of the codes, whatever the source of randomness ----------------------------------
def _robot(name, rows, pick, lengths, *, offsets, spellings=False, anti_parallel=None, base_tool=False):
    """A Robot of the pattern ``rows``. ``pick`` draws: ``pick.choice(seq)``, ``pick.uniform(lo, hi)``,
    ``pick.coin()`` (a fair coin). ``anti_parallel``: None, each "A" row 0° or 180° by a coin;
    False, every one 0° (parallel); True, each 180° by a coin, and at least one of them.

    The draws come in a fixed order: the coins of "A" (unless anti_parallel is False), then per
    row a sign and an angle (whatever its codes: "P" and "F" use them), its lengths, its offset;
    the base and the tool last. The seeded robots of a pattern stay the same from run to run."""
    lo, hi = lengths
    anti = [anti_parallel is not False and pick.coin() for _ in rows]
    parallel = [k for k, row in enumerate(rows) if row[2] == "A"]
    if anti_parallel and parallel and not any(anti[k] for k in parallel):
        anti[parallel[0]] = True

    def length(code):
        if code == "0" or (code == "*" and pick.coin()):
            return 0.0
        return pick.choice((-1.0, 1.0)) * pick.uniform(lo, hi)

    joints = []
    for k, (dc, ac, al) in enumerate(rows):
        sign, angle = pick.choice((1.0, -1.0)), pick.uniform(-math.pi, math.pi)
        if al == "P":
            alpha = sign * math.pi / 2
        elif al == "A":
            alpha = math.pi if anti[k] else 0.0
        elif al == "F":
            alpha = angle
        elif al == "S":
            alpha = pick.choice(ALPHA_SPELLINGS if spellings else ALPHAS)
        else:
            alpha = math.radians(float(al))
        d, a = length(dc), length(ac)
        joints.append(Joint(d, a, alpha, pick.uniform(-math.pi, math.pi) if offsets else 0.0))
    base = tool = None
    if base_tool:
        base = transform(pick.uniform(-1, 1, 3), pick.uniform(-math.pi, math.pi, 3))
        tool = transform(pick.uniform(-0.2, 0.2, 3), pick.uniform(-math.pi, math.pi, 3))
    return Robot(name, joints, base=base, tool=tool)


class _Seeded:
    """Draws from a numpy Generator."""

    def __init__(self, rng: np.random.Generator):
        self.rng = rng

    def choice(self, seq):
        return seq[int(self.rng.choice(len(seq)))]

    def uniform(self, lo: float, hi: float, n: int | None = None):
        return float(self.rng.uniform(lo, hi)) if n is None else self.rng.uniform(lo, hi, n)

    def coin(self) -> bool:
        return bool(self.rng.random() < 0.5)


class _Drawn:
    """Draws from a hypothesis ``draw`` (examples shrink towards zero lengths, alpha 0, ...)."""

    def __init__(self, draw):
        from hypothesis import strategies as st

        self.draw, self.st = draw, st

    def choice(self, seq):
        return self.draw(self.st.sampled_from(seq))

    def uniform(self, lo: float, hi: float, n: int | None = None):
        if n is None:
            return self.draw(self.st.floats(lo, hi))
        return np.array(self.draw(self.st.lists(self.st.floats(lo, hi), min_size=n, max_size=n)))

    def coin(self) -> bool:
        return self.draw(self.st.booleans())


# -- seeded numpy generators ----------------------------------------------------------------------
VARIANTS = ("plain", "mixed")  # plain: alpha 0 for parallel axes, no offsets, no base/tool


def family_robot(family: str, variant: str = "mixed") -> Robot:
    """The robot of a family and variant, the same in every run (the family's seed): lengths
    0.05-0.5 m of either sign. "plain": parallel axes at alpha 0, no offsets, no base or tool.
    "mixed": every parallel pair anti-parallel with probability 1/2 (at least one), random theta
    offsets, random base and tool transforms."""
    f = FAMILIES[family]
    rng = np.random.default_rng([f.seed, VARIANTS.index(variant)])
    mixed = variant == "mixed"
    return _robot(f"{family}_{variant}", f.rows, _Seeded(rng), FAMILY_LENGTHS, offsets=mixed,
                  anti_parallel=mixed, base_tool=mixed)


def random_table(rng: np.random.Generator, n: int = 6) -> Robot:
    """An n-joint DH table of the structural grammar: alpha in {0, ±90°, 180°}, each length zero
    with probability 1/2, otherwise 0.02-1 m of either sign; no offsets."""
    return _robot("random", _pattern(" ".join(["**S"] * n)), _Seeded(rng), BENCH_LENGTHS, offsets=False)


# -- hypothesis strategies ------------------------------------------------------------------------
def dh_tables(max_joints: int = 7, spellings: bool = True):
    """Tables of 1 to max_joints rows: each length zero or 0.02-1 m of either sign, alpha one of
    0, ±90°, 180° (spellings: also written -180°, 270°, 360°), the last row's alpha that or any
    angle, random theta offsets."""
    from hypothesis import strategies as st

    @st.composite
    def tables(draw):
        n = draw(st.integers(1, max_joints))
        rows = _pattern(" ".join(["**S"] * (n - 1) + [draw(st.sampled_from(["**S", "**F"]))]))
        return _robot("random", rows, _Drawn(draw), HYPOTHESIS_LENGTHS, offsets=True, spellings=spellings)

    return tables()


def family_members(family: str):
    """Robots of one family: any lengths its pattern allows (0.02-1 m of either sign), either sign
    of ±90°, 0° or 180° for parallel axes, random offsets, any last alpha."""
    from hypothesis import strategies as st

    @st.composite
    def members(draw):
        return _robot(family, FAMILIES[family].rows, _Drawn(draw), HYPOTHESIS_LENGTHS, offsets=True)

    return members()


def near_misses(extra=()):
    """Structures zero, one or two changes away from an accepted one (a family's pattern, or one
    of the patterns in ``extra``): an alpha set to 0°, ±90° or 180°, a length made zero (or,
    where it was zero, nonzero). Most random tables are refused early; these reach every kind of
    step, and the refusals right next to a plan."""
    from hypothesis import strategies as st

    bases = [f.rows for f in FAMILIES.values()] + [tuple(tuple(r) for r in p) for p in extra]

    @st.composite
    def near(draw):
        rows = [list(r) for r in draw(st.sampled_from(bases))]
        for _ in range(draw(st.integers(0, 2))):
            k = draw(st.integers(0, len(rows) - 1))
            i = draw(st.sampled_from([0, 1, 2]))  # d, a or alpha
            if i == 2:
                rows[k][2] = draw(st.sampled_from([0, 90, -90, 180]))
            else:
                rows[k][i] = "L" if rows[k][i] == "0" else "0"
        return _robot("near", rows, _Drawn(draw), HYPOTHESIS_LENGTHS, offsets=False)

    return near()
