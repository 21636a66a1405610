"""Benchmark: the vibrated gas by the three methods, side by side in one run.

    .venv/bin/python -m bench.bench_vibrated_methods [--sizes 1000 10000 100000]
        [--repeat 2] [--out bench/results]

The system of the square-box scan (2D, rho sigma^2 = 0.04, H = L = sqrt(N/rho), alpha =
0.99, thermal wall T0 = 1, the workflow's own inputs: lammps_inputs/{edmd,dsmc,md}_
vibrated.in through workflow.studies.section2_size_scan and plan.lammps_variables),
started from the uniform gas at T0 and run for a window of simulated time without dumps
or restarts, on one core:
  - edmd-vibrated: fix edmd (exact events), one LAMMPS step per sample;
  - dsmc-vibrated: fix dsmc with cells, streamed by the fix (stream yes), steps of 0.1 mean free times;
  - md-vibrated:   LAMMPS pair granular (hooke, coeff_restitution), steps of the contact.
Figures: simulated time per wall-clock second (method independent: the same system) and
pair collisions per second.  EDMD and DSMC count their collisions; soft MD has no collision
events, so its collisions per second are its simulated time per second times the EDMD
gas's measured collisions per unit time (the same system; its realised restitution differs
from alpha by 1e-4).  Windows: 20 nominal mean free times for EDMD and DSMC, fewer for soft
MD (its cost per step is steady).  Best of `repeat`; results in OUT/vibrated_methods.json.
"""
from __future__ import annotations

import argparse
import math
import re
import sys
from pathlib import Path

from bench.common import loop_time, workflow_log
from workflow import provenance
from workflow.io import atomic_write_json
from workflow.plan import lammps_variables
from workflow.studies import section2_size_scan

METHODS = ("edmd-vibrated", "dsmc-vibrated", "md-vibrated")
# the column of the pair-collision count in each input's thermo line (None: not counted)
COLLISIONS_COLUMN = {"edmd-vibrated": 4, "dsmc-vibrated": 4, "md-vibrated": None}
WINDOW_MFT = {"edmd-vibrated": 20.0, "dsmc-vibrated": 20.0, "md-vibrated": 1.0}


def last_thermo_row(log: str) -> list[float]:
    """The last numeric row of the last thermo table of a log."""
    rows = [ln.split() for ln in log.splitlines()
            if re.match(r"^\s*\d+\s+[-0-9.eE+]+(\s+[-0-9.eE+]+)+\s*$", ln)]
    return [float(x) for x in rows[-1]]


def bench(method: str, N: int, repeat: int, window_mft: float) -> dict:
    run = section2_size_scan("square", sizes=(N,), method=method, relax_factor=1.0,
                             production_floor=100.0)[0]
    v, derived = lammps_variables(run)
    dt, nu = derived["dt"], derived["collision_frequency"]
    steps = max(1, math.ceil(window_mft / (nu * dt)))
    v.update(nsteps=steps, ndump=0, nrestart=0, nthermo=steps)
    best = None
    for _ in range(repeat):
        log = workflow_log(run, v)
        t = loop_time(log)
        row = last_thermo_row(log)
        col = COLLISIONS_COLUMN[method]
        r = {"method": method, "N": N, "steps": steps, "dt": dt, "loop_seconds": t,
             "simulated_time": steps * dt, "time_per_second": steps * dt / t,
             "collisions": row[col] if col is not None else None}
        if col is not None:
            r["collisions_per_second"] = row[col] / t
            r["collisions_per_time"] = row[col] / (steps * dt)
        if best is None or r["time_per_second"] > best["time_per_second"]:
            best = r
    return best


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[1000, 10000, 100000])
    ap.add_argument("--methods", nargs="+", default=list(METHODS), choices=METHODS)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--md-window", type=float, default=WINDOW_MFT["md-vibrated"],
                    help="soft MD window in mean free times (default %(default)s)")
    ap.add_argument("--out", default="bench/results")
    args = ap.parse_args()
    rows = []
    for N in args.sizes:
        by = {}
        for method in args.methods:
            window = args.md_window if method == "md-vibrated" else WINDOW_MFT[method]
            r = bench(method, N, args.repeat, window)
            by[method] = r
            rows.append(r)
        edmd = by.get("edmd-vibrated")
        for method, r in by.items():
            if r.get("collisions_per_second") is None and edmd is not None:
                r["collisions_per_second"] = r["time_per_second"] * edmd["collisions_per_time"]
                r["collisions_estimated"] = True
            if edmd is not None and method != "edmd-vibrated":
                r["edmd_speedup_per_time"] = edmd["time_per_second"] / r["time_per_second"]
                r["edmd_speedup_per_collision"] = (edmd["collisions_per_second"]
                                                   / r["collisions_per_second"])
        for method, r in by.items():
            extra = ""
            if "edmd_speedup_per_time" in r:
                extra = (f"; EDMD is {r['edmd_speedup_per_time']:.3g}x per simulated time, "
                         f"{r['edmd_speedup_per_collision']:.3g}x per collision")
            print(f"{method:14s} N={N:<7d} {r['time_per_second']:.4g} time units/s, "
                  f"{r['collisions_per_second']:.4g} collisions/s"
                  f"{' (estimated)' if r.get('collisions_estimated') else ''}{extra}", flush=True)
    atomic_write_json(Path(args.out) / "vibrated_methods.json",
                      {"provenance": provenance.collect(1, "edmd_vibrated.in"), "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
