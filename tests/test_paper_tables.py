"""The paper's solution tables (Tables 8, 11, 13, 15, 17 and 19, read with ERRATA.md): every
printed row is among ikgen's solutions, and ikgen finds exactly as many solutions as the table
lists.

Which pose to solve. The paper prints each example's initial configuration Θ and its pose (Eqs.
41-45, 48) rounded to 4 decimals, then the solutions of that pose. A rounded pose is not a
solvable target: its rotation is orthonormal only to ~5e-5, which moves a 6-joint robot's
solutions by up to 0.06° (Table 11 from Eq. 42), and a robot with fewer joints (Table 7's, or
Bot2's FK check) refuses it outright. Θ is exact, and every table lists Θ itself as one of its
rows, so the paper solved FK(Θ): that is what these tests solve, except for Table 17, whose rows
were not computed from FK(Θ) (see there).

Angles are in degrees and compared wrapped. "To the printed 4 decimals" means within half a unit
of the last digit (5e-5°), plus a hair for our own round-off.
"""

import numpy as np
import pytest

import ikgen
from ikgen import Joint

from _oracle import check_solutions, solver, wrap

pytestmark = pytest.mark.compiles  # every test here builds solvers

PRINTED = 5e-5 + 1e-6  # degrees

# name: (robot, Θ in degrees, the printed rows (with the errata applied), tolerance in degrees)
TABLES = {
    # Table 7 is in metres (the header's "mm" is wrong, ERRATA); Θ = (90, 90, 45), Eq. 41.
    "table8": ("table7", [90, 90, 45], [
        [90, 90, 45],
        [-36.8699, -90, -8.1301]], PRINTED),
    # ERRATA: Θ's θ3 is printed as 60°, but Eq. 42 and every row of Table 11 have θ3 = 90°.
    "table11": ("bot1", [90, 60, 90, 60, 30, 30], [
        [90, 60, 90, -120, -30, -150],
        [90, 60, 90, 60, 30, 30],
        [116.7078, 7.3801, 90, -177.4728, -14.4919, -89.1752],
        [116.7078, 7.3801, 90, 2.5272, 14.4919, 90.8248]], PRINTED),
    # ERRATA: Table 12 with θ3 = 90° and α2 = α4 = α5 = -90° (as printed, FK gives Eq. 43's mirror).
    "table13": ("bot1_changed", [90, 60, 90, 60, 30, 30], [
        [90, 60, 90, -120, -30, -150],
        [90, 60, 90, 60, 30, 30],
        [-14.8218, -60, 90, 105.2403, -108.0015, 51.7522],
        [-14.8218, -60, 90, -74.7597, 108.0015, -128.2478]], PRINTED),
    "table15": ("bot2", [90, 60, 60, 45, 45, 45], [
        [-150, -60, 60, -95.1093, 100.7234, 129.3859],
        [-150, -60, 60, -9.6646, -100.7234, -114.6120],
        [90, 60, 60, 45, 45, 45],
        [90, 60, 60, 84.7298, -45, 95.2702]], PRINTED),
    # KingKong: Table 3 is not the robot of Eq. 48 / Table 19 (ERRATA); the built-in `kingkong` has
    # lengths fitted to Eq. 48 and Table 19 by least squares, good to about ±4e-5 m. Lengths that
    # far off move the other seven solutions of FK(Θ) by up to 1.2e-3° (measured: rows 1, 2, 7, 8),
    # so 4 decimals are out of reach here; 2e-3° is asserted. Row 4 is Θ and comes back exactly.
    "table19": ("kingkong", [0, -60, 120, -135, -45, -45], [
        [0, 38.3143, -80.0936, 146.7793, 45, 135],
        [0, -35.7525, 80.0936, 60.6588, 45, 135],
        [0, 47.6172, -120, -2.6172, -45, -45],
        [0, -60, 120, -135, -45, -45],
        [-159.2347, -125.5572, -120.8932, -16.9043, 136.5570, -15.1304],
        [-159.2347, 126.1566, 120.8932, -150.4045, 136.5570, -15.1304],
        [-159.2347, -140.7508, -79.3110, 136.7071, -136.5570, 164.8696],
        [-159.2347, 145.8820, 79.3110, 51.4522, -136.5570, 164.8696]], 2e-3),
}

# Table 17 (Puma560), with ERRATA's sign fixes: row 3 θ4 = -167.0362, row 6 θ6 = -178.6994.
TABLE17_Q0 = [25.5667, -0.0624, 3.0736, -25.5975, 87.2840, 1.3005]
TABLE17 = [
    [167.0434, 89.6199, 3.0711, -78.4733, 166.7756, 101.8339],
    [167.0434, 89.6199, 3.0711, 101.5267, -166.7756, -78.1661],
    [167.0434, -179.9370, -177.6878, -167.0362, 92.3124, 0.5341],
    [167.0434, -179.9370, -177.6878, 12.9638, -92.3124, -179.4659],
    [25.5654, -0.0630, 3.0711, -25.5998, 87.2844, 1.3006],
    [25.5654, -0.0630, 3.0711, 154.4002, -87.2844, -178.6994],
    [25.5654, 90.3801, -177.6878, -84.3875, 154.2989, -83.7756],
    [25.5654, 90.3801, -177.6878, 95.6125, -154.2989, 96.2244],
]


def solve(robot, pose):
    s = solver(robot, "c")
    sols, counts = s.ik_batch(pose[None])
    check_solutions(robot, pose[None], sols, counts, label=robot.name, max_solutions=s.max_solutions)
    return np.degrees(sols[0, :counts[0]])


def match(rows, sols):
    """For each printed row, the nearest solution (largest joint difference, wrapped, degrees):
    (indices, distances)."""
    d = np.abs(wrap(np.radians(sols[None, :, :] - np.asarray(rows, dtype=float)[:, None, :]))).max(-1)
    return d.argmin(1), np.degrees(d.min(1))


@pytest.mark.parametrize("table", sorted(TABLES))
def test_every_row_is_found(table):
    name, q0, rows, tol = TABLES[table]
    robot = ikgen.load(name)
    sols = solve(robot, robot.fk(np.radians(q0)))
    assert len(sols) == len(rows), f"{table}: {len(sols)} solutions, the paper lists {len(rows)}:\n{sols}"
    nearest, dist = match(rows, sols)
    assert len(set(nearest)) == len(rows), f"{table}: two printed rows match the same solution"
    assert dist.max() <= tol, f"{table}: rows off by {np.round(dist, 6)} degrees; solutions\n{np.round(sols, 4)}"
    # Θ itself is one of the rows, and comes back to round-off
    assert match([q0], sols)[1][0] < 1e-9


def test_table17_rows_are_the_solutions_of_one_pose():
    """Table 17's rows are not the solutions of FK(Θ), nor of Eq. 45 as printed. All eight rows map
    (by FK) to one pose only when d3 = 0.15005 m, the Toolbox's value (Table 16 prints 150.03 mm):
    then they agree to 1e-6 m, while with 0.15003 the two shoulder branches disagree by 3.8e-5 m.
    That common pose has a rotation 6e-5 away from Eq. 45's exact 0/±1 matrix, and it is not
    FK(Θ) either (row 5, the solution nearest Θ, differs from Θ by up to 2.5e-3°). So the pose the
    paper solved is recovered here as the mean of FK(rows) on that robot (projected back onto a
    rotation), and the rows must come back from it. That pose carries the rows' own rounding
    (±5e-5° per joint) with it, so 4 decimals are not quite reachable: the rows are found within
    9e-5° (measured); 1e-4° is asserted."""
    paper = ikgen.load("puma560_paper")
    joints = list(paper.joints)
    joints[2] = Joint(0.15005, joints[2].a, joints[2].alpha)
    robot = paper.replace(name="puma560_d3_15005", joints=joints)
    f = robot.fk(np.radians(TABLE17))
    assert np.ptp(f[:, :3, 3], axis=0).max() < 2e-6
    assert np.ptp(paper.fk(np.radians(TABLE17))[:, 1, 3]) > 3e-5
    pose = f.mean(0)
    u, _, vt = np.linalg.svd(pose[:3, :3])
    pose[:3, :3] = u @ vt
    sols = solve(robot, pose)
    assert len(sols) == 8
    nearest, dist = match(TABLE17, sols)
    assert len(set(nearest)) == 8
    assert dist.max() <= 1e-4, np.round(dist, 6)


def test_table17_from_the_builtin_puma560_paper():
    """With the built-in robot (Table 16 in metres, d3 = 0.15003) and FK(Θ), each of Table 17's rows
    is still found, to the 9e-3° (measured 8.6e-3°) that the d3 discrepancy and Θ ≠ row 5 cost."""
    robot = ikgen.load("puma560_paper")
    sols = solve(robot, robot.fk(np.radians(TABLE17_Q0)))
    assert len(sols) == 8
    nearest, dist = match(TABLE17, sols)
    assert len(set(nearest)) == 8
    assert dist.max() <= 9e-3, np.round(dist, 6)
    assert match([TABLE17_Q0], sols)[1][0] < 1e-9
