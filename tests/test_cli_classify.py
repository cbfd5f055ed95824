"""`ikgen classify`: axis relations, the plan and its bound, the reason there is none, --json,
the tolerances, and exit codes 0 (closed form), 3 (none) and 2 (bad input)."""

import json
import math

import pytest

from ikgen import Plan, classify, cli, load


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def write_arm(tmp_path, alpha1_rad):
    """UR5's DH table in a file, with alpha1 given in radians."""
    ur5 = load("ur5")
    rows = "".join(
        f"[[joints]]\nd = {j.d!r}\na = {j.a!r}\nalpha = {alpha1_rad if k == 0 else j.alpha!r}\n"
        for k, j in enumerate(ur5.joints)
    )
    p = tmp_path / "arm.toml"
    p.write_text(f'name = "arm"\nconvention = "standard"\nlength_unit = "m"\nangle_unit = "rad"\n{rows}')
    return str(p)


def test_classify_ur5(capsys):
    code, out, err = run(capsys, "classify", "ur5")
    assert code == 0 and err == ""
    lines = out.splitlines()
    assert lines[0] == "axes: z1ᵃ ⊥ z2 ∥ z3 ∥ z4ᵃ ⊥ z5ᵃ ⊥ z6"
    assert lines[1] == "1. θ1 by 3.2.1 (translation, D = d2+d3+d4), 2 branches"
    assert lines[2].startswith("2. θ2+θ3+θ4, θ5, θ6 by 3.3.1 (rotation")
    assert lines[3].startswith("3. θ2, θ3, θ4 by 3.4.2 (sub-chains")
    assert "at most 8 solutions" in lines
    assert lines[-1] == "(alpha tolerance 0.001 rad, length tolerance 0.001 m)"


@pytest.mark.parametrize("name,problems,bound", [
    ("puma560", ["3.2.1", "3.2.2", "3.3.1"], 8),
    ("bot2", ["3.3.1", "3.4.6", "3.4.2"], 8),
    ("table7", ["3.3.2", "3.4.2"], 2),
])
def test_classify_other_builtins(capsys, name, problems, bound):
    code, out, _ = run(capsys, "classify", name)
    assert code == 0
    plan_lines = [line for line in out.splitlines() if line[:1].isdigit()]
    assert [line.split(" by ")[1].split()[0] for line in plan_lines] == problems
    assert f"at most {bound} solutions" in out


def test_classify_table9_has_no_closed_form(capsys):
    code, out, err = run(capsys, "classify", "table9")
    assert code == 3 and err == ""
    lines = out.splitlines()
    assert lines[0] == "axes: z1 ∥ z2 ∥ z3 ∥ z4"
    assert lines[1].startswith("no closed form: ") and "[3, 0, 0]" in lines[1]
    assert len(lines) == 2


@pytest.mark.parametrize("name", ["pieper_pc1", "pieper_pc2"])
def test_classify_pieper_counter_examples(capsys, name):
    code, out, _ = run(capsys, "classify", name)
    assert code == 3 and "no closed form: " in out


def test_classify_json_plan(capsys):
    code, out, err = run(capsys, "classify", "bot2", "--json")
    assert code == 0 and err == ""
    d = json.loads(out)
    assert d["closed_form"] is True and d["robot"] == "bot2" and d["max_solutions"] == 8
    assert d["relations"] == "z1 ∥ z2 ⊥ z3 ⊥ z4 ∥ z5 ∥ z6"
    assert [s["problem"] for s in d["steps"]] == ["3.3.1", "3.4.6", "3.4.2"]
    assert d["steps"][0]["sums"] == [[1, 2], [4, 5, 6]] and d["steps"][0]["joints"] == [3]
    assert Plan.from_dict(d).to_dict() == classify(load("bot2")).to_dict()


def test_classify_json_no_closed_form(capsys):
    code, out, err = run(capsys, "classify", "table9", "--json")
    assert code == 3 and err == ""
    d = json.loads(out)
    assert d["closed_form"] is False and "[3, 0, 0]" in d["reason"]
    assert d["robot"] == "table9" and d["relations"] == "z1 ∥ z2 ∥ z3 ∥ z4"


def test_classify_angle_tolerance(capsys, tmp_path):
    path = write_arm(tmp_path, math.pi / 2 + 1e-6)
    code, out, _ = run(capsys, "classify", path, "--angle-tol", "1e-7")
    assert code == 3 and "alpha1 (joint 1)" in out and "1e-06 rad from 90°" in out
    code, out, _ = run(capsys, "classify", path, "--angle-tol", "1e-5")
    assert code == 0 and "at most 8 solutions" in out
    assert "(alpha tolerance 1e-05 rad, length tolerance 0.001 m)" in out
    # planned on the ideal 90°, answered on the exact alpha
    assert "every closed-form solution is refined on them" in out
    code, out, _ = run(capsys, "classify", path, "--angle-tol", "1e-5", "--json")
    d = json.loads(out)
    assert code == 0 and d["tolerance"] == {"angle": 1e-5, "length": 1e-3}
    assert d["exact_model"]["refined"] is True and 0 < d["exact_model"]["rotation"] < 1e-5


def test_classify_length_tolerance(capsys, tmp_path):
    ur5 = load("ur5")
    rows = "".join(f"[[joints]]\nd = {j.d!r}\na = {1e-4 if k == 4 else j.a!r}\nalpha = {j.alpha!r}\n"
                   for k, j in enumerate(ur5.joints))
    p = tmp_path / "arm.toml"
    p.write_text(f'name = "arm"\nconvention = "standard"\nlength_unit = "m"\nangle_unit = "rad"\n{rows}')
    code, out, _ = run(capsys, "classify", str(p), "--length-tol", "1e-5")
    assert code == 3 and "a5" in out
    code, out, _ = run(capsys, "classify", str(p))
    assert code == 0 and "length tolerance 0.001 m" in out and "refined" in out


@pytest.mark.parametrize("argv,part", [
    (["classify", "no_such_robot_file.toml"], "no_such_robot_file.toml"),
    (["classify", "ur5", "--angle-tol", "-1"], "--angle-tol"),
    (["classify", "ur5", "--angle-tol", "nan"], "--angle-tol"),
    (["classify", "ur5", "--length-tol", "inf"], "--length-tol"),
    (["classify", "ur5", "--angle-tol", "x"], "--angle-tol"),
    (["classify"], "ROBOT"),
])
def test_classify_bad_input_exits_2(capsys, argv, part):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.startswith("ikgen: error: ") and err.count("\n") == 1 and part in err


def test_classify_bad_file_exits_2(capsys, tmp_path):
    p = tmp_path / "broken.toml"
    p.write_text('name = "x"\n[[joints]]\nd = "far"\n')
    code, out, err = run(capsys, "classify", str(p))
    assert code == 2 and out == "" and err.startswith("ikgen: error: ") and "Traceback" not in err
