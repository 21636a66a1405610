"""Study: the white-noise kick interval tau_k of the event-driven MD (issue 11).

    .venv/bin/python bench/study_kick_interval.py [--out results/kick_interval] [--jobs 2]
        [--N 100] [--collisions 10000]

fix edmd applies the white noise as kicks of every atom at the times m tau_k, each the
exact Wiener increment of tau_k; between kicks the flights are free.  The white-noise gas
is the limit tau_k -> 0.  For N = 100 at alpha = 0.5 and 0.9 (density 0.04), tau_k = 0.01
... 1 mean free times (workflow.studies.KICK_FRACTIONS), beside the DSMC's white noise
(exact: the kicks are folded into the flights): sigma_E^2 and a2 with their errors (the
blocked jackknife of the summaries), the difference to the smallest tau_k in combined
standard errors (z), and the EDMD/DSMC difference.  The runs are cached in OUT (a second
call only prints); the table goes to OUT/kick_interval.json and stdout.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from granfluct.analysis.results import summary_from_dict  # noqa: E402
from granfluct.workflow.io import atomic_write_json  # noqa: E402
from granfluct.workflow.sweep import run_sweep  # noqa: E402
from granfluct.workflow.studies import kick_interval_runs  # noqa: E402


def z(a, b) -> float:
    """(a - b) in combined standard errors of two Measurements."""
    return (a.value - b.value) / math.hypot(a.error, b.error)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/kick_interval")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--N", type=int, default=100)
    ap.add_argument("--collisions", type=float, default=10000.0,
                    help="production of every run (collisions per particle)")
    args = ap.parse_args()
    runs = kick_interval_runs(N=args.N, collisions_per_particle=args.collisions)
    out = Path(args.out)
    summaries = [summary_from_dict(s) for s in run_sweep(runs, out, jobs=args.jobs)]
    rows = []
    for alpha in sorted({r.alpha for r in runs}):
        group = [(r, s) for r, s in zip(runs, summaries) if r.alpha == alpha]
        dsmc = next(s for r, s in group if r.method == "dsmc")
        edmd = [(r.kick_interval, s) for r, s in group if r.method != "dsmc"]
        edmd.sort(key=lambda x: x[0])
        ref = edmd[0][1]
        print(f"alpha = {alpha}: DSMC sigma_E^2 = {dsmc.sigma_E2}, a2 = {dsmc.a2}")
        print(f"  {'tau_k':>6s}  {'sigma_E^2':>16s}  {'z(tau_min)':>10s}  {'z(DSMC)':>8s}  "
              f"{'a2':>18s}  {'z(DSMC)':>8s}")
        for tau, s in edmd:
            row = {"alpha": alpha, "tau_k_mean_free_times": tau,
                   "sigma_E2": [s.sigma_E2.value, s.sigma_E2.error],
                   "a2": [s.a2.value, s.a2.error],
                   "z_sigma_E2_vs_smallest_tau": z(s.sigma_E2, ref.sigma_E2),
                   "z_sigma_E2_vs_dsmc": z(s.sigma_E2, dsmc.sigma_E2),
                   "z_a2_vs_dsmc": z(s.a2, dsmc.a2),
                   "dsmc_sigma_E2": [dsmc.sigma_E2.value, dsmc.sigma_E2.error],
                   "dsmc_a2": [dsmc.a2.value, dsmc.a2.error]}
            rows.append(row)
            print(f"  {tau:6.3g}  {str(s.sigma_E2):>16s}  "
                  f"{row['z_sigma_E2_vs_smallest_tau']:10.2f}  {row['z_sigma_E2_vs_dsmc']:8.2f}  "
                  f"{str(s.a2):>18s}  {row['z_a2_vs_dsmc']:8.2f}", flush=True)
    atomic_write_json(out / "kick_interval.json", {"N": args.N, "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
