"""Cartesian paths by arc length: lines, arcs, parametric curves, orientation, path files."""

import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from ikgen import MotionError, cli, transform
from ikgen.motion.expressions import numeric
from ikgen.paths import (Arc, CartesianPath, Curve, Fixed, Line, Slerp, load_path, parse_expression, parse_path,
                         quat_from_rot, rot_from_quat, rotation_angle)

EXAMPLES = Path(__file__).resolve().parent.parent / "examples" / "paths"
HELIX_SPEED = math.sqrt((0.15 * math.pi) ** 2 + 0.05 ** 2)  # |p'(t)| is constant on the helix
START = transform((0.4, -0.1, 0.3), (0.3, -0.2, 1.0))


def helix():
    return Curve("0.15*cos(pi*t) - 0.15", "0.15*sin(pi*t)", "0.05*t", (0, 5))


def test_paper_helix_arc_length():
    c = helix()
    assert c.length == pytest.approx(2.36942, abs=1e-5)     # Equation 50 (with the errata's cos(πt))
    assert c.length == pytest.approx(5 * HELIX_SPEED, abs=1e-12)
    assert c.length_error < 1e-12
    # with the printed cos(2πt) the length is 3.4993 m (ERRATA.md), not the stated 2.3694 m
    printed = Curve("0.15*cos(2*pi*t) - 0.15", "0.15*sin(pi*t)", "0.05*t", (0, 5))
    assert printed.length == pytest.approx(3.4993, abs=1e-4)


def test_helix_by_arc_length_is_exact():
    c = helix()
    s = np.linspace(0, c.length, 2001)
    t = c.param(s)
    np.testing.assert_allclose(t, s / HELIX_SPEED, rtol=0, atol=1e-13)
    assert t[0] == 0.0 and t[-1] == 5.0
    p = c.point(s)
    exact = np.stack([0.15 * np.cos(np.pi * t) - 0.15, 0.15 * np.sin(np.pi * t), 0.05 * t], -1)
    np.testing.assert_allclose(p, exact, rtol=0, atol=1e-15)


def test_parabola_arc_length_and_its_inverse():
    # y = t², arc length t·sqrt(1 + 4t²)/2 + asinh(2t)/4: a curve whose speed varies
    c = Curve("t", "t^2", "0", (0, 2))
    L = lambda t: t * np.sqrt(1 + 4 * t * t) / 2 + np.arcsinh(2 * t) / 4  # noqa: E731
    assert c.length == pytest.approx(L(2.0), abs=1e-13)
    tt = np.linspace(0, 2, 5001)
    np.testing.assert_allclose(c.param(L(tt)), tt, rtol=0, atol=1e-13)


def test_a_curve_through_a_stationary_point():
    # (t-1)³: the speed vanishes at t = 1; Newton falls back to bisection there
    c = Curve("(t-1)^3", "0", "0", (0, 2))
    assert c.length == pytest.approx(2.0, abs=1e-12)
    s = np.linspace(0, 2, 401)
    np.testing.assert_allclose(c.point(s)[:, 0], s - 1.0, atol=1e-12)


def test_millimetres_and_offsets():
    c = Curve("100*t", "0", "0", (0, 1), offset=(1, 2, 3), scale=0.001)
    assert c.length == pytest.approx(0.1, abs=1e-15)
    np.testing.assert_allclose(c.point(0.05), [1.05, 2, 3], atol=1e-15)


def test_line():
    line = Line([0, 0, 0], [0.3, 0.4, 0])
    assert line.length == 0.5
    np.testing.assert_allclose(line.point([0, 0.25, 0.5]), [[0, 0, 0], [0.15, 0.2, 0], [0.3, 0.4, 0]], atol=1e-16)
    with pytest.raises(MotionError, match="zero length"):
        Line([1, 2, 3], [1, 2, 3])


def test_arc_about_an_axis():
    arc = Arc([1, 0, 0.5], [0, 0, 7], [0, 0, 2], math.pi / 2)  # the centre is any point on the axis
    assert arc.radius == pytest.approx(1.0) and arc.length == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(arc.point(arc.length), [0, 1, 0.5], atol=1e-15)
    np.testing.assert_allclose(arc.point(arc.length / 2), [math.sqrt(0.5), math.sqrt(0.5), 0.5], atol=1e-15)
    back = Arc([1, 0, 0.5], [0, 0, 0], [0, 0, 1], -math.pi / 2)   # negative: clockwise
    np.testing.assert_allclose(back.point(back.length), [0, -1, 0.5], atol=1e-15)
    turns = Arc([1, 0, 0], [0, 0, 0], [0, 0, 1], 4 * math.pi)
    assert turns.length == pytest.approx(4 * math.pi)
    with pytest.raises(MotionError, match="on its axis"):
        Arc([0, 0, 1], [0, 0, 0], [0, 0, 1], 1.0)
    with pytest.raises(MotionError, match="zero vector"):
        Arc([1, 0, 0], [0, 0, 0], [0, 0, 0], 1.0)


def test_arc_through_three_points():
    arc = Arc.through([1, 0, 0], [0, 1, 0], [-1, 0, 0])
    assert arc.radius == pytest.approx(1.0) and arc.length == pytest.approx(math.pi)
    np.testing.assert_allclose(arc.point(arc.length / 2), [0, 1, 0], atol=1e-15)
    # the long way round: through a via point past the end
    arc = Arc.through([1, 0, 0], [0, -1, 0], [0, 1, 0])
    assert arc.length == pytest.approx(1.5 * math.pi)
    with pytest.raises(MotionError, match="collinear"):
        Arc.through([0, 0, 0], [1, 1, 1], [2, 2, 2])


def test_quaternions_round_trip():
    rng = np.random.default_rng(3)
    r = np.array([transform((0, 0, 0), rng.uniform(-np.pi, np.pi, 3))[:3, :3] for _ in range(500)])
    r[0] = np.diag([1, -1, -1])  # half turns: the cases Shepperd's method exists for
    r[1] = np.diag([-1, 1, -1])
    q = quat_from_rot(r)
    assert np.all(q[:, 0] >= 0)
    np.testing.assert_allclose(rot_from_quat(q), r, atol=1e-15)
    assert np.all(rotation_angle(r, rot_from_quat(q)) < 1e-14)


def test_slerp_turns_in_proportion_to_the_fraction():
    r0 = START[:3, :3]
    r1 = r0 @ transform((0, 0, 0), (0, 0, 2.0))[:3, :3]  # 2 rad about the tool's z
    o = Slerp(r0, r1)
    assert o.angle == pytest.approx(2.0)
    u = np.linspace(0, 1, 11)
    r = o.rotation(u)
    np.testing.assert_allclose(r[0], r0, atol=1e-15)
    np.testing.assert_allclose(r[-1], r1, atol=1e-15)
    np.testing.assert_allclose(rotation_angle(r0, r), 2.0 * u, atol=1e-14)
    # one axis all along: the tool's z axis is fixed, only x and y turn
    np.testing.assert_allclose(r[:, :, 2], np.broadcast_to(r0[:, 2], (11, 3)), atol=1e-15)
    assert np.all(Fixed(r0).rotation(u) == r0)


def test_a_path_gives_poses():
    path = CartesianPath(Line(START[:3, 3], START[:3, 3] + [0.1, 0, 0]), Fixed(START))
    poses = path.poses(np.array([0.0, 0.05, 0.1]))
    assert poses.shape == (3, 4, 4)
    np.testing.assert_allclose(poses[0], START, atol=1e-15)
    np.testing.assert_allclose(poses[2, :3, 3], START[:3, 3] + [0.1, 0, 0], atol=1e-15)


# -- expressions --------------------------------------------------------------------------------
@pytest.mark.parametrize("text, message", [
    ("0.15*cos(pi*t", "cannot parse"),
    ("2t", "cannot parse"),
    ("t**", "cannot parse"),
    ("", "empty"),
    ("foo(t)", "unknown name 'foo'"),
    ("sinn(t)", "did you mean 'sin'"),
    ("x + 1", "unknown name 'x'"),
    ("t.real", "'.' is not allowed"),
    ("[t]", "'[' is not allowed"),
    ("'t'", "not allowed"),
    ("t; t", "';' is not allowed"),
    ("t == 1", "'==' is not allowed"),
    ("1j*t", "imaginary"),
    ("t, t", "not a single expression"),
    ("lambda: 0", "unknown name 'lambda'"),
    (True, "must be a string"),
])
def test_bad_expressions_are_refused_clearly(text, message):
    with pytest.raises(MotionError, match=message.replace("(", r"\(").replace("[", r"\[")) as e:
        parse_expression(text, "x")
    assert str(e.value).startswith("x: ")


def test_expressions_never_run_code(tmp_path):
    marker = tmp_path / "ran"
    for text in (f"__import__('os').system('touch {marker}')", f"open('{marker}', 'w')",
                 "().__class__.__bases__[0].__subclasses__()", "exec('1')", "eval('1')", "t.__class__"):
        with pytest.raises(MotionError):
            parse_expression(text, "x")
    assert not marker.exists()


def test_expressions_allowed():
    t = parse_expression("2^t + e**t - sqrt(abs(t)) + atan2(t, 1) + 3", "x").free_symbols
    assert {s.name for s in t} == {"t"}
    assert float(parse_expression(0.5, "x")) == 0.5 and float(parse_expression("pi", "x")) == pytest.approx(math.pi)


def test_expressions_follow_pythons_arithmetic():
    ts = np.linspace(0.3, 1.7, 15)
    for text, fn in [("-t**2", lambda t: -t**2), ("2**3**2", lambda t: 512 + 0 * t), ("2^t^2", lambda t: 2**t**2),
                     ("2*-t", lambda t: -2 * t), ("t--t", lambda t: 2 * t), ("t**-1", lambda t: 1 / t),
                     ("1/3*t", lambda t: t / 3), ("-2^2", lambda t: -4 + 0 * t), ("(-2)^2", lambda t: 4 + 0 * t),
                     ("  t\t", lambda t: t), ("log(t, 2)", np.log2), ("0x10 + 1_000 + 1.5e3", lambda t: 2516 + 0 * t),
                     ("(t + 1)**100", lambda t: (t + 1)**100), ("t - 2*t/4*2 + t", lambda t: t),
                     ("atan2(t, 1 - t) * abs(t - 1)", lambda t: np.arctan2(t, 1 - t) * abs(t - 1)),
                     ("sqrt(t)**3 - e**t + exp(-t)*tanh(t)", lambda t: t**1.5 - np.exp(t) + np.exp(-t) * np.tanh(t))]:
        f = numeric(parse_expression(text, "x"))
        value, slope = f(ts)
        h = 1e-6
        assert np.allclose(value, fn(ts), rtol=1e-12, atol=0), text
        assert np.allclose(slope, (fn(ts + h) - fn(ts - h)) / (2 * h), rtol=1e-6, atol=1e-6), text


def test_expressions_are_built_as_written_in_bounded_time():
    # sympy's own simplification on construction never runs: these took minutes in sympy
    start = time.perf_counter()
    for text in ("atan2(pi, tanh(2**(t*10**16+t**1.5)))", "sin(t)**2 + cos(t)**2 - tanh(sinh(cosh(2**(t*10**15))))",
                 "+".join(["t"] * 499)):
        parse_expression(text, "x")
    with pytest.raises(MotionError, match="not a finite real number"):
        Curve("exp(10**30*log(2*t))", "0", "t", (0, 1))
    with pytest.raises(MotionError, match="derivative of atan2"):
        Curve("atan2(pi, tanh(2**(t*10**16+t**1.5)))", "0", "t", (0, 1))
    assert time.perf_counter() - start < 5.0


# Path files are downloaded and passed around: an expression is data, refused in bounded time.
DEEP = "(" * 31 + "t" + ")" * 31
UNTRUSTED = [
    ("t.__class__", "'.' is not allowed"),
    ("().__class__.__bases__", "'.' is not allowed"),
    ("t.real", "'.' is not allowed"),
    ("lambda: 0", "unknown name 'lambda'"),
    ("'a'", "is not allowed"),
    ('"os"', "is not allowed"),
    ("__import__('os').system('echo PWNED')", "unknown name '__import__'"),
    ("eval('1')", "unknown name 'eval'"),
    ("exec", "unknown name 'exec'"),
    ("getattr(t, 'real')", "unknown name 'getattr'"),
    ("t[0]", "'[' is not allowed"),
    ("t, t", "not a single expression"),
    ("(t, t)", "not a single expression"),
    ("sin(t, t)", "sin takes 1 argument, got 2"),
    ("sin(x=t)", "unknown name 'x'"),
    ("log(t, base=2)", "unknown name 'base'"),
    ("t; t", "';' is not allowed"),
    ("t\nt", r"the control character '\n'"),
    ("t \\\n + 1", r"the backslash '\\'"),
    ("t \\ 1", r"the backslash '\\'"),
    ("t\x00", r"the control character '\x00'"),
    ("(t := 1)", "':=' is not allowed"),
    ("f'{t}'", "is not allowed"),
    ("b'x'", "is not allowed"),
    ("t # comment", "'# comment' is not allowed"),
    ("t!", "'!' is not allowed"),
    ("\u0435", "non-ASCII character U+0435 CYRILLIC SMALL LETTER IE"),   # a Cyrillic e
    ("\uff54", "U+FF54 FULLWIDTH LATIN SMALL LETTER T (not 't')"),        # NFKC would make 't' of it
    ("\uff53\uff49\uff4e(t)", "(not 's')"),
    ("\u017fin(t)", "U+017F LATIN SMALL LETTER LONG S (not 's')"),
    ("\u212f**t", "U+212F SCRIPT SMALL E (not 'e')"),
    ("t**\u0661", "U+0661 ARABIC-INDIC DIGIT ONE"),
    ("\uff11 + t", "U+FF11 FULLWIDTH DIGIT ONE (not '1')"),
    ("t\u00b2", "U+00B2 SUPERSCRIPT TWO (not '2')"),
    ("1" * 10**6, "1000000 characters long"),
    ("t+" * 500_000 + "t", "1000001 characters long"),
    ("(" * 10**4 + "t" + ")" * 10**4, "20001 characters long"),
    (DEEP, "nested more than 30 levels deep"),
    ("-" * 500 + "t", "nested more than 30 levels deep"),
    ("sin(" * 100 + "t" + ")" * 100, "nested more than 30 levels deep"),
    ("t" + "**t" * 40, "nested more than 30 levels deep"),
    ("9**9**9**9", "the exponent '387420489' in '9**9**9**9' is too large"),
    ("10**10**10", "the exponent '10000000000' in '10**10**10' is too large"),
    ("t**(10**9)", "the exponent '1000000000' in 't**(10**9)' is too large"),
    ("t**10**9", "is too large (at most 100)"),
    ("(t + 1)**101", "the exponent '101'"),
    ("2**2**2**2**2", "the exponent '65536'"),
    ("(2*t)**1e9", "is too large"),
    ("t**(sqrt(2)*10**9)", "is too large"),
    ("e**(10**30*log(3))", "beyond the float range"),
    ("9" * 400, "beyond the float range"),
    ("1e400", "the number '1e400'"),
    ("1e308*10", "beyond the float range"),
    ("exp(exp(exp(10)))", "beyond the float range"),
    ("sin(exp(800))*t", "beyond the float range"),
    ("exp(700)*exp(700)*t", "beyond the float range"),
    ("(10**90)**(11/3)*t", "beyond the float range"),
    ("1/0", "undefined: it divides by zero"),
    ("t/(1 - 1)", "undefined"),
    ("log(0)*t", "undefined"),
    ("sqrt(-1)*t", "not real"),
    ("asin(2)*t", "not real"),
    ("log(-2) + t", "not real"),
    ("1j*t", "imaginary number '1j'"),
    ("gamma(t)", "unknown name 'gamma'"),
    ("factorial(t)", "unknown name 'factorial'"),
]


@pytest.mark.parametrize("text, message", UNTRUSTED, ids=lambda v: ascii(v[:24]) if isinstance(v, str) else None)
def test_untrusted_expressions_are_refused_in_one_line_in_bounded_time(text, message):
    start = time.perf_counter()
    with pytest.raises(MotionError) as e:
        parse_expression(text, "x")
    assert time.perf_counter() - start < 2.0
    msg = str(e.value)
    assert msg.startswith("x: ") and message in msg
    assert "\n" not in msg and len(msg) < 400 and msg.isascii()


@pytest.mark.parametrize("text, message", UNTRUSTED[:: 4], ids=lambda v: ascii(v[:24]) if isinstance(v, str) else None)
def test_untrusted_expressions_in_a_path_file_name_the_field(text, message):
    with pytest.raises(MotionError) as e:
        parse_path({"type": "curve", "x": "0", "y": text, "z": "t", "t": [0, 1]}, "evil.toml")
    assert str(e.value).startswith("evil.toml: field 'y': ") and message in str(e.value)


def test_the_limits_themselves_are_allowed():
    assert parse_expression("(" * 30 + "t" + ")" * 30, "x").name == "t"
    long = "+".join(["0.15*cos(pi*t)"] * 66).ljust(1000)
    assert float(parse_expression(long, "x").subs(sp.Symbol("t", real=True), 0)) == pytest.approx(9.9)
    with pytest.raises(MotionError, match="1001 characters long, over the 1000 allowed"):
        parse_expression(long + " ", "x")
    with pytest.raises(MotionError, match="nested more than 30"):
        parse_expression("(" * 31 + "t" + ")" * 31, "x")
    parse_expression("(t + 1)**100 + (2*t)**-100 + t**(1/3) + 10**100 + 1.7e308 + 9**100 + exp(100*log(t))", "x")
    Curve("0.01*sin(1000*t)", "t", "0", (0, 1))                                  # 159 wiggles
    Curve("cos(1" + "0" * 300 + ")*t", "atan(" * 5 + "9" * 300 + ")" * 5 + "*t", "t", (0, 1))  # numpy takes no such int


def test_a_wildly_oscillating_curve_is_refused_in_bounded_time():
    start = time.perf_counter()
    with pytest.raises(MotionError, match="needs more than 65536 panels: its speed"):
        Curve("sin(1e9*t)", "0", "t", (0, 1))
    assert time.perf_counter() - start < 5.0
    long = "+".join(f"0.001*cos(t+{i})" for i in range(40))                  # a smooth y, but a long derivative
    with pytest.raises(MotionError, match="needs more than [0-9]+ panels: its speed .* for expressions this long"):
        Curve("sin(1e4*t)", long, "t", (0, 1))
    assert time.perf_counter() - start < 10.0


def test_an_untrusted_path_file_on_the_command_line_is_one_line_exit_2(tmp_path, capsys):
    f = write(tmp_path, 'type = "curve"\nx = "9**9**9**9"\ny = "0"\nz = "t"\nt = [0, 1]\n', "evil.toml")
    argv = [sys.executable, "-m", "ikgen", "track", "kingkong", "--path", str(f), "--vmax", "0.1", "--amax", "0.1",
            "--jmax", "1", "--start-q", "0", "-60", "120", "-135", "-45", "-45", "--out", str(tmp_path / "o.csv")]
    done = subprocess.run(argv, capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr == f"ikgen: error: {f}: field 'x': the exponent '387420489' in '9**9**9**9' is too large " \
                          "(at most 100)\n"
    assert not (tmp_path / "o.csv").exists()
    for x in ("(" * 10**5 + "t" + ")" * 10**5, "\uff54", "sin(1e9*t)"):     # and inside the test process
        g = write(tmp_path, f'type = "curve"\nx = "{x}"\ny = "0"\nz = "t"\nt = [0, 1]\n', "evil.toml")
        code = cli.main(argv[3:6] + [str(g)] + argv[7:])
        err = capsys.readouterr().err
        assert code == 2 and err.startswith(f"ikgen: error: {g}: ") and err.count("\n") == 1 and len(err) < 300


@pytest.mark.parametrize("x, t, message", [
    ("sqrt(t)", (0, 1), "derivative of sqrt\\(t\\) is not a finite real number at t = 0"),
    ("1/(t - 1)", (0, 2), "not a finite real number at t = 1"),
    ("log(t - 3)", (0, 2), "not a finite real number at t = 0"),
    ("t", (1, 1), "t0 < t1"),
    ("0", (0, 1), "zero length"),
])
def test_bad_curves_are_refused(x, t, message):
    with pytest.raises(MotionError, match=message):
        Curve(x, "0", "0", t)


# -- path files -------------------------------------------------------------------------------
def test_the_example_helix_file():
    spec = load_path(EXAMPLES / "helix.toml")
    assert (spec.type, spec.frame, spec.orientation) == ("curve", "start", "fixed")
    path = spec.build(START)
    assert path.length == pytest.approx(2.36942, abs=1e-5)
    s = np.linspace(0, path.length, 101)
    t = s / HELIX_SPEED
    rel = np.stack([0.15 * np.cos(np.pi * t) - 0.15, 0.15 * np.sin(np.pi * t), 0.05 * t], -1)
    np.testing.assert_allclose(path.position(s), START[:3, 3] + rel, rtol=0, atol=1e-14)
    assert np.all(path.rotation(s) == START[:3, :3])


def write(tmp_path, text, name="p.toml"):
    f = tmp_path / name
    f.write_text(text)
    return f


def test_line_file_in_mm_world_frame_with_slerp(tmp_path):
    f = write(tmp_path, 'type = "line"\nframe = "world"\nlength_unit = "mm"\nend = [500, 0, 300]\n'
                        '[orientation]\nmode = "slerp"\nrpy = [180, 0, 90]\n')
    path = load_path(f).build(START)
    np.testing.assert_allclose(path.position(path.length), [0.5, 0, 0.3], atol=1e-15)
    np.testing.assert_allclose(path.rotation(path.length), transform((0, 0, 0), np.radians([180, 0, 90]))[:3, :3],
                               atol=1e-15)
    np.testing.assert_allclose(path.rotation(0.0), START[:3, :3], atol=1e-15)


def test_arc_files(tmp_path):
    f = write(tmp_path, 'type = "arc"\ncenter = [0, 0.1, 0]\naxis = [0, 0, 1]\nangle = 180\n')
    path = load_path(f).build(START)
    assert path.length == pytest.approx(0.1 * math.pi)
    np.testing.assert_allclose(path.position(path.length), START[:3, 3] + [0, 0.2, 0], atol=1e-15)
    f = write(tmp_path, 'type = "arc"\nangle_unit = "rad"\nvia = [0.1, 0.1, 0]\nend = [0, 0.2, 0]\n')
    path = load_path(f).build(START)
    assert path.length == pytest.approx(0.1 * math.pi)


@pytest.mark.parametrize("text, message", [
    ('type = "spline"\n', "field 'type': must be one of 'line', 'arc', 'curve', got 'spline'"),
    ('end = [1, 0, 0]\n', "field 'type': missing"),
    ('type = "line"\nend = [1, 0]\n', "field 'end': must be an array of 3 numbers"),
    ('type = "line"\nend = [1, 0, "0"]\n', "field 'end': must be a finite number"),
    ('type = "line"\nstart = [0, 0, 0]\nend = [1, 0, 0]\n', "field 'start': unknown field for type = 'line'"),
    ('type = "line"\nedn = [1, 0, 0]\n', "did you mean 'end'"),
    ('type = "line"\n', "field 'end': missing (required for type = 'line')"),
    ('type = "line"\nframe = "tool"\nend = [1, 0, 0]\n', "field 'frame': must be one of 'start', 'world'"),
    ('type = "line"\nlength_unit = "cm"\nend = [1, 0, 0]\n', "field 'length_unit'"),
    ('type = "arc"\ncenter = [0, 0, 0]\naxis = [0, 0, 1]\n', "field 'angle': missing"),
    ('type = "arc"\ncenter = [0, 0, 0]\naxis = [0, 0, 0]\nangle = 90\n', "field 'axis': must not be the zero vector"),
    ('type = "arc"\ncenter = [0, 0, 0]\naxis = [0, 0, 1]\nangle = 90\nend = [1, 0, 0]\n', "not both"),
    ('type = "curve"\nx = "t"\ny = "0"\nz = "0"\n', "field 't': missing"),
    ('type = "curve"\nx = "t"\ny = "0"\nz = "0"\nt = [1, 0]\n', "field 't': needs t0 < t1"),
    ('type = "curve"\nx = "cos(t"\ny = "0"\nz = "0"\nt = [0, 1]\n', "field 'x': cannot parse 'cos(t'"),
    ('type = "curve"\nx = "t"\ny = "u"\nz = "0"\nt = [0, 1]\n', "field 'y': unknown name 'u'"),
    ('type = "line"\nend = [1, 0, 0]\n[orientation]\nmode = "slerp"\n', "field 'rpy': [orientation] mode"),
    ('type = "line"\nend = [1, 0, 0]\n[orientation]\nrpy = [0, 0, 0]\n', "field 'rpy': only with mode = 'slerp'"),
    ('type = "line"\nend = [1, 0, 0]\n[orientation]\nmod = "fixed"\n', "did you mean 'mode'"),
    ('type = "line"\nend = [1, 0, 0\n', "not valid TOML"),
])
def test_bad_path_files_give_one_clear_error(tmp_path, text, message):
    f = write(tmp_path, text)
    with pytest.raises(MotionError) as e:
        load_path(f)
    assert str(e.value).startswith(f"{f}: ")
    assert message in str(e.value)
    assert "\n" not in str(e.value)


def test_a_curve_must_start_at_the_start_pose(tmp_path):
    f = write(tmp_path, 'type = "curve"\nx = "0.1*cos(t)"\ny = "0.1*sin(t)"\nz = "0"\nt = [0, 3]\n')
    spec = load_path(f)
    with pytest.raises(MotionError, match=r"starts 0.1 m away from the start pose's position \(x, y, z must be 0"):
        spec.build(START)
    f = write(tmp_path, 'type = "curve"\nframe = "world"\nx = "0.4 + t"\ny = "-0.1"\nz = "0.3"\nt = [0, 0.1]\n')
    path = load_path(f).build(START)
    assert path.length == pytest.approx(0.1)
    f = write(tmp_path, 'type = "curve"\nframe = "world"\nx = "t"\ny = "0"\nz = "0"\nt = [0, 1]\n')
    with pytest.raises(MotionError, match="away from the start pose's position"):
        load_path(f).build(START)


def test_missing_path_file(tmp_path):
    with pytest.raises(MotionError, match="cannot read the path file"):
        load_path(tmp_path / "nope.toml")


def test_parse_path_from_a_table():
    spec = parse_path({"type": "line", "end": [0.1, 0, 0]})
    assert spec.build(START).length == pytest.approx(0.1)


def test_the_documented_path_file_example_is_a_valid_path_file(tmp_path):
    manual = (Path(__file__).resolve().parent.parent / "docs" / "motion.md").read_text(encoding="utf-8")
    section = manual.split("## Path files", 1)[1]
    example = section.split("```toml\n", 1)[1].split("```", 1)[0]
    spec = load_path(write(tmp_path, example))
    assert spec.type == "curve" and spec.build(START).length == pytest.approx(2.36942, abs=1e-5)


def _random_expression(rng, depth=0):
    atoms = ["t", "pi", "e", "2", "10**16", "1.5", "0", "1e300", "3"]
    if depth > 4 or rng.random() < 0.25:
        return rng.choice(atoms)
    r = rng.random()
    if r < 0.4:
        fn = rng.choice(["sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "exp", "log", "sqrt", "abs"])
        return f"{fn}({_random_expression(rng, depth + 1)})"
    if r < 0.5:
        return f"atan2({_random_expression(rng, depth + 1)}, {_random_expression(rng, depth + 1)})"
    op = rng.choice(["+", "-", "*", "/", "**"])
    return f"({_random_expression(rng, depth + 1)}){op}({_random_expression(rng, depth + 1)})"


def test_random_expressions_make_a_curve_or_one_line_error_in_bounded_time():
    import random
    rng = random.Random(7)
    for _ in range(300):
        text = _random_expression(rng)
        start = time.perf_counter()
        try:
            c = Curve(text, "0", "t", (0, 1))
        except MotionError as e:
            assert "\n" not in str(e) and len(str(e)) < 400, text
        else:
            s = np.linspace(0, c.length, 7)
            assert np.all(np.isfinite(c.point(s))), text
        assert time.perf_counter() - start < 5.0, text
