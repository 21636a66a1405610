"""Study: the homogeneously driven gas by event-driven MD beside DSMC (issue 11).

    .venv/bin/python bench/study_homogeneous_methods.py [--out results/homogeneous_methods]
        [--jobs 2] [--collisions 4000] [--sizes 100,1000]

Every system of section III's ``full`` statistics (N = 100 and 1000, alpha = 0.3, 0.5,
0.7, 0.9, 0.99, white noise and the Gaussian thermostat, density 0.04) by the two
methods, each at the same production: ``--collisions`` collisions per particle at alpha =
0.5 (a tenth of ``full``'s, errors of ~3 %), scaled with the energy's relaxation time as
section III's runs (workflow.studies).  The white noise of EDMD uses the default kick
interval (workflow.runplan.kick_interval).  Printed and written to
OUT/homogeneous_methods.json: sigma_E^2 and a2 of each method with their errors (the
blocked jackknife of the summaries), the EDMD - DSMC difference in combined standard errors
(z), and each run's collisions per second.  The runs are cached in OUT (a second call only
prints).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from bench.study_kick_interval import z  # noqa: E402
from analysis.results import summary_from_dict  # noqa: E402
from workflow.io import atomic_write_json  # noqa: E402
from workflow.studies import ALPHAS, section3_runs  # noqa: E402
from workflow.sweep import run_sweep  # noqa: E402


def rate(s) -> float:
    """Collisions per second of wall time of a run's summary."""
    return s.raw.get("collisions", float("nan")) / max(s.raw.get("wall_seconds", 0.0), 1e-9)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="results/homogeneous_methods")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--collisions", type=float, default=4000.0,
                    help="production at alpha = 0.5 (collisions per particle)")
    ap.add_argument("--sizes", default="100,1000", help="comma-separated N")
    args = ap.parse_args()
    statistics = {"collisions_per_particle": args.collisions,
                  "sizes": tuple(int(n) for n in args.sizes.split(",")), "alphas": ALPHAS,
                  "xi2_factors": (1.0,), "elastic": {}}
    dsmc = section3_runs(statistics, method="dsmc")
    edmd = section3_runs(statistics, method="edmd-homogeneous")
    runs = dsmc + edmd
    out = Path(args.out)
    failed: dict = {}
    summaries = [None if s is None else summary_from_dict(s)
                 for s in run_sweep(runs, out, jobs=args.jobs, failed=failed)]
    by_key = {(r.method, r.thermostat, r.N, r.alpha): s for r, s in zip(runs, summaries)}
    why = {(runs[i].method, runs[i].thermostat, runs[i].N, runs[i].alpha): m
           for i, m in failed.items()}
    rows = []
    print(f"{'thermostat':>10s} {'N':>5s} {'alpha':>5s}  {'sigma_E^2 DSMC':>16s}  "
          f"{'sigma_E^2 EDMD':>16s}  {'z':>6s}  {'a2 DSMC':>18s}  {'a2 EDMD':>18s}  {'z':>6s}  "
          f"{'EDMD coll/s':>11s}")
    for r in dsmc:
        d = by_key[("dsmc", r.thermostat, r.N, r.alpha)]
        e = by_key[("edmd-homogeneous", r.thermostat, r.N, r.alpha)]
        if d is None or e is None:    # e.g. an inelastic collapse of the EDMD (clusters)
            for m in ("dsmc", "edmd-homogeneous"):
                if (m, r.thermostat, r.N, r.alpha) in why:
                    msg = why[(m, r.thermostat, r.N, r.alpha)].splitlines()[0]
                    rows.append({"thermostat": r.thermostat, "N": r.N, "alpha": r.alpha,
                                 "failed": m, "message": msg})
                    print(f"{r.thermostat:>10s} {r.N:5d} {r.alpha:5.2f}  {m} failed: {msg}")
            continue
        row = {"thermostat": r.thermostat, "N": r.N, "alpha": r.alpha,
               "collisions_per_particle": r.collisions_per_particle,
               "dsmc_sigma_E2": [d.sigma_E2.value, d.sigma_E2.error],
               "edmd_sigma_E2": [e.sigma_E2.value, e.sigma_E2.error],
               "z_sigma_E2": z(e.sigma_E2, d.sigma_E2),
               "dsmc_a2": [d.a2.value, d.a2.error], "edmd_a2": [e.a2.value, e.a2.error],
               "z_a2": z(e.a2, d.a2), "edmd_collisions_per_second": rate(e),
               "dsmc_collisions_per_second": rate(d)}
        rows.append(row)
        print(f"{r.thermostat:>10s} {r.N:5d} {r.alpha:5.2f}  {str(d.sigma_E2):>16s}  "
              f"{str(e.sigma_E2):>16s}  {row['z_sigma_E2']:6.2f}  {str(d.a2):>18s}  "
              f"{str(e.a2):>18s}  {row['z_a2']:6.2f}  {row['edmd_collisions_per_second']:11.3g}",
              flush=True)
    atomic_write_json(out / "homogeneous_methods.json",
                      {"statistics": {k: v for k, v in statistics.items() if k != "elastic"},
                       "rows": rows})
    return 0


if __name__ == "__main__":
    sys.exit(main())
