"""N_f/(N d) of vibrated runs that have no summary yet (a production being extended), beside
finished ones, and the exponent of N_f(N) over them.

    .venv/bin/python bench/provisional_scan.py --runs DIR [DIR ...] [--min-N 3000] [--blocks 20]

For every run directory at or below DIR (one with run.json): a finished run's summary
numbers (analysis.scans.scan_rows); an unfinished one's from its series.dat so far, the
production window of its plan (analysis.homogeneous.production), N_f and T_E by
analysis.estimators.energy_statistics in ``--blocks`` equal blocks (the blocked jackknife
without the 10 tau_int rule, whose blocks are printed in tau_int: a provisional error bar),
and the theory's N_f/(Nd) at the run's X (docs/theory.md §V5).  Then the weighted fit
N_f ~ N^beta (analysis.scans.scan_exponent) over the rows with N >= --min-N.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from analysis import estimators, theory
from analysis.homogeneous import load_series, production
from analysis.scans import scan_exponent, scan_rows
from workflow import rundir


def provisional_row(out: Path, blocks: int) -> dict:
    """The energy statistics of an unfinished vibrated run's series so far."""
    meta = json.loads((out / rundir.RUN_JSON).read_text())
    p, der = meta["params"], dict(meta["derived"])
    data = load_series(out / rundir.SERIES, None)
    der["last_step"] = int(data[-1, 0])
    prod = production(data, der)
    N, d = int(p["N"]), 2
    s = estimators.energy_statistics(prod[:, 1], N, d, dof=N * d, dt=der["sample_dt"],
                                     block_len=len(prod) // blocks)
    X = math.sqrt(theory.a_profile(p["alpha"], d)) * theory.ell_max(N, der["L"], d)
    return {"N": N, "N_f": s["N_f"], "N_f_err": s["N_f_err"], "Nf_Nd": s["N_f"] / (N * d),
            "Nf_Nd_err": s["N_f_err"] / (N * d), "T_E": s["T_E"], "T_E_err": s["T_E_err"],
            "T_g": s["T_g"], "T_g_err": s["T_g_err"], "X": X,
            "theory_Nf_Nd": float(theory.nf_over_Nd(X)),
            "production_cpp": (der["last_step"] - der["equilibrate_steps"])
            / der["steps_per_collision_per_particle"],
            "blocks_in_tau_int": len(prod) / blocks / s["tau_int"], "provisional": True}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", nargs="+", required=True)
    ap.add_argument("--min-N", type=int, default=3000)
    ap.add_argument("--blocks", type=int, default=20)
    args = ap.parse_args()
    rows = []
    for root in args.runs:
        for meta in sorted(Path(root).rglob(rundir.RUN_JSON)):
            out = meta.parent
            if (out / rundir.SUMMARY).exists():
                rows += scan_rows(rundir.runs_below(out)[0])
            elif (out / rundir.SERIES).exists():
                rows.append(provisional_row(out, args.blocks))
    rows.sort(key=lambda r: r["N"])
    for r in rows:
        extra = (f"  provisional: {r['production_cpp']:.0f} collisions per particle, blocks of "
                 f"{r['blocks_in_tau_int']:.2g} tau_int, T_E = {r['T_E']:.4g} +- "
                 f"{r['T_E_err']:.2g}, T_g = {r['T_g']:.5g} +- {r['T_g_err']:.2g}"
                 if r.get("provisional") else "")
        print(f"N = {r['N']:6d}  X = {r['X']:.3g}  N_f/(Nd) = {r['Nf_Nd']:.4g} +- "
              f"{r['Nf_Nd_err']:.2g}  theory {r['theory_Nf_Nd']:.4g}{extra}")
    big = [r for r in rows if r["N"] >= args.min_N]
    if len(big) >= 2:
        f = scan_exponent(big)
        print(f"N_f ~ N^beta over N = {f['N']}: beta = {f['beta']:.3f} +- {f['beta_err']:.3f} "
              f"(chi2/dof {f['chi2_dof']:.2g}); the theory's slope there {f['theory_beta']:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
