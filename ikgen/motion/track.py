"""A Cartesian path under a speed law, sampled every dt and solved into a joint trajectory.

``track(robot, path, law, q_start, dt=0.002)`` samples the law at ``t_k = k·dt`` (k = 0 up to
the first sample at or after the end, where the tool rests at the path's end), takes the path's
pose at each ``s(t_k)``, solves it with the in-limit solution nearest the previous configuration
(``ikgen.follow``: ``ik_nearest`` from the last one, unreachable steps and jumps flagged), and
differentiates the joints by central finite differences on the uniform grid, second-order
accurate::

    velocity      (q[k+1] − q[k−1]) / (2 dt)
    acceleration  (q[k+1] − 2 q[k] + q[k−1]) / dt²
    jerk          (q[k+2] − 2 q[k+1] + 2 q[k−1] − q[k−2]) / (2 dt³)

with the robot at rest before the first sample and after the last (the law starts and ends at
rest), so the same stencils hold at the ends. The path's own s, ṡ, s̈ and jerk are exact (the
law's closed forms). ``err_pos`` and ``err_rot`` compare the forward kinematics of each solved
configuration (the robot model's numpy FK, not the solver's) with the commanded pose. A sample
where a joint's speed or acceleration exceeds its ``vmax`` or ``amax`` (``Joint``, from the robot
file or the URDF's velocity limits) is "over-speed"; ``speed_excess`` says how far the whole
trajectory exceeds them, the factor its time must stretch by (``scaled_law``).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import MotionError
from .follow import DEFAULT_MAX_JUMP, follow
from .geometry import START_TOL, CartesianPath, quat_from_rot, rotation_angle
from .scurve import SCurve

DEFAULT_DT = 0.002
MAX_SAMPLES = 2_000_000  # ~0.5 GB of poses and joint arrays


@dataclass
class TrackResult:
    """A sampled joint trajectory. Arrays have one row per sample; joints in radians (and rad/s,
    rad/s², rad/s³), lengths in metres. ``status[k]`` is "ok", "unreachable" (no in-limit
    solution: the previous configuration is held), "jump" (a joint moved more than
    ``max_jump`` in one step) or "over-speed" (a joint faster than its ``vmax``, or accelerating
    harder than its ``amax``)."""

    robot_name: str
    dt: float
    t: np.ndarray
    s: np.ndarray
    s_vel: np.ndarray
    s_acc: np.ndarray
    s_jerk: np.ndarray
    poses: np.ndarray
    q: np.ndarray
    q_vel: np.ndarray
    q_acc: np.ndarray
    q_jerk: np.ndarray
    err_pos: np.ndarray
    err_rot: np.ndarray
    status: np.ndarray
    jump: np.ndarray
    max_jump: float
    law: SCurve
    path: CartesianPath
    seconds: dict = field(default_factory=dict)
    vmax: np.ndarray | None = None  # per joint (inf where not given); None: no joint has one
    amax: np.ndarray | None = None
    sliding: tuple[bool, ...] = ()  # which joints are prismatic (their rates are m/s, not rad/s)
    reached: np.ndarray | None = None  # (N, 3): the tool position of each solved configuration
    joint_names: tuple[str, ...] = ()  # "joint k", or the robot file's / URDF's names
    limits: tuple = ()  # each joint's (lower, upper), or None

    @property
    def speed_excess(self) -> float:
        """How far the reached samples exceed the joints' speed and acceleration limits: the
        largest |velocity| / vmax and sqrt(|acceleration| / amax) (1 or less: within them). A
        trajectory on the same path run slower by this factor (``scaled_law``) has its speeds
        divided by it and its accelerations by its square."""
        ratio = 0.0
        ok = self.status != "unreachable"
        for lim, rate, power in ((self.vmax, self.q_vel, 1.0), (self.amax, self.q_acc, 0.5)):
            if lim is not None and ok.any():
                ratio = max(ratio, float(np.max((np.abs(rate[ok]) / lim) ** power)))
        return ratio

    @property
    def ok(self) -> bool:
        """Every sample reached, no jump."""
        return bool(np.all(self.status == "ok"))

    @property
    def flagged(self) -> np.ndarray:
        """The indices of the samples that are not "ok"."""
        return np.nonzero(self.status != "ok")[0]

    def columns(self) -> list[str]:
        n = self.q.shape[1]
        return (["t", "s", "s_vel", "s_acc", "s_jerk", "x", "y", "z", "qw", "qx", "qy", "qz", "err_pos", "err_rot"]
                + [f"q{k}" for k in range(1, n + 1)] + [f"q{k}_vel" for k in range(1, n + 1)]
                + [f"q{k}_acc" for k in range(1, n + 1)] + [f"q{k}_jerk" for k in range(1, n + 1)] + ["status"])

    def table(self) -> np.ndarray:
        """The numeric columns (every column but ``status``) as one (N, M) array."""
        quat = quat_from_rot(self.poses[:, :3, :3])
        # one sign all along (q and -q are the same rotation): no flips in a plot
        for k in range(1, len(quat)):
            if np.dot(quat[k], quat[k - 1]) < 0:
                quat[k] = -quat[k]
        return np.column_stack([self.t, self.s, self.s_vel, self.s_acc, self.s_jerk, self.poses[:, :3, 3], quat,
                                self.err_pos, self.err_rot, self.q, self.q_vel, self.q_acc, self.q_jerk])

    def write_csv(self, file) -> None:
        """Write the trajectory as CSV: a header row, then one row per sample (``%.15g``)."""
        data = self.table()
        row = ",".join(["%.15g"] * data.shape[1]) + ",%s\n"
        with open(file, "w", newline="") as f:
            f.write(",".join(self.columns()) + "\n")
            for values, st in zip(data.tolist(), self.status.tolist()):
                f.write(row % (*values, st))

    def problems(self) -> str:
        """One sentence on the flagged samples (empty when there are none)."""
        bad = self.flagged
        if bad.size == 0:
            return ""
        parts = []
        for kind in ("unreachable", "jump", "over-speed"):
            idx = np.nonzero(self.status == kind)[0]
            if idx.size == 0:
                continue
            runs = consecutive_runs(idx)
            where = ", ".join(f"t = {self.t[r[0]]:.4g} s" if r.size == 1 else
                              f"t = {self.t[r[0]]:.4g}–{self.t[r[-1]]:.4g} s" for r in runs[:3])
            more = f" and {len(runs) - 3} more" if len(runs) > 3 else ""
            if kind == "unreachable":
                parts.append(f"{idx.size} unreachable (no solution in the joint limits; held the last "
                             f"configuration) at {where}{more}")
            elif kind == "over-speed":
                parts.append(f"{idx.size} over the joints' speed or acceleration limits ({self._worst_rate(idx)}) "
                             f"at {where}{more}")
            else:
                worst = idx[np.argmax(self.jump[idx])]
                parts.append(f"{idx.size} with a joint jump above {math.degrees(self.max_jump):.4g} deg per step "
                             f"(largest {math.degrees(self.jump[worst]):.4g} deg at t = {self.t[worst]:.4g} s) "
                             f"at {where}{more}")
        return (f"{bad.size} of {len(self.t)} samples flagged: " + "; ".join(parts)
                + " (see the CSV's status column)")

    def _worst_rate(self, idx: np.ndarray) -> str:
        """The largest excess among the samples idx: which joint, how fast, its limit."""
        best = (0.0, "")
        for lim, rate, word, unit in ((self.vmax, self.q_vel, "speed", "/s"), (self.amax, self.q_acc, "acceleration",
                                                                                 "/s²")):
            if lim is None:
                continue
            r = np.abs(rate[idx]) / lim
            i, k = np.unravel_index(int(np.argmax(r)), r.shape)
            if r[i, k] > best[0]:
                deg = 1.0 if self.sliding[k] else math.degrees(1.0)
                u = ("deg" if deg != 1.0 else "m") + unit
                best = (float(r[i, k]), f"joint {k + 1} {word} {abs(rate[idx[i], k]) * deg:.4g} {u} at "
                                        f"t = {self.t[idx[i]]:.4g} s, its limit {lim[k] * deg:.4g} {u}")
        return best[1]


def consecutive_runs(indices: np.ndarray) -> list[np.ndarray]:
    """Sorted sample indices split where they stop being consecutive: [3, 4, 5, 9] -> [3, 4, 5], [9]."""
    return np.split(indices, np.nonzero(np.diff(indices) > 1)[0] + 1)


def scaled_law(law: SCurve, factor: float) -> SCurve:
    """``law`` run ``factor`` times slower: its speed, acceleration and jerk limits divided by
    factor, factor² and factor³ (the same S-curve, its time stretched by factor)."""
    return SCurve(law.kind, law.S, law.v_max / factor, law.a_max / factor**2, law.j_max / factor**3,
                  law.n if law.kind == "s15" else 1.0)


def differentiate(q: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Velocity, acceleration and jerk of samples ``q`` (N, ...) on a uniform grid of step dt,
    by second-order central differences, the samples held constant beyond both ends (at rest)."""
    q = np.asarray(q, dtype=float)
    pad = np.concatenate([np.repeat(q[:1], 2, axis=0), q, np.repeat(q[-1:], 2, axis=0)])
    m2, m1, c, p1, p2 = pad[:-4], pad[1:-3], pad[2:-2], pad[3:-1], pad[4:]
    vel = (p1 - m1) / (2.0 * dt)
    acc = (p1 - 2.0 * c + m1) / (dt * dt)
    jerk = (p2 - 2.0 * p1 + 2.0 * m1 - m2) / (2.0 * dt ** 3)
    return vel, acc, jerk


def track(robot, path: CartesianPath, law: SCurve, q_start, dt: float = DEFAULT_DT, solver=None,
          backend: str = "c", max_jump: float = DEFAULT_MAX_JUMP, weights=None, progress=None) -> TrackResult:
    """Sample ``path`` under ``law`` every ``dt`` seconds and solve it into a joint trajectory,
    starting from ``q_start`` (radians). ``solver``: an ``ikgen.compile`` solver of ``robot``
    (compiled with ``backend`` when not given). ``progress(done, total)``: see ``ikgen.follow``."""
    dt = float(dt)
    if not (math.isfinite(dt) and dt > 0):
        raise MotionError(f"dt must be a finite number > 0, got {dt!r}")
    if abs(law.S - path.length) > 1e-9 * max(1.0, path.length):
        raise MotionError(f"the speed law is for a move of {law.S:.9g} m but the path is {path.length:.9g} m long")
    steps = law.duration / dt
    if not steps < MAX_SAMPLES:  # (an infinite duration too: limits so small the move never ends)
        raise MotionError(f"dt = {dt:g} s gives {steps:.3g} samples over {law.duration:.6g} s (at most {MAX_SAMPLES})")
    count = math.ceil(steps) + 1
    q0 = np.asarray(q_start, dtype=float)
    if q0.shape != (robot.dof,) or not np.all(np.isfinite(q0)):
        raise MotionError(f"{robot.name} has {robot.dof} joints: the start configuration needs {robot.dof} "
                          f"finite values, got shape {q0.shape}")
    start = robot.fk(q0)
    p_miss = float(np.linalg.norm(path.position(0.0) - start[:3, 3]))
    r_miss = float(rotation_angle(path.rotation(0.0), start[:3, :3]))
    if p_miss > START_TOL or r_miss > START_TOL:
        raise MotionError(f"the path starts {p_miss:.3g} m and {math.degrees(r_miss):.3g} deg away from the start "
                          "configuration's tool pose")
    clock = time.perf_counter()
    if solver is None:
        from ..runtime.compile import compile as compile_solver
        solver = compile_solver(robot, backend)
    solver.ik_nearest(start, q0, weights)  # a numba solver compiles on its first call: not IK time
    seconds = {"compile": time.perf_counter() - clock}

    clock = time.perf_counter()
    t = law.times(dt)
    s, s_vel, s_acc, s_jerk = law.sample(t)
    poses = path.poses(s)
    seconds["path"] = time.perf_counter() - clock

    clock = time.perf_counter()
    traj = follow(solver, poses, q0, max_jump=max_jump, weights=weights, progress=progress)
    seconds["ik"] = time.perf_counter() - clock

    clock = time.perf_counter()
    q = traj.q
    q_vel, q_acc, q_jerk = differentiate(q, dt)
    fk = robot.fk(q)
    err_pos = np.linalg.norm(fk[:, :3, 3] - poses[:, :3, 3], axis=-1)
    err_rot = rotation_angle(fk[:, :3, :3], poses[:, :3, :3])
    status = np.full(len(t), "ok", dtype=object)
    vmax, amax = (np.array([getattr(j, f) or math.inf for j in robot.joints]) if any(getattr(j, f) for j in robot.joints)
                  else None for f in ("vmax", "amax"))
    # (a hair over a limit is round-off of the finite differences, not a fault)
    for lim, rate in ((vmax, q_vel), (amax, q_acc)):
        if lim is not None:
            status[(np.abs(rate) > lim * (1 + 1e-9)).any(axis=1)] = "over-speed"
    status[traj.jump > traj.max_jump] = "jump"
    status[~traj.reached] = "unreachable"
    seconds["check"] = time.perf_counter() - clock
    return TrackResult(robot.name, dt, t, s, s_vel, s_acc, s_jerk, poses, q, q_vel, q_acc, q_jerk, err_pos,
                       err_rot, status.astype(str), traj.jump, traj.max_jump, law, path, seconds, vmax, amax,
                       tuple(j.prismatic for j in robot.joints), fk[:, :3, 3].copy(),
                       tuple(j.name or f"joint {k + 1}" for k, j in enumerate(robot.joints)),
                       tuple(j.limits for j in robot.joints))
