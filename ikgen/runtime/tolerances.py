"""The tolerances of the generated solvers' runtime, each defined here once.

The Python wrappers (``ikgen.runtime.poses``) read them directly; the renderer passes them to
the templates, so the generated Python and C carry the same numbers as literals (the
generated files import nothing of ikgen).
"""

from __future__ import annotations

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
LIMIT_SLACK = 1e-12


def template_values() -> dict[str, float]:
    """The tolerances the templates use, by the name they use them under."""
    return {"ortho": ORTHO_TOL, "row": ROW_TOL, "limit_slack": LIMIT_SLACK}
