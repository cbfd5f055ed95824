"""sympy printers for the generated code: full-precision literals, x*x instead of pow.

Every printer is constructed as ``Printer(prefix)``, the prefix of the robot's file-level names
(``ur5_``): the renderer builds any backend's printer the same way.
"""

from __future__ import annotations

import sympy as sp
from sympy.printing.c import C99CodePrinter
from sympy.printing.pycode import PythonCodePrinter


def _float_literal(x: sp.Float) -> str:
    # repr of the double round-trips exactly; sympy's own printing depends on its version
    return repr(float(x))


class _Literals:
    """What both printers print alike: exact literals, small powers as products (pow and
    ** cost more and read worse), max and min of several as nested calls of two. ``_SQRT`` names
    the square root; ``blocks``: the language has block scopes (a lane program's unrolled loop
    turns are blocks of their own, or, without, follow one another at one indentation)."""

    _SQRT = "sqrt"
    blocks = True
    # the suffix of a literal of the type the code computes in ("f": single precision in C)
    suffix = ""

    def _lane_join(self, expr, op: str) -> str:
        # a lane program's truth values joined bit by bit ("&", "|": no jump), each operand in
        # parentheses but a name (and, in a conjunction, a negation)
        bare = (sp.Symbol, sp.Not) if op == "&" else (sp.Symbol,)
        return f" {op} ".join(self._print(a) if isinstance(a, bare) else f"({self._print(a)})" for a in expr.args)

    def _fold(self, fn: str, expr) -> str:
        # two arguments each: nest them left to right
        args = [self._print(a) for a in expr.args]
        out = args[0]
        for a in args[1:]:
            out = f"{fn}({out}, {a})"
        return out

    def _print_Float(self, expr):
        return _float_literal(expr)

    def _print_Integer(self, expr):
        return f"{int(expr)}.0{self.suffix}"

    def _print_Rational(self, expr):
        return self._print_Float(sp.Float(expr))

    def _print_Pow(self, expr, *args):
        b, e = expr.as_base_exp()
        if e == 2:
            s = self.parenthesize(b, 100)
            return f"{s}*{s}"
        if e == sp.S.Half:
            return f"{self._SQRT}({self._print(b)})"
        if e == -1:
            return f"1.0{self.suffix}/{self.parenthesize(b, 100)}"
        if e == -sp.S.Half:
            return f"1.0{self.suffix}/{self._SQRT}({self._print(b)})"
        return super()._print_Pow(expr, *args)

    def _print_Mul(self, expr):
        # a square in a denominator prints as a product, which needs parentheses there (a/(u*u))
        saved = getattr(self, "_squares_below", frozenset())
        self._squares_below = frozenset(sp.Pow(f.base, 2) for f in expr.args if f.is_Pow and f.exp == -2)
        try:
            return super()._print_Mul(expr)
        finally:
            self._squares_below = saved

    def parenthesize(self, item, level, strict=False):
        if item in getattr(self, "_squares_below", ()):
            return f"({self._print(item)})"
        return super().parenthesize(item, level, strict)

    def _print_Indexed(self, expr):
        # integer subscripts (the Integer rule above prints numbers as doubles)
        return self._element(self._print(expr.base.label), [int(i) for i in expr.indices], expr.base.shape)

    def _element(self, array: str, index: list[int], shape) -> str:
        return f"{array}[{', '.join(map(str, index))}]"

    def constant(self, x: float) -> str:
        """A named constant (a tolerance) as a literal, written the way one writes it by hand:
        the shortest round-trip digits, the exponent unpadded (1e-6, not 1e-06)."""
        mantissa, e, exponent = repr(float(x)).partition("e")
        return (f"{mantissa}e{int(exponent)}" if e else mantissa) + self.suffix


class PyPrinter(_Literals, PythonCodePrinter):
    """Python for numba: math.* functions, exact float literals, small powers multiplied out."""

    _SQRT = "math.sqrt"
    blocks = False

    def __init__(self, prefix: str = "") -> None:
        # the module's own names (_wrap, _atan2) need no prefix: a module is its namespace
        super().__init__({"fully_qualified_modules": True, "standard": "python3"})
        self.prefix = prefix

    # In the lane program of a batch (``lanes``: a loop that LLVM runs in SIMD lanes), truth
    # values are joined by & and | (and and or are jumps), and wrap, max and min are the
    # module's select-only versions.
    lanes: bool = False

    def _print_Abs(self, expr):
        return f"abs({self._print(expr.args[0])})"

    def _print_Not(self, expr):
        # a comparison prints in parentheses already
        inner = self._print(expr.args[0])
        if self.lanes:
            return f"(not {inner})"
        return f"not {inner}" if isinstance(expr.args[0], sp.core.relational.Relational) else f"not ({inner})"

    def _print_And(self, expr):
        return self._lane_join(expr, "&") if self.lanes else super()._print_And(expr)

    def _print_Or(self, expr):
        return self._lane_join(expr, "|") if self.lanes else super()._print_Or(expr)

    def _print_Max(self, expr):
        if self.lanes:
            return self._fold("_lmax", expr)
        return super()._print_Max(expr)

    def _print_Min(self, expr):
        if self.lanes:
            return self._fold("_lmin", expr)
        return super()._print_Min(expr)

    def _print_Wrap(self, expr):
        return f"_{'l' if self.lanes else ''}wrap({self._print(expr.args[0])})"

    def _print_HalfTurn(self, expr):
        a = self._print(expr.args[0])
        return f"({a} - math.copysign(math.pi, {a}))"

    def _print_atan2(self, expr):
        return f"_atan2({self._print(expr.args[0])}, {self._print(expr.args[1])})"


# the C library functions the generated C calls, each through a macro <NAME>_IK_<MACRO> that a
# build may define to its own (the template defines the rest as these)
C_MATH = {"SQRT": "sqrt", "FABS": "fabs", "SIN": "sin", "COS": "cos", "FLOOR": "floor", "CEIL": "ceil",
          "COPYSIGN": "copysign"}


class CPrinter(_Literals, C99CodePrinter):
    """C99 that plain -std=c99 accepts: literals instead of M_PI constants, x*x for squares, and
    the maths through the solver's overridable macros (``C_MATH``)."""

    def __init__(self, prefix: str = "") -> None:
        super().__init__()
        self.prefix = prefix
        macro = {fn: f"{prefix.upper()}IK_{m}" for m, fn in C_MATH.items()}
        self._SQRT = macro["sqrt"]
        self._COPYSIGN = macro["copysign"]
        self.known_functions = {**self.known_functions, "Abs": macro["fabs"], "sin": macro["sin"],
                                "cos": macro["cos"], "floor": macro["floor"], "ceiling": macro["ceil"],
                                "sqrt": macro["sqrt"]}

    def _print_Piecewise(self, expr):
        # one line: (c1) ? a : (c2) ? b : ... (sympy's own spreads it over several)
        from sympy.printing.precedence import precedence

        out = self._print(expr.args[-1].expr)
        for e, c in reversed(expr.args[:-1]):
            out = f"(({self._print(c)}) ? {self.parenthesize(e, precedence(expr))} : {out})"
        return out

    # equality of doubles through the solver's eq_ (a <= b && a >= b, the same test, NaN unequal
    # included), which -Wfloat-equal accepts: the solver compares exact values on purpose, flags
    # it holds as 0.0 and 1.0 and a value a clamp left unchanged; an int loop index with an int
    ints: frozenset = frozenset()  # names of the int variables (the loops' indices)

    def _equal(self, expr, op: str) -> str:
        a, b = expr.args
        if isinstance(a, sp.Symbol) and str(a) in self.ints and b.is_Integer:
            return f"{a} {op} {int(b)}"
        eq = f"{self.prefix}eq_({self._print(a)}, {self._print(b)})"
        return eq if op == "==" else f"!{eq}"

    def _print_Symbol(self, expr):
        # an int loop index in float arithmetic: converted explicitly (-Wconversion; an int in
        # double arithmetic converts exactly)
        if self.suffix and str(expr) in self.ints:
            return f"(float){expr}"
        return super()._print_Symbol(expr)

    def _print_Equality(self, expr):
        return self._equal(expr, "==")

    def _print_Unequality(self, expr):
        return self._equal(expr, "!=")

    # In the lane program of a batch (``lanes``: a loop that compilers run in SIMD lanes), the
    # truth values are ints joined by & and |, and max, min (and atan2's) are bit-mask selects:
    # && and || are jumps, and gcc splits sqrt(max(0, x)) at x = 0 into two paths; either keeps
    # the loop scalar.
    lanes: bool = False

    def _print_Or(self, expr):
        # && inside || in parentheses, as -Wparentheses (in -Wall) asks
        from sympy.printing.precedence import precedence

        if self.lanes:
            return self._lane_join(expr, "|")
        return " || ".join(f"({self._print(a)})" if isinstance(a, sp.And) else self.parenthesize(a, precedence(expr))
                           for a in expr.args)

    def _print_And(self, expr):
        return self._lane_join(expr, "&") if self.lanes else super()._print_And(expr)

    def _element(self, array: str, index: list[int], shape) -> str:
        # C arrays here are flat: row-major offset of a multi-dimensional subscript
        flat = 0
        for i, n in zip(index, shape or (1,) * len(index)):
            flat = flat * int(n) + i
        return f"{array}[{flat}]"

    def _print_Wrap(self, expr):
        return f"{self.prefix}wrap_({self._print(expr.args[0])})"

    def _print_HalfTurn(self, expr):
        a = self._print(expr.args[0])
        return f"({a} - {self._COPYSIGN}(3.141592653589793{self.suffix}, {a}))"

    def _print_Pi(self, expr):
        return f"3.141592653589793{self.suffix}"  # M_PI is not C99

    def _print_atan2(self, expr):
        return f"{self.prefix}{'l' if self.lanes else ''}atan2_({self._print(expr.args[0])}, {self._print(expr.args[1])})"

    def _print_Float(self, expr):
        s = _float_literal(expr)
        return (s if ("." in s or "e" in s or "inf" in s or "nan" in s) else s + ".0") + self.suffix

    def _print_BooleanTrue(self, expr):
        return "1"

    def _print_BooleanFalse(self, expr):
        return "0"

    # the solver's own max/min (the template defines them): a comparison and a select, where
    # C99's fmax/fmin are library calls unless -ffinite-math-only
    def _print_Max(self, expr):
        return self._fold(f"{self.prefix}{'l' if self.lanes else ''}max_", expr)

    def _print_Min(self, expr):
        return self._fold(f"{self.prefix}{'l' if self.lanes else ''}min_", expr)
