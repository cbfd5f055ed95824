"""The tolerances of the generated solvers' runtime, each defined here once.

The Python wrappers (``ikgen.runtime.poses``) read them directly; the renderer passes them to
the templates, so the generated Python and C carry the same numbers as literals (the
generated files import nothing of ikgen).
"""

from __future__ import annotations

import math

from ..codegen.precision import DOUBLE_TOLERANCES, Tolerances

# A pose given to ik is a rigid transform, within round-off:
ORTHO_TOL = 1e-6  # max |R^T R - I| of its rotation part (and det R > 0)
ROW_TOL = 1e-9  # its bottom row against [0 0 0 1], entry by entry

# A pose typed by hand or printed to a few decimals (``ikgen ik --pose``, ``ikgen.nearest_pose``)
# is solved as its nearest rigid transform when its rotation part is this close to orthonormal
# (max |R^T R - I|). Rounding each entry of a rotation to 4 decimals moves R^T R by at most
# 2·sqrt(3)·5e-5 ≈ 1.7e-4 (the paper's printed poses: 1.9e-5 to 7.4e-5), so these pass with a
# margin; a rotation farther off than 1e-3 is not a rounding of one but a mistyped pose.
TYPED_POSE_TOL = 1e-3

# A solution this far outside a joint's limits (radians, or metres for a sliding joint) is
# still inside them: round-off of the solve must not drop a solution that sits on a limit.
LIMIT_SLACK = DOUBLE_TOLERANCES.limit_slack


# A pose whose translation is farther from the base than REACH_MARGIN times the robot's reach
# (Robot.reach) is out of reach: the solver returns no solution before any arithmetic, which
# would otherwise overflow for absurd but finite poses (1e300 m) and give NaN. Every slide counts
# SLIDE_REACH times the robot's size: _ik solves without the limits, so a slide may go that far.
REACH_MARGIN = 2.0
SLIDE_REACH = 1e6


def far(robot) -> float:
    """The distance beyond which the solvers return no solution at once (see REACH_MARGIN),
    rounded up to three significant digits, as the generated code writes it. (A robot of no
    length at all, whose reach is 0, counts its size: 1.)"""
    x = REACH_MARGIN * max(robot.reach(slide=SLIDE_REACH * robot.scale), robot.scale)
    step = 10.0 ** (math.floor(math.log10(x)) - 2)
    return float(f"{math.ceil(x / step) * step:.3g}")


def template_values(tol: Tolerances = DOUBLE_TOLERANCES) -> dict[str, float]:
    """The tolerances the templates use, by the name they use them under (``tol``: those of the
    floating-point type the solver computes in)."""
    return {"ortho": ORTHO_TOL, "row": ROW_TOL, "limit_slack": tol.limit_slack}


# A solver whose robot's exact kinematics differ from the nominal structure it is planned on
# (``ikgen.method.deviation``) refines every closed-form branch on the exact forward kinematics:
# at most REFINE_STEPS damped Gauss-Newton steps, stopping at the first configuration whose pose
# is within REFINE_ACCURACY of the target (radians of rotation; metres times max(1 m, the robot's
# size) of position). A branch that never gets there is dropped; two refined branches within
# REFINE_SAME (radians, or metres for a slide) of each other are one solution. From a nominal
# branch 1e-3 away the error squares with each step (1e-3, 1e-6, 1e-12): three or four steps;
# the rest is for configurations near singular ones, where convergence is slower.
REFINE_STEPS = 12
REFINE_ACCURACY = DOUBLE_TOLERANCES.refine_accuracy
REFINE_SAME = DOUBLE_TOLERANCES.refine_same
# The damping mu of (JᵀJ + mu·I) dq = Jᵀe, times the square of the robot's size (rotation rows
# weighted by the size, so every row is a length): far below JᵀJ's eigenvalues at regular
# configurations (convergence stays quadratic), it bounds the step where J is singular.
REFINE_DAMPING = DOUBLE_TOLERANCES.refine_damping
# A step longer than this (rad, or m for a slide) in any joint is shortened to it: near singular
# configurations Gauss-Newton's step along the nearly lost direction overshoots.
REFINE_MAX_STEP = 0.25


def refine_values(robot, tol: Tolerances = DOUBLE_TOLERANCES) -> dict[str, float]:
    """The refinement's numbers for ``robot``, by the names the templates use them under
    (``tol``: the tolerances of the floating-point type the solver computes in)."""
    size = robot.scale
    return {"steps": REFINE_STEPS, "acc_p": tol.refine_accuracy * max(1.0, size), "acc_r": tol.refine_accuracy,
            "same": tol.refine_same, "weight": size, "damping": tol.refine_damping * size * size,
            "max_step": REFINE_MAX_STEP}
