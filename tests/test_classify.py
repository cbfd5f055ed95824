"""The classifier: the paper's decision flow from the DH structure to a Plan of basic
problems, or a NoClosedForm with a reason.

The named robots are checked step by step against the paper (Sections 3-5); the property tests
draw DH tables from the structural grammar (alpha in {0, ±90°, 180°}, lengths zero or not) and
check, numerically on the forward kinematics, the structural claims each step relies on.
Set IKGEN_LONG_TESTS=1 for many more (and non-derandomized) examples.
"""

import json
import math
import os
import time

import numpy as np
import pytest
from hypothesis import HealthCheck, given, note, settings
from hypothesis import strategies as st

from ikgen import Joint, NoClosedForm, Plan, Robot, Step, Tolerance, classify, load
from ikgen.model import dh_matrix
from ikgen.method.structure import DEFAULT_ANGLE_TOL, DEFAULT_LENGTH_TOL, row_shape

from grammar import FAMILIES, PAPER_FAMILIES, dh_tables, family_members, near_misses

LONG = os.environ.get("IKGEN_LONG_TESTS") == "1"
PROPERTY = settings(
    max_examples=3000 if LONG else 150,
    derandomize=not LONG,  # a fixed sequence in CI; fresh examples on a long run
    database=None,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)

UR_FAMILY = ["ur3", "ur3e", "ur5", "ur5e", "ur10", "ur10e", "ur16e", "kingkong", "kingkong_table3"]


def steps(plan):
    """(problem, type, joints, sums, branches) of every step."""
    return [(s.problem, s.type, s.joints, s.sums, s.branches) for s in plan.steps]


def robot(rows, name="arm"):
    """A robot from (d, a, alpha in degrees) rows."""
    return Robot(name, [Joint(d, a, math.radians(al)) for d, a, al in rows])


def with_row(r, k, **changes):
    """A copy of robot r with joint k (0-based) changed; alpha in degrees."""
    js = list(r.joints)
    j = js[k]
    kw = dict(d=j.d, a=j.a, alpha=j.alpha, offset=j.offset)
    if "alpha" in changes:
        changes["alpha"] = math.radians(changes["alpha"])
    kw.update(changes)
    js[k] = Joint(**kw)
    return r.replace(joints=js)


def no_closed_form(r, tol=None):
    with pytest.raises(NoClosedForm) as info:
        classify(r, tol)
    e = info.value
    assert isinstance(e.reason, str) and e.reason and e.reason == str(e)
    return e


UR_STEPS = [
    ("3.2.1", 1, (1,), (), 2),
    ("3.3.1", 2, (5, 6), ((2, 3, 4),), 2),
    ("3.4.2", 3, (2, 3, 4), (), 2),
]


# -- the paper's robots --------------------------------------------------------------------------
@pytest.mark.parametrize("name", UR_FAMILY)
def test_ur_family_and_kingkong(name):
    """Section 5.4: θ1 by 3.2.1, θ2+θ3+θ4, θ5, θ6 by 3.3.1, then θ2, θ3, θ4 by 3.4.2."""
    plan = classify(load(name))
    assert steps(plan) == UR_STEPS
    assert plan.max_solutions == 8
    assert plan.relations == "z1ᵃ ⊥ z2 ∥ z3 ∥ z4ᵃ ⊥ z5ᵃ ⊥ z6"
    assert plan.dof == 6 and plan.robot == name
    assert plan.steps[0].note == "D = d2+d3+d4"


@pytest.mark.parametrize("name", ["puma560", "puma560_paper"])
def test_puma560(name):
    """Section 5.3: θ1 by 3.2.1, θ2, θ3 by a translation step (3.2.2), θ4-θ6 by 3.3.1."""
    plan = classify(load(name))
    assert steps(plan) == [
        ("3.2.1", 1, (1,), (), 2),
        ("3.2.2", 1, (2, 3), (), 2),
        ("3.3.1", 2, (4, 5, 6), (), 2),
    ]
    assert plan.max_solutions == 8
    assert plan.steps[0].note == "D = d2+d3"


@pytest.mark.parametrize("name", ["bot1", "bot1_changed"])
def test_bot1(name):
    """Section 5.2 (Tables 10 and 12): θ1-θ3 by 3.2.2 (θ3 from the translation along axis 1,
    then θ1, θ2 as a planar two-link), θ4-θ6 by the rotation step."""
    plan = classify(load(name))
    assert steps(plan) == [
        ("3.2.2", 1, (3,), (), 2),
        ("3.2.2", 1, (1, 2), (), 2),
        ("3.3.1", 2, (4, 5, 6), (), 2),
    ]
    assert plan.steps[0].data.part == "axial" and plan.steps[1].data.part == "planar"
    assert plan.max_solutions == 8


def test_bot2():
    """Table 14: the three sub-chain sums by 3.3.1, then 3.4.6 (θ1, θ2) and 3.4.2 (θ4-θ6)."""
    plan = classify(load("bot2"))
    assert steps(plan) == [
        ("3.3.1", 2, (3,), ((1, 2), (4, 5, 6)), 2),
        ("3.4.6", 3, (1, 2), (), 2),
        ("3.4.2", 3, (4, 5, 6), (), 2),
    ]
    assert plan.max_solutions == 8
    assert plan.relations == "z1 ∥ z2 ⊥ z3 ⊥ z4 ∥ z5 ∥ z6"


def test_table7_three_parallel_joints():
    plan = classify(load("table7"))
    assert steps(plan) == [("3.3.2", 2, (), ((1, 2, 3),), 1), ("3.4.2", 3, (1, 2, 3), (), 2)]
    assert plan.max_solutions == 2
    assert "single sub-chain" in plan.steps[0].note


def test_table9_four_parallel_joints_has_no_closed_form():
    e = no_closed_form(load("table9"))
    assert "[3, 0, 0]" in e.reason
    assert e.step == 1  # after the rotation step solved the sum
    assert set(e.joints) <= {1, 2, 3, 4} and e.joints


def test_pieper_counter_example_1():
    """Table 1: three parallel joints first while the rotation has four unknowns."""
    e = no_closed_form(load("pieper_pc1"))
    assert "axes 1, 2 and 3 are parallel" in e.reason and "Pieper" in e.reason
    assert e.step == 0 and e.joints == (1, 2, 3, 4, 5, 6)


def test_pieper_counter_example_2():
    """Table 2: z1 ∥ z2 ∥ z3 ⊥ z4 ∥ z5 ∥ z6: the rotation leaves [2, 2, 0] unknowns."""
    e = no_closed_form(load("pieper_pc2"))
    assert "[2, 2, 0]" in e.reason and "sub-chain" in e.reason
    assert e.step == 1


def test_eight_joints_are_redundant():
    r = robot([(0.3, 0, 90), (0, 0.4, 0), (0, 0.3, 0), (0.1, 0, 90), (0.1, 0, -90), (0.1, 0, 90), (0.1, 0, 0),
               (0.1, 0, 0)])
    e = no_closed_form(r)
    assert "redundant" in e.reason and "8 joints" in e.reason
    assert e.step == 0 and e.joints == tuple(range(1, 9))


def test_every_builtin_classifies_or_says_why():
    from ikgen.robotfile import builtin_robots

    outcome = {}
    for r in builtin_robots():
        try:
            outcome[r.name] = classify(r).max_solutions
        except NoClosedForm:
            outcome[r.name] = None
    assert {n for n, v in outcome.items() if v is None} == {"table9", "pieper_pc1", "pieper_pc2"}


# -- low-DOF robots ------------------------------------------------------------------------------
def test_one_joint():
    plan = classify(robot([(0.1, 0.2, 0)]))
    assert steps(plan) == [("3.3.2", 2, (1,), (), 1)]
    assert plan.max_solutions == 1 and plan.relations == "z1"


def test_planar_2r():
    plan = classify(robot([(0, 0.3, 0), (0, 0.2, 0)]))
    assert steps(plan) == [("3.3.2", 2, (), ((1, 2),), 1), ("3.4.1", 3, (1, 2), (), 1)]
    assert plan.max_solutions == 1


def test_planar_2r_with_coincident_axes_is_degenerate():
    e = no_closed_form(robot([(0, 0, 0), (0, 0.2, 0)]))
    assert "a1 = 0" in e.reason


def test_perpendicular_2r_is_solved_by_the_rotation():
    plan = classify(robot([(0.1, 0.3, 90), (0, 0.2, 0)]))
    assert steps(plan) == [("3.3.2", 2, (1, 2), (), 1)]


def test_rrr_elbow_arm():
    """α = 90, 0, 0: the rotation gives θ1 and θ2+θ3, the plane the rest (3.4.1)."""
    plan = classify(robot([(0.3, 0, 90), (0, 0.4, 0), (0, 0.3, 0)]))
    assert steps(plan) == [("3.3.2", 2, (1,), ((2, 3),), 1), ("3.4.1", 3, (2, 3), (), 1)]
    assert plan.relations == "z1ᵃ ⊥ z2 ∥ z3"


def test_spherical_wrist_alone():
    plan = classify(robot([(0.3, 0, -90), (0, 0, 90), (0.1, 0, 0)]))
    assert steps(plan) == [("3.3.1", 2, (1, 2, 3), (), 2)]


def test_four_joints_two_pairs_of_parallel_axes():
    """z1 ∥ z2 ⊥ z3 ∥ z4: [1, 1, 0] after the rotation: 3.4.3, then 3.4.1."""
    plan = classify(robot([(0.3, 0.4, 0), (0, 0.3, 90), (0.1, 0.1, 0), (0.1, 0.1, 0)]))
    assert steps(plan) == [
        ("3.3.2", 2, (), ((1, 2), (3, 4)), 1),
        ("3.4.3", 3, (3, 4), (), 2),
        ("3.4.1", 3, (1, 2), (), 1),
    ]


def test_four_parallel_joints_have_no_closed_form():
    e = no_closed_form(robot([(0.3, 0.4, 0), (0, 0.3, 0), (0.1, 0.1, 0), (0.1, 0, 0)]))
    assert "[3, 0, 0]" in e.reason


def test_ur5_without_its_last_joint():
    """Five joints, i - P = 3: no translation step; the rotation, then the planar two-link."""
    plan = classify(load("ur5").replace(joints=load("ur5").joints[:5]))
    assert steps(plan) == [("3.3.1", 2, (1, 5), ((2, 3, 4),), 2), ("3.4.2", 3, (2, 3, 4), (), 2)]
    assert plan.max_solutions == 4


def test_ur5_without_its_last_two_joints():
    plan = classify(load("ur5").replace(joints=load("ur5").joints[:4]))
    assert steps(plan) == [("3.3.2", 2, (1,), ((2, 3, 4),), 1), ("3.4.2", 3, (2, 3, 4), (), 2)]


def test_puma560_without_its_last_joint():
    """i - P = 4: θ1 by 3.2.1 still; then the rotation gives θ2+θ3, θ4, θ5 and 3.4.1 θ2."""
    plan = classify(load("puma560").replace(joints=load("puma560").joints[:5]))
    assert steps(plan) == [
        ("3.2.1", 1, (1,), (), 2),
        ("3.3.1", 2, (4, 5), ((2, 3),), 2),
        ("3.4.1", 3, (2, 3), (), 1),
    ]


def test_four_perpendicular_joints():
    """i - P = 4 > 3: θ1 by 3.2.1 (which needs a3 = 0), then the rotation gives θ2, θ3, θ4."""
    plan = classify(robot([(0.3, 0, 90), (0.1, 0.3, 90), (0.1, 0, 90), (0.1, 0.1, 0)]))
    assert steps(plan) == [("3.2.1", 1, (1,), (), 2), ("3.3.1", 2, (2, 3, 4), (), 2)]


# -- every sub-chain problem, by the lengths [s1, s2, s3] left after the rotation ------------------
SUB_CHAIN_CASES = [
    # alphas (degrees; the last is free), expected steps
    ([0, 0, 90, 0, 90, 0], [("3.3.1", 2, (6,), ((1, 2, 3), (4, 5)), 2), ("3.4.3", 3, (4, 5), (), 2),
                            ("3.4.2", 3, (1, 2, 3), (), 2)]),  # [2, 1, 0]
    ([0, 90, 0, 90, 0], [("3.3.1", 2, (5,), ((1, 2), (3, 4)), 2), ("3.4.3", 3, (3, 4), (), 2),
                         ("3.4.1", 3, (1, 2), (), 1)]),  # [1, 1, 0]
    ([0, 90, 0, 0, 90, 0], [("3.3.1", 2, (6,), ((1, 2), (3, 4, 5)), 2), ("3.4.4", 3, (1, 2), (), 2),
                            ("3.4.2", 3, (3, 4, 5), (), 2)]),  # [1, 2, 0]
    ([0, 0, 90, 90, 0, 0], [("3.3.1", 2, (4,), ((1, 2, 3), (5, 6)), 2), ("3.4.5", 3, (5, 6), (), 2),
                            ("3.4.2", 3, (1, 2, 3), (), 2)]),  # [2, 0, 1]
    ([0, 90, 90, 0, 0], [("3.3.1", 2, (3,), ((1, 2), (4, 5)), 2), ("3.4.5", 3, (4, 5), (), 2),
                         ("3.4.1", 3, (1, 2), (), 1)]),  # [1, 0, 1]
    ([0, -90, 90, 0, 0, 0], [("3.3.1", 2, (3,), ((1, 2), (4, 5, 6)), 2), ("3.4.6", 3, (1, 2), (), 2),
                             ("3.4.2", 3, (4, 5, 6), (), 2)]),  # [1, 0, 2], Bot2
    # a first sub-chain of one joint is known after the rotation: reduce the robot by it
    ([90, 0, 0, 90, 0, 0], [("3.3.1", 2, (1,), ((2, 3, 4), (5, 6)), 2), ("3.4.3", 3, (5, 6), (), 2),
                            ("3.4.2", 3, (2, 3, 4), (), 2)]),  # [0, 2, 1] -> [2, 1, 0]
    ([90, 0, 90, 0, 0, 0], [("3.3.1", 2, (1,), ((2, 3), (4, 5, 6)), 2), ("3.4.4", 3, (2, 3), (), 2),
                            ("3.4.2", 3, (4, 5, 6), (), 2)]),  # [0, 1, 2] -> [1, 2, 0]
]


@pytest.mark.parametrize("alphas,expected", SUB_CHAIN_CASES, ids=[
    "3.4.3-[2,1,0]", "3.4.3-[1,1,0]", "3.4.4-[1,2,0]", "3.4.5-[2,0,1]", "3.4.5-[1,0,1]", "3.4.6-[1,0,2]",
    "[0,2,1]", "[0,1,2]"])
def test_every_sub_chain_problem(alphas, expected):
    lengths = [0.31, 0.17, 0.23, 0.29, 0.13, 0.19]
    r = robot([(lengths[k], lengths[-1 - k], al) for k, al in enumerate(alphas)])
    plan = classify(r)
    assert steps(plan) == expected
    check_step_claims(ideal(r), plan)


@pytest.mark.parametrize("alphas,left", [
    ([0, 90, 0, 90, 0, 0], "[1, 1, 1]"),  # the paper: too complex for a closed form
    ([0, 0, 90, 0, 0, 0], "[2, 2, 0]"),
    ([0, 0, 0, 90, 90, 0], "[3, 0, 0]"),
    ([0, 0, 0, 90, 0, 0], "[3, 1, 0]"),
])
def test_sub_chain_lengths_without_a_basic_problem(alphas, left):
    e = no_closed_form(robot([(0.1, 0.2, al) for al in alphas]))
    assert left in e.reason


# -- anti-parallel axes, wrapped angles, the free last alpha --------------------------------------
def test_antiparallel_is_parallel():
    """α2 = 180° instead of 0: z2 and z3 still parallel (pointing opposite ways)."""
    ur5 = load("ur5")
    flipped = with_row(ur5, 1, alpha=180)
    plan = classify(flipped)
    assert steps(plan) == UR_STEPS
    assert plan.relations == "z1ᵃ ⊥ z2 ∥⁻ z3 ∥ z4ᵃ ⊥ z5ᵃ ⊥ z6"
    for al in (-180, 540):
        assert steps(classify(with_row(ur5, 1, alpha=al))) == UR_STEPS


def test_antiparallel_in_bot1_and_bot2():
    b1 = with_row(load("bot1"), 0, alpha=180)
    assert steps(classify(b1)) == steps(classify(load("bot1")))
    assert "alpha1 = 180°" in classify(b1).steps[0].facts[0]
    b2 = with_row(with_row(load("bot2"), 3, alpha=180), 4, alpha=-180)
    assert steps(classify(b2)) == steps(classify(load("bot2")))


def test_alpha_written_as_270_or_minus_270():
    ur5 = load("ur5")
    assert steps(classify(with_row(ur5, 4, alpha=270))) == UR_STEPS  # 270° = -90°
    assert steps(classify(with_row(ur5, 0, alpha=-270))) == UR_STEPS  # -270° = 90°
    assert steps(classify(with_row(ur5, 1, alpha=360))) == UR_STEPS


@pytest.mark.parametrize("alpha6", [37, 0, 90, -123.4])
def test_last_alpha_is_never_restricted(alpha6):
    plan = classify(with_row(load("ur5"), 5, alpha=alpha6))
    assert steps(plan) == UR_STEPS
    assert plan.relations == "z1ᵃ ⊥ z2 ∥ z3 ∥ z4ᵃ ⊥ z5ᵃ ⊥ z6"


def test_last_row_lengths_are_never_restricted():
    plan = classify(with_row(with_row(load("puma560"), 5, d=0.3, a=0.2), 5, alpha=12))
    assert [s.problem for s in plan.steps] == ["3.2.1", "3.2.2", "3.3.1"]


def test_offsets_do_not_matter():
    r = load("bot2")
    shifted = r.replace(joints=[Joint(j.d, j.a, j.alpha, offset=0.3 * (k + 1)) for k, j in enumerate(r.joints)])
    assert steps(classify(shifted)) == steps(classify(r))


def test_base_and_tool_do_not_matter():
    from ikgen import transform

    r = load("ur5").replace(base=transform((0.1, 0.2, 0.3), (0.1, 0.2, 0.3)), tool=transform((0, 0, 0.15), (0, 1.0, 0)))
    assert steps(classify(r)) == UR_STEPS


# -- tolerance -----------------------------------------------------------------------------------
def test_default_tolerance_takes_calibrated_arms_and_is_carried_in_the_plan():
    plan = classify(load("ur5"))
    assert plan.tolerance == Tolerance() == Tolerance(DEFAULT_ANGLE_TOL, DEFAULT_LENGTH_TOL)
    # loose enough for a calibrated arm's deviations (about 1e-3 rad and 1 mm), which the
    # solver then refines its answers on; an exactly structured arm has no deviation at all
    assert DEFAULT_ANGLE_TOL == 1e-3 and DEFAULT_LENGTH_TOL == 1e-3
    assert plan.deviation is None and not plan.refined
    tol = Tolerance(angle=1e-4, length=1e-5)
    plan = classify(load("ur5"), tol)
    assert plan.tolerance == tol
    assert plan.to_dict()["tolerance"] == {"angle": 1e-4, "length": 1e-5}


@pytest.mark.parametrize("k", [0, 1, 3, 4])  # rows with alpha 90, 0, 90, -90
def test_alpha_within_the_tolerance_counts_as_the_ideal_value(k):
    ur5 = load("ur5")
    near = with_row(ur5, k, alpha=math.degrees(ur5.joints[k].alpha + 0.5 * DEFAULT_ANGLE_TOL))
    assert near.joints[k].alpha != ur5.joints[k].alpha
    plan = classify(near)
    assert steps(plan) == UR_STEPS and plan.refined  # the exact alpha is the answer's
    off = 1e-6
    far = with_row(ur5, k, alpha=math.degrees(ur5.joints[k].alpha - off))
    e = no_closed_form(far, Tolerance(angle=1e-7))
    assert f"alpha{k + 1} (joint {k + 1})" in e.reason and f"axes {k + 1} and {k + 2}" in e.reason
    assert "1e-06 rad from" in e.reason  # how far, so the value never reads as the ideal one
    plan = classify(far, Tolerance(angle=1e-5))
    assert steps(plan) == UR_STEPS and plan.tolerance.angle == 1e-5


def test_alpha_far_from_every_ideal_value_names_the_joint():
    e = no_closed_form(with_row(load("puma560"), 2, alpha=45))
    assert "alpha3 (joint 3) = 45°" in e.reason and "axes 3 and 4" in e.reason
    assert "neither parallel nor perpendicular" in e.reason
    two = with_row(with_row(load("ur5"), 1, alpha=30), 3, alpha=60)
    e = no_closed_form(two)
    assert "alpha2 (joint 2) = 30°" in e.reason and "alpha4 (joint 4) = 60°" in e.reason


def test_alpha_just_off_180_reads_as_off_180():
    e = no_closed_form(with_row(load("ur5"), 1, alpha=-179.9))
    assert "-179.9°" in e.reason and "from 180°" in e.reason


def test_length_within_the_tolerance_counts_as_zero():
    ur5 = load("ur5")
    tiny = with_row(ur5, 4, a=1e-12)  # a5: 3.2.1 needs it 0
    assert steps(classify(tiny)) == UR_STEPS
    small = with_row(ur5, 4, a=1e-4)
    e = no_closed_form(small, Tolerance(length=1e-5))
    assert "a5" in e.reason
    assert steps(classify(small)) == UR_STEPS
    e = no_closed_form(with_row(ur5, 4, a=2e-3))  # beyond the default
    assert "a5" in e.reason


def test_length_tolerance_never_hides_a_degenerate_robot():
    """Six perpendicular axes with axes 3-6 through one point: a 4-axis wrist, degenerate. With
    d4 = 5e-4 and a length tolerance of 1e-3 the structure reads d4 = 0, and so must the check
    for degeneracy (it once used the real d4 and gave this robot a 16-solution plan)."""
    rows = [(0.3, 0.1, 90), (0.1, 0.4, 90), (0.2, 0, 90), (5e-4, 0, 90), (0, 0, 90), (0.1, 0.1, 0)]
    e = no_closed_form(robot(rows), Tolerance(length=1e-3))
    assert "degenerate" in e.reason and "rank 5 < 6" in e.reason


def test_degenerate_robots_are_refused():
    # a2 = 0 with z2 ∥ z3: θ2 would not move the wrist of the planar chain
    e = no_closed_form(with_row(load("ur5"), 1, a=0.0))
    assert "a2 = 0" in e.reason
    # Bot1 with a1 = 0: axes 1 and 2 coincide
    e = no_closed_form(with_row(load("bot1"), 0, a=0.0))
    assert "coincide" in e.reason


# -- a Plan is data ------------------------------------------------------------------------------
PLAN_ROBOTS = ["ur5", "puma560", "bot1", "bot1_changed", "bot2", "table7"]


def json_round_trip(plan):
    return Plan.from_dict(json.loads(json.dumps(plan.to_dict())))


@pytest.mark.parametrize("name", PLAN_ROBOTS)
def test_plan_json_round_trip(name):
    plan = classify(load(name), Tolerance(angle=2e-9, length=3e-9))
    back = json_round_trip(plan)
    assert back.to_dict() == plan.to_dict()
    assert back == plan
    assert back.max_solutions == plan.max_solutions
    assert back.tolerance == Tolerance(angle=2e-9, length=3e-9)
    assert [s.data for s in back.steps] == [s.data for s in plan.steps]


@pytest.mark.parametrize("name", PLAN_ROBOTS)
def test_plan_dict_fields(name):
    plan = classify(load(name))
    d = plan.to_dict()
    assert d["closed_form"] is True and d["format"] == 1
    assert d["robot"] == name and d["dof"] == (3 if name == "table7" else 6)
    assert d["max_solutions"] == plan.max_solutions == math.prod(s["branches"] for s in d["steps"])
    for s in d["steps"]:
        assert s["problem"] in PROBLEM_TYPES
        assert s["type"] in (1, 2, 3) and s["type"] == int(s["problem"][2]) - 1  # 3.2.x, 3.3.x, 3.4.x
        assert s["branches"] in (1, 2)
        assert all(1 <= j <= d["dof"] for j in s["joints"])
        assert all(1 <= j <= d["dof"] for c in s["sums"] for j in c)
        assert isinstance(s["facts"], list) and all(isinstance(f, str) for f in s["facts"])


def test_step_describe_lines():
    lines = classify(load("ur5")).describe().splitlines()
    assert lines == [
        "1. θ1 by 3.2.1 (translation, D = d2+d3+d4), 2 branches",
        "2. θ2+θ3+θ4, θ5, θ6 by 3.3.1 (rotation, three mutually perpendicular sub-chains), 2 branches",
        "3. θ2, θ3, θ4 by 3.4.2 (sub-chains, planar two-link, law of cosines), 2 branches",
        "at most 8 solutions",
    ]
    assert classify(robot([(0, 0.3, 0), (0, 0.2, 0)])).describe().endswith("at most 1 solution")


def test_step_from_dict_minimal():
    s = Step.from_dict({"problem": "3.4.1", "type": 3, "joints": [1, 2], "branches": 1})
    assert s == Step("3.4.1", 3, (1, 2), 1)
    assert s.sums == () and s.facts == () and s.note == "" and s.data is None
    assert s.to_dict()["data"] == {}


# -- property tests: random DH tables from the structural grammar ---------------------------------
PAPER_PROBLEMS = {"3.2.1", "3.2.2", "3.3.1", "3.3.2", "3.4.1", "3.4.2", "3.4.3", "3.4.4", "3.4.5", "3.4.6"}
# each revolute problem's type: the paper's from its number; S.1 (beyond the paper) a translation one
PROBLEM_TYPES = {**{p: int(p[2]) - 1 for p in PAPER_PROBLEMS}, "S.1": 1}
def ideal(r, tol=Tolerance()):
    """The robot as the classifier sees it: alpha snapped, zero lengths exactly zero, no offsets."""
    rows = []
    for k, j in enumerate(r.joints):
        sh = row_shape(j.alpha, j.a, j.d, tol)
        al = sh.alpha if sh.relation != "other" else j.alpha
        rows.append(Joint(0.0 if sh.d_zero else j.d, 0.0 if sh.a_zero else j.a, al))
    return Robot("ideal", rows)


def frames(r, q):
    """frames[k] = A_1 ... A_k (frames[0] is the identity), for a batch q (N, n)."""
    t = np.broadcast_to(np.eye(4), (q.shape[0], 4, 4))
    out = [t]
    for k, j in enumerate(r.joints):
        t = t @ dh_matrix(q[:, k], j.d, j.a, j.alpha)
        out.append(t)
    return out


def in_frame(f, p):
    """Points p (N, 3) in frames f (N, 4, 4)."""
    r, o = f[:, :3, :3], f[:, :3, 3]
    return np.einsum("nji,nj->ni", r, p - o)


def assert_depends_only_on(r, value, keep, n_samples=6, rng=None):
    """value(frames) -> (N, m) must not change when every joint not in ``keep`` (0-based) moves."""
    rng = rng or np.random.default_rng(7)
    q = rng.uniform(-math.pi, math.pi, (n_samples, r.dof))
    q2 = rng.uniform(-math.pi, math.pi, (n_samples, r.dof))
    q2[:, list(keep)] = q[:, list(keep)]
    v1, v2 = value(frames(r, q)), value(frames(r, q2))
    assert np.allclose(v1, v2, atol=1e-9 * r.scale), (keep, v1, v2)


def check_step_claims(r, plan):
    """The structural claims each step relies on, checked numerically on the (ideal) FK.

    Type 1 works on the wrist point O_{n-1} (the last row decoupled); type 2 on the rotation.
    """
    n = r.dof
    wrist = lambda f: f[n - 1][:, :3, 3]  # noqa: E731
    axial_at = set()
    for st_ in plan.steps:
        if st_.type == 1:
            s = st_.data.start
            if st_.problem == "S.1":
                # in the frame after joint s+1: the wrist point's distance to its origin (the point
                # where axes s+1 and s+2 meet) and its component along axis s+2 depend on θ_{s+3} only
                if st_.data.part == "elbow":
                    assert_depends_only_on(r, lambda f: np.linalg.norm(in_frame(f[s + 1], wrist(f)), axis=-1),
                                           keep=(s + 2,))
                elif st_.data.part == "axial":
                    assert_depends_only_on(r, lambda f: in_frame(f[s + 1], wrist(f))[:, 2], keep=(s + 2,))
                else:  # and the point itself on joints s+2, s+3 only
                    assert_depends_only_on(r, lambda f: in_frame(f[s + 1], wrist(f)), keep=(s + 1, s + 2))
            elif st_.problem == "3.2.1":
                # Equation 14: along axis s+2, in the frame after joint s+1, the wrist point is constant
                assert_depends_only_on(r, lambda f: in_frame(f[s + 1], wrist(f))[:, 2], keep=())
            elif st_.data.part == "axial":
                axial_at.add(s)
                # along the common axis of joints s+1, s+2 only θ_{s+3} moves the wrist point
                assert_depends_only_on(r, lambda f: in_frame(f[s], wrist(f))[:, 2], keep=(s + 2,))
            else:
                keep = (s, s + 1, s + 2) if s in axial_at else (s, s + 1)
                assert_depends_only_on(r, lambda f: in_frame(f[s], wrist(f)), keep=keep)
        elif st_.type == 2:
            s = st_.data.start
            chains = [list(c) for c in st_.data.chains]
            # the rotation of the reduced robot depends only on the sub-chain sums: move the
            # joints inside each chain, keeping its sum (signed: after an alpha = 180° row the
            # next axis points the other way, Rotz(a) Rotx(π) Rotz(b) = Rotz(a - b) Rotx(π))
            rng = np.random.default_rng(11)
            q = rng.uniform(-math.pi, math.pi, (6, n))
            q2 = q.copy()
            for c in chains:
                sign = [1.0]
                for k in c[:-1]:
                    sign.append(sign[-1] * (-1.0 if abs(abs(r.joints[k].alpha) - math.pi) < 1e-12 else 1.0))
                delta = rng.uniform(-math.pi, math.pi, (6, len(c)))
                delta[:, -1] = -sign[-1] * (delta[:, :-1] * sign[:-1]).sum(axis=1)
                q2[:, c] += delta
            q2[:, :s] = rng.uniform(-math.pi, math.pi, (6, s))
            rel = lambda f: np.einsum("nji,njk->nik", f[s][:, :3, :3], f[n][:, :3, :3])  # noqa: E731
            assert np.allclose(rel(frames(r, q)), rel(frames(r, q2)), atol=1e-9)


def check_plan_shape(r, plan):
    n = r.dof
    assert plan.dof == n and 1 <= len(plan.steps)
    types = [s.type for s in plan.steps]
    assert types == sorted(types) and types.count(2) == 1  # translation steps, one rotation, sub-chains
    solved = [j for s in plan.steps for j in s.joints]
    assert sorted(solved) == list(range(1, n + 1))  # every joint exactly once
    assert plan.max_solutions == math.prod(s.branches for s in plan.steps)
    for s in plan.steps:
        assert s.type == PROBLEM_TYPES[s.problem]
        assert s.branches in (1, 2)
        assert all(1 <= j <= n for j in s.joints)
        assert list(s.joints) == sorted(s.joints)
    rot = next(s for s in plan.steps if s.type == 2)
    start = rot.data.start
    assert all(s.data.start < start for s in plan.steps if s.type == 1)
    # the rotation covers the unsolved joints start+1..n: single-joint chains solved, longer ones summed
    covered = sorted(list(rot.joints) + [j for c in rot.sums for j in c])
    assert covered == list(range(start + 1, n + 1))
    assert all(len(c) >= 2 and list(c) == list(range(c[0], c[-1] + 1)) for c in rot.sums)
    assert rot.problem == ("3.3.1" if len(rot.sums) + len(rot.joints) == 3 else "3.3.2")
    assert rot.branches == (2 if rot.problem == "3.3.1" else 1)


def check_outcome(r):
    """classify(r) is a consistent Plan or a NoClosedForm with a reason, and quick."""
    note(repr([(j.d, j.a, round(math.degrees(j.alpha), 3)) for j in r.joints]))
    t0 = time.perf_counter()
    try:
        plan = classify(r)
    except NoClosedForm as e:
        assert time.perf_counter() - t0 < 0.25
        assert isinstance(e.reason, str) and len(e.reason) > 20
        assert e.joints and all(1 <= j <= r.dof for j in e.joints)
        assert 0 <= e.step <= r.dof
        if r.dof > 7:
            assert "redundant" in e.reason
        elif r.dof == 7:  # every joint the classifier tries as the locked one, with its reason
            assert "no joint tried as the locked one" in e.reason and "joint 7: with joint 7 locked" in e.reason
        return None
    assert time.perf_counter() - t0 < 0.25
    assert r.dof <= 6 or (r.dof == 7 and len(plan.locked) == 1)
    note(plan.describe())
    solved = r
    if plan.locked:  # the steps are the rest of the chain's
        from ikgen.method.lock import lock

        solved = lock(r, plan.locked).chain
    if plan.reversed:  # the steps are the chain's read from tool to base
        from ikgen.method.reverse import reversed_robot

        solved = reversed_robot(solved).nominal
    check_plan_shape(solved, plan)
    check_step_claims(ideal(solved), plan)
    assert json_round_trip(plan).to_dict() == plan.to_dict()
    assert classify(r) == plan  # deterministic
    return plan


@PROPERTY
@given(dh_tables())
def test_random_tables_give_a_plan_or_a_reason(r):
    check_outcome(r)


# -- structure, never numbers ---------------------------------------------------------------------
@pytest.mark.parametrize("family", sorted(FAMILIES))
@settings(PROPERTY, max_examples=300 if LONG else 25)
@given(data=st.data())
def test_random_lengths_give_the_same_plan(family, data):
    """Any nonzero lengths (and signs of ±90°, 0 or 180° for parallel, offsets, the last row)
    give the family's plan: the classifier reads structure, never numbers."""
    r = data.draw(family_members(family))
    plan = classify(r)
    assert steps(plan) == list(FAMILIES[family].steps)
    check_step_claims(ideal(r), plan)


def test_paper_families_match_their_builtins():
    for family, name in PAPER_FAMILIES.items():
        assert steps(classify(load(name))) == list(FAMILIES[family].steps)


# the sub-chain structures above, every length zero or not, join the families as starting points
near_a_family = near_misses(extra=[[("*", "*", al) for al in alphas] for alphas, _ in SUB_CHAIN_CASES])


@settings(PROPERTY, max_examples=3000 if LONG else 200)
@given(near_a_family)
def test_tables_near_a_family_give_a_plan_or_a_reason(r):
    check_outcome(r)
