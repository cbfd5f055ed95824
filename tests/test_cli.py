"""The ikgen command line: robots, show, fk, help, version and clean one-line errors."""

import shutil
import subprocess
import sys

import numpy as np
import pytest

from ikgen import NoClosedForm, __version__, cli, load
from ikgen.robotfile import builtin_names

from _cli import run

FK_UR5 = ["fk", "ur5", "--q", "0", "-60", "120", "-135", "-45", "-45"]


def assert_one_line_error(code, out, err, *parts, exit_code=2):
    assert code == exit_code
    assert out == ""
    assert err.startswith("ikgen: error: ") and err.endswith("\n") and err.count("\n") == 1
    assert "Traceback" not in err
    for p in parts:
        assert p in err


def test_robots_lists_every_builtin_with_its_description(capsys):
    code, out, err = run(capsys, "robots")
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert [line.split()[0] for line in lines] == list(builtin_names())
    for line in lines:
        name = line.split()[0]
        assert line[len(name):].strip() == load(name).description


def test_show_prints_table_limits_and_axis_relations(capsys):
    code, out, err = run(capsys, "show", "ur5")
    assert code == 0 and err == ""
    assert out.startswith("ur5: Universal Robots UR5")
    assert "standard DH" in out and "theta_k = q_k + offset_k" in out
    assert "d [m]" in out and "alpha [deg]" in out and "limits [deg]" in out
    rows = [line.split() for line in out.splitlines() if " revolute " in line]
    assert rows[0] == ["1", "revolute", "0.089159", "0", "90", "0", "[-360,", "360]"]
    assert rows[2][:5] == ["3", "revolute", "0", "-0.39225", "0"]
    assert rows[4][4] == "-90"
    assert out.rstrip().endswith("axes: z1ᵃ ⊥ z2 ∥ z3 ∥ z4ᵃ ⊥ z5ᵃ ⊥ z6")
    assert "tool:" not in out and "base:" not in out  # identity transforms are not shown


def test_show_a_file_with_a_tool_and_no_limits(capsys, tmp_path):
    path = tmp_path / "arm.toml"
    path.write_text('name = "Arm One"\nconvention = "standard"\nlength_unit = "mm"\nangle_unit = "deg"\n'
                    "[[joints]]\nd = 100\na = 0\nalpha = 0\noffset = -90\n"
                    "[[joints]]\nd = 0\na = 250\nalpha = 0\n"
                    "[tool]\nxyz = [0, 0, 100]\nrpy = [0, 90, 0]\n")
    code, out, _ = run(capsys, "show", str(path))
    assert code == 0
    assert out.startswith("arm_one\n")
    rows = [line.split() for line in out.splitlines() if " revolute " in line]
    assert rows == [["1", "revolute", "0.1", "0", "0", "-90", "-"], ["2", "revolute", "0", "0.25", "0", "0", "-"]]
    assert "tool: xyz = [0, 0, 0.1] m, rpy = [0, 90, 0] deg" in out
    assert "axes: z1ᵃ ∥ z2" in out


def test_fk_prints_the_pose_to_4_decimals(capsys):
    code, out, err = run(capsys, "fk", "kingkong", "--q", "0", "-60", "120", "-135", "-45", "-45", "--digits", "4")
    assert code == 0 and err == ""
    # the paper's Equation 48, digit for digit
    assert out.split("\n") == [
        "  -0.5536    0.8124    0.1830   -0.4961",
        "   0.5000    0.5000   -0.7071   -0.1330",
        "  -0.6660   -0.3000   -0.6830    0.0895",
        "   0.0000    0.0000    0.0000    1.0000",
        "",
    ]


def test_fk_prints_the_pose_at_full_precision_by_default(capsys):
    code, out, err = run(capsys, "fk", "kingkong", "--q", "0", "-60", "120", "-135", "-45", "-45")
    assert code == 0 and err == ""
    printed = np.array([[float(v) for v in line.split()] for line in out.splitlines()])
    assert np.array_equal(printed, load("kingkong").fk(np.radians([0, -60, 120, -135, -45, -45])))
    assert out.splitlines()[-1].split() == ["0", "0", "0", "1"]


def test_fk_degrees_and_radians_agree(capsys):
    code, out_deg, _ = run(capsys, *FK_UR5)
    assert code == 0
    q = np.radians([0, -60, 120, -135, -45, -45])
    code, out_rad, _ = run(capsys, "fk", "ur5", "--rad", "--q", *[repr(float(v)) for v in q])
    assert code == 0 and out_rad == out_deg
    printed = np.array([[float(v) for v in line.split()] for line in out_deg.splitlines()])
    np.testing.assert_allclose(printed, load("ur5").fk(q), atol=5e-5)


def test_fk_wrong_number_of_values(capsys):
    assert_one_line_error(*run(capsys, "fk", "ur5", "--q", "1", "2"), "ur5 has 6 joints", "2 values")


def test_fk_not_a_number(capsys):
    assert_one_line_error(*run(capsys, "fk", "ur5", "--q", "1", "x"), "invalid float value: 'x'", "ikgen fk --help")


def test_fk_non_finite(capsys):
    assert_one_line_error(*run(capsys, "fk", "ur5", "--q", "0", "0", "0", "0", "0", "nan"), "finite")


def test_fk_needs_q(capsys):
    assert_one_line_error(*run(capsys, "fk", "ur5"), "--q")


def test_unknown_robot(capsys):
    assert_one_line_error(*run(capsys, "show", "no_such_robot"), "no_such_robot", "ikgen robots")


def test_bad_robot_file(capsys, tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "x"\nconvention = "standard"\nlength_unit = "m"\nangle_unit = "deg"\n'
                    '[[joints]]\nd = 0\na = 0\nalpha = "90"\n')
    assert_one_line_error(*run(capsys, "fk", str(path), "--q", "0"), str(path), "joint 1", "field 'alpha'")


def test_no_command_and_unknown_command(capsys):
    assert_one_line_error(*run(capsys), "COMMAND")
    assert_one_line_error(*run(capsys, "frobnicate"), "invalid choice", "frobnicate")


def test_no_closed_form_exits_3(capsys, monkeypatch):
    def refuse(args):
        raise NoClosedForm("joints 2, 3 and 4 are parallel and none is solvable first")

    monkeypatch.setattr(cli.robots, "_cmd_show", refuse)
    assert_one_line_error(*run(capsys, "show", "table9"), "parallel", exit_code=3)


@pytest.mark.parametrize("argv", [[], ["robots"], ["show"], ["fk"]])
def test_help(capsys, argv):
    code, out, err = run(capsys, *argv, "--help")
    assert code == 0 and err == ""
    assert out.startswith("usage: ikgen")
    if argv == ["fk"]:
        assert "--rad" in out and "--q" in out
    if not argv:
        assert all(c in out for c in ("robots", "show", "fk"))


def test_version(capsys):
    code, out, _ = run(capsys, "--version")
    assert code == 0 and out.strip() == f"ikgen {__version__}"


def test_python_dash_m_ikgen():
    ok = subprocess.run([sys.executable, "-m", "ikgen", *FK_UR5], capture_output=True, text=True, timeout=60)
    assert ok.returncode == 0 and len(ok.stdout.splitlines()) == 4 and ok.stderr == ""
    bad = subprocess.run([sys.executable, "-m", "ikgen", "fk", "ur5", "--q", "1"], capture_output=True, text=True,
                         timeout=60)
    assert bad.returncode == 2 and bad.stdout == ""
    assert bad.stderr == "ikgen: error: ur5 has 6 joints, but --q gave 1 value\n"


def test_a_mistyped_command_or_choice_gets_a_suggestion(capsys):
    code, out, err = run(capsys, "clasify", "ur5")
    assert code == 2 and "did you mean 'classify'?" in err
    code, out, err = run(capsys, "generate", "ur5", "--lang", "cc")
    assert code == 2 and "did you mean 'c'?" in err
    code, out, err = run(capsys, "classify", "ur55")
    assert code != 0 and "did you mean 'ur5'?" in err


@pytest.mark.compiles
def test_a_pose_beyond_the_reach_says_how_far(capsys):
    code, out, _ = run(capsys, "ik", "ur5", "--pose", *"1 0 0 400 0 1 0 300 0 0 1 200 0 0 0 1".split())
    assert code == 0 and "0 solutions" in out and "538.5 m from the world origin" in out
    assert "a pose in millimetres?" in out
    code, out, _ = run(capsys, "ik", "ur5", "--pose", *"1 0 0 1.4 0 1 0 0 0 0 1 0.2 0 0 0 1".split())
    assert "beyond the arm's reach" in out and "millimetres" not in out


COMPLETE = """
source "$1"
complete_line() {{ COMP_WORDS=("$@"); COMP_CWORD=$(( $# - 1 )); _ikgen; echo "${{COMPREPLY[*]}}"; }}
{calls}
"""


@pytest.mark.skipif(shutil.which("bash") is None, reason="needs bash")
@pytest.mark.parametrize("shell", ["bash", "zsh"])
def test_completion_completes_commands_options_choices_and_robots(capsys, tmp_path, shell):
    assert cli.main(["completion", shell]) == 0
    script = tmp_path / "ikgen.sh"
    text = capsys.readouterr().out
    if shell == "zsh":
        assert text.splitlines()[1] == "autoload -U +X bashcompinit && bashcompinit"
        text = "\n".join(text.splitlines()[2:])  # (the rest is the bash function, which bash runs here)
    script.write_text(text)
    (tmp_path / "path.toml").write_text("")
    cases = {("ikgen", "gen"): "generate", ("ikgen", "generate", "ur1"): "ur10 ur10e ur16e",
             ("ikgen", "generate", "ur5", "--re"): "--real", ("ikgen", "generate", "ur5", "--real", ""): "double float",
             ("ikgen", "ik", "ur5", "--backend", ""): "c numba", ("ikgen", "completion", ""): "bash zsh",
             ("ikgen", "track", "ur5", "--path", "pat"): "path.toml"}
    calls = "\n".join("complete_line " + " ".join(f"'{w}'" for w in words) for words in cases)
    r = subprocess.run(["bash", "-c", COMPLETE.format(calls=calls), "bash", str(script)], capture_output=True,
                       text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines() == list(cases.values())
