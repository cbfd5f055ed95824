"""Checking the fields of a parsed file (a robot file, a path file), with one wording per check.

A ``Where`` says where a value sits (the file, and in a robot file the joint and table), which
error type to raise and how to show a wrong value; the checks below raise that error with a
message that names the field. Two ways of showing a value:

* robot files (the default) spell it as the file does and name its kind: ``must be a number, got
  a string ("90")``; ``must be a finite number, got inf``;
* path files (``terse=True``) show its Python repr, and a number's type and finiteness are one
  requirement: ``must be a finite number, got '90'``.
"""

from __future__ import annotations

import difflib
import json
import math
from typing import Any, Collection, Sequence

from .errors import IkgenError, RobotError


def kind(v: Any) -> str:
    """The file-format word for a value's type, for 'wrong type' messages."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "a boolean"
    if isinstance(v, (int, float)):
        return "a number"
    if isinstance(v, str):
        return "a string"
    if isinstance(v, list):
        return "an array"
    if isinstance(v, dict):
        return "a table"
    return f"a {type(v).__name__}"  # TOML dates and times


def show(v: Any, limit: int = 40) -> str:
    """A value as the file would spell it (true, null, "text", [1, 2]), shortened for messages."""
    if isinstance(v, (bool, type(None), str)):
        text = json.dumps(v, ensure_ascii=False)
    elif isinstance(v, list):
        text = "[" + ", ".join(show(x, limit) for x in v) + "]"
    else:
        text = str(v)
    return text if len(text) <= limit else text[: limit - 3] + "..."


class Where:
    """Where in which file a value sits, the error to raise about it, and how to show values."""

    def __init__(self, source: str, error: type[IkgenError] = RobotError, joint: int | None = None,
                 table: str | None = None, terse: bool = False) -> None:
        self.source, self.error_type, self.joint, self.table, self.terse = source, error, joint, table, terse

    def at(self, joint: int | None = None, table: str | None = None) -> "Where":
        """The same file, at a joint (1-based) or in a table."""
        return Where(self.source, self.error_type, joint, table, self.terse)

    def error(self, message: str, field: str | None = None) -> IkgenError:
        """The error, its message prefixed with the file, joint, table and field."""
        parts = [self.source]
        if self.joint is not None:
            parts.append(f"joint {self.joint}")
        if self.table is not None:
            parts.append(f"[{self.table}]")
        if field is not None and (field or not self.terse):  # path files never named an empty key
            parts.append(f"field '{field}'")
        return self.error_type(": ".join(parts) + ": " + message)

    def spell(self, v: Any) -> str:
        """A value as messages show it."""
        return repr(v) if self.terse else show(v)

    def got(self, v: Any, what: str | None = None) -> str:
        """What a message says was given instead: the value, and (robot files) ``what`` it is."""
        return repr(v) if self.terse else f"{what or kind(v)} ({show(v)})"


def check_fields(table: dict, allowed: Sequence[str], where: Where, required: Sequence[str] = (),
                 context: str = "") -> None:
    """No key outside ``allowed`` (with a "did you mean" for a near miss), and every ``required`` one.

    ``context`` follows "unknown field" and "required", e.g. " for type = 'arc'"."""
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(key, list(allowed), n=1)
            hint = f"; did you mean '{close[0]}'?" if close else f" (allowed: {', '.join(allowed)})"
            raise where.error(f"unknown field{context}{hint}", key)
    require(table, required, where, context)


def require(table: dict, names: Sequence[str], where: Where, context: str = "") -> None:
    """Every key of ``names`` is in the table."""
    for key in names:
        if key not in table:
            raise where.error(f"missing (required{context})", key)


def number(v: Any, field: str, where: Where) -> float:
    """A finite number (an int or a float, never a boolean) as a float."""
    # bool is an int subclass in Python, but true/false where a number belongs is always a mistake.
    numeric = isinstance(v, (int, float)) and not isinstance(v, bool)
    if not numeric and not where.terse:
        raise where.error(f"must be a number, got {where.got(v)}", field)
    x = math.nan
    if numeric:
        try:
            x = float(v)
        except OverflowError:  # a JSON or TOML integer beyond the float range
            x = math.inf
    if not math.isfinite(x):
        raise where.error(f"must be a finite number, got {where.spell(v)}", field)
    return x


def numbers(v: Any, n: int, field: str, where: Where) -> list[float]:
    """An array of exactly ``n`` finite numbers."""
    if not isinstance(v, list) or len(v) != n:
        what = f"{len(v)} values" if isinstance(v, list) else None
        raise where.error(f"must be an array of {n} numbers, got {where.got(v, what)}", field)
    return [number(x, field, where) for x in v]


def string(v: Any, field: str, where: Where) -> str:
    """A string."""
    if not isinstance(v, str):
        raise where.error(f"must be a string, got {where.got(v)}", field)
    return v


def choice(v: Any, options: Collection[str], field: str, where: Where, what: str = "value") -> str:
    """One of ``options``. Robot files: a string first, then an "unknown <what>"; path files: "must be one of"."""
    if where.terse:
        if v not in options:
            raise where.error(f"must be one of {', '.join(map(repr, options))}, got {v!r}", field)
        return v
    s = string(v, field, where)
    if s not in options:
        raise where.error(f"unknown {what} {s!r} (expected {' or '.join(repr(c) for c in options)})", field)
    return s
