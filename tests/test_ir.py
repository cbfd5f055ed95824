"""The IR passes on hand-made programs: what dead-code removal keeps of guarded blocks, where
values sink, and how a guarded block prints in C and Python (it compiles, and only poses that
enter it pay for it)."""

from __future__ import annotations

import sympy as sp

from ikgen.codegen.ir import Assign, Branch, EndGuard, Guard, Reject, Store, Update, prune, sink

x, y, z, w, g, sg = sp.symbols("x y z w g sg")


def kinds(nodes):
    return [type(nd).__name__ for nd in nodes]


def test_prune_keeps_a_guard_whose_output_is_used_and_drops_what_nothing_reads():
    nodes = [Assign(x, sp.Symbol("px")),
             Guard(x > 0, [y, z], [sp.Integer(0), sp.Integer(1)]),
             Assign(w, x * 2), Update(y, w), Update(z, w + 1),
             EndGuard(),
             Store([y])]
    out = prune(nodes)
    guard = next(nd for nd in out if isinstance(nd, Guard))
    assert guard.outputs == [y] and guard.defaults == [0]  # z is read by nothing after the block
    assert kinds(out) == ["Assign", "Guard", "Assign", "Update", "EndGuard", "Store"]


def test_prune_drops_a_guard_whose_outputs_nothing_reads_and_everything_inside_it():
    nodes = [Assign(x, sp.Symbol("px")),
             Guard(x > 0, [y], [sp.Integer(0)]),
             Guard(x > 1, [z], [sp.Integer(0)]), Update(z, x), EndGuard(),
             Update(y, z),
             EndGuard(),
             Store([x])]
    assert kinds(prune(nodes)) == ["Assign", "Store"]


def test_sink_moves_a_value_below_the_rejections_before_its_use_but_not_into_a_loop_or_block():
    nodes = [Assign(x, sp.atan2(sp.Symbol("b"), sp.Symbol("a"))),
             Assign(y, sp.Symbol("a") + 1),
             Reject(y > 2, "out of reach"),
             Assign(z, y * 3),
             Reject(z > 5, "out of reach"),
             Store([x, z])]
    out = sink(nodes)
    assert kinds(out) == ["Assign", "Reject", "Assign", "Reject", "Assign", "Store"]
    assert out[-2].var == x  # the atan2 only a stored solution reads: below both rejections
    looped = [Assign(x, sp.Symbol("a") * 2), Reject(sp.Symbol("a") > 1, ""), Branch(sg), Reject(sg < 0, ""),
              Store([x])]
    out = sink(looped)
    assert [type(nd).__name__ for nd in out[:3]] == ["Reject", "Assign", "Branch"]  # stops at the loop
    guarded = [Assign(x, sp.Symbol("a") * 2), Reject(sp.Symbol("a") > 1, ""), Guard(g > 0, [y], [sp.Integer(0)]),
               Update(y, x), EndGuard(), Store([y])]
    out = sink(guarded)
    assert kinds(out)[:3] == ["Reject", "Assign", "Guard"]  # and at a guarded block


def test_a_guarded_block_renders_in_both_languages():
    import ikgen
    from ikgen.codegen.generate import build_program
    from ikgen.codegen import render

    program = build_program(ikgen.load("ur5"))
    assert any(isinstance(nd, Guard) for nd in program.nodes)
    c = render.render(program, "c")["ur5_ik.c"]
    py = render.render(program, "python")["ur5_ik.py"]
    # the near-singular wrist's block: its outputs declared with their defaults, then the test
    assert "double c234n = c234;" in c and "if (sq5 <= 0.0001) {" in c
    assert "c234n = c234\n" in py and "if (sq5 <= 0.0001):" in py
    compile(py, "ur5_ik.py", "exec")
