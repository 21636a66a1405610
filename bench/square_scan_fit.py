"""The square-box scan of the vibrated gas as one table per method, with the exponent of N_f.

    .venv/bin/python bench/square_scan_fit.py --runs DIR [DIR ...] [--min-N 3000] [--json PATH]

Reads every finished vibrated run below the given directories (workflow.rundir.runs_below),
groups them by method and cell shape (DSMC slab / grid, EDMD, MD), and prints, per group and
N: N_f/(N d), T_E/T0 and the fitted T0 with their errors (the summaries' blocked jackknife),
the uncorrelated theory at the run's X (docs/theory.md §V5), the largest packing fraction of
the density profile, the excluded-volume check (analysis.vibrated.packing_check; "-" for a
summary written before it) and the LAMMPS wall seconds.  Then the weighted fit N_f ∝ N^beta
(analysis.vibrated.fit_power_law) over the runs with N >= --min-N, beside the slope of the
theory's own N_f over the same N (the least-squares slope of log N_f^th against log N: the
comparison docs/theory.md §V6 asks for, as X is of order 1 at these sizes), and the distance
of T_E/T0 from its asymptote 1/2 in standard errors.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from analysis.io import json_ready
from analysis.scans import scan_exponent, scan_rows
from workflow.rundir import runs_below


def group_name(summary: dict) -> str:
    p = summary["params"]
    method = p["method"]
    if method == "dsmc-vibrated":    # summaries from before --cell-shape: slabs
        return f"DSMC {p.get('cell_shape') or 'slab'}"
    return {"edmd-vibrated": "EDMD", "md-vibrated": "soft MD"}.get(method, method)


def table(runs_dirs, min_N: int) -> dict:
    groups: dict[str, list] = {}
    for root in runs_dirs:
        records, damaged = runs_below(Path(root))
        for path, problem in damaged:
            print(f"square_scan_fit: left out {path}: {problem}", file=sys.stderr)
        for rec in records:
            if "fit" in rec.summary:
                groups.setdefault(group_name(rec.summary), []).append(rec)
    out = {}
    for name, recs in sorted(groups.items()):
        rows = scan_rows(recs)
        extra = {}
        for r in recs:
            N = r.summary["params"]["N"]
            if N in extra:
                raise SystemExit(f"square_scan_fit: two {name} runs of N = {N} ({r.name}); pass "
                                 "directories with one run per N and method")
            extra[N] = r.summary
        for row in rows:
            s = extra[row["N"]]
            pk = s.get("packing")    # absent in summaries from before the packing check
            row.update(wall_seconds=s.get("wall_seconds"),
                       phi_max=float(np.nanmax(s["profile"]["n"])) * math.pi / 4.0,
                       beyond=None if pk is None else pk["max_count"] > pk["bound"])
        big = [r for r in rows if r["N"] >= min_N]
        fit = scan_exponent(big) if len(big) >= 2 else None
        out[name] = {"rows": rows, "fit": fit}
    return out


def _pm(v, e, nd=3):
    return f"{v:.{nd}f} +- {e:.{nd}f}"


def markdown(result: dict, min_N: int) -> str:
    lines = []
    for name, g in result.items():
        lines += [f"**{name}**", "",
                  "| N | X | N_f/(Nd) | theory | ratio | T_E/T0 | (T_E/T0 - 1/2)/err | T0 (fit) | "
                  "phi max (profile) | beyond close packing | wall s |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in g["rows"]:
            phi = f"{r['phi_max']:.3g}"
            beyond = "-" if r["beyond"] is None else ("yes" if r["beyond"] else "no")
            wall = "-" if r["wall_seconds"] is None else f"{r['wall_seconds']:.0f}"
            lines.append(
                f"| {r['N']} | {r['X']:.2f} | {_pm(r['Nf_Nd'], r['Nf_Nd_err'])} | "
                f"{r['theory_Nf_Nd']:.3f} | {r['Nf_Nd'] / r['theory_Nf_Nd']:.2f} | "
                f"{_pm(r['TE_T0'], r['TE_T0_err'])} | {(r['TE_T0'] - 0.5) / r['TE_T0_err']:.1f} | "
                f"{r['T0']:.4f} | {phi} | {beyond} | {wall} |")
        f = g["fit"]
        if f is not None:
            lines += ["", f"N_f ∝ N^beta over N = {', '.join(map(str, f['N']))}: beta = "
                          f"{f['beta']:.3f} +- {f['beta_err']:.3f} (chi2/dof {f['chi2_dof']:.2g}); "
                          f"the theory's slope over the same N: {f['theory_beta']:.3f}; "
                          f"the X >> 1 limit: 0.5"]
        else:
            lines += ["", f"(fewer than 2 runs with N >= {min_N}: no exponent)"]
        lines.append("")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", nargs="+", required=True, help="directories holding run directories")
    ap.add_argument("--min-N", type=int, default=3000, help="smallest N of the exponent fit")
    ap.add_argument("--json", type=Path, help="also write the tables here")
    a = ap.parse_args(argv)
    missing = [d for d in a.runs if not Path(d).is_dir()]
    if missing:
        print(f"square_scan_fit: --runs {missing[0]} is not a directory", file=sys.stderr)
        return 2
    result = table(a.runs, a.min_N)
    print(markdown(result, a.min_N))
    if a.json:
        a.json.write_text(json.dumps(json_ready(result), indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
