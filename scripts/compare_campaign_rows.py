"""The brief's check for a change meant not to move results: a campaign's rows identical.

Usage: ``python scripts/compare_campaign_rows.py BEFORE.sqlite AFTER.sqlite [--rtol 0]``.

Pairs the trial rows of the two stores by (campaign id, controller, trial) and compares
every column except the ones that measure the machine rather than the controller (wall
time, solve times, the finishing time, the row id) and, inside ``extra_json``, the keys
that are timings (``*_time*``, ``*_us``, ``*_s`` of wall clocks: ``wall_s``).  Floats are
equal within ``--rtol`` (default 0: the same bits).  Prints the number of paired rows, the
rows present in one store only, and every differing field with both values.

Exit status: 0 when every paired row is identical and no row is unpaired, 1 otherwise,
2 on bad input.
"""

from __future__ import annotations

import argparse
import json
import math
import sqlite3
import sys
from pathlib import Path

SKIP = {"id", "wall_time_s", "solve_time_median_us", "solve_time_max_us", "finished_utc"}


def _timing(key: str) -> bool:
    return "time" in key or key.endswith("_us") or key == "wall_s"


def _rows(path: Path) -> dict[tuple, dict]:
    con = sqlite3.connect(f"file:{path}?mode=ro", uri=True)
    con.row_factory = sqlite3.Row
    try:
        rows = con.execute("SELECT * FROM trials").fetchall()
    finally:
        con.close()
    return {(r["campaign_id"], r["controller"], r["trial"]): dict(r) for r in rows}


def _same(a: object, b: object, rtol: float) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) and math.isnan(b):
            return True
        return a == b or abs(a - b) <= rtol * max(abs(a), abs(b))
    return a == b


def _differences(a: dict, b: dict, rtol: float) -> list[tuple[str, object, object]]:
    out = []
    for key in sorted(set(a) | set(b)):
        if key in SKIP:
            continue
        va, vb = a.get(key), b.get(key)
        if key == "extra_json" and va and vb:
            ea, eb = json.loads(va), json.loads(vb)
            for k in sorted(set(ea) | set(eb)):
                if not _timing(k) and not _same(ea.get(k), eb.get(k), rtol):
                    out.append((f"extra_json.{k}", ea.get(k), eb.get(k)))
        elif not _same(va, vb, rtol):
            out.append((key, va, vb))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    parser.add_argument("--rtol", type=float, default=0.0)
    args = parser.parse_args(argv)
    for path in (args.before, args.after):
        if not path.is_file():
            print(f"error: no store at {path}", file=sys.stderr)
            return 2
    try:
        before, after = _rows(args.before), _rows(args.after)
    except sqlite3.Error as exc:
        print(f"error: cannot read the stores: {exc}", file=sys.stderr)
        return 2
    paired = sorted(set(before) & set(after))
    unpaired = sorted(set(before) ^ set(after))
    if not paired:
        print("error: no trial of one store is in the other", file=sys.stderr)
        return 2
    differing = 0
    for key in paired:
        diffs = _differences(before[key], after[key], args.rtol)
        if diffs:
            differing += 1
            print(f"{key[1]} trial {key[2]} (campaign {key[0]}):")
            for field, va, vb in diffs:
                print(f"  {field}: {va!r} -> {vb!r}")
    for key in unpaired:
        print(f"only in {'before' if key in before else 'after'}: {key[1]} trial {key[2]} "
              f"(campaign {key[0]})")
    print(f"{len(paired)} paired rows, {differing} differing (rtol {args.rtol:g}, timings "
          f"ignored), {len(unpaired)} unpaired")
    return 0 if differing == 0 and not unpaired else 1


if __name__ == "__main__":
    sys.exit(main())
