"""Expressions in ``t`` from path files, read as data: ``parse_expression`` builds the sympy
expression from checked tokens with sympy's constructors (nothing is run as Python), bounded in
length, depth and the size of every number, and ``numeric`` turns one into a vectorised float
function for the arc-length quadrature of ``ikgen.motion.geometry.Curve``.
"""

from __future__ import annotations

import cmath
import difflib
import io
import math
import tokenize
import unicodedata
from typing import NoReturn

import numpy as np
import sympy as sp

from ..errors import MotionError

FUNCTIONS = {
    "sin": sp.sin, "cos": sp.cos, "tan": sp.tan, "asin": sp.asin, "acos": sp.acos, "atan": sp.atan,
    "atan2": sp.atan2, "sinh": sp.sinh, "cosh": sp.cosh, "tanh": sp.tanh, "exp": sp.exp, "log": sp.log,
    "sqrt": sp.sqrt, "abs": sp.Abs,
}
_T = sp.Symbol("t", real=True)
_NAMES = {"t": _T, "pi": sp.pi, "e": sp.E, **FUNCTIONS}
_OPS = {"+", "-", "*", "/", "**", "^", "(", ")", ","}
_LAYOUT = (tokenize.NEWLINE, tokenize.NL, tokenize.INDENT, tokenize.DEDENT)
_ARITY = {"atan2": (2,), "log": (1, 2)}  # every other function takes one argument
_UNDEFINED = (sp.zoo, sp.nan, sp.oo, -sp.oo)
_CMATH = {  # what sympy may make of a real constant, in floating point
    sp.exp: cmath.exp, sp.log: cmath.log, sp.sin: cmath.sin, sp.cos: cmath.cos, sp.tan: cmath.tan,
    sp.asin: cmath.asin, sp.acos: cmath.acos, sp.atan: cmath.atan, sp.sinh: cmath.sinh, sp.cosh: cmath.cosh,
    sp.tanh: cmath.tanh, sp.asinh: cmath.asinh, sp.acosh: cmath.acosh, sp.atanh: cmath.atanh,
    sp.cot: lambda x: 1 / cmath.tan(x), sp.sec: lambda x: 1 / cmath.cos(x), sp.csc: lambda x: 1 / cmath.sin(x),
    sp.coth: lambda x: 1 / cmath.tanh(x), sp.acot: lambda x: cmath.atan(1 / x), sp.Abs: abs, sp.atan2: math.atan2,
}
MAX_LENGTH = 1000   # characters in an expression
MAX_DEPTH = 30      # levels of nesting in an expression: sympy recurses some 15 frames deep per level
MAX_EXPONENT = 100  # the largest number as an exponent
MAX_BITS = 1024     # exact numbers: numerator and denominator below 2**1024, the float range


# -- expressions ---------------------------------------------------------------------------------
class _Refused(Exception):
    """Why an expression is refused (``parse_expression`` adds the field's name)."""


def _short(text: str, n: int = 60) -> str:
    return text if len(text) <= n else text[:n - 3] + "..."


def _show(src: str) -> str:
    """The expression as quoted in a message: short, one line, ASCII."""
    return ascii(_short(src))


class _Builder:
    """Recursive descent over checked tokens (Python's grammar of sums, products, signs, powers
    right to left with ``^`` as ``**``, and atoms), building the expression with sympy's
    constructors. Each node is checked by ``guard`` as it is made; ``power`` and ``call`` check
    their operands first."""

    def __init__(self, tokens: list[tokenize.TokenInfo], show: str) -> None:
        self.toks = [k for k in tokens if k.type not in _LAYOUT]  # ends with ENDMARKER
        self.i, self.show = 0, show
        self.vals: dict[int, float | None] = {}  # the nodes checked, by id: their values (None: not constant)
        self.keep: list[sp.Basic] = []  # ... kept alive, so that no id is reused

    def fail(self, why: str) -> NoReturn:
        raise _Refused(f"cannot parse {self.show}: {why}")

    def peek(self) -> str:
        return self.toks[self.i].string

    def take(self, want: str | None = None) -> tokenize.TokenInfo:
        tok = self.toks[self.i]
        if want is not None and tok.string != want:
            self.fail(f"expected '{want}' at character {tok.start[1] + 1}, found "
                      + (f"'{tok.string}'" if tok.string else "the end"))
        self.i = min(self.i + 1, len(self.toks) - 1)
        return tok

    def deeper(self, depth: int) -> int:
        if depth >= MAX_DEPTH:
            raise _Refused(f"{self.show} is nested more than {MAX_DEPTH} levels deep (each parenthesis, function "
                           "call, sign and power is a level)")
        return depth + 1

    def parse(self) -> sp.Expr:
        node = self.sum(0)
        if self.peek() == ",":
            raise _Refused(f"{self.show} is not a single expression")
        if self.peek():
            self.fail(f"unexpected '{self.peek()}' at character {self.toks[self.i].start[1] + 1}")
        return node

    def sum(self, depth: int) -> sp.Expr:
        node = self.product(depth)
        while self.peek() in ("+", "-"):
            op = self.take().string
            rhs = self.product(depth)
            node = self.guard(node + rhs if op == "+" else node - rhs)
        return node

    def product(self, depth: int) -> sp.Expr:
        node = self.signed(depth)
        while self.peek() in ("*", "/"):
            op = self.take().string
            rhs = self.signed(depth)
            node = self.guard(node * rhs if op == "*" else node / rhs)
        return node

    def signed(self, depth: int) -> sp.Expr:
        if self.peek() in ("+", "-"):
            op = self.take().string
            arg = self.signed(self.deeper(depth))
            return arg if op == "+" else self.guard(-arg)
        base = self.atom(depth)
        if self.peek() not in ("**", "^"):
            return base
        self.take()
        return self.power(base, self.signed(self.deeper(depth)))

    def atom(self, depth: int) -> sp.Expr:
        tok = self.take()
        if tok.type == tokenize.NUMBER:
            return self.number(tok.string)
        if tok.string in FUNCTIONS:
            self.take("(")
            args = [self.sum(self.deeper(depth))]
            while self.peek() == ",":
                self.take()
                args.append(self.sum(depth + 1))
            self.take(")")
            return self.call(tok.string, args)
        if tok.type == tokenize.NAME:
            if self.peek() == "(":
                self.fail(f"'{tok.string}' is not a function")
            return self.guard(_NAMES[tok.string])
        if tok.string == "(":
            node = self.sum(self.deeper(depth))
            if self.peek() == ",":
                raise _Refused(f"{self.show} is not a single expression")
            self.take(")")
            return node
        self.fail(f"unexpected '{tok.string}' at character {tok.start[1] + 1}" if tok.string else "it ends too soon")

    def number(self, text: str) -> sp.Expr:
        is_float = "." in text or ("e" in text.lower() and not text.lower().startswith("0x"))
        try:
            value = float(text) if is_float else int(text, 0)
        except ValueError:
            self.fail(f"'{text}' is not a number")
        if math.isinf(value) if is_float else value.bit_length() > MAX_BITS:
            raise _Refused(f"the number {_show(text)} in {self.show} is beyond the float range")
        return self.guard(sp.Float(text) if is_float else sp.Integer(value))

    def power(self, base: sp.Expr, exp: sp.Expr) -> sp.Expr:
        if base is sp.E:
            return self.call("exp", [exp])
        if self.vals[id(exp)] is not None and abs(self.vals[id(exp)]) > MAX_EXPONENT:
            raise _Refused(f"the exponent {_show(str(exp))} in {self.show} is too large (at most {MAX_EXPONENT})")
        return self.guard(base ** exp)

    def call(self, name: str, args: list[sp.Expr]) -> sp.Expr:
        arity = _ARITY.get(name, (1,))
        if len(args) not in arity:
            self.fail(f"{name} takes {' or '.join(map(str, arity))} argument{'s' * (arity[-1] > 1)}, got {len(args)}")
        if name == "exp" and args[0].has(sp.log):  # sympy makes x**a of exp(a*log(x)): a is an exponent
            big = [n for n in args[0].atoms(sp.Rational) if abs(n) > MAX_EXPONENT]
            if big:
                raise _Refused(f"the number {_show(str(big[0]))} in {self.show} is too large for an exponent with a "
                               f"log in it (exp(a*log(x)) is x**a; at most {MAX_EXPONENT})")
        return self.guard(FUNCTIONS[name](*args))

    def guard(self, node: sp.Expr) -> sp.Expr:
        """``node``, once each of its parts not seen before is checked by ``value``, innermost first."""
        todo = [node]
        while todo:
            n = todo[-1]
            if id(n) in self.vals:
                todo.pop()
            elif args := [a for a in n.args if id(a) not in self.vals]:
                todo.extend(args)
            else:
                self.vals[id(n)] = self.value(todo.pop())
                self.keep.append(n)
        return node

    def value(self, n: sp.Basic) -> float | None:
        """The value of a constant part of the expression (``None`` if it depends on t), computed in
        floating point, or ``_Refused`` if it is undefined, not real or beyond the float range: sympy
        reasons about constants numerically, which takes no time for these and forever for others."""
        if n.is_Rational and (n.p.bit_length() > MAX_BITS or n.q.bit_length() > MAX_BITS):
            raise _Refused(f"{self.show} makes an exact number beyond the float range (over {MAX_BITS} bits)")
        if any(n is u for u in _UNDEFINED):
            raise _Refused(f"{self.show} is undefined: it divides by zero (or takes log(0), ...)")
        args = [self.vals[id(a)] for a in n.args]
        if n.is_Symbol or None in args:
            return None
        try:
            if n.is_Rational:
                v = n.p / n.q
            elif n.is_Float or n.is_NumberSymbol:
                v = float(n)
            elif n.is_Add or n.is_Mul:
                v = math.fsum(args) if n.is_Add else math.prod(args)
            elif n.is_Pow:
                v = complex(args[0]) ** args[1]
            elif type(n) in _CMATH:
                v = _CMATH[type(n)](*args)
            elif n is sp.I:
                raise _Refused(f"{self.show} is not real: it has an imaginary constant (like sqrt(-1) or asin(2))")
            else:
                raise _Refused(f"cannot evaluate {self.show}: sympy makes a {type(n).__name__} of a constant in it")
        except OverflowError:
            v = math.inf
        except (ZeroDivisionError, ValueError):
            raise _Refused(f"{self.show} is undefined: it divides by zero (or takes log(0), ...)") from None
        if not cmath.isfinite(v):
            raise _Refused(f"{self.show} makes a number beyond the float range")
        if abs(complex(v).imag) > 1e-12 * max(1.0, abs(v)):
            raise _Refused(f"{self.show} is not real: it has a constant {complex(v):.6g} (like sqrt(-1) or asin(2))")
        return complex(v).real


def parse_expression(text, field: str = "expression") -> sp.Expr:
    """A sympy expression in ``t`` from ``text`` (a string or a number), or a one-line
    ``MotionError`` naming ``field`` that says what is wrong with it.

    Path files are passed around, so their expressions are data, read by a whitelist in bounded
    time and memory: at most ``MAX_LENGTH`` (1000) ASCII characters (no look-alike letters or
    digits, which Python's NFKC normalisation would make names of) on one line; Python's
    tokenizer, then only numbers, ``t``, ``pi``, ``e``, the ``FUNCTIONS`` and ``+ - * / ** ^ ( ) ,``;
    then ``_Builder``, a recursive-descent parser that calls sympy's constructors (nothing is
    compiled or evaluated as Python), with at most ``MAX_DEPTH`` (30) levels of nesting, functions
    with their number of arguments, and no comma elsewhere. Every constant part made must be real
    and within the float range (exact numbers below 2**1024), and an exponent that is a number
    (also a in exp(a*log(x))) at most ``MAX_EXPONENT`` (100): so sympy never computes an exact
    number of more than some 100 * 2048 bits, and never evaluates a huge or complex constant.
    """
    if isinstance(text, bool) or not isinstance(text, (str, int, float)):
        raise MotionError(f"{field}: must be a string (an expression in t) or a number, got {_short(repr(text))}")
    if not isinstance(text, str):
        if not math.isfinite(text) if isinstance(text, float) else text.bit_length() > MAX_BITS:
            raise MotionError(f"{field}: must be a finite number, got {_short(repr(text))}")
        return sp.Float(text) if isinstance(text, float) else sp.Integer(text)
    if len(text) > MAX_LENGTH:
        raise MotionError(f"{field}: the expression is {len(text)} characters long, over the {MAX_LENGTH} allowed")
    src = text.strip()
    show = _show(src)
    if not src:
        raise MotionError(f"{field}: the expression is empty")
    for i, ch in enumerate(src):
        if not (" " <= ch <= "~" and ch != "\\" or ch == "\t"):
            alike, kind = unicodedata.normalize("NFKC", ch), "backslash" if ch == "\\" else "control character"
            what = (f"the non-ASCII character U+{ord(ch):04X} {unicodedata.name(ch, '')}".rstrip()
                    + (f" (not {alike!r})" if alike != ch and alike.isascii() else "")
                    if ord(ch) > 127 else f"the {kind} {ch!r}")
            raise MotionError(f"{field}: {show} has {what} at character {i + 1}: write it on one line in ASCII")
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(src).readline))
    except (tokenize.TokenError, SyntaxError) as e:
        raise MotionError(f"{field}: cannot parse {show}: {e.args[0] if e.args else e}") from None
    for tok in tokens:
        if tok.type == tokenize.NAME and tok.string not in _NAMES:
            close = difflib.get_close_matches(tok.string, list(_NAMES), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else ""
            raise MotionError(f"{field}: unknown name {_show(tok.string)} in {show}{hint} (allowed: t, pi, e, "
                              f"{', '.join(FUNCTIONS)})")
        if tok.type == tokenize.NUMBER and tok.string[-1] in "jJ":
            raise MotionError(f"{field}: imaginary number '{tok.string}' in {show}")
        if tok.type not in (tokenize.NAME, tokenize.NUMBER, tokenize.ENDMARKER, *_LAYOUT) and (
                tok.type != tokenize.OP or tok.string not in _OPS):
            raise MotionError(f"{field}: {_show(tok.string)} is not allowed in {show} (only numbers, t, pi, e, "
                              f"functions and + - * / ** ^ ( ))")
    try:
        return _Builder(tokens, show).parse()
    except _Refused as e:
        raise MotionError(f"{field}: {e}") from None
    except Exception as e:  # sympy's own refusals (TypeError, ...): one line all the same
        raise MotionError(f"{field}: cannot evaluate {show}: {_short(' '.join(str(e).split())) or type(e).__name__}"
                          ) from None


def _numeric(expr: sp.Expr):
    f = sp.lambdify(_T, expr, modules="numpy")

    def g(t):
        t = np.asarray(t, dtype=float)
        with np.errstate(all="ignore"):
            try:
                out = np.asarray(f(t))
            except OverflowError:  # an integer beyond the float range in it (10**307 * 100): not finite
                out = np.full(t.shape, np.inf)
        if np.iscomplexobj(out):
            out = np.where(np.abs(out.imag) <= 1e-14 * np.maximum(np.abs(out.real), 1.0), out.real, np.nan)
        try:
            out = out.astype(float)
        except OverflowError:  # an integer beyond the float range (10**400): not finite
            out = np.full(out.shape, np.inf)
        return np.broadcast_to(out, t.shape)

    return g
