"""Study: the white-noise kick interval tau_k of the event-driven MD (issue 11).

    .venv/bin/python bench/study_kick_interval.py [--out results/kick_interval] [--jobs 2]
        [--N 100] [--collisions 10000]

fix edmd applies the white noise as kicks of every atom at the times m tau_k, each the
exact Wiener increment of tau_k; between kicks the flights are free.  The white-noise gas
is the limit tau_k -> 0.  tau_k is measured by the energy a kick injects, the fraction
h = xi0^2 tau_k / T of the kinetic energy (workflow.runplan.heating_interval): for N = 100
at alpha = 0.3, 0.5, 0.9 and 0.99 (density 0.04), h = 0.003 ... 0.1
(workflow.studies.KICK_HEATINGS; the runs' default is 0.01), beside the DSMC's white
noise (exact: the kicks are folded into the flights): sigma_E^2 and a2 with their errors
(the blocked jackknife of the summaries), the difference to the smallest h in combined
standard errors (z), the EDMD/DSMC difference, and the collisions per second.  The runs are cached in OUT (a second
call only prints); the table goes to OUT/kick_interval.json and stdout.
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from analysis.results import summary_from_dict  # noqa: E402
from workflow.io import atomic_write_json  # noqa: E402
from workflow.sweep import run_sweep  # noqa: E402
from workflow.runplan import heating_interval  # noqa: E402
from workflow.studies import kick_interval_runs  # noqa: E402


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
        base = next(r for r, s in group if r.method != "dsmc")
        per_heating = heating_interval(base, 1.0)    # mean free times per unit heating
        print(f"alpha = {alpha}: DSMC sigma_E^2 = {dsmc.sigma_E2}, a2 = {dsmc.a2}")
        print(f"  {'h':>6s}  {'tau_k':>6s}  {'sigma_E^2':>16s}  {'z(h_min)':>8s}  "
              f"{'z(DSMC)':>8s}  {'a2':>18s}  {'z(DSMC)':>8s}  {'coll/s':>8s}")
        for tau, s in edmd:
            rate = s.raw.get("collisions", 0.0) / max(s.raw.get("wall_seconds", 0.0), 1e-9)
            row = {"alpha": alpha, "tau_k_mean_free_times": tau,
                   "heating_per_kick": tau / per_heating, "collisions_per_second": rate,
                   "sigma_E2": [s.sigma_E2.value, s.sigma_E2.error],
                   "a2": [s.a2.value, s.a2.error],
                   "z_sigma_E2_vs_smallest_tau": z(s.sigma_E2, ref.sigma_E2),
                   "z_sigma_E2_vs_dsmc": z(s.sigma_E2, dsmc.sigma_E2),
                   "z_a2_vs_dsmc": z(s.a2, dsmc.a2),
                   "dsmc_sigma_E2": [dsmc.sigma_E2.value, dsmc.sigma_E2.error],
                   "dsmc_a2": [dsmc.a2.value, dsmc.a2.error]}
            rows.append(row)
            print(f"  {tau / per_heating:6.3g}  {tau:6.3g}  {str(s.sigma_E2):>16s}  "
                  f"{row['z_sigma_E2_vs_smallest_tau']:8.2f}  {row['z_sigma_E2_vs_dsmc']:8.2f}  "
                  f"{str(s.a2):>18s}  {row['z_a2_vs_dsmc']:8.2f}  {rate:8.3g}", flush=True)
    atomic_write_json(out / "kick_interval.json", {"N": args.N, "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
