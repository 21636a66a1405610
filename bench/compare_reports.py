"""Two reports of the same preset, row by row: how far each measured number moved, in
units of its error bar.

    .venv/bin/python -m bench.compare_reports OLD NEW [--out FILE.json]

OLD and NEW are ``report.json`` files of ``granfluct reproduce`` (or the rows file of
tests/data/quick_report_rows.json).  For every quantity both hold: the measured values, the
shift (new - old) / sqrt(err_old^2 + err_new^2) (the two measurements are of the same runs,
so the shift of a re-analysis is far below 1, and that of a new sampling of the same
trajectory about 1 at most), and the relative change of the error bar.  Prints the rows
sorted by |shift| and a line of totals; exit 1 when the two reports do not hold the same
quantities.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from workflow.io import atomic_write_json


def rows_of(path: Path) -> list[dict]:
    return json.loads(Path(path).read_text())["rows"]


def compare(old: list[dict], new: list[dict]) -> list[dict]:
    """The rows of both (matched by quantity, in order), with their shift in error bars."""
    by_name = {}
    for r in new:
        by_name.setdefault(r["quantity"], []).append(r)
    out = []
    for r in old:
        match = by_name.get(r["quantity"], [])
        if not match:
            continue
        n = match.pop(0)
        a, b, ea, eb = r.get("measured"), n.get("measured"), r.get("err"), n.get("err")
        row = {"quantity": r["quantity"], "old": a, "new": b, "err_old": ea, "err_new": eb}
        if all(isinstance(v, (int, float)) for v in (a, b, ea, eb)) and (ea or eb):
            row["shift"] = (b - a) / math.hypot(ea, eb)
            row["err_change"] = eb / ea - 1.0 if ea else None
        out.append(row)
    return out


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old")
    ap.add_argument("new")
    ap.add_argument("--out")
    args = ap.parse_args()
    old, new = rows_of(Path(args.old)), rows_of(Path(args.new))
    rows = compare(old, new)
    if [r["quantity"] for r in old] != [r["quantity"] for r in new]:
        print("the reports do not hold the same quantities", file=sys.stderr)
        return 1
    shifted = sorted((r for r in rows if "shift" in r), key=lambda r: -abs(r["shift"]))
    for r in shifted:
        if r["shift"] != 0.0:
            print(f"{r['shift']:+7.3f} sigma  err {100 * (r['err_change'] or 0):+6.1f} %  "
                  f"{r['quantity']}: {r['old']:.6g} -> {r['new']:.6g}")
    same = sum(1 for r in shifted if r["shift"] == 0.0)
    worst = max((abs(r["shift"]) for r in shifted), default=0.0)
    print(f"{len(rows)} rows, {len(shifted)} with an error bar: {same} unchanged to the last "
          f"bit, the largest shift {worst:.3g} sigma")
    if args.out:
        atomic_write_json(Path(args.out), {"old": args.old, "new": args.new, "rows": rows,
                                           "largest_shift_sigma": worst})
    return 0


if __name__ == "__main__":
    sys.exit(main())
