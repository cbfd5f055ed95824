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


def test_sink_passes_a_guarded_block_that_does_not_read_the_value():
    a = sp.Symbol("a")
    nodes = [Assign(x, sp.atan2(a, 2)),
             Guard(a > 0, [y], [a]), Update(y, a * 3), EndGuard(),
             Reject(y > 2, "out of reach"),
             Store([x, y])]
    out = sink(nodes)
    assert kinds(out) == ["Guard", "Update", "EndGuard", "Reject", "Assign", "Store"]
    reads = [Assign(x, sp.atan2(a, 2)),
             Guard(a > 0, [y], [a]), Update(y, x), EndGuard(),
             Reject(y > 2, "out of reach"),
             Store([x, y])]
    assert kinds(sink(reads))[0] == "Assign"  # the block reads it: it stays above


def test_the_tangent_of_a_program_matches_its_finite_difference():
    """Forward differentiation through assignments, a select, a square root, atan2, Max and a
    guarded block's output (as its default, with the block's condition reported)."""
    from ikgen.codegen.ir import Select
    from ikgen.codegen.tangent import Tangent

    c, s, th, p = sp.symbols("c s th p")
    u, v, m, r, out = sp.symbols("u v m r out")
    nodes = [Assign(u, c * p + s),
             Assign(v, sp.sqrt(u**2 + 1)),
             Select(m, p > 0, sp.atan2(u, v), -u),
             Guard(p < -10, [r], [sp.Max(m, u / 2) * th]), Update(r, 0), EndGuard(),
             Assign(out, r + v)]
    tg = Tangent(nodes, {c: -s, s: c, th: sp.Integer(1)}, "x")
    assert tg.depends(out) and not tg.depends(p)

    class Sink:
        def __init__(self):
            self.nodes = []

        def assign(self, name, expr, comment=""):
            sym = sp.Symbol(name)
            self.nodes.append(Assign(sym, expr))
            return sym

    lw = Sink()
    d = tg.of(lw, out)
    assert tg.guards == [p < -10]

    def run(t, pv):
        env = {c: sp.cos(t), s: sp.sin(t), th: t, p: pv}
        for nd in nodes + lw.nodes:
            if isinstance(nd, Assign):
                env[nd.var] = sp.N(nd.expr.subs(env))
            elif isinstance(nd, Select):
                env[nd.var] = sp.N((nd.then if bool(nd.cond.subs(env)) else nd.other).subs(env))
            elif isinstance(nd, Guard):
                for o, dflt in zip(nd.outputs, nd.defaults):  # (the block does not run for these p)
                    env[o] = sp.N(dflt.subs(env))
        return env

    for pv in (0.7, -0.4):
        for t in (0.3, 2.0):
            h = 1e-6
            fd = (run(t + h, pv)[out] - run(t - h, pv)[out]) / (2 * h)
            assert abs(float(sp.N(d.subs(run(t, pv)))) - float(fd)) < 1e-6


def test_a_square_in_a_denominator_prints_in_parentheses():
    """Squares print as products (u*u); under a division they need parentheses, a/(u*u), in
    both languages, and nowhere else gain any."""
    from ikgen.codegen.printers import CPrinter, PyPrinter

    a, b, u = sp.symbols("a b u")
    for printer in (CPrinter(), PyPrinter()):
        assert printer.doprint(a / u**2) == "a/(u*u)"
        assert printer.doprint(a * u**2) == "a*u*u"
        assert printer.doprint(a * b / (u**2 * b**2 + 1)) == "a*b/(b*b*u*u + 1.0)"
        value = eval(printer.doprint(a / (u**2 * b)).replace("a", "3.0").replace("b", "2.0").replace("u", "5.0"))
        assert value == 3.0 / (25.0 * 2.0)
