"""What the benchmark scripts print (benchmarks/run.py, benchmarks/compare.py): each section's result
as a small table, or the whole run as JSON.

A section is ``def bench_<name>(args) -> dict`` returning ``{"title": ..., "columns": [...],
"rows": [[...], ...], "notes": [...], "text_columns": N}`` (the first N columns are text,
left-aligned; default 1), optionally ``"then"``: a second table of the same form printed after
it, and anything else for the JSON only.
"""

from __future__ import annotations

import argparse
import json


def print_table(res: dict) -> None:
    print(res["title"])
    rows = [res["columns"]] + [[str(c) for c in r] for r in res["rows"]]
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    left = res.get("text_columns", 1)
    for i, r in enumerate(rows):
        print("  " + "  ".join(c.ljust(w) if j < left else c.rjust(w) for j, (c, w) in enumerate(zip(r, widths))))
        if i == 0:
            print("  " + "  ".join("-" * w for w in widths))
    for n in res.get("notes", []):
        print("  " + n)
    print()
    if "then" in res:  # a section's second table
        print_table(res["then"])


def parser(description: str, sections: dict) -> argparse.ArgumentParser:
    """The options every benchmark script takes: the sections to run, and --json."""
    p = argparse.ArgumentParser(description=description)
    p.add_argument("sections", nargs="*", metavar="SECTION",
                   help=f"sections to run (default all): {', '.join(sections)}")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    return p


def run_sections(p: argparse.ArgumentParser, args, sections: dict, environment) -> dict:
    """Run the sections args.sections names (every one when it is empty) in order: each table
    printed as it is done, or, with args.json, one JSON document at the end with
    ``environment()`` and every section's result. An unknown name is p's usage error. Returns
    {name: result}."""
    unknown = [s for s in args.sections if s not in sections]
    if unknown:
        p.error(f"unknown section(s) {', '.join(unknown)}: choose from {', '.join(sections)}")
    results = {}
    for name in args.sections or list(sections):
        results[name] = sections[name][0](args)
        if not args.json:
            print_table(results[name])
    if args.json:
        print(json.dumps({"environment": environment(), "sections": results}, indent=2, ensure_ascii=False))
    return results
