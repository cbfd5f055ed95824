"""Fuzzing the robot-file loader: whatever the bytes, ``load`` returns a Robot or raises
RobotError, and ``ikgen show`` exits 0 or 2 with no traceback. Hypothesis generates TOML-ish and
JSON-ish text and mutations of a valid file; derandomised (a fixed seed) with a small budget by
default, IKGEN_LONG_TESTS=1 for a long random run. Also malformed files that test_robotfile.py's
table does not list (binary, prose, huge, NaN/inf, bad units, names without letters, duplicate
keys), each through the command line."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ikgen import Robot, RobotError, cli, load

LONG = os.environ.get("IKGEN_LONG_TESTS") == "1"
FUZZ = settings(max_examples=3000 if LONG else 150, derandomize=not LONG, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])

GOOD = """name = "arm"
convention = "standard"
length_unit = "mm"
angle_unit = "deg"

[[joints]]
d = 100
a = 0
alpha = 90
limits = [-170, 170]

[[joints]]
type = "prismatic"
d = 0
a = 300
alpha = 0
theta = 90

[tool]
xyz = [0, 0, 50]
rpy = [0, 90, 0]
"""

KEYS = ["name", "convention", "length_unit", "angle_unit", "joints", "d", "a", "alpha", "offset", "theta",
        "type", "limits", "tool", "base", "xyz", "rpy", "description"]
WORDS = st.sampled_from(KEYS + ["standard", "m", "mm", "deg", "rad", "revolute", "prismatic", "[[joints]]",
                                "[tool]", "[base]", "=", "\n", "[", "]", "{", "}", ",", '"', "nan", "inf", "-inf",
                                "1e400", "0", "-1", "true", "null", "1979-05-27", "#", " "])
TOMLISH = st.lists(st.one_of(WORDS, st.text(max_size=5)), max_size=60).map(" ".join)
JSON_VALUE = st.recursive(
    st.one_of(st.none(), st.booleans(), st.floats(allow_nan=True), st.integers(), st.text(max_size=8),
              st.sampled_from(["standard", "m", "mm", "deg", "rad", "revolute", "prismatic"])),
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.sampled_from(KEYS), inner, max_size=6)),
    max_leaves=25)


def _mutations(draw_ops):
    """GOOD with some bytes deleted, inserted or replaced."""
    text = GOOD
    for op, pos, s in draw_ops:
        i = pos % (len(text) + 1)
        if op == 0:
            text = text[:i] + text[i + len(s) + 1:]
        elif op == 1:
            text = text[:i] + s + text[i:]
        else:
            text = text[:i] + s + text[i + len(s):]
    return text


MUTATED = st.lists(st.tuples(st.integers(0, 2), st.integers(0, 10**6), st.text(max_size=6)), min_size=1,
                   max_size=6).map(_mutations)


def _load_ok_or_robot_error(path):
    try:
        assert isinstance(load(path), Robot)
    except RobotError as e:
        assert str(e).startswith(str(path)) and "\n" not in str(e), str(e)


@FUZZ
@given(text=st.one_of(TOMLISH, MUTATED, st.text(max_size=200), st.binary(max_size=200).map(
    lambda b: b.decode("latin-1"))))
def test_fuzz_toml_load_returns_a_robot_or_a_robot_error(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("fuzz") / "robot.toml"
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    _load_ok_or_robot_error(path)


@FUZZ
@given(data=st.one_of(JSON_VALUE, st.dictionaries(st.sampled_from(KEYS), JSON_VALUE, max_size=8)),
       joints=st.lists(st.dictionaries(st.sampled_from(KEYS), JSON_VALUE, max_size=6), max_size=3))
def test_fuzz_json_load_returns_a_robot_or_a_robot_error(tmp_path_factory, data, joints):
    if isinstance(data, dict) and joints:
        data = {"name": "x", "convention": "standard", "length_unit": "m", "angle_unit": "deg", **data,
                "joints": joints}
    path = tmp_path_factory.mktemp("fuzz") / "robot.json"
    path.write_text(json.dumps(data))
    _load_ok_or_robot_error(path)


@settings(max_examples=300 if LONG else 40, derandomize=not LONG, deadline=None,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(text=st.one_of(MUTATED, TOMLISH))
def test_fuzz_cli_show_exits_0_or_2(tmp_path_factory, capsys, text):
    path = tmp_path_factory.mktemp("fuzz") / "robot.toml"
    path.write_bytes(text.encode("utf-8", "surrogatepass"))
    code = cli.main(["show", str(path)])
    out, err = capsys.readouterr()
    assert code in (0, 2), (code, err)
    assert "Traceback" not in err and "Traceback" not in out
    assert (code == 2) == err.startswith("ikgen: error: "), err


# -- malformed files, through the command line --------------------------------------------------
def _joint(d="0.1", a="0.2", alpha="90"):
    return f"[[joints]]\nd = {d}\na = {a}\nalpha = {alpha}\n"


HEAD = 'name = "arm"\nconvention = "standard"\nlength_unit = "m"\nangle_unit = "deg"\n'
MALFORMED = {
    "binary": (b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR" + bytes(range(256)), ["not UTF-8"]),
    "prose": (b"This is not a robot file.\nIt has words.\n", ["not valid TOML"]),
    "huge": ((HEAD + _joint() + ("# " + "x" * 100 + "\n") * 100000 + "d = = 1\n").encode(),
             ["not valid TOML", "line 100009"]),
    "number as string": ((HEAD + _joint(a='"0.2"')).encode(), ["joint 1", "field 'a'", "must be a number"]),
    "nan": ((HEAD + _joint(alpha="nan")).encode(), ["joint 1", "field 'alpha'", "finite"]),
    "inf": ((HEAD + _joint(d="-inf")).encode(), ["joint 1", "field 'd'", "finite"]),
    "negative unit": (HEAD.replace('"m"', '"-1"').encode() + _joint().encode(), ["field 'length_unit'", "unknown"]),
    "zero-size unit": (HEAD.replace('"m"', "0").encode() + _joint().encode(), ["field 'length_unit'", "string"]),
    "empty unit": (HEAD.replace('"deg"', '""').encode() + _joint().encode(), ["field 'angle_unit'", "unknown"]),
    "name only punctuation": (HEAD.replace('"arm"', '"-- ! --"').encode() + _joint().encode(),
                              ["field 'name'", "no letters or digits"]),
    "name empty": (HEAD.replace('"arm"', '""').encode() + _joint().encode(), ["field 'name'"]),
    "duplicate key": ((HEAD + 'name = "b"\n' + _joint()).encode(), ["not valid TOML"]),
    "duplicate joint key": ((HEAD + _joint() + "d = 3\n").encode(), ["not valid TOML"]),
}


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_malformed_file_cli_exit_2_without_traceback(tmp_path, case):
    data, words = MALFORMED[case]
    path = tmp_path / "robot.toml"
    path.write_bytes(data)
    r = subprocess.run([sys.executable, "-m", "ikgen", "show", str(path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert r.stderr.startswith(f"ikgen: error: {path}: "), r.stderr
    for w in words:
        assert w in r.stderr, r.stderr


def test_a_name_that_normalises_to_a_keyword_or_a_digit_is_made_an_identifier(tmp_path):
    for name, ident in (("for", "for_robot"), ("int", "int_robot"), ("6 axis", "robot_6_axis")):
        path = tmp_path / "r.toml"
        path.write_text(HEAD.replace('"arm"', f'"{name}"') + _joint())
        assert load(path).name == ident and ident.isidentifier()


def test_a_thousand_joints(tmp_path, capsys):
    """A 1000-joint file loads (it is well formed) and show prints it; classify says it has no
    closed form (exit 3) or refuses it (2), never a traceback or a hang."""
    path = tmp_path / "long.toml"
    path.write_text(HEAD + _joint() * 1000)
    assert load(path).dof == 1000
    assert cli.main(["show", str(path)]) == 0
    capsys.readouterr()
    code = cli.main(["classify", str(path)])
    out, err = capsys.readouterr()
    assert code in (2, 3) and "Traceback" not in out + err, (code, out, err)
