"""The floating-point type a generated solver computes in, and every tolerance it follows from.

``ikgen generate --real double`` (the default) or ``--real float``. The solvers' tolerances
were set for double precision (``ikgen.codegen.lower``, ``ikgen.runtime.tolerances``, where
each says what it is for); each grows with the type's machine epsilon as the kind of error it
absorbs does:

- round-off itself: the noise of ρ² − C² at a double root, 2·K·ε, K the roundings the pose and
  its reduction carry. A double-precision pose comes from a forward kinematics computed in
  double precision, whose roundings count as much as the solver's (K = 256, four times the worst
  measured); a single-precision one is rounded to float once, and the reduction's own roundings
  count (K = 16: on 5,000 random Bot2 poses, K = 256 left 40 poses without a solution and
  lost 169 of 14,862, K = 16 none and 36);
- round-off relative to a small quantity it is compared with (``p = 2/3``): a vector too short
  to have a direction, a limit's slack;
- an error that a square root amplifies (``p = 1/2``): a discriminant near a double root, a
  clamp at the edge of the reach, the singular wrist's |sin Φ2|, the refinement's damping (the
  round-off of JᵀJ, relative to its eigenvalues);
- the turns that bring near-singular angles into a later step's reach, and the distance below
  which two configurations are one (``p = 1/3``; 8.1e-4 rad in single precision).

The forward-kinematics check of every solution is the accuracy asked of it: 1e-8 of the robot's
size (and in each rotation entry) in double precision, 1e-5 in single precision. (Scaled by
p = 1/3 it would be 8.1e-6, which on 100,000 random poses of the changed Bot1 left one pose
near a folded elbow without a solution: its merged double root missed the rotation by 8.9e-6.)
A solver refined on an arm's exact kinematics stops refining at 1e-12 in double precision, at
half the check, 5e-6, in single precision, where the forward kinematics' own round-off is some
1e-7 of the size and 12 steps often end above 6.6e-7 (p = 2/3) near a singular configuration.

A tolerance t for double precision is t · (ε / ε_double)^p for a type of epsilon ε: the same
number in double precision (the solvers it generated are unchanged), and in single precision
``FLOAT_TOLERANCES`` below.
"""

from __future__ import annotations

from dataclasses import dataclass

DOUBLE_EPS = 2.0**-52
FLOAT_EPS = 2.0**-23


@dataclass(frozen=True)
class Tolerances:
    """The lowering's and the runtime's tolerances for one floating-point type (see the
    constants of ``ikgen.codegen.lower`` and ``ikgen.runtime.tolerances`` for what each does)."""

    reach: float  # REACH_EPS: an equation past its reach by this (× size) is clamped
    unit: float  # UNIT_EPS: a vector shorter than this (× size) has no direction
    sing: float  # SING_EPS: a wrist with |sin Φ2| below this is singular
    dup: float  # DUP_EPS: roots closer than about this are a double root
    dup_same: float  # DUP_SAME: configurations this close (rad) are one
    dup_noise: float  # DUP_NOISE: round-off of ρ² − C² (× size × ρ)
    verify: float  # VERIFY_EPS: the final FK check (rotation entries; position × size)
    nudge_max: float  # NUDGE_MAX: the largest Newton turn into a later step's reach (rad)
    loose: float  # LOOSE: an angle fixed more weakly than this may be turned into reach
    turn_max: float  # TURN_MAX: how far such a turn may move angles already solved
    band_roundoff: float  # BAND_ROUNDOFF: a band edge this close to a circle (× R²) is on it
    near_singular: float  # NEAR_SINGULAR_SHIFT and _TURN: a near-singular step's allowed turn
    sq_floor: float  # the floor of a square root's argument in the free-angle search
    unit_sq: float  # a squared length below which a direction is lost (× size²)
    limit_slack: float  # LIMIT_SLACK: a solution this far outside a limit is inside it
    refine_accuracy: float  # REFINE_ACCURACY
    refine_same: float  # REFINE_SAME
    refine_damping: float  # REFINE_DAMPING


# (the double-precision value, the exponent p) of each tolerance
_SCALING = {
    "reach": (1e-10, 1 / 2), "unit": (1e-12, 2 / 3), "sing": (1e-10, 1 / 2), "dup": (1e-7, 1 / 2),
    "dup_same": (1e-6, 1 / 3),
    "nudge_max": (1e-4, 1 / 3), "loose": (1e-4, 1 / 3), "turn_max": (1e-5, 1 / 3),
    "band_roundoff": (1e-9, 1 / 2), "near_singular": (1e-12, 2 / 3), "sq_floor": (1e-12, 2 / 3),
    "unit_sq": (1e-24, 4 / 3), "limit_slack": (1e-12, 2 / 3),
    "refine_same": (1e-9, 1 / 2), "refine_damping": (1e-12, 1 / 2),
}


def tolerances_for(eps: float, roundings: int, verify: float, refine_accuracy: float) -> Tolerances:
    """Every tolerance for a floating-point type of machine epsilon ``eps`` whose poses carry
    ``roundings`` roundings (K above), its solutions checked to ``verify`` and refined to
    ``refine_accuracy``."""
    ratio = eps / DOUBLE_EPS
    scaled = {name: value * ratio**p for name, (value, p) in _SCALING.items()}  # (1.0**p is 1.0 exactly)
    return Tolerances(dup_noise=2 * roundings * eps, verify=verify, refine_accuracy=refine_accuracy, **scaled)


DOUBLE_TOLERANCES = tolerances_for(DOUBLE_EPS, 256, 1e-8, 1e-12)
FLOAT_TOLERANCES = tolerances_for(FLOAT_EPS, 16, 1e-5, 5e-6)


@dataclass(frozen=True)
class Real:
    """A floating-point type of the generated C: its name, the suffix of its literals and of the
    C library's functions, the unsigned integer its bits are read through, its exponent field
    (``exp_shift`` bits up, ``exp_mask`` wide) and the least positive value the solver's atan2
    counts as nonzero."""

    name: str
    eps: float
    suffix: str
    bits: str
    exp_shift: int
    exp_mask: int
    tiny: str

    @property
    def tol(self) -> Tolerances:
        return DOUBLE_TOLERANCES if self.name == "double" else FLOAT_TOLERANCES


REALS = {
    "double": Real("double", DOUBLE_EPS, "", "uint64_t", 52, 0x7FF, "1e-300"),
    "float": Real("float", FLOAT_EPS, "f", "uint32_t", 23, 0xFF, "1e-30"),
}
DEFAULT_REAL = "double"


def real(name: str) -> Real:
    """The type named ``name`` (double or float), or ValueError listing the choices."""
    if name not in REALS:
        raise ValueError(f"unknown real type {name!r}: choose {' or '.join(REALS)}")
    return REALS[name]
