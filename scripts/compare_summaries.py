"""Compare two run summaries (summary.json) figure by figure: exit 1 if any differs.

Usage: ``python scripts/compare_summaries.py BEFORE/summary.json AFTER/summary.json [--rtol
1e-9]``.  Every number except ``solve_time_*`` (wall-clock) must agree to ``rtol`` relative
(absolute for values below 1); strings, booleans and nulls must be equal; the ``config`` tree
must be identical.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any


def _walk(a: Any, b: Any, path: str, rtol: float, out: list[str]) -> None:
    if isinstance(a, dict) and isinstance(b, dict):
        for key in sorted(set(a) | set(b)):
            if key.startswith("solve_time"):
                continue
            if key not in a or key not in b:
                out.append(f"{path}.{key}: only in {'after' if key in b else 'before'}")
                continue
            _walk(a[key], b[key], f"{path}.{key}", rtol, out)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            _walk(x, y, f"{path}[{i}]", rtol, out)
    elif isinstance(a, bool) or isinstance(b, bool) or not isinstance(a, int | float) \
            or not isinstance(b, int | float):
        if a != b:
            out.append(f"{path}: {a!r} != {b!r}")
    elif abs(a - b) > rtol * max(1.0, abs(a), abs(b)):
        out.append(f"{path}: {a!r} != {b!r} (rel {abs(a - b) / max(abs(a), 1e-300):.3g})")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before")
    parser.add_argument("after")
    parser.add_argument("--rtol", type=float, default=1e-9)
    args = parser.parse_args(argv)
    with open(args.before, encoding="utf-8") as fa, open(args.after, encoding="utf-8") as fb:
        a, b = json.load(fa), json.load(fb)
    diffs: list[str] = []
    _walk(a, b, "summary", args.rtol, diffs)
    for line in diffs:
        print(line)
    print(f"{args.after}: {'identical' if not diffs else f'{len(diffs)} differences'} "
          f"(rtol {args.rtol:g}, solve_time_* ignored)")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
