"""Robot files: the built-in robots, TOML/JSON/unit equivalence, round trips and every bad-file message."""

import json
import math
import tomllib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ikgen import Joint, Robot, RobotError, load, normalize_name, transform
from ikgen.robotfile import builtin_names, builtin_robots, dump, from_dict, to_toml

# a robot file with every field of the format, each commented
FORMAT_EXAMPLE = """
name = "ur5"
description = "Universal Robots UR5"
convention = "standard"      # standard DH; anything else: a clear error for now
length_unit = "m"            # "m" or "mm"
angle_unit = "deg"           # "deg" or "rad": applies to alpha, offset and limits

[[joints]]
name = "shoulder_pan"        # optional: the joint's name
type = "revolute"            # optional, default revolute
d = 0.089159
a = 0.0
alpha = 90
offset = 0                   # optional, default 0
limits = [-360, 360]         # optional
vmax = 180                   # optional: angle_unit per second (length_unit for a prismatic joint)
amax = 360                   # optional: per second squared

[tool]                       # optional; same for [base]
xyz = [0, 0, 0.1]            # in length_unit
rpy = [0, 0, 0]              # roll-pitch-yaw in angle_unit
"""

PAPER = ["table7", "table9", "bot1", "bot1_changed", "bot2", "puma560_paper", "kingkong_table3", "kingkong",
         "pieper_pc1", "pieper_pc2"]
OTHERS = ["ur3", "ur5", "ur10", "ur3e", "ur5e", "ur10e", "ur16e", "puma560", "scara_ls6", "stanford", "gantry3",
          "gantry6", "panda", "fr3", "iiwa7", "iiwa14"]


def write(tmp_path, text, name="robot.toml"):
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


# -- built-in robots ---------------------------------------------------------------------------
def test_builtin_set_is_complete():
    assert set(builtin_names()) == set(PAPER + OTHERS)


@pytest.mark.parametrize("name", PAPER + OTHERS)
def test_every_builtin_loads(name):
    robot = load(name)
    assert isinstance(robot, Robot)
    assert robot.name == name
    assert robot.description and "\n" not in robot.description
    assert robot.dof == {"table7": 3, "table9": 4, "scara_ls6": 4, "gantry3": 3, "panda": 7, "fr3": 7,
                         "iiwa7": 7, "iiwa14": 7}.get(name, 6)
    for j in robot.joints:
        # degree files give exactly the float of pi/2, so the structure is exact
        assert j.alpha in (0.0, math.pi / 2, -math.pi / 2, math.pi)
    assert np.array_equal(robot.base, np.eye(4)) and np.array_equal(robot.tool, np.eye(4))


def test_builtin_names_are_case_insensitive():
    assert load("UR5") == load("ur5")
    assert load("Puma560_Paper") == load("puma560_paper")


def dh(robot):
    return [(j.d, j.a, round(math.degrees(j.alpha), 9)) for j in robot.joints]


UR_DH = {
    "ur3": (0.1519, -0.24365, -0.21325, 0.11235, 0.08535, 0.0819),
    "ur5": (0.089159, -0.425, -0.39225, 0.10915, 0.09465, 0.0823),
    "ur10": (0.1273, -0.612, -0.5723, 0.163941, 0.1157, 0.0922),
    "ur3e": (0.15185, -0.24355, -0.2132, 0.13105, 0.08535, 0.0921),
    "ur5e": (0.1625, -0.425, -0.3922, 0.1333, 0.0997, 0.0996),
    "ur10e": (0.1807, -0.6127, -0.57155, 0.17415, 0.11985, 0.11655),
    "ur16e": (0.1807, -0.4784, -0.36, 0.17415, 0.11985, 0.11655),
    "kingkong_table3": (0.089459, -0.425, -0.39225, 0.10915, 0.09465, 0.0823),
    "kingkong": (0.11349, -0.42501, -0.37491, 0.0928, 0.1103, 0.05685),
}


@pytest.mark.parametrize("name", sorted(UR_DH))
def test_ur_like_dh_parameters(name):
    d1, a2, a3, d4, d5, d6 = UR_DH[name]
    assert dh(load(name)) == [(d1, 0, 90), (0, a2, 0), (0, a3, 0), (d4, 0, 90), (d5, 0, -90), (d6, 0, 0)]
    if name.startswith("ur"):
        assert all(j.limits == (-2 * math.pi, 2 * math.pi) for j in load(name).joints)


def test_puma560_models():
    assert dh(load("puma560_paper")) == [(0, 0, 90), (0, 0.4318, 0), (0.15003, 0.0203, -90), (0.4318, 0, 90),
                                         (0, 0, -90), (0, 0, 0)]
    toolbox = load("puma560")
    assert dh(toolbox) == [(0.67183, 0, 90), (0, 0.4318, 0), (0.15005, 0.0203, -90), (0.4318, 0, 90),
                           (0, 0, -90), (0, 0, 0)]
    limits = [tuple(round(math.degrees(v), 9) for v in j.limits) for j in toolbox.joints]
    assert limits == [(-160, 160), (-45, 225), (-225, 45), (-110, 170), (-100, 100), (-266, 266)]


def test_bot1_changed_has_the_errata_alphas():
    assert [round(math.degrees(j.alpha)) for j in load("bot1_changed").joints] == [0, -90, 0, -90, -90, 0]


# -- the file format ---------------------------------------------------------------------------
def test_the_format_example_loads(tmp_path):
    robot = load(write(tmp_path, FORMAT_EXAMPLE))
    assert robot.name == "ur5" and robot.dof == 1
    j = robot.joints[0]
    assert (j.d, j.a, j.alpha, j.offset, j.type) == (0.089159, 0.0, math.pi / 2, 0.0, "revolute")
    assert j.limits == (-2 * math.pi, 2 * math.pi)
    np.testing.assert_array_equal(robot.tool, transform((0, 0, 0.1), (0, 0, 0)))
    np.testing.assert_array_equal(robot.base, np.eye(4))


def test_optional_fields_default(tmp_path):
    text = FORMAT_EXAMPLE.replace('type = "revolute"', "").replace("offset = 0", "").replace("limits = [-360, 360]", "")
    j = load(write(tmp_path, text)).joints[0]
    assert (j.type, j.offset, j.limits) == ("revolute", 0.0, None)


def test_offsets_and_radians(tmp_path):
    text = FORMAT_EXAMPLE.replace('angle_unit = "deg"', 'angle_unit = "rad"').replace("alpha = 90", "alpha = 1.25")
    text = text.replace("offset = 0 ", "offset = -0.5 ").replace("[-360, 360]", "[-3, 3]")
    j = load(write(tmp_path, text)).joints[0]
    assert (j.alpha, j.offset, j.limits) == (1.25, -0.5, (-3.0, 3.0))


def test_rpy_is_fixed_axis_roll_then_pitch_then_yaw(tmp_path):
    text = FORMAT_EXAMPLE.replace("rpy = [0, 0, 0]", "rpy = [10, 20, 30]") + '\n[base]\nrpy = [0, 0, 90]\n'
    robot = load(write(tmp_path, text))
    r, p, y = np.radians([10, 20, 30])
    rx = np.array([[1, 0, 0], [0, math.cos(r), -math.sin(r)], [0, math.sin(r), math.cos(r)]])
    ry = np.array([[math.cos(p), 0, math.sin(p)], [0, 1, 0], [-math.sin(p), 0, math.cos(p)]])
    rz = np.array([[math.cos(y), -math.sin(y), 0], [math.sin(y), math.cos(y), 0], [0, 0, 1]])
    np.testing.assert_allclose(robot.tool[:3, :3], rz @ ry @ rx, atol=1e-15)
    np.testing.assert_allclose(robot.tool[:3, 3], [0, 0, 0.1], atol=0)
    np.testing.assert_allclose(robot.base[:3, :3], [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)


def test_name_normalisation(tmp_path):
    assert normalize_name("KUKA KR6") == "kuka_kr6"
    assert normalize_name("  Universal-Robots UR5e ") == "universal_robots_ur5e"
    robot = load(write(tmp_path, FORMAT_EXAMPLE.replace('name = "ur5"', 'name = "KUKA KR6"')))
    assert robot.name == "kuka_kr6"


def test_toml_and_json_give_the_same_robot(tmp_path):
    as_json = {
        "name": "ur5", "description": "Universal Robots UR5", "convention": "standard",
        "length_unit": "m", "angle_unit": "deg",
        "joints": [{"name": "shoulder_pan", "type": "revolute", "d": 0.089159, "a": 0.0, "alpha": 90, "offset": 0,
                    "limits": [-360, 360], "vmax": 180, "amax": 360}],
        "tool": {"xyz": [0, 0, 0.1], "rpy": [0, 0, 0]},
    }
    from_toml = load(write(tmp_path, FORMAT_EXAMPLE))
    assert load(write(tmp_path, json.dumps(as_json), "robot.json")) == from_toml
    # no suffix: the content decides
    assert load(write(tmp_path, json.dumps(as_json), "robot_json")) == from_toml
    assert load(write(tmp_path, FORMAT_EXAMPLE, "robot_toml")) == from_toml


@pytest.mark.parametrize("name", PAPER + OTHERS)
def test_builtin_as_json_is_the_same_robot(tmp_path, name):
    from importlib import resources

    data = tomllib.loads((resources.files("ikgen.robot") / "robots" / f"{name}.toml").read_text(encoding="utf-8"))
    assert load(write(tmp_path, json.dumps(data), f"{name}.json")) == load(name)


def test_mm_and_m_files_give_the_same_robot(tmp_path):
    metres = """
name = "arm"
convention = "standard"
length_unit = "m"
angle_unit = "deg"
[[joints]]
d = 0.089459
a = -0.39225
alpha = 90
[[joints]]
d = 0.10915
a = 0.0203
alpha = 0
[base]
xyz = [0.1, -0.25, 0.6718]
rpy = [0, 0, 45]
[tool]
xyz = [0, 0, 0.0823]
"""
    millimetres = metres.replace('"m"', '"mm"')
    for m, mm in [("0.089459", "89.459"), ("-0.39225", "-392.25"), ("0.10915", "109.15"), ("0.0203", "20.3"),
                  ("[0.1, -0.25, 0.6718]", "[100, -250, 671.8]"), ("[0, 0, 0.0823]", "[0, 0, 82.3]")]:
        millimetres = millimetres.replace(m, mm)
    assert "0.0" not in millimetres.replace("alpha = 0", "")  # every length really was rewritten
    assert load(write(tmp_path, metres, "m.toml")) == load(write(tmp_path, millimetres, "mm.toml"))


# -- writing robot files -----------------------------------------------------------------------
@pytest.mark.parametrize("name", PAPER + OTHERS)
def test_builtin_round_trips_through_toml_and_json(tmp_path, name):
    robot = load(name)
    for suffix in (".toml", ".json"):
        path = tmp_path / f"out{suffix}"
        dump(robot, path)
        assert load(path) == robot
    assert 'angle_unit = "deg"' in to_toml(robot)


def test_round_trip_with_base_tool_offsets_and_odd_angles(tmp_path):
    robot = Robot("Odd Arm", [Joint(0.1, -0.2, 0.3, offset=1e-3, limits=(-1.0, 2.5)), Joint(0, 0.4, -math.pi / 2)],
                  description='quotes " and \\ and ⊥',
                  base=transform((1, 2, 3), (0.1, -0.2, 0.3)), tool=transform((0, 0, 0.1), (math.pi, 0, 0)))
    path = tmp_path / "odd.toml"
    dump(robot, path)
    back = load(path)
    assert back.name == "odd_arm" and back.description == robot.description
    assert back.joints == robot.joints  # exact: angles with no exact degree value are written in radians
    np.testing.assert_allclose(back.base, robot.base, rtol=0, atol=1e-15)
    np.testing.assert_allclose(back.tool, robot.tool, rtol=0, atol=1e-15)
    assert 'angle_unit = "rad"' in path.read_text()


finite = st.floats(min_value=-10, max_value=10, allow_nan=False, allow_infinity=False)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(finite, finite, finite, finite, st.none() | st.tuples(finite, finite)), min_size=1, max_size=7))
def test_any_table_round_trips_exactly(rows):
    joints = [Joint(d, a, al, off, limits=None if lim is None else tuple(sorted(lim))) for d, a, al, off, lim in rows]
    robot = Robot("r", joints)
    assert from_dict(tomllib.loads(to_toml(robot))) == robot


# -- bad files: one RobotError naming the file, the joint and the field -----------------------
GOOD = """name = "arm"
convention = "standard"
length_unit = "m"
angle_unit = "deg"

[[joints]]
d = 0.1
a = 0.2
alpha = 90

[[joints]]
d = 0
a = 0.3
alpha = 0

[[joints]]
d = 0
a = 0.25
alpha = -90
limits = [-90, 90]
"""


def edit(old, new, count=1):
    assert old in GOOD
    return GOOD.replace(old, new, count)


def nth_joint(k, extra):
    """GOOD with ``extra`` lines added to joint k (1-based)."""
    parts = GOOD.split("[[joints]]\n")
    parts[k] = extra + "\n" + parts[k]
    return "[[joints]]\n".join(parts)


BAD_TOML = {
    "missing top field": (edit('angle_unit = "deg"\n', ""), ["field 'angle_unit'", "missing"]),
    "missing joint field": (edit("a = 0.3\nalpha = 0\n", "a = 0.3\n"), ["joint 2", "field 'alpha'", "missing"]),
    "missing joints": (GOOD.split("[[joints]]")[0], ["field 'joints'", "missing"]),
    "unknown top field": (edit('name = "arm"', 'name = "arm"\nunits = "m"'), ["field 'units'", "unknown field"]),
    "unknown joint field": (nth_joint(3, "alhpa = 4"), ["joint 3", "field 'alhpa'", "unknown field", "'alpha'"]),
    "unknown tool field": (GOOD + "[tool]\nxyzz = [0, 0, 1]\n", ["[tool]", "field 'xyzz'", "unknown field"]),
    "number as string": (edit("d = 0.1", 'd = "0.1"'), ["joint 1", "field 'd'", "must be a number", "got a string (\"0.1\")"]),
    "boolean as number": (edit("a = 0.3", "a = true"), ["joint 2", "field 'a'", "must be a number", "got a boolean (true)"]),
    "array as number": (edit("alpha = 0", "alpha = [0]"), ["joint 2", "field 'alpha'", "must be a number"]),
    "date as number": (edit("a = 0.25", "a = 1979-05-27"), ["joint 3", "field 'a'", "must be a number", "date"]),
    "nan": (edit("d = 0.1", "d = nan"), ["joint 1", "field 'd'", "finite"]),
    "inf offset": (nth_joint(2, "offset = -inf"), ["joint 2", "field 'offset'", "finite"]),
    "inf limit": (edit("[-90, 90]", "[-90, inf]"), ["joint 3", "field 'limits'", "finite"]),
    "unknown length unit": (edit('length_unit = "m"', 'length_unit = "cm"'),
                            ["field 'length_unit'", "unknown length unit 'cm'", "'mm'"]),
    "unknown angle unit": (edit('angle_unit = "deg"', 'angle_unit = "grad"'),
                           ["field 'angle_unit'", "unknown angle unit 'grad'"]),
    "unit not a string": (edit('length_unit = "m"', "length_unit = 1"), ["field 'length_unit'", "must be a string"]),
    "unknown convention": (edit('convention = "standard"', 'convention = "modified"'),
                           ["field 'convention'", "unknown convention 'modified'"]),
    "unknown joint type": (nth_joint(2, 'type = "spherical"'), ["joint 2", "field 'type'", "unknown joint type"]),
    "no joints": (GOOD.split("[[joints]]")[0] + "joints = []\n", ["field 'joints'", "no joints"]),
    "joints not an array": (GOOD.split("[[joints]]")[0] + "joints = 3\n", ["field 'joints'", "array"]),
    "limits reversed": (edit("[-90, 90]", "[90, -90]"), ["joint 3", "field 'limits'", "lower 90 > upper -90"]),
    "limits not a pair": (edit("[-90, 90]", "[-90, 0, 90]"), ["joint 3", "field 'limits'", "array of 2 numbers"]),
    "limits a number": (edit("[-90, 90]", "90"), ["joint 3", "field 'limits'", "array of 2 numbers"]),
    "name not a string": (edit('name = "arm"', "name = 5"), ["field 'name'", "must be a string"]),
    "name with no letters": (edit('name = "arm"', 'name = "!!"'), ["field 'name'", "no letters or digits"]),
    "description not a string": (edit('name = "arm"', 'name = "arm"\ndescription = 1'), ["field 'description'"]),
    "tool xyz too short": (GOOD + "[tool]\nxyz = [0, 1]\n", ["[tool]", "field 'xyz'", "array of 3 numbers"]),
    "base rpy string": (GOOD + "[base]\nrpy = [0, 0, \"90\"]\n", ["[base]", "field 'rpy'", "string"]),
    "base not a table": (edit('name = "arm"', 'name = "arm"\nbase = 1'), ["field 'base'", "must be a table"]),
    "not TOML": (edit("d = 0.1", "d = = 0.1"), ["not valid TOML", "line 7"]),
    "duplicate TOML key": (edit("d = 0.1", "d = 0.1\nd = 0.2"), ["not valid TOML"]),
}


def good_json():
    return tomllib.loads(GOOD)


def json_case(mutate):
    data = good_json()
    mutate(data)
    return json.dumps(data)


BAD_JSON = {
    "not JSON": ('{"name": "arm",}', ["not valid JSON", "line 1"]),
    "top level array": ("[1, 2]", ["must hold a table"]),
    "joint not an object": (json_case(lambda d: d["joints"].__setitem__(1, 5)), ["joint 2", "must be a table"]),
    "Infinity": (json_case(lambda d: d["joints"][0].__setitem__("a", math.inf)), ["joint 1", "field 'a'", "finite"]),
    "huge integer": (json_case(lambda d: d["joints"][2].__setitem__("d", 10**400)), ["joint 3", "field 'd'", "finite"]),
    "null": (json_case(lambda d: d["joints"][1].__setitem__("alpha", None)), ["joint 2", "field 'alpha'", "got null (null)"]),
    "duplicate key": ('{"name": "a", "name": "b"}', ["field 'name'", "appears twice"]),
}


BAD_FILES = {**{("bad.toml", k): v for k, v in BAD_TOML.items()}, **{("bad.json", k): v for k, v in BAD_JSON.items()}}


@pytest.mark.parametrize("filename,case", sorted(BAD_FILES), ids=[f"{f}: {c}" for f, c in sorted(BAD_FILES)])
def test_bad_file_gives_one_clear_error(tmp_path, filename, case):
    text, expected = BAD_FILES[filename, case]
    path = write(tmp_path, text, filename)
    with pytest.raises(RobotError) as info:
        load(path)
    message = str(info.value)
    assert message.startswith(str(path) + ": ")
    assert "\n" not in message
    for part in expected:
        assert part in message
    if not any(p.startswith("joint ") for p in expected):
        assert "joint " not in message.split(":")[1]  # a top-level problem names no joint


def test_good_json_is_good(tmp_path):
    assert load(write(tmp_path, json.dumps(good_json()), "good.json")) == load(write(tmp_path, GOOD, "good.toml"))


def test_not_utf8(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_bytes(b'name = "\xff"\n')
    with pytest.raises(RobotError, match="UTF-8"):
        load(path)


def test_missing_file_and_unknown_name(tmp_path):
    with pytest.raises(RobotError, match="file not found") as info:
        load(tmp_path / "nope.toml")
    assert str(tmp_path / "nope.toml") in str(info.value)
    with pytest.raises(RobotError, match="no built-in robot"):
        load("no_such_robot")
    with pytest.raises(RobotError, match="not a file"):
        load(tmp_path)
    with pytest.raises(RobotError, match="file path or a built-in name"):
        load(42)


def test_file_wins_over_builtin_name(tmp_path, monkeypatch):
    write(tmp_path, FORMAT_EXAMPLE.replace('name = "ur5"', 'name = "mine"'), "ur5")
    monkeypatch.chdir(tmp_path)
    assert load("ur5").name == "mine"


def test_builtin_robots_lists_every_builtin():
    assert [r.name for r in builtin_robots()] == sorted(PAPER + OTHERS)


def test_a_mistyped_builtin_name_gets_a_suggestion():
    with pytest.raises(RobotError, match=r"ur55: no such file, and no built-in robot of that name; did you mean 'ur5'\?"):
        load("ur55")
    with pytest.raises(RobotError, match=r"see 'ikgen robots'"):
        load("xyzzy")


def test_a_robot_file_is_written_only_under_a_robot_file_name(tmp_path):
    for name in ("arm.yaml", "arm.urdf", "arm"):
        with pytest.raises(RobotError, match=r"written as \.toml or \.json"):
            dump(load("ur5"), tmp_path / name)
        assert not (tmp_path / name).exists()


def test_the_public_functions_take_names_and_paths(tmp_path):
    import ikgen

    assert ikgen.classify("ur5") == ikgen.classify(load("ur5"))
    path = tmp_path / "arm.toml"
    dump(load("puma560"), path)
    assert ikgen.classify(path).max_solutions == 8 and ikgen.classify(str(path)).max_solutions == 8
    g = ikgen.generate("ur5", "c")
    assert g.plan == ikgen.classify("ur5") and "ur5_ik.c" in g.files


def test_joint_speed_and_acceleration_limits(tmp_path):
    """vmax and amax: the angle unit per second (and per second²) for a revolute joint, the
    length unit for a prismatic one; written back by to_toml; refused unless a number > 0."""
    text = """name = "r"
convention = "standard"
length_unit = "mm"
angle_unit = "deg"
[[joints]]
d = 100
a = 0
alpha = 90
vmax = 180
amax = 360
[[joints]]
type = "prismatic"
d = 0
a = 0
alpha = 0
vmax = 250
[[joints]]
d = 0
a = 300
alpha = 0
"""
    r = load(write(tmp_path, text))
    assert r.joints[0].vmax == pytest.approx(math.pi) and r.joints[0].amax == pytest.approx(2 * math.pi)
    assert r.joints[1].vmax == pytest.approx(0.25) and r.joints[1].amax is None
    assert r.joints[2].vmax is None
    assert load(write(tmp_path, to_toml(r), "back.toml")) == r
    for old, bad, message in (("vmax = 180", "vmax = 0", "joint 1: field 'vmax': must be > 0, got 0"),
                              ("amax = 360", 'amax = "fast"', "joint 1: field 'amax'")):
        with pytest.raises(RobotError, match=message):
            load(write(tmp_path, text.replace(old, bad), "bad.toml"))
    with pytest.raises(RobotError, match="'vmax' must be a finite number > 0"):
        Joint(d=0, a=0, alpha=0, vmax=-1.0)
