"""The ``singular`` section of benchmarks/run.py: how the solvers fare at and near singular
configurations.

For each robot and each family of singular configurations (wrist, shoulder, elbow stretched or
folded, pairs of them, the paper robots' coincidences) it draws N seeded configurations that lie
exactly on the singular set, then moves the singular joints off it by 1e-12 ... 1e-3 rad (each in a
random direction), makes the poses by FK and hands the same poses to every solver: ikgen's C and
numba backends (``ik_batch``), EAIK and ik-geo when installed. Per (family, robot, distance) and
solver it counts

- MISS: poses for which no returned solution is FK-exact (position within 1e-9 x robot.scale,
  orientation within 1e-9 rad: the tests' oracle, tests/_oracle.py);
- ORIG: poses whose original configuration is not among the solutions (every joint within
  1e-6 rad, wrapped). On the singular set itself the solutions form a continuum (a wrist at
  θ5 = 0 fixes only θ4 ± θ6) and a solver returns one member of it: ORIG is then expected;
- WRONG: returned solutions that are not FK-exact (NaN included);
- DUP: pairs of returned solutions of one pose within 1e-9 rad of each other (every joint, wrapped).

How the singular configurations are found: every quantity below moves on a circle as the one
joint k turns (a point or a direction carried by the frames after joint k is
``c + cos(q_k) u + sin(q_k) v``), so c, u, v come from three evaluations of the frames and the
singular q_k follows in closed form (an alignment or a height: atan2) or by bisection on the
derivative (a squared distance from a line), to rounding:

- ``align``: the axes of two joints parallel (the dot product of their directions at ±1);
- ``dist``: a point's distance from a joint axis largest (elbow stretched) or smallest (elbow
  folded; shoulder: the wrist point nearest axis 1);
- ``height``: a point's height along a joint axis largest or smallest (Bot1's θ3, which the
  solver finds from the wrist centre's height along axis 1: its two branches meet there).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))  # run from a checkout without installing
sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(1, str(Path(__file__).resolve().parents[1] / "tests"))  # the tests' FK oracle

import ikgen  # noqa: E402
import peers  # noqa: E402
from peers import Unavailable  # noqa: E402
from _oracle import ORI_TOL, POS_TOL, SAME, pose_errors  # noqa: E402

DISTANCES = (0.0, 1e-12, 1e-9, 1e-7, 1e-5, 1e-3)  # rad from the singular set
DUP_TOL = 1e-9  # rad: two returned solutions are the same configuration
TWO_PI = 2.0 * math.pi

# A condition: (kind, joint k (0-based) that is set, then the kind's arguments, pick).
#   ("align", k, i, j, pick): the axes of joints i and j; pick "near0" (of the two extremes of
#       their dot product, the q_k nearest 0), "max" (parallel), "min" (anti-parallel)
#   ("dist", k, line, frame, pick): the origin of frame `frame` (0 = base, n = last DH frame) from
#       the axis of joint `line`; pick "max" or "min"
#   ("height", k, axis, frame, pick): the origin of frame `frame` along the axis of joint `axis`
UR_WRIST = ("align", 4, 3, 5, "near0")
UR_FAMILIES = {
    "wrist θ5 = 0": [UR_WRIST],
    "shoulder": [("dist", 1, 0, 5, "min")],
    "elbow stretched θ3 = 0": [("dist", 2, 1, 3, "max")],
    "elbow folded θ3 = π": [("dist", 2, 1, 3, "min")],
    "wrist + elbow stretched": [UR_WRIST, ("dist", 2, 1, 3, "max")],
    "wrist + elbow folded": [UR_WRIST, ("dist", 2, 1, 3, "min")],
    "shoulder + elbow stretched": [("dist", 2, 1, 3, "max"), ("dist", 1, 0, 5, "min")],
    "shoulder + elbow folded": [("dist", 2, 1, 3, "min"), ("dist", 1, 0, 5, "min")],
}
PUMA_FAMILIES = {
    "wrist θ5 = 0": [UR_WRIST],
    "shoulder": [("dist", 1, 0, 4, "min")],
    "elbow stretched": [("dist", 2, 1, 4, "max")],
    "elbow folded": [("dist", 2, 1, 4, "min")],
    "wrist + elbow stretched": [UR_WRIST, ("dist", 2, 1, 4, "max")],
    "wrist + elbow folded": [UR_WRIST, ("dist", 2, 1, 4, "min")],
    "shoulder + elbow stretched": [("dist", 2, 1, 4, "max"), ("dist", 1, 0, 4, "min")],
    "shoulder + elbow folded": [("dist", 2, 1, 4, "min"), ("dist", 1, 0, 4, "min")],
}
BOT1_FAMILIES = {
    "wrist θ5 = 0": [UR_WRIST],
    "θ3 highest wrist": [("height", 2, 0, 4, "max")],
    "θ3 lowest wrist": [("height", 2, 0, 4, "min")],
    "θ2 stretched": [("dist", 1, 0, 4, "max")],
    "θ2 folded": [("dist", 1, 0, 4, "min")],
    "wrist + θ3 highest": [UR_WRIST, ("height", 2, 0, 4, "max")],
}
BOT2_FAMILIES = {
    "θ3: z1 ∥ z4": [("align", 2, 0, 3, "max")],
    "θ3: z1 anti-∥ z4": [("align", 2, 0, 3, "min")],
    "θ5 stretched": [("dist", 4, 3, 5, "max")],
    "θ5 folded": [("dist", 4, 3, 5, "min")],
    "θ3 z1 ∥ z4 + θ5 stretched": [("align", 2, 0, 3, "max"), ("dist", 4, 3, 5, "max")],
}
ROBOTS = {"ur5": UR_FAMILIES, "ur10": UR_FAMILIES, "ur3e": UR_FAMILIES, "kingkong": UR_FAMILIES,
          "puma560": PUMA_FAMILIES, "bot1": BOT1_FAMILIES, "bot2": BOT2_FAMILIES}

SOLVERS = (("ikgen-c", "ikgen C"), ("ikgen-numba", "ikgen numba"), ("eaik", "EAIK"), ("ik-geo", "ik-geo"))


# -- options -------------------------------------------------------------------------------------
def add_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("singular (solvers at and near singular configurations)")
    g.add_argument("--n", type=int, default=2000,
                   help="configurations per family and distance (default 2000)")
    g.add_argument("--peer-n", type=int, default=None,
                   help="of those, how many the peers solve (default: all --n)")
    g.add_argument("--singular-seed", type=int, default=0, help="seed of the configurations (default 0)")
    g.add_argument("--grammar", action="store_true",
                   help="also one random robot of each six-joint family of tests/grammar.py, at configurations "
                        "where det J = 0 (ikgen only)")
    # --robot and --no-peers are the speed section's options (benchmarks/compare.py), shared


# -- frames and singular values ------------------------------------------------------------------
def frames(robot, q: np.ndarray) -> list[np.ndarray]:
    """T_0 (the base) ... T_n (the last DH frame) of configurations q (N, dof): (N, 4, 4) each."""
    q = np.atleast_2d(q)
    out = [np.broadcast_to(robot.base, (len(q), 4, 4))]
    for j, jt in enumerate(robot.joints):
        if jt.prismatic:
            raise ValueError("the singular section handles revolute joints only")
        th = q[:, j] + jt.offset
        ct, st = np.cos(th), np.sin(th)
        ca, sa = math.cos(jt.alpha), math.sin(jt.alpha)
        m = np.zeros((len(q), 4, 4))
        m[:, 0, 0], m[:, 0, 1], m[:, 0, 2], m[:, 0, 3] = ct, -st * ca, st * sa, jt.a * ct
        m[:, 1, 0], m[:, 1, 1], m[:, 1, 2], m[:, 1, 3] = st, ct * ca, -ct * sa, jt.a * st
        m[:, 2, 1], m[:, 2, 2], m[:, 2, 3] = sa, ca, jt.d
        m[:, 3, 3] = 1.0
        out.append(out[-1] @ m)
    return out


def _circle(robot, q: np.ndarray, k: int, extract) -> tuple[np.ndarray, np.ndarray, np.ndarray, Any]:
    """extract(frames) as c + cos(q_k) u + sin(q_k) v (each (N, 3)), and extract's other output
    (what does not depend on q_k, taken at q_k = 0)."""
    vals = []
    for t in (0.0, math.pi / 2, math.pi):
        qq = q.copy()
        qq[:, k] = t
        vals.append(extract(frames(robot, qq)))
    (x0, fixed), (x1, _), (x2, _) = vals
    c = (x0 + x2) / 2
    return c, (x0 - x2) / 2, x1 - c, fixed


def _dot(a, b):
    return np.einsum("ni,ni->n", a, b)


def _nearest0(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.where(np.abs(peers.wrap(a)) <= np.abs(peers.wrap(b)), a, b)


def singular_value(robot, q: np.ndarray, cond: tuple) -> np.ndarray:
    """The value of joint cond[1] that puts each configuration of q on the singular set cond
    (the other joints as in q)."""
    kind, k = cond[0], cond[1]
    if kind in ("align", "height"):
        if kind == "align":
            i, j, pick = cond[2], cond[3], cond[4]
            c, u, v, e = _circle(robot, q, k, lambda f: (f[j][:, :3, 2], f[i][:, :3, 2]))
        else:
            i, fr, pick = cond[2], cond[3], cond[4]
            c, u, v, e = _circle(robot, q, k, lambda f: (f[fr][:, :3, 3], f[i][:, :3, 2]))
        hi = np.arctan2(_dot(e, v), _dot(e, u))  # e·X(θ) largest
        lo = hi + math.pi
        out = {"max": hi, "min": lo}.get(pick)
        if out is None:  # near0
            out = _nearest0(hi, lo)
        return peers.wrap(out)
    if kind == "dist":
        line, fr, pick = cond[2], cond[3], cond[4]
        c, u, v, (o, e) = _circle(robot, q, k, lambda f: (f[fr][:, :3, 3], (f[line][:, :3, 3], f[line][:, :3, 2])))
        proj = lambda x: x - _dot(x, e)[:, None] * e  # noqa: E731 - perpendicular to the line
        C, U, V = proj(c - o), proj(u), proj(v)

        def f(th):  # squared distance, (N, G) for th (N, G)
            ct, st = np.cos(th)[..., None], np.sin(th)[..., None]
            r = C[:, None, :] + ct * U[:, None, :] + st * V[:, None, :]
            return np.einsum("ngi,ngi->ng", r, r)

        def df(th):  # half its derivative, (N,) for th (N,)
            ct, st = np.cos(th)[:, None], np.sin(th)[:, None]
            return _dot(C + ct * U + st * V, -st * U + ct * V)

        g = 720
        grid = np.linspace(-math.pi, math.pi, g, endpoint=False)[None, :].repeat(len(q), 0)
        vals = f(grid)
        idx = np.argmax(vals, axis=1) if pick == "max" else np.argmin(vals, axis=1)
        step = TWO_PI / g
        a, b = grid[np.arange(len(q)), idx] - step, grid[np.arange(len(q)), idx] + step
        # bisection on the derivative: positive left of a maximum and negative right of it
        sign = 1.0 if pick == "max" else -1.0
        for _ in range(80):
            m = 0.5 * (a + b)
            left = sign * df(m) > 0
            a, b = np.where(left, m, a), np.where(left, b, m)
        return peers.wrap(0.5 * (a + b))
    raise ValueError(f"unknown condition {kind}")


def jacobian_det(robot, q: np.ndarray) -> np.ndarray:
    """det J of a six-joint revolute arm at configurations q (N, 6): the geometric Jacobian's
    columns (z_k × (o_n − o_k), z_k), axis k the z of frame k (standard DH)."""
    f = frames(robot, q)
    end = f[-1][:, :3, 3]
    cols = []
    for k in range(robot.dof):
        z, o = f[k][:, :3, 2], f[k][:, :3, 3]
        cols.append(np.concatenate([np.cross(z, end - o), z], axis=1))
    return np.linalg.det(np.stack(cols, axis=2))


def det_configs(robot, n: int, rng) -> tuple[np.ndarray, np.ndarray]:
    """n random configurations of a six-joint arm put where det J = 0 by turning one joint (per
    configuration, the first of a random order along which det J changes sign on a grid of 64
    values; then bisection to rounding), and that joint of each."""
    out_q, out_k = [], []
    grid = np.linspace(-math.pi, math.pi, 65)
    while sum(len(x) for x in out_q) < n:
        q = rng.uniform(-math.pi, math.pi, (n, robot.dof))
        order = np.argsort(rng.uniform(size=(n, robot.dof)), axis=1)
        found = np.full(n, -1)
        lo, hi = np.zeros(n), np.zeros(n)
        for r in range(robot.dof):
            k = order[:, r]
            vals = []
            for t in grid:
                qq = q.copy()
                qq[np.arange(n), k] = t
                vals.append(jacobian_det(robot, qq))
            vals = np.array(vals)  # (65, n)
            change = np.sign(vals[:-1]) * np.sign(vals[1:]) < 0
            first = np.argmax(change, axis=0)
            new = (found < 0) & change.any(axis=0)
            found = np.where(new, k, found)
            lo, hi = np.where(new, grid[first], lo), np.where(new, grid[first + 1], hi)
        keep = found >= 0
        q, k, a, b = q[keep], found[keep], lo[keep], hi[keep]
        idx = np.arange(len(q))

        def det_at(t):
            qq = q.copy()
            qq[idx, k] = t
            return jacobian_det(robot, qq)

        fa = det_at(a)
        for _ in range(80):
            m = 0.5 * (a + b)
            fm = det_at(m)
            left = np.sign(fm) == np.sign(fa)
            a, fa, b = np.where(left, m, a), np.where(left, fm, fa), np.where(left, b, m)
        q[idx, k] = 0.5 * (a + b)
        out_q.append(q)
        out_k.append(k)
    return np.concatenate(out_q)[:n], np.concatenate(out_k)[:n]


def family_configs(robot, conds: list, n: int, rng) -> tuple[np.ndarray, list[int]]:
    """n random configurations put on the singular set of every condition of conds (in order),
    and the joints they set."""
    q = rng.uniform(-math.pi, math.pi, (n, robot.dof))
    for cond in conds:
        q[:, cond[1]] = singular_value(robot, q, cond)
    return q, [c[1] for c in conds]


# -- scoring -------------------------------------------------------------------------------------
def score(robot, poses: np.ndarray, q0: np.ndarray, sols: np.ndarray, counts: np.ndarray) -> dict:
    """MISS, ORIG, WRONG, DUP (see the module docstring) of padded solutions sols (N, M, dof)
    with counts (N,)."""
    n, m, dof = sols.shape
    valid = np.arange(m)[None, :] < counts[:, None]
    idx = np.nonzero(valid)[0]
    s = sols[valid]
    exact = np.zeros(len(s), bool)
    if len(s):
        with np.errstate(invalid="ignore"):
            pe, oe = pose_errors(robot, s, poses[idx])
            exact = (pe <= POS_TOL) & (oe <= ORI_TOL)
    has_exact = np.zeros(n, bool)
    has_exact[idx[exact]] = True
    with np.errstate(invalid="ignore"):
        d0 = np.max(np.abs(peers.wrap(sols - q0[:, None, :])), axis=2)
        orig = np.any(valid & (d0 <= SAME), axis=1)
        d = np.max(np.abs(peers.wrap(sols[:, :, None, :] - sols[:, None, :, :])), axis=3)
    pair = valid[:, :, None] & valid[:, None, :] & np.triu(np.ones((m, m), bool), 1)[None]
    dup = int(np.sum(pair & (d <= DUP_TOL)))
    return {"poses": n, "solutions": int(counts.sum()), "miss": int(np.sum(~has_exact)),
            "orig": int(np.sum(~orig)), "wrong": int(np.sum(~exact)), "dup": dup}


def _pad(results: list[np.ndarray], dof: int) -> tuple[np.ndarray, np.ndarray]:
    counts = np.array([len(r) for r in results], dtype=int)
    m = max(1, int(counts.max()) if len(counts) else 1)
    out = np.full((len(results), m, dof), np.nan)
    for i, r in enumerate(results):
        if len(r):
            out[i, :len(r)] = r
    return out, counts


# -- the section ---------------------------------------------------------------------------------
def _robots(args) -> list[str]:
    chosen = getattr(args, "robot", None)
    if not chosen:
        return list(ROBOTS)
    return [r for r in chosen if r in ROBOTS]


def measure(args) -> dict:
    n = args.n
    peer_n = n if args.peer_n is None else min(args.peer_n, n)
    no_peers = getattr(args, "no_peers", False)
    out: dict[str, Any] = {"n": n, "peer_n": peer_n, "seed": args.singular_seed, "distances": list(DISTANCES),
                           "robots": {}, "skipped": {}, "singular_values": {}}
    for ri, name in enumerate(_robots(args)):
        t0 = time.perf_counter()
        robot = ikgen.load(name)
        check = np.random.default_rng(99).uniform(-3, 3, (5, robot.dof))
        assert np.allclose(frames(robot, check)[-1] @ robot.tool, robot.fk(check), atol=1e-12), name
        compiled = peers.ikgen_solvers(robot)
        peer_solvers = {}
        if no_peers:
            out["skipped"][name] = {"eaik": "--no-peers", "ik-geo": "--no-peers"}
        else:
            out["skipped"][name] = {}
            for key, make in (("eaik", peers.eaik_solver), ("ik-geo", peers.ikgeo_solver)):
                try:
                    peer_solvers[key] = make(robot)
                except Unavailable as e:
                    out["skipped"][name][key] = str(e)
        fams: dict[str, Any] = {}
        for fi, (fam, conds) in enumerate(ROBOTS[name].items()):
            rng = np.random.default_rng([args.singular_seed, ri, fi])
            q_sing, joints = family_configs(robot, conds, n, rng)
            vals = q_sing[:, joints]
            spread = np.max(np.abs(peers.wrap(vals - vals[:1])), axis=0)
            out["singular_values"].setdefault(name, {})[fam] = {
                "joints": [j + 1 for j in joints],
                "constant": [float(v) if w < 1e-9 else None for v, w in zip(vals[0], spread)]}
            moves = np.broadcast_to(np.array(joints), (n, len(joints)))
            fams[fam] = _rows(args, robot, compiled, peer_solvers, q_sing, moves, peer_n, [ri, fi])
        out["robots"][name] = fams
        print(f"[singular] {name} done in {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)
    if getattr(args, "grammar", False):
        _grammar(args, out, n)
    return out


def _rows(args, robot, compiled, peer_solvers, q_sing, moves, peer_n, seed) -> dict:
    """The cells of one family: for each distance, configurations q_sing with the joints
    ``moves`` (N, m) of each moved off by it, solved by ikgen's solvers and the peers."""
    n = len(q_sing)
    rows = {}
    for di, dist in enumerate(DISTANCES):
        q = q_sing.copy()
        if dist:
            signs = np.random.default_rng([args.singular_seed, *seed, di]).choice([-1.0, 1.0], moves.shape)
            np.add.at(q, (np.arange(n)[:, None].repeat(moves.shape[1], 1), moves), dist * signs)
        poses = np.ascontiguousarray(robot.fk(q))
        cell: dict[str, Any] = {}
        for key, solver in (("ikgen-c", compiled["c"]), ("ikgen-numba", compiled["numba"])):
            sols, counts = solver.ik_batch(poses)
            cell[key] = score(robot, poses, q, peers.wrap(sols), counts)
        for key, ps in peer_solvers.items():
            res, raised = [], 0
            for T in poses[:peer_n]:
                try:
                    res.append(ps.solve(T))
                except Exception:  # noqa: BLE001 - a peer that fails on a pose: no solutions
                    res.append(np.zeros((0, robot.dof)))
                    raised += 1
            sols, counts = _pad(res, robot.dof)
            cell[key] = score(robot, poses[:peer_n], q[:peer_n], sols, counts)
            cell[key]["raised"] = raised
        rows[f"{dist:g}"] = cell
    return rows


def grammar_robots() -> dict:
    """The six-joint revolute families of tests/grammar.py, each its "mixed" robot (anti-parallel
    axes, offsets, base and tool): family -> Robot."""
    import grammar  # tests/grammar.py

    robots = {fam: grammar.family_robot(fam, "mixed") for fam in grammar.FAMILIES}
    return {fam: r for fam, r in robots.items() if r.dof == 6 and not any(j.prismatic for j in r.joints)}


def _grammar(args, out: dict, n: int) -> None:
    """One robot of each six-joint revolute family of tests/grammar.py, at configurations where
    det J = 0, ikgen's solvers alone."""
    import grammar  # tests/grammar.py

    robots = grammar_robots()
    for gi, fam in enumerate(grammar.FAMILIES):
        if fam not in robots:
            continue
        robot = robots[fam]
        t0 = time.perf_counter()
        name = f"grammar {fam}"
        compiled = peers.ikgen_solvers(robot)
        q_sing, k = det_configs(robot, n, np.random.default_rng([args.singular_seed, 1000, gi]))
        out["singular_values"].setdefault(name, {})["det J = 0"] = {
            "joints": sorted({int(x) + 1 for x in k}), "constant": [None] * len(set(k.tolist()))}
        out["skipped"][name] = {"eaik": "grammar robots: ikgen only", "ik-geo": "grammar robots: ikgen only"}
        out["robots"][name] = {"det J = 0": _rows(args, robot, compiled, {}, q_sing, k[:, None], 0, [1000, gi])}
        print(f"[singular] {name} done in {time.perf_counter() - t0:.0f} s", file=sys.stderr, flush=True)


def _cell(c: dict | None) -> str:
    if c is None:
        return "—"
    return f"{c['miss']}/{c['orig']}/{c['wrong']}/{c['dup']}"


def bench_singular(args) -> dict:
    res = measure(args)
    rows, notes = [], []
    for name, fams in res["robots"].items():
        for fam, by_dist in fams.items():
            for dist, cell in by_dist.items():
                rows.append([fam, name, "exact" if dist == "0" else dist] + [_cell(cell.get(k)) for k, _ in SOLVERS])
    notes.append("cell: MISS/ORIG/WRONG/DUP. MISS: poses with no FK-exact solution (position <= "
                 f"{POS_TOL:g} x robot size, orientation <= {ORI_TOL:g} rad); ORIG: poses whose original "
                 f"configuration is not among the solutions (within {SAME:g} rad); WRONG: solutions off the pose; "
                 f"DUP: pairs of solutions within {DUP_TOL:g} rad")
    notes.append(f"{res['n']} configurations per row (seed {res['seed']}), the singular joints moved off the "
                 f"set by the distance in a random direction each"
                 + (f"; the peers solve the first {res['peer_n']} of them" if res["peer_n"] != res["n"] else ""))
    notes.append("at an exact singularity the solutions form a continuum: a solver returns one member, so "
                 "ORIG counts poses whose original configuration is another member")
    for name, fams in res["singular_values"].items():
        parts = []
        for fam, sv in fams.items():
            vals = [f"θ{j} = {v:.6g}" if v is not None else f"θ{j} varies" for j, v in zip(sv["joints"], sv["constant"])]
            parts.append(f"{fam}: {', '.join(vals)}")
        notes.append(f"{name} singular joints: " + "; ".join(parts))
    for name, why in res["skipped"].items():
        for peer, msg in why.items():
            notes.append(f"{name}: {peer} —: {msg}")
    raised = [(name, fam, d, k, c["raised"]) for name, fams in res["robots"].items() for fam, bd in fams.items()
              for d, cell in bd.items() for k, c in cell.items() if c.get("raised")]
    for name, fam, d, k, r in raised:
        notes.append(f"{name} / {fam} / {d}: {k} raised on {r} poses (counted as no solutions)")
    return {"title": "singular: solvers at and near singular configurations (MISS/ORIG/WRONG/DUP per solver)",
            "columns": ["family", "robot", "distance rad"] + [label for _, label in SOLVERS],
            "rows": rows, "notes": notes, "text_columns": 3, "singular": res}


SECTIONS = {
    "singular": (bench_singular, "solvers at and near singular configurations: missed, wrong and duplicate "
                 "solutions (ikgen C and numba, EAIK, ik-geo)", add_options),
}
