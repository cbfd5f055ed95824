"""Figures like the paper's Figures 7, 8 and 10–16 (and 20–25), with matplotlib (optional extra).

``plot_track(result, file)``: one figure, one row for the path's arc length (displacement,
velocity, acceleration, jerk against time: Figure 10) and one row per joint (Figures 11–16, in
degrees). ``plot_law(law, file)``: the four curves of a speed law alone (Figures 7 and 8).
matplotlib is only imported here; without it these raise ``IkgenError`` with the pip command.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import IkgenError
from .track import consecutive_runs

INSTALL_HINT = "pip install 'ikgen[plot]'"


def require_matplotlib():
    """matplotlib's ``Figure`` class, or an ``IkgenError`` saying how to install it."""
    try:
        from matplotlib.figure import Figure
    except ImportError:
        raise IkgenError(f"plotting needs matplotlib, an optional extra: {INSTALL_HINT}") from None
    return Figure


def _row(axes, t, curves, names, units, color):
    for ax, y, name, unit in zip(axes, curves, names, units):
        ax.plot(t, y, color=color, linewidth=1.0)
        ax.set_title(name, fontsize=9)
        ax.set_ylabel(unit, fontsize=8)
        ax.grid(True, linewidth=0.3)
        ax.tick_params(labelsize=7)


_COLUMNS = ("displacement", "velocity", "acceleration", "jerk")


def _save(fig, file) -> None:
    try:
        fig.savefig(file)
    except (OSError, ValueError) as e:  # ValueError: an unknown image format
        raise IkgenError(f"cannot write the plot {file}: {getattr(e, 'strerror', None) or e}") from None


def plot_law(law, file, dt: float | None = None) -> None:
    """The displacement, velocity, acceleration and jerk of a speed law (Figures 7 and 8)."""
    Figure = require_matplotlib()
    t = np.linspace(0.0, law.duration, 4001) if dt is None else law.times(dt)
    fig = Figure(figsize=(12, 3.0), layout="constrained")
    axes = fig.subplots(1, 4)
    _row(axes, t, law.sample(t), [f"path {c}" for c in _COLUMNS], ["m", "m/s", "m/s²", "m/s³"], "C0")
    for ax in axes:
        ax.set_xlabel("t [s]", fontsize=8)
    fig.suptitle(law.describe(), fontsize=9)
    _save(fig, file)


def _flat(ax, y) -> None:
    """A curve that does not move (a joint at rest, round-off of 1e-15) is drawn flat, at its
    value, not stretched over the panel with an offset label."""
    lo, hi = float(np.min(y)), float(np.max(y))
    if hi - lo <= 1e-9 * max(1.0, abs(lo), abs(hi)):
        mid = 0.5 * (lo + hi)
        ax.set_ylim(mid - 1.0, mid + 1.0)
    ax.ticklabel_format(axis="y", useOffset=False, style="plain")


def _flagged_runs(result) -> list[tuple[float, float]]:
    """The time spans of consecutive flagged samples (each at least one sample period wide)."""
    bad = result.flagged
    if bad.size == 0:
        return []
    return [(result.t[r[0]] - 0.5 * result.dt, result.t[r[-1]] + 0.5 * result.dt) for r in consecutive_runs(bad)]


def track_figure(result):
    """The figure ``plot_track`` draws, as a matplotlib ``Figure``."""
    Figure = require_matplotlib()
    dof = result.q.shape[1]
    height = 2.2 * (dof + 2)
    fig = Figure(figsize=(14, height))
    grid = fig.add_gridspec(dof + 2, 4)
    # fixed margins rather than a constrained layout: as readable here, and much quicker to draw
    fig.subplots_adjust(left=0.06, right=0.99, top=1 - 1.05 / height, bottom=0.45 / height, hspace=0.45,
                        wspace=0.28)
    # at most ~3000 points a curve: a 14-inch figure shows no more, and it draws several times faster
    step = max(1, math.ceil(len(result.t) / 3000))
    t = result.t[::step]
    # the path in space: commanded and reached tool positions
    ax3 = fig.add_subplot(grid[0, 0], projection="3d")
    cmd = result.poses[::step, :3, 3]
    ax3.plot(cmd[:, 0], cmd[:, 1], cmd[:, 2], color="C0", linewidth=1.5, label="commanded")
    if result.reached is not None:
        got = result.reached[::step]
        ax3.plot(got[:, 0], got[:, 1], got[:, 2], color="C1", linewidth=0.8, linestyle="--", label="reached")
    ax3.set_title("tool position [m], world frame", fontsize=9)
    ax3.tick_params(labelsize=6)
    ax3.legend(fontsize=7, loc="upper left")
    err = [fig.add_subplot(grid[0, k]) for k in (1, 2)]
    _row(err, t, (result.err_pos[::step], result.err_rot[::step]), ["tracking error, position",
                                                                     "tracking error, rotation"], ["m", "rad"], "C3")
    axes = [[fig.add_subplot(grid[r, c]) for c in range(4)] for r in range(1, dof + 2)]
    _row(axes[0], t, (result.s[::step], result.s_vel[::step], result.s_acc[::step], result.s_jerk[::step]),
         [f"path {c}" for c in _COLUMNS], ["m", "m/s", "m/s²", "m/s³"], "C0")
    deg = 180.0 / math.pi
    names = result.joint_names or tuple(f"joint {k + 1}" for k in range(dof))
    for k in range(dof):
        sliding = bool(result.sliding and result.sliding[k])
        f, u = (1.0, "m") if sliding else (deg, "deg")
        curves = (result.q[::step, k] * f, result.q_vel[::step, k] * f, result.q_acc[::step, k] * f,
                  result.q_jerk[::step, k] * f)
        _row(axes[k + 1], t, curves, [f"{names[k]} {c}" for c in _COLUMNS],
             [u, f"{u}/s", f"{u}/s²", f"{u}/s³"], f"C{(k + 1) % 10}")
        limit = result.limits[k] if result.limits else None
        if limit is not None:  # the joint's limits, where the curve comes within reach of them
            lo, hi = float(np.min(curves[0])), float(np.max(curves[0]))
            span = max(hi - lo, 1.0 if not sliding else 0.01)
            for v in limit:
                if lo - 2 * span <= v * f <= hi + 2 * span:
                    axes[k + 1][0].axhline(v * f, color="black", linewidth=0.8, linestyle="--")
        for lim, c in ((result.vmax, 1), (result.amax, 2)):
            if lim is not None and np.isfinite(lim[k]):
                for sign in (1, -1):
                    axes[k + 1][c].axhline(sign * lim[k] * f, color="black", linewidth=0.8, linestyle="--")
        for ax, y in zip(axes[k + 1], curves):
            _flat(ax, y)
    runs = _flagged_runs(result)
    for ax in [a for row in axes for a in row] + err:
        for a, b in runs:  # light, behind the curves
            ax.axvspan(a, b, color="red", alpha=0.12, linewidth=0, zorder=0)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]", fontsize=8)
    kinds = {k: int(np.sum(result.status == k)) for k in ("unreachable", "jump", "over-speed")}
    flagged = ", ".join(f"{n} {k}" for k, n in kinds.items() if n)
    fig.suptitle(f"{result.robot_name}: {result.path.describe()}\n{result.law.describe()}, dt = {result.dt:g} s"
                 + (f"; flagged (shaded red): {flagged}" if flagged else "")
                 + "; joint limits dashed", fontsize=9)
    return fig


def plot_track(result, file) -> None:
    """The path in space and its tracking error; the path's arc length and every joint against
    time, each with its three derivatives (degrees, or metres for a prismatic joint), the joint
    limits dashed and the flagged samples shaded; written to ``file``."""
    _save(track_figure(result), file)
