"""Independent DSMC replicas of one homogeneous system: the mean over seeds and its error.

    .venv/bin/python bench/dsmc_replicas.py --N 100 --alpha 0.5 --thermostat stochastic \
        [--seeds 1-24] [--cpp 20000] [--out FILE.json]

Each seed is a full `granfluct run dsmc` (in a temporary directory).  Printed: the mean
over seeds of sigma_E^2, a2 and T_g with the standard error of the mean (seeds are
independent, so this error needs no autocorrelation analysis), and the ratio of the
seed-to-seed scatter of sigma_E^2 to the mean error each run quotes (blocked jackknife):
a check of the error bars.  With GRANFLUCT_PLUGIN pointing at another build, the same
command compares two versions of the plugin (for example a kernel change) at a precision
no single run gives.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from workflow import paths  # noqa: E402
from workflow.io import atomic_write_json  # noqa: E402
from workflow.runner import run_system  # noqa: E402
from workflow.schema import HomogeneousRun  # noqa: E402


def replicas(N: int, alpha: float, thermostat: str, seeds: range, cpp: float) -> dict:
    rows = []
    for seed in seeds:
        run = HomogeneousRun(method="dsmc", N=N, alpha=alpha, thermostat=thermostat, seed=seed,
                             collisions_per_particle=cpp)
        with tempfile.TemporaryDirectory() as tmp:
            s = run_system(run, Path(tmp) / "run")
        rows.append([s["sigma_E2"], s["sigma_E2_err"], s["a2"], s["T_g"]])
    r = np.array(rows)
    n = len(r)

    def mean(col):
        return {"mean": float(r[:, col].mean()), "err": float(r[:, col].std(ddof=1) / np.sqrt(n))}
    return {"N": N, "alpha": alpha, "thermostat": thermostat, "collisions_per_particle": cpp,
            "seeds": [seeds.start, seeds.stop - 1], "plugin": str(paths.plugin_path()),
            "sigma_E2": mean(0), "a2": mean(2), "T_g": mean(3),
            "scatter_over_quoted_error": float(r[:, 0].std(ddof=1) / r[:, 1].mean()),
            "runs": rows}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--N", type=int, required=True)
    ap.add_argument("--alpha", type=float, required=True)
    ap.add_argument("--thermostat", choices=("stochastic", "gaussian"), required=True)
    ap.add_argument("--seeds", default="1-24", help="first-last (inclusive)")
    ap.add_argument("--cpp", type=float, default=20000, help="production collisions per particle")
    ap.add_argument("--out", help="write the result as JSON")
    args = ap.parse_args()
    first, last = (int(x) for x in args.seeds.split("-"))
    if not 1 <= first <= last:
        ap.error(f"--seeds={args.seeds!r} is invalid: need first-last with 1 <= first <= last")
    res = replicas(args.N, args.alpha, args.thermostat, range(first, last + 1), args.cpp)
    print(f"{res['plugin']}: {last - first + 1} seeds, N={args.N} alpha={args.alpha} "
          f"{args.thermostat}")
    for k in ("sigma_E2", "a2", "T_g"):
        print(f"  {k:8s} = {res[k]['mean']:.5f} +- {res[k]['err']:.5f}")
    print(f"  scatter of sigma_E2 / quoted error = {res['scatter_over_quoted_error']:.2f}")
    if args.out:
        atomic_write_json(Path(args.out), res)
    return 0


if __name__ == "__main__":
    sys.exit(main())
