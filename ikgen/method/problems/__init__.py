"""The basic problems: ``PROBLEMS``, the one registry, problem id -> problem (see ``base``).

One module per family: ``p321`` (3.2.1, also 3.2.3), ``p322`` (3.2.2), ``rotation`` (3.3.1,
3.3.2), ``planar`` (3.4.1, 3.4.2), ``projected`` (3.4.3-3.4.6), ``prismatic`` (P.1-P.3, beyond
the paper), ``shoulder`` (S.1, beyond the paper). Each holds its problems' rules, step data and lowering.

The order is the order in which classify tries them (type 1 first match wins; type 3 by the
table of remaining unknowns, in this order in the refusal's list). Adding a basic problem: its
module here, and one line below.
"""

from __future__ import annotations

from . import p321, p322, planar, prismatic, projected, rotation, shoulder
from .base import Problem, SubChainProblem, Type3Entry

class _Registry(dict):
    """A dict that counts its changes, so that what classify derives from it (``_views``) is
    computed once per content, and a problem registered later (or for a test) is seen at once."""

    version = 0

    def _changed(self) -> None:
        self.version += 1

    def __setitem__(self, key, value):
        super().__setitem__(key, value)
        self._changed()

    def __delitem__(self, key):
        super().__delitem__(key)
        self._changed()

    def pop(self, *args):
        out = super().pop(*args)
        self._changed()
        return out

    def popitem(self):
        out = super().popitem()
        self._changed()
        return out

    def setdefault(self, key, default=None):
        out = super().setdefault(key, default)
        self._changed()
        return out

    def update(self, *args, **kwargs):
        super().update(*args, **kwargs)
        self._changed()

    def clear(self):
        super().clear()
        self._changed()

    def __ior__(self, other):
        super().__ior__(other)
        self._changed()
        return self


PROBLEMS: dict[str, Problem] = _Registry({p.id: p for p in (
    prismatic.P1,  # leading slides: tried before the sub-chains are counted
    prismatic.P2,  # z_s ⊥ z_{s+1} with a sliding s+1: before 3.2.1, which takes z_s ⊥ z_{s+1} otherwise
    shoulder.S1,  # where 3.2.1 would refuse: a shoulder of two meeting axes, an elbow, a fixed wrist point
    p321.P321,
    p322.P322,
    rotation.P331,
    rotation.P332,
    planar.P341,
    planar.P342,
    projected.P343,
    projected.P344,
    projected.P345,
    projected.P346,
    prismatic.P3,
)})


def of_type(t: int) -> tuple[Problem, ...]:
    """The registered problems of type t (1, 2, 3), in registry order."""
    return _views()[0].get(t, ())


def type3_table() -> dict[tuple[int, int, int], Type3Entry]:
    """Remaining unknowns of the sub-chains -> the type-3 problem for them, in registry order:
    the one table behind classify's choice, its refusal text and the projection checks."""
    return _views()[1]


def type3_keys_text() -> str:
    """The table's keys as the refusal lists them: "[1,0,0], [2,0,0], ... and [1,0,2]"."""
    return _views()[2]


_last: tuple[int, tuple] | None = None  # (the registry's version, the views derived from it)


def _views() -> tuple[dict[int, tuple[Problem, ...]], dict[tuple[int, int, int], Type3Entry], str]:
    """What classify reads of the registry on every call, derived once per registry content."""
    global _last
    version = PROBLEMS.version
    if _last is not None and _last[0] == version:
        return _last[1]
    by_type: dict[int, list[Problem]] = {}
    table: dict[tuple[int, int, int], Type3Entry] = {}
    for p in PROBLEMS.values():
        by_type.setdefault(p.type, []).append(p)
        if isinstance(p, SubChainProblem):
            for key, (solve, proj) in p.table.items():
                if key in table:
                    raise RuntimeError(f"{p.id} and {table[key].problem.id} both claim the sub-chain unknowns {list(key)}")
                table[key] = Type3Entry(key, p, solve, proj)
    keys = ["[" + ",".join(str(x) for x in key) + "]" for key in table]
    text = ", ".join(keys[:-1]) + " and " + keys[-1] if len(keys) > 1 else "".join(keys)
    _last = (version, ({t: tuple(ps) for t, ps in by_type.items()}, table, text))
    return _last[1]


__all__ = ["PROBLEMS", "Problem", "Type3Entry", "of_type", "type3_keys_text", "type3_table"]
