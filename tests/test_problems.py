"""The registry of basic problems (ikgen.method.problems): every problem has a rule, a step
data class and a lowering; its data round-trips through JSON in the shape `ikgen classify
--json` prints; the type-3 table is defined once and is what classify, its refusal text and the
projection checks use; and a problem added to the registry is used without touching classify."""

import dataclasses
import json
import math
import re

import pytest

from ikgen import Joint, NoClosedForm, Plan, Robot, Step, classify, load
from ikgen.method.plan import StepData
from ikgen.method.problems import PROBLEMS, of_type, type3_table
from ikgen.method.problems.base import (Problem, RotationProblem, SubChainProblem, TranslationProblem, Type3Entry,
                                        j1)
from ikgen.method.problems.projected import ProjectedData


def robot(rows, types=None):
    """(d, a, alpha in degrees) rows."""
    types = types or ["revolute"] * len(rows)
    return Robot("t", [Joint(d, a, math.radians(al), 0.0, t) for (d, a, al), t in zip(rows, types)])


# Robots whose plans reach every registered problem (the built-ins leave 3.4.1, 3.4.3-3.4.5 out).
REACH = {
    "3.4.1": robot([(0, 0.3, 0), (0, 0, 0)]),
    "3.4.3": robot([(0.1, 0.1, 0), (0.1, 0, -90), (0.1, 0.3, 0), (0.1, 0.1, 0)]),
    "3.4.4": robot([(0, 0.2, 0), (0, 0, 90), (0.5, 0.9, 180), (0, 0.7, 180), (0.8, 0.5, 90), (0, 0.1, -90)]),
    "3.4.5": robot([(0, 0.2, 180), (0, 0.1, 90), (0.2, 0, -90), (0, 0.9, 180), (0, 0.6, 180)]),
}
BUILTINS = ["ur5", "puma560", "bot2", "table7", "stanford", "gantry3", "gantry6", "scara_ls6", "iiwa14"]
# three sub-chains of two parallel joints each: [1, 1, 1] unknowns after the rotation
REM_111 = robot([(0, 0.2, 0), (0, 0.3, 90), (0, 0.2, 0), (0, 0.3, 90), (0, 0.2, 0), (0, 0.3, 0)])


def all_plans():
    return [classify(r) for r in REACH.values()] + [classify(load(n)) for n in BUILTINS]


def steps_by_problem():
    out = {}
    for plan in all_plans():
        for st in plan.steps:
            out.setdefault(st.problem, []).append(st)
    return out


# -- the registry itself ---------------------------------------------------------------------------
def test_registry_holds_every_basic_problem_once_in_the_order_classify_tries_them():
    assert list(PROBLEMS) == ["P.1", "P.2", "S.1", "3.2.1", "3.2.2", "3.3.1", "3.3.2",
                              "3.4.1", "3.4.2", "3.4.3", "3.4.4", "3.4.5", "3.4.6", "P.3"]
    assert all(key == p.id for key, p in PROBLEMS.items())
    types = [p.type for p in PROBLEMS.values()]
    assert types == sorted(types)  # translation, rotation, sub-chains
    assert [p.id for p in of_type(1)] == ["P.1", "P.2", "S.1", "3.2.1", "3.2.2"]
    assert [p.id for p in of_type(2)] == ["3.3.1", "3.3.2"]


@pytest.mark.parametrize("pid", list(PROBLEMS))
def test_every_problem_has_a_rule_a_data_class_and_a_lowering(pid):
    p = PROBLEMS[pid]
    assert isinstance(p, Problem) and p.type in (1, 2, 3)
    base = {1: TranslationProblem, 2: RotationProblem, 3: SubChainProblem}[p.type]
    assert isinstance(p, base)
    # the data: a frozen dataclass of its own
    assert issubclass(p.Data, StepData) and p.Data is not StepData and dataclasses.is_dataclass(p.Data)
    assert p.Data.__dataclass_params__.frozen
    # the lowering
    assert type(p).lower is not Problem.lower
    # the rule
    if p.type in (1, 2):
        assert type(p).applies is not base.applies and type(p).classify is not base.classify
    elif p.table:
        assert type(p).classify is not SubChainProblem.classify
    else:  # a type-3 problem outside the table (P.3): checks the sub-chains, adds its steps last
        assert type(p).check_chains is not SubChainProblem.check_chains
        assert type(p).finish is not SubChainProblem.finish


def test_only_s1_3_4_5_and_3_4_6_need_the_final_fk_check():
    # their coefficient vanishes at run time in singular poses, where the angle is a guess
    assert [p.id for p in PROBLEMS.values() if p.needs_verify] == ["S.1", "3.4.5", "3.4.6"]


# -- typed step data, JSON as before -----------------------------------------------------------------
# each problem's "data" keys in `ikgen classify --json` ("prismatic" follows when the robot slides)
JSON_KEYS = {
    "P.1": ["start", "count"], "P.2": ["start"], "S.1": ["start", "part"], "3.2.1": ["start"], "3.2.2": ["start", "part"],
    "3.3.1": ["start", "chains"], "3.3.2": ["start", "chains"],
    **{f"3.4.{i}": ["chain", "proj"] for i in range(1, 7)},
    "P.3": ["chain", "proj", "slide"],
}


def test_the_sample_plans_reach_every_problem():
    assert set(steps_by_problem()) == set(PROBLEMS)


@pytest.mark.parametrize("pid", list(PROBLEMS))
def test_step_data_round_trips_in_the_same_json_shape(pid):
    for st in steps_by_problem()[pid]:
        assert type(st.data) is PROBLEMS[pid].Data
        d = st.to_dict()["data"]
        keys = JSON_KEYS[pid] + (["prismatic"] if st.data.prismatic is not None else [])
        assert list(d) == keys
        assert [f.name for f in dataclasses.fields(st.data) if f.name != "prismatic"] == JSON_KEYS[pid]
        assert all(not isinstance(v, tuple) for v in d.values())  # JSON lists, not tuples
        back = Step.from_dict(json.loads(json.dumps(st.to_dict())))
        assert back == st and back.data == st.data and type(back.data) is type(st.data)
        assert back.to_dict() == st.to_dict()
        assert PROBLEMS[pid].Data.from_dict(json.loads(json.dumps(d))) == st.data
        with pytest.raises(dataclasses.FrozenInstanceError):
            st.data.prismatic = ()


def test_prismatic_is_set_on_every_step_of_a_sliding_robot_only():
    for plan in all_plans():
        slides = plan.robot in ("stanford", "gantry3", "gantry6", "scara_ls6")
        for st in plan.steps:
            assert (st.data.prismatic is not None) == slides
    st = classify(load("stanford")).steps[1]
    assert st.problem == "P.2" and st.data.prismatic == (3,) and st.to_dict()["data"] == {"start": 1, "prismatic": [3]}
    assert st.describe().startswith("θ2, d3 by P.2")


def test_from_dict_refuses_unknown_problems_and_fields():
    with pytest.raises(ValueError, match="unknown basic problem 'X.9'"):
        Step.from_dict({"problem": "X.9", "type": 3, "joints": [1], "branches": 1})
    with pytest.raises(ValueError, match="unknown step data field chian"):
        Step.from_dict({"problem": "3.4.1", "type": 3, "joints": [1, 2], "branches": 1,
                        "data": {"chian": [0, 1], "proj": None}})
    with pytest.raises(ValueError, match="PlanarData"):
        Step.from_dict({"problem": "3.4.1", "type": 3, "joints": [1, 2], "branches": 1, "data": {"proj": None}})


def test_classify_json_output_is_unchanged_for_ur5():
    # the exact text `ikgen classify ur5 --json` prints for the steps' data
    steps = json.loads(json.dumps(classify(load("ur5")).to_dict()))["steps"]
    assert [s["data"] for s in steps] == [
        {"start": 0},
        {"start": 1, "chains": [[1, 2, 3], [4], [5]]},
        {"chain": [1, 2, 3], "proj": None},
    ]


# -- the type-3 table, once ---------------------------------------------------------------------------
# the paper's Section 3.4: remaining unknowns [s1, s2, s3] -> problem, chain solved, chain projected on
PAPER_TABLE = {
    (1, 0, 0): ("3.4.1", 0, None), (2, 0, 0): ("3.4.2", 0, None),
    (1, 1, 0): ("3.4.3", 1, 0), (2, 1, 0): ("3.4.3", 1, 0), (1, 2, 0): ("3.4.4", 0, 1),
    (1, 0, 1): ("3.4.5", 2, 0), (2, 0, 1): ("3.4.5", 2, 0), (1, 0, 2): ("3.4.6", 0, 2),
}


def test_type3_table_is_the_papers():
    table = type3_table()
    assert {k: (e.problem.id, e.solve, e.proj) for k, e in table.items()} == PAPER_TABLE
    assert list(table) == list(PAPER_TABLE)  # registry order
    for key, e in table.items():
        assert isinstance(e, Type3Entry) and e.key == key and e.problem is PROBLEMS[e.problem.id]
        assert key[0] > 0 and key[e.solve] > 0  # the first chain has unknowns (else classify shifts)
        assert e.proj is None or key[e.proj] > 0


def refusal_list(reason):
    m = re.search(r"\(only (.*) are\)", reason)
    assert m, reason
    return re.findall(r"\[(\d),(\d),(\d)\]", m.group(1))


def test_the_refusal_lists_exactly_the_table():
    e = pytest.raises(NoClosedForm, classify, REM_111).value
    assert "still hold [1, 1, 1] unknown joints" in e.reason
    direct = e.reason.split(" (and read from tool to base")[0]  # the chain as given, then reversed
    assert [tuple(int(x) for x in k) for k in refusal_list(direct)] == list(type3_table())
    assert "only [1,0,0], [2,0,0], [1,1,0], [2,1,0], [1,2,0], [1,0,1], [2,0,1] and [1,0,2] are" in e.reason


def test_the_projection_checks_follow_the_table():
    """A slide in the sub-chain the table's 3.4.3 projects on (chain 0, axis 1) is refused; the
    same structure with that joint turning is solved by 3.4.3."""
    rows = [(0, 0.5, 0), (0.6, 0, 0), (0.6, 0.4, 90), (0, 0.3, 180), (0, 0.7, 90), (0, 0.2, 90)]
    turning = classify(robot(rows[:1] + [(0.6, 0.3, 0)] + rows[2:]))  # joint 2 turns (and a2 ≠ 0)
    assert [s.problem for s in turning.steps] == ["3.3.1", "3.4.3", "3.4.2"]
    e = pytest.raises(NoClosedForm, classify, robot(rows, ["revolute", "prismatic"] + ["revolute"] * 4)).value
    entry = type3_table()[(1, 1, 0)]
    assert (entry.problem.id, entry.proj) == ("3.4.3", 0)
    assert e.reason == ("the sub-chain step projects the position onto axis 1, where the unknown slide of "
                        "prismatic joint 2 does not vanish (not covered)")
    assert e.joints == (2,) and e.step == 1


# -- adding a problem: one module and one registry line -----------------------------------------------
class OneOneOne(SubChainProblem):
    """A made-up type-3 problem for [1, 1, 1]: what a new module in problems/ would hold."""

    id = "X.1"
    Data = ProjectedData
    table = {(1, 1, 1): (0, 1)}

    def classify(self, cl, entry, chains, full):
        c = [k for k in chains[entry.solve] if not cl.prismatic(k)]
        cl.steps.append(Step(self.id, 3, j1(c[:2]), 2, note="made up",
                             data=ProjectedData(tuple(chains[entry.solve]), tuple(chains[entry.proj]))))

    def lower(self, lw, step):
        raise NotImplementedError


def test_a_registered_problem_is_used_by_classify_and_its_refusals(monkeypatch):
    monkeypatch.setitem(PROBLEMS, "X.1", OneOneOne())  # the one registry line
    plan = classify(REM_111)
    assert [s.problem for s in plan.steps] == ["3.3.1", "X.1", "3.4.3", "3.4.1"]
    assert Plan.from_dict(json.loads(json.dumps(plan.to_dict()))).to_dict() == plan.to_dict()
    e = pytest.raises(NoClosedForm, classify, load("table9")).value  # [3, 0, 0]: still refused
    assert refusal_list(e.reason)[-1] == ("1", "1", "1")


def test_two_problems_cannot_claim_the_same_unknowns(monkeypatch):
    class Twin(OneOneOne):
        id = "X.2"
        table = {(1, 0, 0): (0, None)}

    monkeypatch.setitem(PROBLEMS, "X.2", Twin())
    with pytest.raises(RuntimeError, match="X.2 and 3.4.1 both claim"):
        type3_table()


def test_lowering_refuses_a_step_no_problem_knows():
    from ikgen.codegen.lower import LoweringError, lower

    r = load("table7")
    plan = classify(r)
    bad = dataclasses.replace(plan, steps=plan.steps[:1] + (Step("X.9", 3, (1,), 1),))
    with pytest.raises(LoweringError, match="'X.9' is no basic problem"):
        lower(r, bad)


def test_classify_module_names_no_problem():
    """classify.py is the decision loop: no problem ids, no step data keys."""
    import inspect

    import ikgen.method.classify as c

    src = inspect.getsource(c)
    code = src.split('"""', 2)[2]  # past the module docstring (which explains the method in words)
    code = "\n".join(line.split("#")[0] for line in code.splitlines())
    assert not re.search(r'"(3\.[234]\.\d|P\.\d)"', code)
    assert not re.search(r"data\[|data\.get\(", code)
