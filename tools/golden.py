"""The solvers checked in under ``generated/``: every built-in robot that has a closed form,
in Python and C. One command regenerates them all; a test regenerates and compares.

    python tools/golden.py            # rewrite generated/
    python tools/golden.py --check    # exit 1 and print a diff if generated/ is stale
"""

from __future__ import annotations

import argparse
import difflib
import sys
from pathlib import Path

from ikgen import NoClosedForm, generate
from ikgen.robot.robotfile import builtin_robots

REPO = Path(__file__).resolve().parent.parent
DEFAULT_OUT = REPO / "generated"


def expected() -> dict[str, str]:
    """{relative path: text} of every file generated/ should hold (besides its README)."""
    files: dict[str, str] = {}
    for robot in builtin_robots():
        try:
            g = generate(robot, "all")
        except NoClosedForm:
            continue
        for name, text in g.files.items():
            files[f"{robot.name}/{name}"] = text
    return files


def stale(out: Path = DEFAULT_OUT) -> list[str]:
    """Unified diffs (one per differing file) between generated/ and a fresh generation."""
    want = expected()
    have = {str(p.relative_to(out)): p.read_text() for p in out.glob("*/*") if p.is_file()}
    diffs = []
    for rel in sorted(set(want) | set(have)):
        a, b = have.get(rel, ""), want.get(rel, "")
        if a != b:
            diffs.append("".join(difflib.unified_diff(a.splitlines(True), b.splitlines(True),
                                                      f"generated/{rel} (checked in)", f"generated/{rel} (fresh)")))
    return diffs


def write(out: Path = DEFAULT_OUT) -> list[Path]:
    """Regenerate every file under out (removing solvers of robots no longer there)."""
    want = expected()
    for p in out.glob("*/*"):
        if p.is_file() and str(p.relative_to(out)) not in want:
            p.unlink()
    paths = []
    for rel, text in want.items():
        p = out / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)
        paths.append(p)
    for d in out.iterdir():
        if d.is_dir() and not any(d.iterdir()):
            d.rmdir()
    return paths


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python tools/golden.py", description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="only compare; exit 1 with a diff when stale")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help="directory (default: the repository's generated/)")
    args = ap.parse_args(argv)
    if args.check:
        diffs = stale(args.out)
        for d in diffs:
            sys.stdout.write(d)
        return 1 if diffs else 0
    for p in write(args.out):
        print(f"wrote {p}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
