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


def plot_track(result, file) -> None:
    """The path's arc length and every joint against time, each with its three derivatives."""
    Figure = require_matplotlib()
    dof = result.q.shape[1]
    height = 2.2 * (dof + 1)
    fig = Figure(figsize=(14, height))
    axes = np.atleast_2d(fig.subplots(dof + 1, 4, sharex=True))
    # fixed margins rather than a constrained layout: as readable here, and much quicker to draw
    fig.subplots_adjust(left=0.05, right=0.99, top=1 - 1.05 / height, bottom=0.45 / height, hspace=0.35,
                        wspace=0.28)
    # at most ~3000 points a curve: a 14-inch figure shows no more, and it draws several times faster
    step = max(1, math.ceil(len(result.t) / 3000))
    t = result.t[::step]
    _row(axes[0], t, (result.s[::step], result.s_vel[::step], result.s_acc[::step], result.s_jerk[::step]),
         [f"path {c}" for c in _COLUMNS], ["m", "m/s", "m/s²", "m/s³"], "C0")
    deg = 180.0 / math.pi
    for k in range(dof):
        curves = (result.q[::step, k] * deg, result.q_vel[::step, k] * deg, result.q_acc[::step, k] * deg,
                  result.q_jerk[::step, k] * deg)
        _row(axes[k + 1], t, curves, [f"joint {k + 1} {c}" for c in _COLUMNS],
             ["deg", "deg/s", "deg/s²", "deg/s³"], f"C{(k + 1) % 10}")
    bad = result.flagged
    if bad.size:
        for ax in axes.ravel():
            for i in bad[:: max(1, bad.size // 200)]:
                ax.axvline(result.t[i], color="red", linewidth=0.5, alpha=0.4)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]", fontsize=8)
    fig.suptitle(f"{result.robot_name}: {result.path.describe()}\n{result.law.describe()}, dt = {result.dt:g} s"
                 + (f", {bad.size} samples flagged (red)" if bad.size else ""), fontsize=9)
    _save(fig, file)
