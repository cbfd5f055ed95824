"""The ``ikgen`` command line.

Each sub-command is a ``_cmd_<name>(args) -> int`` function plus an ``add_<name>(subparsers)``
that registers it, in a module per group: ``robots`` (robots, show, fk, dh), ``solve`` (classify,
generate, ik), ``motion`` (track) and ``completion`` (the shell completion script); ``args`` holds the arguments and checks they share.
``_COMMANDS`` lists the registrations in the order ``ikgen --help`` shows them. Add a command by
writing both functions and appending its ``add_`` function there.

Exit codes: 0 success, 2 bad input (``IkgenError.exit_code``; 3 for ``NoClosedForm``), with a
one-line ``ikgen: error: ...`` on stderr and no traceback; 4 from ``ikgen track`` when the
trajectory it wrote has unreachable or jumping samples.
"""

from __future__ import annotations

import argparse
import difflib
import os
import re
import sys
from typing import Callable, Sequence

import numpy as np

from .._version import __version__
from ..codegen.escape import one_line
from ..errors import IkgenError
from ..robot.robotfile import load
from . import completion, motion, robots, solve
from .args import ROBOT_HELP, add_links, joint_values
from .motion import TRACK_FLAGGED
from .robots import show_text

__all__ = ["ROBOT_HELP", "TRACK_FLAGGED", "build_parser", "joint_values", "main", "show_text"]


# Every way float() writes a negative number: argparse alone takes "-1e-05" and "-inf" for options,
# so a pose printed by `ikgen fk` could not be pasted back as values.
_NEGATIVE_NUMBER = re.compile(r"^-(\d[\d_]*\.?[\d_]*|\.\d[\d_]*)([eE][+-]?\d[\d_]*)?$|^-(inf|infinity|nan)$",
                              re.IGNORECASE)


class _Parser(argparse.ArgumentParser):
    """argparse, but usage errors are one line and exit 2 like every other bad input, and a
    negative number in any notation is a value, never an option."""

    def __init__(self, *args, **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str):  # type: ignore[override]
        # "invalid choice: 'clasify' (choose from ...)": name the nearest choice
        m = re.search(r"invalid choice: '([^']*)' \(choose from (.*)\)", message)
        if m:
            choices = [c.strip(" '") for c in m.group(2).split(",")]
            close = difflib.get_close_matches(m.group(1), choices, n=1, cutoff=0.6)
            if close:
                message += f"; did you mean '{close[0]}'?"
        self.exit(2, f"ikgen: error: {message} (see '{self.prog} --help')\n")


_COMMANDS: list[Callable] = [robots.add_robots, robots.add_show, robots.add_fk, solve.add_classify,
                             solve.add_generate, solve.add_ik, robots.add_dh, motion.add_track,
                             completion.add_completion]


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every registered sub-command."""
    parser = _Parser(prog="ikgen", description="Generate closed-form inverse-kinematics solvers from a robot's "
                                               "standard Denavit-Hartenberg table.")
    parser.add_argument("--version", action="version", version=f"ikgen {__version__}")
    sub = parser.add_subparsers(title="commands", dest="command", metavar="COMMAND", required=True,
                                parser_class=_Parser)
    for add in _COMMANDS:
        add(sub)
    for p in sub.choices.values():  # every command that reads a robot: --base/--tip for a URDF
        if any(a.dest in ("robot", "urdf") for a in p._actions):
            add_links(p)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ikgen command line; returns the exit code."""
    for stream in (sys.stdout, sys.stderr):
        # Axis relations print as ⊥ and ∥: never die on a terminal that cannot show them.
        if hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="replace")
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as e:  # --help, --version and usage errors: argparse has printed already
        return e.code if isinstance(e.code, int) else 0
    try:
        if isinstance(getattr(args, "robot", None), str):
            # ROBOT is read once, here, for every command (a URDF with its --base/--tip chain); the
            # commands' own load(args.robot) then passes the Robot through.
            args.robot_arg = args.robot
            args.robot = load(args.robot, base_link=args.base, tip_link=args.tip,
                              calibration=getattr(args, "calibration", None))
        # numpy's overflow warnings are not for the user of a command: where numbers the user
        # typed overflow, the commands check the result (a pose that is not finite is an error)
        with np.errstate(all="ignore"):
            return args.func(args)
    except IkgenError as e:
        print("ikgen: error: " + one_line(str(e)), file=sys.stderr)
        return e.exit_code
    except BrokenPipeError:  # e.g. `ikgen robots | head -1`: stop quietly, as cat would
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except KeyboardInterrupt:
        return 130
