"""Joint trajectories along a path (`ikgen.track.track`, `ikgen track`) and their plots."""

import csv
import math
import sys
from pathlib import Path

import numpy as np
import pytest

import ikgen
from ikgen import cli
from ikgen.paths import load_path
from ikgen.scurve import law
from ikgen.track import differentiate, track

from _cli import run

HELIX_FILE = Path(__file__).resolve().parent.parent / "examples" / "paths" / "helix.toml"
HELIX_SPEED = math.sqrt((0.15 * math.pi) ** 2 + 0.05 ** 2)
Q48_DEG = [0, -60, 120, -135, -45, -45]          # Equation 48's start configuration
Q48 = np.radians(Q48_DEG)
LIMITS = ["--vmax", "0.125", "--amax", "0.025", "--jmax", "0.01"]


@pytest.fixture(scope="module")
def kingkong():
    robot = ikgen.load("kingkong")
    return robot, ikgen.compile(robot, "c")



def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    status = [r[-1] for r in body]
    data = np.array([[float(x) for x in r[:-1]] for r in body])
    return header, data, status


def helix_points(start_xyz, s):
    """The helix at arc length s, computed here independently of ikgen.paths (|p'| is constant)."""
    t = s / HELIX_SPEED
    return start_xyz + np.stack([0.15 * np.cos(np.pi * t) - 0.15, 0.15 * np.sin(np.pi * t), 0.05 * t], -1)


@pytest.mark.compiles
def test_track_the_paper_helix_from_the_cli(capsys, tmp_path, kingkong):
    robot, _ = kingkong
    out_csv = tmp_path / "traj.csv"
    # dt = 10 ms keeps the test quick; the accuracy checks do not depend on dt
    code, out, err = run(capsys, "track", "kingkong", "--path", HELIX_FILE, "--law", "s15", *LIMITS, "--n", "1",
                         "--dt", "0.01", "--start-q", *Q48_DEG, "--out", out_csv)
    assert code == 0, err
    assert err == ""  # no progress bar when stderr is not a terminal
    assert "T = 27.1821 s" in out and "wrote " + str(out_csv) in out
    header, data, status = read_csv(out_csv)
    dof = 6
    assert header[:14] == ["t", "s", "s_vel", "s_acc", "s_jerk", "x", "y", "z", "qw", "qx", "qy", "qz",
                           "err_pos", "err_rot"]
    assert header[14:20] == [f"q{k}" for k in range(1, 7)] and header[-1] == "status"
    assert len(header) == 14 + 4 * dof + 1
    col = {name: i for i, name in enumerate(header[:-1])}
    t, s = data[:, col["t"]], data[:, col["s"]]
    assert set(status) == {"ok"}
    np.testing.assert_allclose(np.diff(t), 0.01, atol=1e-12)
    assert t[-1] >= 27.1821 > t[-2]
    assert s[0] == 0 and s[-1] == pytest.approx(2.36942, abs=1e-5)
    start_xyz = robot.fk(Q48)[:3, 3]
    # the CSV's tool poses are the path's, and the joints' forward kinematics lands on them
    xyz = data[:, [col["x"], col["y"], col["z"]]]
    path_xyz = helix_points(start_xyz, s)
    assert np.abs(xyz - path_xyz).max() < 1e-12
    q = data[:, col["q1"]:col["q1"] + dof]
    fk = robot.fk(q)
    assert np.linalg.norm(fk[:, :3, 3] - path_xyz, axis=1).max() < 1e-9
    assert data[:, col["err_pos"]].max() < 1e-9
    # the orientation is held at the start pose's
    quat = data[:, col["qw"]:col["qw"] + 4]
    assert np.abs(quat - quat[0]).max() < 1e-12
    assert np.abs(fk[:, :3, :3] - robot.fk(Q48)[:3, :3]).max() < 1e-9
    # the joint curves are continuous: they start at Equation 48's configuration and no step
    # is more than a small multiple of the typical one (a branch switch would be ~1 rad)
    np.testing.assert_allclose(q[0], Q48, atol=1e-12)
    steps = np.abs(np.diff(q, axis=0))
    assert steps.max() < 0.01        # rad per 10 ms; peak joint speed here is ~0.45 rad/s
    # ... and so are their derivatives, which start and end at rest
    for name in ("q1_vel", "q1_acc"):
        block = data[:, col[name]:col[name] + dof]
        assert np.abs(block[0]).max() < 1e-6 and np.abs(block[-1]).max() < 1e-6


@pytest.mark.compiles
def test_full_helix_at_2_ms_through_the_api(kingkong):
    """The paper's 2 ms cycle: ~13,600 poses, each within 1e-9 m of the path."""
    robot, solver = kingkong
    path = load_path(HELIX_FILE).build(robot.fk(Q48))
    r = track(robot, path, law("s15", path.length, 0.125, 0.025, 0.01, 1), Q48, dt=0.002, solver=solver)
    assert len(r.t) == 13592 + 1 and r.ok
    assert r.err_pos.max() < 1e-9 and r.err_rot.max() < 1e-9
    assert np.abs(r.poses[:, :3, 3] - helix_points(robot.fk(Q48)[:3, 3], r.s)).max() < 1e-12
    assert np.abs(np.diff(r.q, axis=0)).max() < 0.002


@pytest.mark.compiles
def test_joint_jerk_is_continuous_under_s15_and_jumps_under_s7(kingkong):
    """Figures 11-16 against 20-25, as numbers: the largest step of a joint's jerk between samples
    shrinks with dt under the 15-segment law and stays put under the 7-segment one."""
    robot, solver = kingkong
    path = load_path(HELIX_FILE).build(robot.fk(Q48))
    step = {}
    for kind in ("s15", "s7"):
        for dt in (0.01, 0.0025):
            r = track(robot, path, law(kind, path.length, 0.125, 0.025, 0.01, 1), Q48, dt=dt, solver=solver)
            step[kind, dt] = np.abs(np.diff(r.q_jerk, axis=0)).max()
    # s15: ~1.1 rad/s^4 x dt (0.011 -> 0.0027); s7: ~0.018 rad/s^3 at any dt this small, the
    # path's jerk step of 0.01 m/s^3 seen through the joints
    assert step["s15", 0.0025] < step["s15", 0.01] / 3
    assert step["s7", 0.0025] > 0.8 * step["s7", 0.01]
    assert step["s7", 0.0025] > 5 * step["s15", 0.0025]


def test_differentiate_is_exact_on_low_order_polynomials():
    t = np.arange(0, 1.0001, 0.01)
    c = 0.01
    q = np.stack([2 * t * t, t ** 3], -1)
    vel, acc, jerk = differentiate(q, c)
    inner = slice(2, -2)
    np.testing.assert_allclose(vel[inner, 0], 4 * t[inner], atol=1e-11)
    np.testing.assert_allclose(acc[inner, 0], 4, atol=1e-8)
    np.testing.assert_allclose(acc[inner, 1], 6 * t[inner], atol=1e-8)
    np.testing.assert_allclose(jerk[inner, 1], 6, atol=1e-5)
    # held at rest beyond the ends
    vel, acc, jerk = differentiate(np.ones((5, 2)), c)
    assert not vel.any() and not acc.any() and not jerk.any()


@pytest.mark.compiles
def test_unreachable_steps_exit_4_and_are_marked(capsys, tmp_path):
    f = tmp_path / "far.toml"
    f.write_text('type = "line"\nend = [2, 0, 0]\n')  # KingKong reaches about 1 m
    out_csv = tmp_path / "far.csv"
    code, out, err = run(capsys, "track", "kingkong", "--path", f, "--law", "s7", "--vmax", "1", "--amax", "2",
                         "--jmax", "10", "--dt", "0.01", "--start-q", *Q48_DEG, "--out", out_csv)
    assert code == 4
    assert err.startswith("ikgen: error: ") and err.count("\n") == 1
    assert "unreachable" in err and "status column" in err
    _, _, status = read_csv(out_csv)
    assert status[0] == "ok" and status[-1] == "unreachable"


@pytest.mark.compiles
def test_jumps_exit_4(capsys, tmp_path):
    code, out, err = run(capsys, "track", "kingkong", "--path", HELIX_FILE, *LIMITS, "--dt", "0.05",
                         "--start-q", *Q48_DEG, "--max-jump", "0.001", "--out", tmp_path / "j.csv")
    assert code == 4 and "joint jump above 0.001 deg per step" in err and err.count("\n") == 1


@pytest.mark.compiles
def test_radians_and_a_slerped_line(capsys, tmp_path):
    f = tmp_path / "line.toml"
    f.write_text('type = "line"\nend = [0, 0, 0.05]\n[orientation]\nmode = "slerp"\nrpy = [0, 0, 0]\n')
    code, out, err = run(capsys, "track", "kingkong", "--path", f, "--vmax", "0.1", "--amax", "0.5", "--jmax", "5",
                         "--dt", "0.01", "--rad", "--start-q", *Q48, "--out", tmp_path / "l.csv")
    assert code == 0, err
    header, data, status = read_csv(tmp_path / "l.csv")
    robot = ikgen.load("kingkong")
    q = data[:, header.index("q1"):header.index("q1") + 6]
    fk = robot.fk(q[-1])
    np.testing.assert_allclose(fk[:3, :3], np.eye(3), atol=1e-9)  # slerped to rpy = 0
    np.testing.assert_allclose(fk[:3, 3], robot.fk(Q48)[:3, 3] + [0, 0, 0.05], atol=1e-9)


@pytest.mark.compiles
def test_progress_bar(capsys, tmp_path):
    code, out, err = run(capsys, "track", "kingkong", "--path", HELIX_FILE, *LIMITS, "--dt", "0.05",
                         "--start-q", *Q48_DEG, "--out", tmp_path / "p.csv", "--progress")
    assert code == 0
    assert err.startswith("\rikgen track kingkong [") and err.endswith("100.0% 545/545\n")


@pytest.mark.parametrize("argv, message", [
    (["--start-q", "0", "0"], "kingkong has 6 joints: --start-q needs 6 finite values, got 2"),
    (["--vmax", "0"], "--vmax must be a finite number > 0"),
    (["--dt", "-1"], "--dt must be a finite number > 0"),
    (["--n", "nan"], "--n must be a finite number > 0"),
    (["--path", "missing.toml"], "missing.toml: cannot read the path file"),
    (["--law", "s9"], "invalid choice: 's9'"),
])
def test_bad_track_input_is_one_line_exit_2(capsys, tmp_path, argv, message):
    base = {"--path": str(HELIX_FILE), "--vmax": "0.125", "--amax": "0.025", "--jmax": "0.01", "--dt": "0.01",
            "--n": "1", "--law": "s15"}
    args = ["track", "kingkong", "--out", str(tmp_path / "x.csv")]
    given = dict(zip(argv[::2], argv[1::2])) if argv[0] != "--start-q" else {}
    for k, v in base.items():
        args += [k, given.get(k, v)]
    args += argv if argv[0] == "--start-q" else ["--start-q", *map(str, Q48_DEG)]
    code, out, err = run(capsys, *args)
    assert code == 2 and out == ""
    assert err.startswith("ikgen: error: ") and err.count("\n") == 1 and message in err
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.compiles
def test_plot(capsys, tmp_path):
    pytest.importorskip("matplotlib")
    png = tmp_path / "traj.png"
    code, out, err = run(capsys, "track", "kingkong", "--path", HELIX_FILE, "--law", "s7", *LIMITS, "--dt", "0.1",
                         "--start-q", *Q48_DEG, "--out", tmp_path / "t.csv", "--plot", png)
    assert code == 0, err
    assert f"wrote {png}" in out
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_plot_without_matplotlib_is_one_line_exit_2(capsys, tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # import matplotlib now raises ImportError
    monkeypatch.setitem(sys.modules, "matplotlib.figure", None)
    code, out, err = run(capsys, "track", "kingkong", "--path", HELIX_FILE, *LIMITS, "--dt", "0.1",
                         "--start-q", *Q48_DEG, "--out", tmp_path / "t.csv", "--plot", tmp_path / "t.png")
    assert code == 2 and out == ""
    assert err == "ikgen: error: plotting needs matplotlib, an optional extra: pip install 'ikgen[plot]'\n"
    assert not (tmp_path / "t.csv").exists()  # refused before any work


def test_matplotlib_is_the_plot_extra():
    import tomllib

    pyproject = tomllib.loads((Path(__file__).resolve().parent.parent / "pyproject.toml").read_text())
    assert pyproject["project"]["optional-dependencies"]["plot"] == ["matplotlib>=3.7"]
    assert "matplotlib" not in " ".join(pyproject["project"]["dependencies"])


def test_a_quick_run_on_a_terminal_shows_no_progress_bar(capsys, monkeypatch):
    clock = iter([0.0, 0.1, 0.2, 0.3])
    monkeypatch.setattr(cli.motion.time, "monotonic", lambda: next(clock))
    bar = cli.motion._Progress("ikgen track x", delay=0.5)
    for done in (0, 50, 90, 100):
        bar(done, 100)
    assert capsys.readouterr().err == ""
    clock = iter([0.0, 0.6, 0.65, 0.9])
    bar = cli.motion._Progress("ikgen track x", delay=0.5)
    for done in (0, 50, 90, 100):
        bar(done, 100)
    assert capsys.readouterr().err == ("\rikgen track x [###############               ]  50.0% 50/100"
                                       "\rikgen track x [##############################] 100.0% 100/100\n")


SLOW_UR5 = "\n".join(['name = "ur5_slow"', 'convention = "standard"', 'length_unit = "m"',
                    'angle_unit = "deg"'] + [
    f"[[joints]]\nd = {d}\na = {a}\nalpha = {al}\nvmax = {v}" + ("\namax = 60" if k == 0 else "")
    for k, (d, a, al, v) in enumerate([(0.089159, 0, 90, 30), (0, -0.425, 0, 30), (0, -0.39225, 0, 30),
                                       (0.10915, 0, 90, 60), (0.09465, 0, -90, 60), (0.0823, 0, 0, 60)])]) + "\n"


@pytest.mark.compiles
def test_joint_speed_limits_flag_samples_and_auto_time_scale_keeps_within_them(capsys, tmp_path):
    common = ["track", _slow_robot(tmp_path), "--path", _line(tmp_path), "--vmax", "0.5", "--amax", "1", "--jmax", "5",
              "--start-q", "10", "-60", "90", "-120", "-90", "30"]
    code, out, err = run(capsys, *common, "--out", tmp_path / "a.csv")
    assert code == 4 and err.count("\n") == 1
    assert "over the joints' speed or acceleration limits (joint 3 speed 76" in err and "its limit 30 deg/s" in err
    _, _, status = read_csv(tmp_path / "a.csv")
    assert "over-speed" in status and status[0] == "ok"
    code, out, err = run(capsys, *common, "--time-scale", "auto", "--out", tmp_path / "b.csv")
    assert code == 0, err
    assert "time scale 2.5" in out
    header, rows, status = read_csv(tmp_path / "b.csv")
    vel = np.degrees(np.abs(rows[:, [header.index(f"q{k}_vel") for k in range(1, 7)]]))
    acc = np.degrees(np.abs(rows[:, header.index("q1_acc")]))
    assert (vel <= np.array([30, 30, 30, 60, 60, 60]) * (1 + 1e-9)).all() and (acc <= 60 * (1 + 1e-9)).all()
    assert vel[:, 2].max() > 29.9  # as slow as the slowest joint needs, no slower
    code, out, err = run(capsys, *common, "--time-scale", "2", "--out", tmp_path / "c.csv")
    assert "time scale 2\n" in out and "T = 3.15447 s" in out  # twice 1.577235 s
    code, out, err = run(capsys, "track", "ur5", *common[2:], "--time-scale", "auto", "--out", tmp_path / "d.csv")
    assert code == 2 and "ur5 has no joint speed or acceleration limits" in err
    code, out, err = run(capsys, *common, "--time-scale", "0", "--out", tmp_path / "e.csv")
    assert code == 2 and "--time-scale must be a number > 0 or 'auto', got '0'" in err


@pytest.mark.compiles
def test_the_track_figure_reads_like_a_report(tmp_path):
    """The figure of a flagged run: the path in space (commanded and reached) and the tracking
    error over time; joints by their names, in degrees, with their limits dashed; a joint at
    rest drawn flat at its value (no 1e-15 offset label); the flagged samples shaded, not hatched."""
    pytest.importorskip("matplotlib")
    from ikgen.motion.plot import track_figure

    robot = ikgen.load(_slow_robot(tmp_path, named=True))
    line = load_path(_line(tmp_path)).build(robot.fk(np.radians([10, -60, 90, -120, -90, 30])))
    result = track(robot, line, law("s15", line.length, 0.5, 1.0, 5.0), np.radians([10, -60, 90, -120, -90, 30]))
    assert "over-speed" in set(result.status)
    fig = track_figure(result)
    titles = [ax.get_title() for ax in fig.axes]
    assert "tool position [m], world frame" in titles and "tracking error, position" in titles
    assert "shoulder_pan displacement" in titles and "joint 2 velocity" in titles
    by_title = dict(zip(titles, fig.axes))
    assert by_title["joint 2 displacement"].get_ylabel() == "deg"
    rest = by_title["joint 5 displacement"]  # wrist 5 does not move on this line
    lo, hi = rest.get_ylim()
    assert lo == pytest.approx(-91) and hi == pytest.approx(-89)
    dashed = [ln for ln in by_title["joint 3 velocity"].get_lines() if ln.get_linestyle() == "--"]
    assert sorted(ln.get_ydata()[0] for ln in dashed) == pytest.approx([-30, 30])
    assert by_title["joint 3 velocity"].patches, "the flagged samples are shaded"
    assert "flagged (shaded red): " in fig.texts[0].get_text() and "over-speed" in fig.texts[0].get_text()
    fig.savefig(tmp_path / "report.png")


def _slow_robot(tmp_path, named=False):
    f = tmp_path / "slow.toml"
    f.write_text(SLOW_UR5.replace("[[joints]]\nd = 0.089159", '[[joints]]\nname = "shoulder_pan"\nd = 0.089159', 1)
                 if named else SLOW_UR5)
    return f


def _line(tmp_path):
    f = tmp_path / "line.toml"
    f.write_text('type = "line"\nframe = "start"\nend = [0.3, 0.2, -0.1]\n')
    return f
