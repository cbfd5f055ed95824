"""examples/controller: generate, build with the strict C flags and run the control loop briefly."""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "controller"
CC = os.environ.get("CC") or "cc"

pytestmark = [pytest.mark.compiles, pytest.mark.skipif(
    shutil.which("make") is None or shutil.which(CC) is None,
    reason=f"the controller example needs make and a C compiler ({CC}) on the PATH")]


def make(tmp_path, *args):
    return subprocess.run(["make", "-C", str(EXAMPLE), f"O={tmp_path}", f"IKGEN={sys.executable} -m ikgen", *args],
                          capture_output=True, text=True, timeout=300)


@pytest.mark.parametrize("robot, period", [("ur5", 100), ("puma560", 0)])
def test_controller_builds_and_follows_the_circle(tmp_path, robot, period):
    r = make(tmp_path, f"ROBOT={robot}", "run", f"ARGS=-p {period} -n 400 -c 200")
    assert r.returncode == 0, r.stdout + r.stderr
    out = r.stdout
    assert f"robot {robot}:" in out and "-Werror -pedantic" in out
    m = re.search(r"ik_nearest per cycle: worst ([\d.]+) us, p99 ([\d.]+) us, median ([\d.]+) us", out)
    assert m and 0 < float(m[3]) <= float(m[2]) <= float(m[1]), out
    assert re.search(r"missed deadlines: \d+ of 400", out), out
    assert "unsolved cycles: 0, jumps (> 0.05 rad): 0" in out, out
    pos, rot = map(float, re.search(r"max FK error: (\S+) m, (\S+) \(rotation\)", out).groups())
    assert pos < 1e-12 and rot < 1e-12
    assert ("wake-up latency" in out) == (period > 0)


def test_controller_refuses_a_robot_without_six_joints(tmp_path):
    r = make(tmp_path, "ROBOT=table7")
    assert r.returncode != 0 and "the robot needs 6 joints" in r.stdout + r.stderr


def test_controller_rejects_bad_options(tmp_path):
    r = make(tmp_path, "ROBOT=ur5")
    assert r.returncode == 0, r.stdout + r.stderr
    exe = tmp_path / "ur5" / "controller"
    bad = subprocess.run([str(exe), "-p", "abc"], capture_output=True, text=True)
    assert bad.returncode == 2 and "usage:" in bad.stderr
    # a start out of reach of its own circle's branch: the elbow stretched straight
    ok = subprocess.run([str(exe), "-p", "0", "-n", "10", "-q", "10,-90,0,-90,90,0"], capture_output=True, text=True)
    assert ok.returncode == 1 and "the circle from the given start" in ok.stderr
